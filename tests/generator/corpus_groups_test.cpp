// Tests for groups.cpp: every group activity for 3..6 people is physically valid per person
// (bone lengths, ground, skating, planted slide, jitter), keeps the people apart (capsule
// clearance, only the ring dance's held forearms excepted), has one frame count for all, lasts
// 2..10 s, lists everyone's role and parameters, and is captioned with the head count in words
// the vocabulary knows; the formations do what they say (hands held, paths towards or away from
// a centre, one circle for the column, a line at the end); same seed, same clip.
#include "umf/generator/corpus/groups.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <set>

#include "test_paths.h"
#include "umf/generator/corpus/captions.h"
#include "umf/generator/text/vocab.h"
#include "umf/motion/error.h"
#include "umf/motion/metrics.h"

namespace umf::corpus {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

// Mean jitter bound, m/s^3, as for actions and the corpus validity check: walking formations
// keep under it by walking at a speed that follows the leg length (locomotion at full walking
// speed is about 220).
constexpr double kJitterBound = 150.0;

SeparationOptions separation_options(const Scene& scene) {
  SeparationOptions options;
  if (scene.source.contains("contact_parts"))
    for (const auto& part : scene.source["contact_parts"]) {
      EXPECT_EQ(part, "forearm");
      options.exclude_kinds.push_back(CapsuleKind::kForearm);
    }
  return options;
}

Vector2d ground(const Motion& m, int64_t t) { return m.joint_d(t, kPelvis).head<2>(); }

struct Worst {
  double clearance_m = 1e9, slide_mm = 0, skating = 0, jitter = 0, bone_m = 0, min_z_m = 1e9;
};

TEST(CorpusGroupsTest, EveryActivityIsValidForThreeToSixPeople) {
  const text::Vocab vocab = text::Vocab::load(test::bundled_vocab_path());
  std::printf("%-18s %9s %9s %8s %8s %9s\n", "activity", "clear_m", "slide_mm", "skating",
              "jitter", "min_z_m");
  for (const std::string& name : group_activities()) {
    Worst worst;
    for (int n = kMinGroupPeople; n <= kMaxGroupPeople; ++n)
      for (int64_t i = 0; i < 2; ++i) {
        nn::Rng rng(clip_seed(11 + n, i));
        const GeneratedClip clip = generate_group_clip(rng, n, name);
        SCOPED_TRACE(name + " n " + std::to_string(n) + " seed " + std::to_string(i));
        const Scene& scene = clip.scene;
        ASSERT_EQ(scene.num_people(), n);
        const int64_t frames = scene.num_frames();
        const double seconds = static_cast<double>(frames - 1) / 30.0;
        EXPECT_GE(seconds, kMinClipSeconds - 1e-9);
        EXPECT_LE(seconds, kMaxClipSeconds + 1e-9);
        for (const Motion& m : scene.people) {
          EXPECT_EQ(m.num_frames(), frames);
          EXPECT_EQ(m.fps, 30.0);
          const MotionMetrics k = motion_metrics(m);
          EXPECT_LE(k.bone_length_range_max_m, 1e-4);
          EXPECT_GE(k.min_z_m, -1e-6);
          EXPECT_LE(k.skating_ratio, 0.05);
          EXPECT_LE(k.planted_slide_mean_mm, 2.0);
          EXPECT_LE(k.jitter_mean_m_per_s3, kJitterBound);
          worst.bone_m = std::max(worst.bone_m, k.bone_length_range_max_m);
          worst.min_z_m = std::min(worst.min_z_m, k.min_z_m);
          worst.slide_mm = std::max(worst.slide_mm, k.planted_slide_mean_mm);
          worst.skating = std::max(worst.skating, k.skating_ratio);
          worst.jitter = std::max(worst.jitter, k.jitter_mean_m_per_s3);
        }
        const bool contact = scene.source.contains("contact_parts");
        const double clearance = scene_separation(scene, separation_options(scene)).min_clearance_m;
        EXPECT_GT(clearance, contact ? 0.02 : 0.05);
        worst.clearance_m = std::min(worst.clearance_m, clearance);
        EXPECT_EQ(scene.source["kind"], "umf-corpus");
        EXPECT_EQ(scene.source["generator"], "group");
        EXPECT_EQ(scene.source["activity"], name);
        EXPECT_EQ(contact, name == "ring_dance");
        // one action list per person, each with a name, a role and parameters
        ASSERT_TRUE(clip.actions.is_array());
        ASSERT_EQ(clip.actions.size(), static_cast<size_t>(n));
        for (const auto& person : clip.actions) {
          ASSERT_TRUE(person.is_array());
          ASSERT_GE(person.size(), 1u);
          for (const auto& action : person) {
            EXPECT_TRUE(action["name"].is_string());
            EXPECT_TRUE(action["role"].is_string());
            EXPECT_TRUE(action["params"].is_object());
          }
        }
        // captions: distinct, with the head count, every word known
        ASSERT_GE(scene.texts.size(), 3u);
        EXPECT_EQ(std::set<std::string>(scene.texts.begin(), scene.texts.end()).size(),
                  scene.texts.size());
        for (const std::string& caption : scene.texts) {
          EXPECT_NE(caption.find(count_word(n)), std::string::npos) << caption;
          EXPECT_TRUE(vocab.encode(caption).unknown.empty()) << caption;
        }
      }
    std::printf("%-18s %9.4f %9.3f %8.4f %8.1f %9.4f\n", name.c_str(), worst.clearance_m,
                worst.slide_mm, worst.skating, worst.jitter, worst.min_z_m);
  }
}

TEST(CorpusGroupsTest, EveryCaptionTemplateExpansionIsInTheVocabulary) {
  const text::Vocab vocab = text::Vocab::load(test::bundled_vocab_path());
  std::set<std::string> unknown;
  size_t expansions = 0;
  for (const std::string& name : group_activities())
    for (int n = kMinGroupPeople; n <= kMaxGroupPeople; ++n)
      for (const std::string& pattern : group_caption_templates(name, n))
        for (const std::string& caption : all_expansions(pattern)) {
          ++expansions;
          for (const std::string& word : vocab.encode(caption).unknown) unknown.insert(word);
        }
  std::string missing;
  for (const std::string& word : unknown) missing += word + " ";
  EXPECT_TRUE(unknown.empty()) << missing;
  EXPECT_GT(expansions, 1000u);
}

// the ring dance's held wrists stay together: each dancer's right wrist next to the right-hand
// neighbour's left wrist in every frame (the dancers are listed counterclockwise)
TEST(CorpusGroupsTest, RingDanceHoldsHandsWithBothNeighbours) {
  double worst = 0.0;
  for (int n = kMinGroupPeople; n <= kMaxGroupPeople; ++n)
    for (int64_t i = 0; i < 3; ++i) {
      nn::Rng rng(clip_seed(40 + n, i));
      const GeneratedClip clip = generate_group_clip(rng, n, "ring_dance");
      const Scene& scene = clip.scene;
      const Vector2d centre(clip.actions[0][0]["params"]["centre_xy"][0].get<double>(),
                            clip.actions[0][0]["params"]["centre_xy"][1].get<double>());
      for (int k = 0; k < n; ++k) {
        const Motion& a = scene.people[k];
        const Motion& b = scene.people[(k + 1) % n];
        for (int64_t t = 0; t < scene.num_frames(); ++t) {
          const double d = (a.joint_d(t, kRightWrist) - b.joint_d(t, kLeftWrist)).norm();
          worst = std::max(worst, d);
          EXPECT_LT(d, 0.12) << "n " << n << " dancer " << k << " frame " << t;
          // facing the centre: the centre is ahead of the pelvis
          const Vector3d across = a.joint_d(t, kRightHip) - a.joint_d(t, kLeftHip);
          const Vector2d forward(-across.y(), across.x());
          EXPECT_GT(forward.normalized().dot((centre - ground(a, t)).normalized()), 0.9);
        }
      }
    }
  std::printf("ring dance: held wrists at most %.3f m apart\n", worst);
}

TEST(CorpusGroupsTest, FormationsDoWhatTheySay) {
  for (int n = kMinGroupPeople; n <= kMaxGroupPeople; ++n) {
    nn::Rng rng(clip_seed(77, n));
    const auto centre_of = [](const GeneratedClip& clip) {
      const auto& c = clip.actions[0][0]["params"]["centre_xy"];
      return Vector2d(c[0].get<double>(), c[1].get<double>());
    };
    // gather: everyone ends much closer to the centre; scatter: much farther
    const GeneratedClip g = generate_group_clip(rng, n, "gather");
    const GeneratedClip s = generate_group_clip(rng, n, "scatter");
    for (int k = 0; k < n; ++k) {
      const Motion& mg = g.scene.people[k];
      const Motion& ms = s.scene.people[k];
      const int64_t last = g.scene.num_frames() - 1, last_s = s.scene.num_frames() - 1;
      EXPECT_LT((ground(mg, last) - centre_of(g)).norm(), 1.5 * n / 3.0 + 0.6);
      EXPECT_GT((ground(mg, 0) - centre_of(g)).norm() - (ground(mg, last) - centre_of(g)).norm(),
                2.0);
      EXPECT_GT((ground(ms, last_s) - centre_of(s)).norm() - (ground(ms, 0) - centre_of(s)).norm(),
                2.0);
    }
    // gather and line up end standing still; scatter starts standing still
    const GeneratedClip l0 = generate_group_clip(rng, n, "line_up");
    for (const GeneratedClip* clip : {&g, &l0})
      for (const Motion& m : clip->scene.people) {
        const int64_t last = m.num_frames() - 1;
        EXPECT_LT((m.joint_d(last, kPelvis) - m.joint_d(last - 1, kPelvis)).norm(), 1e-6);
        EXPECT_LT((m.joint_d(last, kLeftWrist) - m.joint_d(last - 1, kLeftWrist)).norm(), 1e-6);
      }
    for (const Motion& m : s.scene.people)
      EXPECT_LT((m.joint_d(1, kPelvis) - m.joint_d(0, kPelvis)).norm(), 1e-3);
    // follow the leader: everyone on the same circle, the leader in front
    const GeneratedClip f = generate_group_clip(rng, n, "follow_the_leader");
    const double radius = f.actions[0][0]["params"]["turn_radius_m"].get<double>();
    EXPECT_EQ(f.actions[0][0]["role"], "leader");
    for (int k = 0; k < n; ++k) {
      EXPECT_EQ(f.actions[k][0]["params"]["turn_radius_m"].get<double>(), radius);
      if (k > 0) {
        EXPECT_EQ(f.actions[k][0]["role"], "follower");
      }
      for (int64_t t = 0; t < f.scene.num_frames(); t += 10)
        EXPECT_NEAR((ground(f.scene.people[k], t) - centre_of(f)).norm(), radius, 0.1);
    }
    // line up: at the end the pelvises are on one line, side by side, at least 0.9 m apart
    const GeneratedClip l = generate_group_clip(rng, n, "line_up");
    const int64_t last = l.scene.num_frames() - 1;
    const double heading = l.actions[0][0]["params"]["heading_rad"].get<double>();
    const Vector2d forward(std::cos(heading), std::sin(heading));
    for (int k = 0; k + 1 < n; ++k) {
      const Vector2d d = ground(l.scene.people[k + 1], last) - ground(l.scene.people[k], last);
      EXPECT_LT(std::abs(d.dot(forward)), 0.1);
      EXPECT_GT(d.norm(), 0.9);
    }
    // walk in line: everyone keeps the same distances to each other
    const GeneratedClip w = generate_group_clip(rng, n, "walk_in_line");
    const int64_t last_w = w.scene.num_frames() - 1;
    for (int k = 0; k + 1 < n; ++k) {
      const double d0 = (ground(w.scene.people[k + 1], 0) - ground(w.scene.people[k], 0)).norm();
      const double d1 =
          (ground(w.scene.people[k + 1], last_w) - ground(w.scene.people[k], last_w)).norm();
      EXPECT_NEAR(d0, d1, 0.1);
    }
  }
}

TEST(CorpusGroupsTest, SameSeedSameClipAndEveryActivityIsDrawn) {
  std::set<std::string> drawn;
  for (int64_t i = 0; i < 40; ++i) {
    const int n = 3 + static_cast<int>(i % 4);
    nn::Rng a(clip_seed(3, i)), b(clip_seed(3, i));
    const GeneratedClip ca = generate_group_clip(a, n);
    const GeneratedClip cb = generate_group_clip(b, n);
    drawn.insert(ca.scene.source["activity"].get<std::string>());
    ASSERT_EQ(ca.scene.num_people(), cb.scene.num_people());
    for (int k = 0; k < ca.scene.num_people(); ++k)
      EXPECT_EQ(ca.scene.people[k].p_W, cb.scene.people[k].p_W);
    EXPECT_EQ(ca.scene.texts, cb.scene.texts);
    EXPECT_EQ(ca.actions, cb.actions);
    if (i >= 8 && drawn.size() == group_activities().size()) break;
  }
  EXPECT_EQ(drawn.size(), group_activities().size());
}

TEST(CorpusGroupsTest, RejectsUnknownActivitiesAndGroupSizes) {
  nn::Rng rng(1);
  EXPECT_THROW(generate_group_clip(rng, 4, "juggle"), Error);
  EXPECT_THROW(generate_group_clip(rng, 2, "gather"), Error);
  EXPECT_THROW(generate_group_clip(rng, 7, "gather"), Error);
  EXPECT_THROW(generate_group_clip(rng, 0), Error);
  EXPECT_THROW(group_caption_templates("juggle", 3), Error);
  EXPECT_GE(group_activities().size(), 7u);
}

}  // namespace
}  // namespace umf::corpus
