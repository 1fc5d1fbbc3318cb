// The corpus issue's validity criteria (validity.h) over a few hundred generated clips of every
// kind, the corpus-wide foot-skating ratio, caption coverage of the vocabulary, and tests that
// the checker itself catches each kind of defect.
#include "umf/generator/corpus/validity.h"

#include <gtest/gtest.h>

#include <map>

#include "test_paths.h"
#include "umf/generator/corpus/build.h"
#include "umf/generator/corpus/groups.h"
#include "umf/generator/corpus/interactions.h"
#include "umf/generator/text/vocab.h"
#include "umf/motion/error.h"

namespace umf::corpus {
namespace {

// A clip's kind: its generator, and the interaction or activity name.
std::string kind_of(const GeneratedClip& clip) {
  std::string kind = clip.scene.source.value("generator", std::string("?"));
  if (clip.scene.source.contains("interaction"))
    kind += ":" + clip.scene.source["interaction"].get<std::string>();
  if (clip.scene.source.contains("activity"))
    kind += ":" + clip.scene.source["activity"].get<std::string>();
  return kind;
}

struct Tally {
  int clips = 0;
  int64_t skating_frames = 0, frame_pairs = 0;
  double worst_clearance_m = 1e9, worst_slide_mm = 0.0, worst_jitter = 0.0, worst_peak = 0.0;
};

void check_clips(const std::vector<GeneratedClip>& clips, const text::Vocab& vocab,
                 std::map<std::string, Tally>& tally) {
  for (const GeneratedClip& clip : clips) {
    const std::string kind = kind_of(clip);
    SCOPED_TRACE(kind);
    const ClipValidity v = clip_validity(clip.scene);
    for (const std::string& problem : v.problems) ADD_FAILURE() << problem;
    const double duration = clip.scene.people.front().duration_s();
    EXPECT_GE(duration, kMinClipSeconds - 1e-9);
    EXPECT_LE(duration, kMaxClipSeconds + 1e-9);
    EXPECT_EQ(clip.scene.people.front().fps, 30.0);
    EXPECT_EQ(clip.actions.size(), static_cast<size_t>(clip.scene.num_people()));
    EXPECT_GE(clip.scene.texts.size(), 3u);
    for (const std::string& caption : clip.scene.texts)
      EXPECT_TRUE(vocab.encode(caption).unknown.empty()) << caption;
    Tally& t = tally[kind];
    ++t.clips;
    t.skating_frames += v.skating_frames;
    t.frame_pairs += v.frame_pairs;
    t.worst_clearance_m = std::min(t.worst_clearance_m, v.min_clearance_m);
    t.worst_slide_mm = std::max(t.worst_slide_mm, v.planted_slide_mean_mm);
    t.worst_jitter = std::max(t.worst_jitter, v.jitter_mean_m_per_s3);
    t.worst_peak = std::max(t.worst_peak, v.jitter_max_m_per_s3);
  }
}

// A few hundred clips as `corpus build` makes them (every kind in its share of the mix), plus
// every interaction and every group activity (n = 3..6) a few times.
TEST(CorpusValidityTest, GeneratedClipsOfEveryKindAreValid) {
  const text::Vocab vocab = text::Vocab::load(test::bundled_vocab_path());
  std::map<std::string, Tally> tally;
  std::vector<GeneratedClip> clips;
  for (int64_t i = 0; i < 200; ++i) clips.push_back(corpus_generate_clip(11, i));
  for (const std::string& name : composed_interactions())
    for (int64_t i = 0; i < 4; ++i) {
      nn::Rng rng(clip_seed(12, i));
      clips.push_back(generate_interaction_clip(rng, name));
    }
  check_clips(clips, vocab, tally);
  clips.clear();
  for (const std::string& name : group_activities())
    for (int people = 3; people <= 6; ++people) {
      nn::Rng rng(clip_seed(13, people));
      clips.push_back(generate_group_clip(rng, people, name));
    }
  check_clips(clips, vocab, tally);
  int64_t skating = 0, pairs = 0;
  for (const auto& [kind, t] : tally) {
    skating += t.skating_frames;
    pairs += t.frame_pairs;
    std::printf("  %-34s %3d clips, skating %.4f, worst slide %.2f mm, jerk %.0f (peak %.0f) m/s^3, "
                "clearance %s\n",
                kind.c_str(), t.clips, double(t.skating_frames) / double(std::max<int64_t>(1, t.frame_pairs)),
                t.worst_slide_mm, t.worst_jitter, t.worst_peak,
                t.worst_clearance_m < 1e8 ? (std::to_string(t.worst_clearance_m) + " m").c_str() : "-");
  }
  EXPECT_LE(double(skating) / double(pairs), 0.10);  // the corpus-wide GMD ratio
  EXPECT_GE(tally.size(), 2u + composed_interactions().size() + group_activities().size());
}

// ---- the checker catches each defect --------------------------------------------------------

Scene valid_pair() {
  nn::Rng rng(clip_seed(3, 1));
  return generate_interaction_clip(rng, "wave_at_each_other").scene;
}

bool has_problem(const ClipValidity& v, const std::string& words) {
  for (const std::string& p : v.problems)
    if (p.find(words) != std::string::npos) return true;
  return false;
}

TEST(CorpusValidityTest, ValidPairPassesAndEachDefectIsCaught) {
  const Scene good = valid_pair();
  ASSERT_TRUE(clip_validity(good).valid());

  Scene stretched = good;  // one frame's hand moves away from its elbow
  stretched.people[0].joint(10, kLeftWrist) += Eigen::Vector3f(0.0f, 0.0f, 0.01f);
  EXPECT_TRUE(has_problem(clip_validity(stretched), "bone length"));

  Scene sunk = good;  // the whole person lowered into the floor
  for (int64_t t = 0; t < sunk.people[1].num_frames(); ++t)
    for (int j = 0; j < kNumJoints; ++j) sunk.people[1].joint(t, j).z() -= 0.05f;
  EXPECT_TRUE(has_problem(clip_validity(sunk), "below the ground"));

  Scene overlapping = good;  // person 1 moved onto person 0
  const Eigen::Vector3f shift = overlapping.people[0].joint(0, kPelvis) -
                                overlapping.people[1].joint(0, kPelvis) +
                                Eigen::Vector3f(0.3f, 0.0f, 0.0f);
  for (int64_t t = 0; t < overlapping.people[1].num_frames(); ++t)
    for (int j = 0; j < kNumJoints; ++j) {
      overlapping.people[1].joint(t, j).x() += shift.x();
      overlapping.people[1].joint(t, j).y() += shift.y();
    }
  EXPECT_TRUE(has_problem(clip_validity(overlapping), "close"));

  Scene jittery = good;  // every joint shaken by +-5 mm, frame to frame
  for (int64_t t = 0; t < jittery.people[0].num_frames(); ++t)
    for (int j = 0; j < kNumJoints; ++j) jittery.people[0].joint(t, j).x() += (t % 2 ? 0.005f : -0.005f);
  EXPECT_TRUE(has_problem(clip_validity(jittery), "jerk"));

  Scene sliding = good;  // the whole person glides 3 mm a frame along the floor
  for (int64_t t = 0; t < sliding.people[0].num_frames(); ++t)
    for (int j = 0; j < kNumJoints; ++j) sliding.people[0].joint(t, j).y() += 0.003f * float(t);
  EXPECT_TRUE(has_problem(clip_validity(sliding), "slide"));
}

TEST(CorpusValidityTest, LimbBendIsMeasuredFromTheJoints) {
  Motion m(1, 30.0);
  // straight right leg, left leg with the shank folded back by 90 degrees
  m.joint(0, kLeftHip) = Eigen::Vector3f(0.0f, 0.1f, 0.9f);
  m.joint(0, kLeftKnee) = Eigen::Vector3f(0.0f, 0.1f, 0.5f);
  m.joint(0, kLeftAnkle) = Eigen::Vector3f(-0.4f, 0.1f, 0.5f);
  m.joint(0, kRightHip) = Eigen::Vector3f(0.0f, -0.1f, 0.9f);
  m.joint(0, kRightKnee) = Eigen::Vector3f(0.0f, -0.1f, 0.5f);
  m.joint(0, kRightAnkle) = Eigen::Vector3f(0.0f, -0.1f, 0.1f);
  m.joint(0, kLeftShoulder) = Eigen::Vector3f(0.0f, 0.2f, 1.4f);
  m.joint(0, kLeftElbow) = Eigen::Vector3f(0.0f, 0.2f, 1.1f);
  m.joint(0, kLeftWrist) = Eigen::Vector3f(0.0f, 0.2f, 0.8f);
  m.joint(0, kRightShoulder) = Eigen::Vector3f(0.0f, -0.2f, 1.4f);
  m.joint(0, kRightElbow) = Eigen::Vector3f(0.0f, -0.2f, 1.1f);
  m.joint(0, kRightWrist) = Eigen::Vector3f(0.0f, -0.2f, 0.8f);
  EXPECT_NEAR(max_limb_bend_deg(m), 90.0, 1e-3);
}

TEST(CorpusValidityTest, ContactPartsAreReadAndChecked) {
  Scene scene = valid_pair();
  scene.source["contact_parts"] = {"forearm", "upper_arm"};
  const auto parts = declared_contact_parts(scene);
  ASSERT_EQ(parts.size(), 2u);
  EXPECT_EQ(parts[0], CapsuleKind::kForearm);
  EXPECT_TRUE(clip_validity(scene).contact);
  scene.source["contact_parts"] = {"torso"};
  EXPECT_THROW(declared_contact_parts(scene), Error);
  scene.source["contact_parts"] = "forearm";
  EXPECT_THROW(clip_validity(scene), Error);
}

}  // namespace
}  // namespace umf::corpus
