// Tests for clips.cpp: generated locomotion clips are valid, captioned and deterministic.
#include "umf/generator/corpus/clips.h"

#include <gtest/gtest.h>

#include <set>

#include "test_paths.h"
#include "umf/generator/corpus/captions.h"
#include "umf/generator/text/vocab.h"
#include "umf/motion/error.h"
#include "umf/motion/metrics.h"

namespace umf::corpus {
namespace {

TEST(CorpusClipsTest, LocomotionClipsAreValidAndCaptioned) {
  const text::Vocab vocab =
      text::Vocab::load(test::bundled_vocab_path());
  std::set<std::string> names;
  for (int64_t i = 0; i < 40; ++i) {
    nn::Rng rng(clip_seed(1, i));
    const GeneratedClip clip = generate_locomotion_clip(rng);
    ASSERT_EQ(clip.scene.num_people(), 1);
    const MotionMetrics m = motion_metrics(clip.scene.people[0]);
    EXPECT_LE(m.bone_length_range_max_m, 1e-4) << i;
    EXPECT_GE(m.min_z_m, -1e-6) << i;
    EXPECT_LE(m.skating_ratio, 0.05) << i;
    EXPECT_LE(m.planted_slide_mean_mm, 2.0) << i;
    const double duration = clip.scene.people[0].duration_s();
    EXPECT_GE(duration, 1.9) << i;
    EXPECT_LE(duration, 10.1) << i;
    EXPECT_GE(clip.scene.texts.size(), 3u) << i;
    for (const std::string& caption : clip.scene.texts)
      EXPECT_TRUE(vocab.encode(caption).unknown.empty()) << caption;
    names.insert(clip.actions[0][0]["name"].get<std::string>());
  }
  EXPECT_GE(names.size(), 6u);  // the kinds and gaits are all drawn
}

// Every word any locomotion template can produce is in the vocabulary.
TEST(CorpusClipsTest, EveryLocomotionCaptionWordIsKnown) {
  const text::Vocab vocab =
      text::Vocab::load(test::bundled_vocab_path());
  for (int kind = 0; kind <= 5; ++kind)
    for (int gait = 0; gait < 3; ++gait)
      for (bool left : {false, true}) {
        LocomotionParams p;
        p.kind = static_cast<LocomotionKind>(kind);
        p.gait = static_cast<Gait>(gait);
        p.turn_left = p.move_left = left;
        for (double speed : {0.5, 1.35, 5.0}) {
          p.speed_mps = speed;
          for (const std::string& s : all_expansions(locomotion_caption_template(p)))
            EXPECT_TRUE(vocab.encode(s).unknown.empty()) << s;
        }
      }
}

TEST(CorpusClipsTest, SameSeedSameClip) {
  nn::Rng a(clip_seed(7, 3)), b(clip_seed(7, 3)), c(clip_seed(7, 4));
  const GeneratedClip x = generate_locomotion_clip(a), y = generate_locomotion_clip(b);
  EXPECT_EQ(x.scene.people[0].p_W, y.scene.people[0].p_W);
  EXPECT_EQ(x.scene.texts, y.scene.texts);
  EXPECT_EQ(x.actions, y.actions);
  EXPECT_NE(generate_locomotion_clip(c).scene.people[0].p_W, x.scene.people[0].p_W);
  EXPECT_NE(clip_seed(7, 3), clip_seed(7, 4));
  EXPECT_NE(clip_seed(7, 3), clip_seed(8, 3));
}

TEST(CorpusClipsTest, CaptionsFollowTheParameters) {
  LocomotionParams p;
  p.kind = LocomotionKind::kCurved;
  p.turn_left = false;
  for (const std::string& s : all_expansions(locomotion_caption_template(p))) {
    EXPECT_EQ(s.find("left"), std::string::npos) << s;
    EXPECT_EQ(s.find("counterclockwise"), std::string::npos) << s;
  }
  p.kind = LocomotionKind::kSideways;
  p.move_left = true;
  for (const std::string& s : all_expansions(locomotion_caption_template(p)))
    EXPECT_NE(s.find("left"), std::string::npos) << s;
}

}  // namespace
}  // namespace umf::corpus

namespace umf::corpus {
namespace {

TEST(CorpusClipsTest, ActionClipsAreValidSequencesWithCaptions) {
  const text::Vocab vocab =
      text::Vocab::load(test::bundled_vocab_path());
  std::set<std::string> names;
  int sequences = 0;
  for (int64_t i = 0; i < 40; ++i) {
    nn::Rng rng(clip_seed(2, i));
    const GeneratedClip clip = generate_action_clip(rng);
    ASSERT_EQ(clip.scene.num_people(), 1);
    const Motion& m = clip.scene.people[0];
    EXPECT_GE(m.duration_s(), 2.0 - 1e-9) << i;
    EXPECT_LE(m.duration_s(), 10.0 + 1e-9) << i;
    const MotionMetrics metrics = motion_metrics(m);
    EXPECT_LE(metrics.bone_length_range_max_m, 1e-4) << i;
    EXPECT_GE(metrics.min_z_m, -1e-6) << i;
    EXPECT_LE(metrics.skating_ratio, 0.05) << i;
    EXPECT_LE(metrics.jitter_mean_m_per_s3, 150.0) << i;
    EXPECT_GE(clip.scene.texts.size(), 3u) << i;
    for (const std::string& caption : clip.scene.texts)
      EXPECT_TRUE(vocab.encode(caption).unknown.empty()) << caption;
    const auto& actions = clip.actions[0];
    sequences += actions.size() > 1;
    for (const auto& a : actions) names.insert(a["name"].get<std::string>());
    if (actions.size() > 1) {  // a sequence is captioned as one
      for (const std::string& caption : clip.scene.texts)
        EXPECT_TRUE(caption.find("then") != std::string::npos ||
                    caption.find("after that") != std::string::npos)
            << caption;
    }
  }
  EXPECT_GE(names.size(), 10u);
  EXPECT_GE(sequences, 4);
}

}  // namespace
}  // namespace umf::corpus
