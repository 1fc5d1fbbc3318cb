// Tests for clips.cpp: generated locomotion clips are valid, captioned and deterministic.
#include "umf/generator/corpus/clips.h"

#include <gtest/gtest.h>

#include <set>

#include "test_paths.h"
#include "umf/generator/corpus/build.h"
#include "umf/generator/corpus/captions.h"
#include "umf/generator/corpus/validity.h"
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

namespace umf::corpus {
namespace {

// mean horizontal slide of the toe joints over frame pairs within 1 cm of their lowest height
// (the rig's toes rest at 0.035 m), mm per frame
double planted_slide_mm(const Motion& m) {
  double sum = 0.0;
  int64_t n = 0;
  for (int f : {kLeftFoot, kRightFoot}) {
    double lowest = 1e9;
    for (int64_t t = 0; t < m.num_frames(); ++t) lowest = std::min(lowest, m.joint_d(t, f).z());
    for (int64_t t = 0; t + 1 < m.num_frames(); ++t) {
      const Eigen::Vector3d a = m.joint_d(t, f), b = m.joint_d(t + 1, f);
      if (a.z() < lowest + 0.01 && b.z() < lowest + 0.01) sum += (b - a).head<2>().norm(), ++n;
    }
  }
  return n > 0 ? 1000.0 * sum / static_cast<double>(n) : 0.0;
}

TEST(CorpusClipsTest, SequenceClipsMixLocomotionAndActionsSeamlessly) {
  const text::Vocab vocab = text::Vocab::load(test::bundled_vocab_path());
  std::set<std::string> names;
  int threes = 0;
  double worst_jitter = 0.0, worst_skating = 0.0, worst_slide = 0.0, skating_sum = 0.0;
  constexpr int kClips = 30;
  for (int64_t i = 0; i < kClips; ++i) {
    nn::Rng rng(clip_seed(3, i));
    const GeneratedClip clip = generate_sequence_clip(rng);
    ASSERT_EQ(clip.scene.num_people(), 1);
    const Motion& m = clip.scene.people[0];
    SCOPED_TRACE(clip.actions.dump());
    EXPECT_GE(m.duration_s(), 2.0 - 1e-9);
    EXPECT_LE(m.duration_s(), 10.0 + 1e-9);
    const MotionMetrics metrics = motion_metrics(m);
    EXPECT_LE(metrics.bone_length_range_max_m, 1e-4);
    EXPECT_GE(metrics.min_z_m, -1e-6);
    EXPECT_LE(metrics.skating_ratio, 0.05);
    EXPECT_LE(planted_slide_mm(m), 2.0);
    // a join with a velocity jump would show as a spike: the max stays in the gaits' range
    EXPECT_LE(metrics.jitter_mean_m_per_s3, 450.0);
    worst_jitter = std::max(worst_jitter, metrics.jitter_mean_m_per_s3);
    worst_skating = std::max(worst_skating, metrics.skating_ratio);
    worst_slide = std::max(worst_slide, planted_slide_mm(m));
    skating_sum += metrics.skating_ratio;
    const auto& actions = clip.actions[0];
    ASSERT_GE(actions.size(), 2u);
    ASSERT_LE(actions.size(), 3u);
    threes += actions.size() == 3;
    if (i < 6) std::printf("  %s (%.1f s)\n", clip.scene.texts[0].c_str(), m.duration_s());
    bool loco = false;
    for (const auto& a : actions) {
      names.insert(a["name"].get<std::string>());
      loco |= a["params"].contains("start_standing");
    }
    EXPECT_TRUE(loco);
    EXPECT_GE(clip.scene.texts.size(), 3u);
    for (const std::string& caption : clip.scene.texts) {
      EXPECT_TRUE(vocab.encode(caption).unknown.empty()) << caption;
      EXPECT_TRUE(caption.find("then") != std::string::npos ||
                  caption.find("after that") != std::string::npos)
          << caption;
    }
  }
  std::printf("sequences: worst jitter %.1f m/s^3, worst skating %.4f (mean %.4f), worst slide "
              "%.3f mm, %zu names, %d of %d with three segments\n",
              worst_jitter, worst_skating, skating_sum / kClips, worst_slide, names.size(), threes,
              kClips);
  EXPECT_GE(names.size(), 12u);
  EXPECT_GE(threes, 3);
}

TEST(CorpusClipsTest, SameSeedSameSequence) {
  nn::Rng a(clip_seed(9, 1)), b(clip_seed(9, 1));
  const GeneratedClip x = generate_sequence_clip(a), y = generate_sequence_clip(b);
  EXPECT_EQ(x.scene.people[0].p_W, y.scene.people[0].p_W);
  EXPECT_EQ(x.scene.texts, y.scene.texts);
  EXPECT_EQ(x.actions, y.actions);
}

}  // namespace
}  // namespace umf::corpus

