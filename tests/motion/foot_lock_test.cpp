// Tests for foot_lock.cpp: a sliding planted foot held still, the knee re-solved with the bone
// lengths kept, the fades around an interval, short intervals and gaps, labels from features,
// bad input; and the real HumanML3D kick with its own contact labels.
#include "umf/motion/foot_lock.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "fixtures.h"
#include "test_paths.h"
#include "umf/motion/error.h"
#include "umf/motion/metrics.h"

namespace umf {
namespace {

using Eigen::Vector3d;

constexpr double kFps = 30.0;

// A standing pose with bent knees (knees 6 cm ahead of the hip-ankle line), metres, in W.
std::array<Vector3d, kNumJoints> bent_knee_pose() {
  std::array<Vector3d, kNumJoints> p;
  for (int j = 0; j < kNumJoints; ++j) p[j] = {0, 0, 1.2};  // the upper body: one point is enough
  p[kPelvis] = {0, 0, 0.90};
  for (const double side : {1.0, -1.0}) {
    const bool left = side > 0;
    p[left ? kLeftHip : kRightHip] = {0, 0.09 * side, 0.85};
    p[left ? kLeftKnee : kRightKnee] = {0.06, 0.10 * side, 0.47};
    p[left ? kLeftAnkle : kRightAnkle] = {0, 0.11 * side, 0.08};
    p[left ? kLeftFoot : kRightFoot] = {0.12, 0.12 * side, 0.0};
  }
  return p;
}

// The pose gliding along +X at `speed` m/s (every foot slides while "planted").
Motion gliding(int64_t T, double speed) {
  const auto pose = bent_knee_pose();
  Motion m(T, kFps);
  for (int64_t t = 0; t < T; ++t)
    for (int j = 0; j < kNumJoints; ++j)
      m.joint(t, j) = (pose[j] + Vector3d(speed * t / kFps, 0, 0)).cast<float>();
  return m;
}

FootContacts contacts(int64_t T, std::initializer_list<std::pair<int, int>> left_intervals) {
  FootContacts c{std::vector<bool>(T, false), std::vector<bool>(T, false)};
  for (const auto& [first, last] : left_intervals)
    for (int t = first; t <= last; ++t) c[0][t] = true;
  return c;
}

double bone(const Motion& m, int64_t t, int a, int b) { return (m.joint_d(t, a) - m.joint_d(t, b)).norm(); }

void expect_leg_lengths_kept(const Motion& before, const Motion& after) {
  for (int64_t t = 0; t < before.num_frames(); ++t) {
    for (const auto& [a, b] : {std::pair{kLeftHip, kLeftKnee}, std::pair{kLeftKnee, kLeftAnkle},
                               std::pair{kLeftAnkle, kLeftFoot}, std::pair{kRightHip, kRightKnee},
                               std::pair{kRightKnee, kRightAnkle}, std::pair{kRightAnkle, kRightFoot}}) {
      ASSERT_NEAR(bone(after, t, a, b), bone(before, t, a, b), 1e-5) << "frame " << t << " bone " << a << "-" << b;
    }
  }
}

TEST(FootLockTest, APlantedFootStaysWhereItIsAndTheLegKeepsItsLengths) {
  const int64_t T = 30;
  const Motion before = gliding(T, 0.3);  // 1 cm per frame
  Motion after = before;
  lock_feet(after, contacts(T, {{10, 19}}));
  // the toe base and ankle hold one horizontal spot over the interval, heights unchanged
  for (int64_t t = 11; t <= 19; ++t) {
    for (const int j : {kLeftFoot, kLeftAnkle}) {
      EXPECT_NEAR((after.joint_d(t, j) - after.joint_d(10, j)).head<2>().norm(), 0.0, 1e-6) << t;
      EXPECT_FLOAT_EQ(after.joint(t, j).z(), before.joint(t, j).z());
    }
  }
  // the spot is the interval's mean: the middle of the glide
  EXPECT_NEAR(after.joint_d(10, kLeftFoot).x(), (before.joint_d(10, kLeftFoot).x() + before.joint_d(19, kLeftFoot).x()) / 2, 1e-6);
  expect_leg_lengths_kept(before, after);
  // the knee still bends forward, and nothing but the left leg's knee, ankle and toe moved
  for (int64_t t = 0; t < T; ++t) {
    EXPECT_GT(after.joint_d(t, kLeftKnee).x() - (after.joint_d(t, kLeftHip).x() + after.joint_d(t, kLeftAnkle).x()) / 2, 0.0);
    for (int j = 0; j < kNumJoints; ++j) {
      if (j == kLeftKnee || j == kLeftAnkle || j == kLeftFoot) continue;
      ASSERT_EQ(after.joint(t, j), before.joint(t, j)) << "joint " << j << " frame " << t;
    }
  }
  // beyond the fades (4 frames each side) the leg is untouched
  for (const int64_t t : {0, 5, 24, 29}) EXPECT_EQ(after.joint(t, kLeftFoot), before.joint(t, kLeftFoot)) << t;
  EXPECT_NE(after.joint(9, kLeftFoot), before.joint(9, kLeftFoot));
  // the fades have no pop: catching up the 4.5 cm held back takes no toe step over 2.5 times
  // the glide's own 1 cm
  for (int64_t t = 0; t + 1 < T; ++t)
    EXPECT_LE((after.joint_d(t + 1, kLeftFoot) - after.joint_d(t, kLeftFoot)).head<2>().norm(), 0.025) << t;
}

TEST(FootLockTest, AGoalOutOfReachIsPulledBackAndStaysFinite) {
  const int64_t T = 60;
  const Motion before = gliding(T, 0.9);  // 3 cm per frame: a 2 s lock's ends are 0.9 m off
  Motion after = before;
  lock_feet(after, contacts(T, {{0, 59}}));
  for (float v : after.p_W) ASSERT_TRUE(std::isfinite(v));
  expect_leg_lengths_kept(before, after);
  for (int64_t t = 0; t < T; ++t) {
    // the ankle never leaves the leg's reach of the hip, and the foot keeps its height
    EXPECT_LE(bone(after, t, kLeftHip, kLeftAnkle), bone(before, t, kLeftHip, kLeftKnee) + bone(before, t, kLeftKnee, kLeftAnkle) + 1e-5);
    EXPECT_FLOAT_EQ(after.joint(t, kLeftFoot).z(), before.joint(t, kLeftFoot).z());
  }
  // the middle frames, within reach, hold the spot
  EXPECT_NEAR((after.joint_d(31, kLeftFoot) - after.joint_d(29, kLeftFoot)).head<2>().norm(), 0.0, 1e-6);
}

// A label on a foot that is high or sweeping fast is not obeyed.
TEST(FootLockTest, LabelsOnAHighOrFastFootAreNotObeyed) {
  const int64_t T = 30;
  Motion high = gliding(T, 0.3);
  for (int64_t t = 0; t < T; ++t) high.joint(t, kLeftFoot).z() = 0.06f;  // above 5 cm
  Motion locked = high;
  lock_feet(locked, contacts(T, {{10, 19}}));
  EXPECT_EQ(locked.p_W, high.p_W);
  const Motion fast = gliding(T, 1.2);  // 4 cm per frame
  locked = fast;
  lock_feet(locked, contacts(T, {{10, 19}}));
  EXPECT_EQ(locked.p_W, fast.p_W);
}

TEST(FootLockTest, FlickersAreIgnoredAndShortGapsClosed) {
  const int64_t T = 30;
  const Motion before = gliding(T, 0.3);
  Motion flicker = before;
  lock_feet(flicker, contacts(T, {{10, 11}}));  // 2 frames < min_frames 3
  EXPECT_EQ(flicker.p_W, before.p_W);
  Motion gap = before;
  lock_feet(gap, contacts(T, {{10, 12}, {14, 16}}));  // a 1-frame gap: one interval 10..16
  for (int64_t t = 11; t <= 16; ++t)
    EXPECT_NEAR((gap.joint_d(t, kLeftFoot) - gap.joint_d(10, kLeftFoot)).head<2>().norm(), 0.0, 1e-6) << t;
  Motion separate = before;
  lock_feet(separate, contacts(T, {{5, 8}, {16, 19}}));  // a 7-frame gap: two spots
  EXPECT_GT((separate.joint_d(16, kLeftFoot) - separate.joint_d(8, kLeftFoot)).head<2>().norm(), 0.05);
}

TEST(FootLockTest, ContactsComeFromTheToeChannelsOfTheFeatures) {
  FeatureMatrix f = FeatureMatrix::Zero(5, kFeatureDim);
  const float left[5] = {0.9f, 0.2f, 0.6f, 0.4f, 0.51f};
  for (int r = 0; r < 5; ++r) {
    f(r, kFeatureContactOffset + 1) = left[r];
    f(r, kFeatureContactOffset + 0) = 1.f;  // the ankle channel is not the toe's
  }
  const FootContacts c = contacts_from_features(f);
  EXPECT_EQ(c[0], (std::vector<bool>{true, false, true, false, true, true}));
  EXPECT_EQ(c[1], std::vector<bool>(6, false));
}

TEST(FootLockTest, BadInputIsRefusedNamingIt) {
  Motion m = gliding(10, 0.3);
  FootContacts short_labels{std::vector<bool>(9, false), std::vector<bool>(10, false)};
  try {
    lock_feet(m, short_labels);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("lock_feet"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("9 frames"), std::string::npos) << e.what();
  }
  FootLockOptions bad;
  bad.min_frames = 0;
  EXPECT_THROW(lock_feet(m, contacts(10, {}), bad), Error);
  bad = {};
  bad.max_speed_mps = 0;
  EXPECT_THROW(lock_feet(m, contacts(10, {}), bad), Error);
}

// The real kick: its own contact labels (features.h's definition) lock the feet without
// changing a bone, and its in-contact foot slide does not grow.
TEST(FootLockTest, RealKickWithItsOwnLabels) {
  UMF_REQUIRE_SHARED_DATA();
  Scene scene;
  scene.people.push_back(motion_resample(test::humanml3d_fixture_W(), kFps));
  const std::vector<FeatureMatrix> features = scene_features(scene);
  const FootContacts c = contacts_from_features(features[0]);
  ASSERT_GT(std::count(c[0].begin(), c[0].end(), true) + std::count(c[1].begin(), c[1].end(), true), 10);
  const Motion& before = scene.people[0];
  Motion after = before;
  lock_feet(after, c);
  expect_leg_lengths_kept(before, after);
  EXPECT_LE(motion_metrics(after).skate_mm, motion_metrics(before).skate_mm + 1e-9);
}

}  // namespace
}  // namespace umf
