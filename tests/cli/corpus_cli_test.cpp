// Tests for `umf corpus build` and `umf corpus stats` on a built corpus.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "cli_run.h"
#include "test_paths.h"

namespace umf {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;
using test::RunResult;
using test::run_umf;

TEST(CorpusCliTest, BuildsACorpusThatStatsDescribes) {
  const fs::path dir = test::scratch_dir();
  const std::string out = (dir / "corpus").string();
  RunResult r = run_umf("corpus build --out " + out + " --clips 40 --seed 3", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("wrote 40 clips"));
  EXPECT_THAT(r.err, HasSubstr("100% 40/40 clips"));  // the progress (no terminal: lines)
  r = run_umf("corpus stats --json " + out, dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto stats = nlohmann::json::parse(r.out);
  EXPECT_EQ(stats["clips"], 40);
  EXPECT_GE(stats["captions"].get<int>(), 120);
  EXPECT_TRUE(stats["missing_words"].empty()) << stats["missing_words"];
  EXPECT_GE(stats["clips_per_action"].size(), 8u);
  EXPECT_GE(stats["clips_per_people"].size(), 3u);
  r = run_umf("corpus stats " + out, dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("40 clips"));
  EXPECT_THAT(r.out, HasSubstr("people 1"));
  r = run_umf("corpus check --json " + out, dir);
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  const auto check = nlohmann::json::parse(r.out);
  EXPECT_EQ(check["clips"], 40);
  EXPECT_EQ(check["invalid_clips"], 0);
  EXPECT_LE(check["skating_ratio"].get<double>(), 0.10);
  r = run_umf("corpus check " + out, dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("40 procedural clips checked"));
}

TEST(CorpusCliTest, PeopleOptionLimitsTheClips) {
  const fs::path dir = test::scratch_dir();
  const std::string out = (dir / "pairs").string();
  RunResult r = run_umf("corpus build --out " + out + " --clips 6 --seed 2 --people 2 --quiet", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  r = run_umf("corpus stats --json " + out, dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto stats = nlohmann::json::parse(r.out);
  EXPECT_EQ(stats["clips_per_people"].size(), 1u);
  EXPECT_EQ(stats["clips_per_people"]["2"], 6);
}

TEST(CorpusCliTest, BadBuildOptionsFailInOneLineAndWriteNothing) {
  const fs::path dir = test::scratch_dir();
  const std::string out = (dir / "c").string();
  for (const std::string args :
       {"--people 0-3", "--people 3-2", "--people 7", "--people two", "--clips 0"}) {
    SCOPED_TRACE(args);
    const RunResult r = run_umf("corpus build --out " + out + " --clips 3 " + args, dir);
    EXPECT_NE(r.exit_code, 0);
    // the first line names the option (CLI11's usage errors add a "Run with --help" line)
    const std::string first = r.err.substr(0, r.err.find('\n'));
    EXPECT_NE(first.find(args.substr(0, args.find(' '))), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out));
  }
  fs::create_directories(dir / "busy");
  { std::ofstream(dir / "busy" / "notes.txt") << "keep\n"; }
  const RunResult r = run_umf("corpus build --out " + (dir / "busy").string() + " --clips 3", dir);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr("busy"));
  EXPECT_THAT(r.err, HasSubstr("not empty"));
}

}  // namespace
}  // namespace umf
