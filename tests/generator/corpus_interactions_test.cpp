// Tests for interactions.cpp: two-person clips keep people apart, describe both roles.
#include "umf/generator/corpus/interactions.h"

#include <gtest/gtest.h>

#include "test_paths.h"
#include "umf/generator/text/vocab.h"
#include "umf/motion/error.h"
#include "umf/motion/metrics.h"

namespace umf::corpus {
namespace {

TEST(CorpusInteractionsTest, ComposedInteractionsKeepPeopleApartAndDescribeBoth) {
  const text::Vocab vocab =
      text::Vocab::load(test::bundled_vocab_path());
  for (const std::string& name : composed_interactions())
    for (int64_t i = 0; i < 6; ++i) {
      nn::Rng rng(clip_seed(5, i));
      const GeneratedClip clip = generate_interaction_clip(rng, name);
      SCOPED_TRACE(name + " seed " + std::to_string(i));
      ASSERT_EQ(clip.scene.num_people(), 2);
      EXPECT_EQ(clip.scene.people[0].num_frames(), clip.scene.people[1].num_frames());
      for (const Motion& m : clip.scene.people) {
        const MotionMetrics metrics = motion_metrics(m);
        EXPECT_LE(metrics.bone_length_range_max_m, 1e-4);
        EXPECT_GE(metrics.min_z_m, -1e-6);
        EXPECT_LE(metrics.skating_ratio, 0.05);
      }
      EXPECT_GT(scene_separation(clip.scene).min_clearance_m, 0.05);
      ASSERT_EQ(clip.actions.size(), 2u);
      EXPECT_GE(clip.scene.texts.size(), 3u);
      for (const std::string& caption : clip.scene.texts)
        EXPECT_TRUE(vocab.encode(caption).unknown.empty()) << caption;
      EXPECT_EQ(clip.scene.source["interaction"], name);
    }
  nn::Rng rng(1);
  EXPECT_THROW(generate_interaction_clip(rng, "juggle"), Error);
}

}  // namespace
}  // namespace umf::corpus
