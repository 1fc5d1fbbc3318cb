// Tests for corpus_io.cpp: writing clips, splits, adding real clips, statistics.
#include "umf/generator/data/corpus_io.h"

#include <gtest/gtest.h>

#include "test_paths.h"
#include "umf/generator/data/dataset.h"
#include "umf/motion/error.h"
#include "umf/motion/importers.h"
#include "umf/motion/io.h"
#include "umf/motion/scene_io.h"

namespace umf::data {
namespace {

namespace fs = std::filesystem;

Scene standing_scene(int people, int64_t frames) {
  Scene scene;
  for (int p = 0; p < people; ++p) {
    Motion m(frames, 30.0);
    for (int64_t t = 0; t < frames; ++t) {
      std::array<Eigen::Vector3d, kNumJoints> x;
      x[0] = Eigen::Vector3d(0.01 * t, 1.5 * p, 0.95);
      for (int j = 1; j < kNumJoints; ++j)
        x[j] = x[kParents[j]] + kRestBoneLengths_m[j] * yup_to_zup(kRestDirections_H[j]);
      for (int j = 0; j < kNumJoints; ++j) m.joint(t, j) = x[j].cast<float>();
    }
    scene.people.push_back(m);
  }
  return scene;
}

TEST(CorpusIoTest, CaptionLinesFollowHumanMl3d) {
  EXPECT_EQ(caption_line("A person walks, then waves."),
            "A person walks, then waves.#a person walks , then waves .#0.0#0.0");
  const auto parsed = humanml3d_parse_captions(caption_line("two people hug.") + "\n", "t");
  ASSERT_EQ(parsed.size(), 1u);
  EXPECT_EQ(parsed[0].text, "two people hug.");
}

TEST(CorpusIoTest, SplitsAreStableAndNearEightyFiveFifteen) {
  std::map<std::string, int> counts;
  for (int i = 0; i < 4000; ++i) ++counts[split_for("clip" + std::to_string(i), 1)];
  EXPECT_NEAR(counts["train"] / 4000.0, 0.80, 0.02);
  EXPECT_NEAR(counts["val"] / 4000.0, 0.05, 0.01);
  EXPECT_NEAR(counts["test"] / 4000.0, 0.15, 0.02);
  EXPECT_EQ(split_for("clip7", 1), split_for("clip7", 1));
  int differ = 0;
  for (int i = 0; i < 100; ++i) {
    const std::string id = "clip" + std::to_string(i);
    differ += split_for(id, 1) != split_for(id, 2);
  }
  EXPECT_GT(differ, 10);
}

TEST(CorpusIoTest, WrittenClipsReadBackWithActionsAndStats) {
  const fs::path root = test::scratch_dir() / "corpus";
  Scene a = standing_scene(1, 60);
  a.texts = {"a person walks forward.", "someone walks ahead slowly."};
  Scene b = standing_scene(2, 90);
  b.texts = {"two people walk side by side."};
  corpus_write_clip(root, "a", a, nlohmann::json::array({nlohmann::json::array({{{"name", "walk"}, {"params", {{"speed_m_per_s", 1.2}}}}})}));
  corpus_write_clip(root, "b", b, nlohmann::json::array({nlohmann::json::array({{{"name", "walk_side_by_side"}}}),
                                                         nlohmann::json::array({{{"name", "walk_side_by_side"}}})}));
  corpus_append_split(root, "train", {"a"});
  corpus_append_split(root, "test", {"b"});
  const DatasetIndex index = dataset_open(root, "train");
  const Scene back = dataset_clip(index, 0);
  EXPECT_EQ(back.texts, a.texts);
  EXPECT_EQ(back.extra_meta["actions"][0][0]["name"], "walk");

  const text::Vocab vocab = text::Vocab::load(test::bundled_vocab_path());
  const CorpusStats stats = corpus_stats(root, &vocab);
  EXPECT_EQ(stats.clips, 2);
  EXPECT_EQ(stats.clips_per_people.at(1), 1);
  EXPECT_EQ(stats.clips_per_people.at(2), 1);
  EXPECT_EQ(stats.clips_per_action.at("walk"), 1);
  EXPECT_EQ(stats.clips_per_action.at("walk_side_by_side"), 1);
  EXPECT_EQ(stats.captions, 3);
  EXPECT_NEAR(stats.max_duration_s, 89.0 / 30.0, 1e-9);
  EXPECT_TRUE(stats.missing_words.empty());
}

TEST(CorpusIoTest, AddsRealClipsAndRefusesClashes) {
  UMF_REQUIRE_SHARED_DATA();
  const fs::path dir = test::scratch_dir();
  const auto h3d = test::shared_data_dir() / "humanml3d";
  scene_write(dir / "000000.npz",
              import_humanml3d(h3d / "000000_new_joints.npy", h3d / "000000_texts.txt"));
  const fs::path root = dir / "corpus";
  EXPECT_EQ(corpus_add(root, {dir / "000000.npz"}, "train"), std::vector<std::string>{"000000"});
  const CorpusStats stats = corpus_stats(root, nullptr);
  EXPECT_EQ(stats.clips, 1);
  EXPECT_EQ(stats.captions, 4);
  EXPECT_EQ(stats.clips_per_action.at("real:humanml3d"), 1);
  // the same id again, and a scene without captions: errors, nothing written
  EXPECT_THROW(corpus_add(root, {dir / "000000.npz"}, "train"), Error);
  Scene bare = standing_scene(1, 10);
  scene_write(dir / "bare.npz", bare);
  EXPECT_THROW(corpus_add(root, {dir / "bare.npz"}, "train"), Error);
  EXPECT_FALSE(fs::exists(root / "motions" / "bare.npz"));
  EXPECT_THROW(corpus_add(root, {dir / "000000.npz"}, "holdout"), Error);
}

TEST(CorpusIoTest, StatsReportMissingWords) {
  const fs::path root = test::scratch_dir() / "corpus";
  Scene a = standing_scene(1, 30);
  a.texts = {"a person zorbles twice."};
  corpus_write_clip(root, "a", a, nlohmann::json());
  corpus_append_split(root, "train", {"a"});
  const text::Vocab vocab = text::Vocab::load(test::bundled_vocab_path());
  const CorpusStats stats = corpus_stats(root, &vocab);
  EXPECT_EQ(stats.missing_words, std::vector<std::string>{"zorbles"});
}

}  // namespace
}  // namespace umf::data
