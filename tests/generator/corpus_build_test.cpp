// Tests for build.cpp: the clip mix, ids, and the corpus folder writer (deterministic,
// byte-identical whatever the thread count, nothing left behind on bad options).
#include "umf/generator/corpus/build.h"

#include <gtest/gtest.h>

#include <map>
#include <set>

#include "test_paths.h"
#include "umf/generator/corpus/validity.h"
#include "umf/generator/data/corpus_io.h"
#include "umf/generator/data/dataset.h"
#include "umf/motion/error.h"
#include "umf/motion/io.h"

namespace umf::corpus {
namespace {
namespace fs = std::filesystem;

TEST(CorpusBuildTest, ClipIdsArePaddedAndOrdered) {
  EXPECT_EQ(corpus_clip_id(0), "umf_000000");
  EXPECT_EQ(corpus_clip_id(42), "umf_000042");
  EXPECT_EQ(corpus_clip_id(12345678), "umf_12345678");
  EXPECT_THROW(corpus_clip_id(-1), Error);
}

TEST(CorpusBuildTest, PeopleFollowTheMixAndTheRange) {
  std::map<int, int> counts;
  for (int64_t i = 0; i < 2000; ++i) ++counts[corpus_clip_people(1, i, 1, 6)];
  ASSERT_EQ(counts.size(), 6u);
  EXPECT_NEAR(counts[1] / 2000.0, 0.40, 0.04);
  EXPECT_NEAR(counts[2] / 2000.0, 0.35, 0.04);
  for (int n = 3; n <= 6; ++n) EXPECT_NEAR(counts[n] / 2000.0, 0.0625, 0.02) << n;
  for (int64_t i = 0; i < 200; ++i) {
    EXPECT_EQ(corpus_clip_people(3, i, 2, 2), 2);
    const int n = corpus_clip_people(3, i, 3, 5);
    EXPECT_GE(n, 3);
    EXPECT_LE(n, 5);
  }
  EXPECT_THROW(corpus_clip_people(1, 0, 0, 3), Error);
  EXPECT_THROW(corpus_clip_people(1, 0, 4, 3), Error);
  EXPECT_THROW(corpus_clip_people(1, 0, 1, 7), Error);
}

TEST(CorpusBuildTest, GeneratedClipsAreDeterministicAndHaveTheirPeople) {
  for (int64_t i = 0; i < 12; ++i) {
    const GeneratedClip a = corpus_generate_clip(9, i), b = corpus_generate_clip(9, i);
    EXPECT_EQ(a.scene.num_people(), corpus_clip_people(9, i, 1, 6)) << i;
    ASSERT_EQ(a.scene.num_people(), b.scene.num_people());
    for (int p = 0; p < a.scene.num_people(); ++p)
      EXPECT_EQ(a.scene.people[p].p_W, b.scene.people[p].p_W);
    EXPECT_EQ(a.scene.texts, b.scene.texts);
    EXPECT_EQ(a.actions, b.actions);
    EXPECT_EQ(a.actions.size(), static_cast<size_t>(a.scene.num_people()));
  }
}

// Every file under root, relative path -> bytes.
std::map<std::string, std::string> folder_bytes(const fs::path& root) {
  std::map<std::string, std::string> files;
  for (const auto& entry : fs::recursive_directory_iterator(root))
    if (entry.is_regular_file()) {
      const auto bytes = read_file_bytes(entry.path());
      files[fs::relative(entry.path(), root).string()] = std::string(bytes.begin(), bytes.end());
    }
  return files;
}

TEST(CorpusBuildTest, SameSeedGivesByteIdenticalFoldersWhateverTheThreads) {
  const fs::path dir = test::scratch_dir();
  CorpusBuildOptions options;
  options.clips = 24;
  options.seed = 5;
  options.out = dir / "one";
  options.threads = 1;
  int64_t last_done = 0;
  options.progress = [&](int64_t done, int64_t total) {
    EXPECT_EQ(done, last_done + 1);
    EXPECT_EQ(total, 24);
    last_done = done;
  };
  const CorpusBuildReport report = corpus_build(options);
  EXPECT_EQ(report.clips, 24);
  EXPECT_EQ(last_done, 24);
  options.progress = nullptr;
  options.out = dir / "two";
  options.threads = 2;
  corpus_build(options);
  const auto one = folder_bytes(dir / "one"), two = folder_bytes(dir / "two");
  EXPECT_EQ(one.size(), 2u * 24u + 3u);  // motions, texts, three splits
  EXPECT_TRUE(one == two);

  options.seed = 6;
  options.out = dir / "three";
  corpus_build(options);
  EXPECT_NE(folder_bytes(dir / "three").at("motions/umf_000000.npz"), one.at("motions/umf_000000.npz"));

  // the splits hold every id once, and the folder reads as a dataset
  std::set<std::string> ids;
  int64_t listed = 0;
  for (const char* split : {"train", "val", "test"}) {
    const data::DatasetIndex index = data::dataset_open(dir / "one", split);
    listed += static_cast<int64_t>(index.ids.size());
    ids.insert(index.ids.begin(), index.ids.end());
    for (size_t i = 0; i < index.ids.size(); ++i) {
      const Scene scene = data::dataset_clip(index, i);
      EXPECT_GE(scene.texts.size(), 3u) << index.ids[i];
      EXPECT_TRUE(scene.extra_meta.contains("actions")) << index.ids[i];
    }
  }
  EXPECT_EQ(listed, 24);
  EXPECT_EQ(ids.size(), 24u);
  for (const auto& entry : fs::directory_iterator(dir))  // no partial folder left behind
    EXPECT_EQ(entry.path().filename().string().find(".partial"), std::string::npos);
}

TEST(CorpusBuildTest, RefusesBadOptionsAndWritesNothing) {
  const fs::path dir = test::scratch_dir();
  CorpusBuildOptions options;
  options.out = dir / "c";
  options.clips = 0;
  EXPECT_THROW(corpus_build(options), Error);
  options.clips = 2;
  options.min_people = 0;
  EXPECT_THROW(corpus_build(options), Error);
  options.min_people = 1;
  options.max_people = 7;
  EXPECT_THROW(corpus_build(options), Error);
  EXPECT_FALSE(fs::exists(dir / "c"));
  // a folder with something in it is left alone
  fs::create_directories(dir / "full");
  write_file_atomic(dir / "full" / "keep.txt", std::string("mine\n"));
  options.max_people = 2;
  options.out = dir / "full";
  try {
    corpus_build(options);
    ADD_FAILURE() << "built into a folder that was not empty";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("not empty"), std::string::npos) << e.what();
  }
  EXPECT_EQ(folder_bytes(dir / "full").size(), 1u);
  // an empty folder is fine
  fs::create_directories(dir / "empty");
  options.out = dir / "empty";
  EXPECT_EQ(corpus_build(options).clips, 2);
  EXPECT_TRUE(fs::exists(dir / "empty" / "train.txt"));
}

// corpus_check reads a built folder back: every clip valid, then one clip broken on disk is found.
TEST(CorpusBuildTest, CheckFindsABrokenClipInABuiltFolder) {
  const fs::path dir = test::scratch_dir();
  CorpusBuildOptions options;
  options.out = dir / "c";
  options.clips = 12;
  options.seed = 4;
  corpus_build(options);
  CorpusCheck check = corpus_check(dir / "c", {}, 2);
  EXPECT_EQ(check.clips, 12);
  EXPECT_EQ(check.invalid_clips, 0) << (check.problems.empty() ? "" : check.problems[0]);
  EXPECT_LE(check.skating_ratio, 0.10);
  EXPECT_GT(check.worst.frame_pairs, 12 * 59);

  // clip 3 with one wrist pulled 5 cm off its forearm in one frame
  GeneratedClip clip = corpus_generate_clip(4, 3);
  clip.scene.people[0].joint(20, kRightWrist) += Eigen::Vector3f(0.05f, 0.0f, 0.0f);
  data::corpus_write_clip(dir / "c", corpus_clip_id(3), clip.scene, clip.actions);
  check = corpus_check(dir / "c", {}, 1);
  EXPECT_EQ(check.invalid_clips, 1);
  ASSERT_FALSE(check.problems.empty());
  EXPECT_EQ(check.problems[0].rfind(corpus_clip_id(3) + ": ", 0), 0u) << check.problems[0];
  EXPECT_THROW(corpus_check(dir / "nothing"), Error);
}

}  // namespace
}  // namespace umf::corpus
