// Tests for `umf vocab build|check|info`: exit codes, summaries, messages, the bundled file.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <fstream>
#include <sstream>

#include "cli_run.h"
#include "test_paths.h"

namespace umf {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
namespace fs = std::filesystem;

using test::run_umf;
using test::slurp;

fs::path write_file(const fs::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

// Five words in the wink layout: 3 dims, then the l2 norm, then the word index.
const char* kTinyWink =
    R"({"precision":8,"l2NormIndex":3,"wordIndex":4,"size":5,"dimensions":3,)"
    R"("words":["the",",","walks","person","cartwheel"],)"
    R"("vectors":{"the":[1,2,2,3,0],",":[0,3,4,5,1],"walks":[2,-3,6,7,2],"person":[1,4,-8,9,3],)"
    R"("cartwheel":[-2,6,9,11,4]},"unkVector":[0,0,0,0,-1]})";

TEST(VocabCliTest, BuildsFromWinkJsonWithAWordList) {
  const fs::path dir = test::scratch_dir();
  const fs::path json = write_file(dir / "tiny.json", kTinyWink);
  const fs::path list = write_file(dir / "list.txt", "# extra\ncartwheel\nbackflip\n");
  const fs::path out = dir / "sub" / "tiny.vocab";
  test::RunResult r = run_umf("vocab build --embeddings " + json.string() + " --size 3 --words " +
                             list.string() + " --dtype f32 --out " + out.string(),
                         dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(out));
  EXPECT_THAT(r.out, HasSubstr("words      4 (3 most frequent, 1 added from the list, 0 aliases)"));
  EXPECT_THAT(r.out, HasSubstr("dims       3"));
  EXPECT_THAT(r.out, HasSubstr("dtype      f32"));
  EXPECT_THAT(r.out, HasSubstr("bytes      " + std::to_string(fs::file_size(out))));
  EXPECT_THAT(r.out, HasSubstr("added      1: cartwheel"));
  EXPECT_THAT(r.out, HasSubstr("not found  1: backflip"));
  EXPECT_THAT(r.err,
              HasSubstr("warning: " + list.string() + ": 'backflip' is not in the embeddings"));

  r = run_umf("vocab info --vocab " + out.string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("words      4"));
  EXPECT_THAT(r.out, HasSubstr("dims       3"));
  EXPECT_THAT(r.out, HasSubstr("dtype      f32"));
  EXPECT_THAT(r.out, HasSubstr("first      the , walks cartwheel"));

  EXPECT_EQ(run_umf("vocab check 'The cartwheel, walks' --vocab " + out.string(), dir).exit_code,
            0);
  r = run_umf("vocab check 'the person walks' --vocab " + out.string(), dir);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.out, HasSubstr("the <unk:person> walks"));

  // f16 by default, and no list
  r = run_umf(
      "vocab build --embeddings " + json.string() + " --out " + (dir / "all.vocab").string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("words      5 (5 most frequent, 0 added from the list, 0 aliases)"));
  EXPECT_THAT(r.out, HasSubstr("dtype      f16"));
  EXPECT_EQ(r.err, "");
}

TEST(VocabCliTest, BadInputExitsWithOneAndUsageErrorsWithTwo) {
  const fs::path dir = test::scratch_dir();
  const fs::path json = write_file(dir / "tiny.json", kTinyWink);
  EXPECT_EQ(run_umf("vocab", dir).exit_code, 2);
  EXPECT_EQ(run_umf("vocab build --embeddings " + json.string(), dir).exit_code, 2);  // no --out
  EXPECT_EQ(run_umf("vocab build --embeddings x.json --dtype bf16 --out x.vocab", dir).exit_code,
            2);
  EXPECT_EQ(run_umf("vocab build --embeddings x.json --size 0 --out x.vocab", dir).exit_code, 2);
  EXPECT_EQ(run_umf("vocab check", dir).exit_code, 2);

  test::RunResult r = run_umf("vocab build --embeddings " + (dir / "missing.json").string() + " --out " +
                             (dir / "x.vocab").string(),
                         dir);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr("missing.json: cannot open"));
  EXPECT_FALSE(fs::exists(dir / "x.vocab"));

  const fs::path broken = write_file(dir / "broken.json", std::string(kTinyWink).substr(0, 120));
  r = run_umf(
      "vocab build --embeddings " + broken.string() + " --out " + (dir / "x.vocab").string(), dir);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr("broken.json: JSON error at byte"));

  const fs::path list = write_file(dir / "list.txt", "Cartwheel\n");
  r = run_umf("vocab build --embeddings " + json.string() + " --words " + list.string() +
                    " --out " + (dir / "x.vocab").string(),
                dir);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr("list.txt: line 1: 'Cartwheel' is not lower case"));

  const fs::path junk = write_file(dir / "junk.vocab", "UMFVOCAB but not really a vocabulary");
  r = run_umf("vocab info --vocab " + junk.string(), dir);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr("junk.vocab:"));
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;  // one line
  r = run_umf("vocab check walks --vocab " + (dir / "none.vocab").string(), dir);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr("none.vocab"));
}

TEST(VocabCliTest, ChecksTextAgainstTheBundledVocabulary) {
  const fs::path dir = test::scratch_dir();
  test::RunResult r = run_umf("vocab check 'a person walks'", dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("a person walks\n3 tokens, 0 unknown"));
  EXPECT_EQ(r.err, "");

  r = run_umf("vocab check 'A person glorpflinks counterclockwise, then zzyzxq.'", dir);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.out,
              HasSubstr("a person <unk:glorpflinks> counterclockwise , then <unk:zzyzxq> ."));
  EXPECT_THAT(r.err, HasSubstr("unknown words (2): glorpflinks zzyzxq"));
  EXPECT_THAT(r.err, Not(HasSubstr("counterclockwise")));

  r = run_umf("vocab info", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("wink-sg100d-30k.vocab"));
  EXPECT_THAT(r.out, HasSubstr("dims       100"));
  EXPECT_THAT(r.out, HasSubstr("dtype      f16"));
}

TEST(VocabCliTest, FindsTheBundledFileThroughUmfModelsDir) {
  const fs::path dir = test::scratch_dir();
  const fs::path json = write_file(dir / "tiny.json", kTinyWink);
  const fs::path models = dir / "models";
  test::RunResult r = run_umf("vocab build --embeddings " + json.string() + " --out " +
                             (models / "vocab" / "wink-sg100d-30k.vocab").string(),
                         dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = run_umf("vocab info", dir, "UMF_MODELS_DIR=" + models.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("words      5"));
  r = run_umf("vocab check walks", dir, "UMF_MODELS_DIR=" + (dir / "empty").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr("UMF_MODELS_DIR"));
}

}  // namespace
}  // namespace umf