namespace umf::corpus {
namespace {

// Speed words agree with the verbs: no "sprints ... slowly", "strolls quickly", "runs slowly
// quickly"; stroll only when slow, sprint and race only when fast.
TEST(CorpusClipsTest, SpeedWordsMatchTheVerbs) {
  for (int kind : {0, 1})
    for (int gait = 0; gait < 3; ++gait)
      for (double f : {0.7, 1.0, 1.3}) {
        LocomotionParams p;
        p.kind = static_cast<LocomotionKind>(kind);
        p.gait = static_cast<Gait>(gait);
        p.speed_mps = f * locomotion_default_speed(p.kind, p.gait);
        for (const std::string& s : all_expansions(locomotion_caption_template(p))) {
          const bool slow = s.find("slow") != std::string::npos || s.find("leisurely") != std::string::npos;
          const bool fast = s.find("quickly") != std::string::npos || s.find("fast") != std::string::npos ||
                            s.find("brisk") != std::string::npos || s.find("full speed") != std::string::npos;
          EXPECT_FALSE(slow && fast) << s;
          if (s.find("sprints") != std::string::npos || s.find("races") != std::string::npos) {
            EXPECT_GT(f, 1.2) << s;
          }
          if (s.find("strolls") != std::string::npos) {
            EXPECT_LT(f, 0.8) << s;
          }
          if (f > 1.2) {
            EXPECT_FALSE(slow) << s;
          }
          if (f < 0.8) {
            EXPECT_FALSE(fast) << s;
          }
        }
      }
}

// Regression: clips 2423, 4069 and 5935 of the seed-1 corpus are sequences of tall characters
// (height factor 1.135..1.145) with short standing-to-standing locomotion segments (walk
// backward 2.68 s, walk sideways 2.57 s, walk 2.52 s): each foot stepped once, from its start
// spot straight to its end spot, so no footstep fitted the pelvis height and it stayed at its
// 1e9 m sentinel (joints at 2.5e9 m/s, bones 64 m off in float). They are whole now. Clips
// 3831, 11003, 12482 and 14627 (short fast curved runs from standing to standing, feet at
// 15.1..15.2 m/s with the longer running step) draw such a segment again.
TEST(CorpusClipsTest, ShortSequenceSegmentsOfTallCharactersStayWhole) {
  for (int64_t index : {2423, 4069, 5935, 3831, 11003, 12482, 14627}) {
    SCOPED_TRACE("clip " + std::to_string(index));
    const GeneratedClip clip = corpus_generate_clip(1, index);
    const ClipValidity v = clip_validity(clip.scene);
    for (const std::string& problem : v.problems) ADD_FAILURE() << problem;
    EXPECT_LE(v.bone_range_m, 1e-4);
    EXPECT_LE(v.max_joint_speed_m_per_s, 15.0);
  }
  // sequence clips over many seeds: every one valid (a locomotion segment that cannot be
  // synthesised throws and is drawn again)
  int sequences = 0;
  for (uint64_t seed = 0; seed < 150; ++seed) {
    nn::Rng rng(seed);
    const GeneratedClip clip = generate_sequence_clip(rng, 1);
    const ClipValidity v = clip_validity(clip.scene);
    EXPECT_TRUE(v.valid()) << "seed " << seed << ": " << (v.valid() ? "" : v.problems[0]);
    ++sequences;
  }
  EXPECT_EQ(sequences, 150);
}

}  // namespace
}  // namespace umf::corpus
