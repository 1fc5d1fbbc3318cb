// Tests for foot_lock.cpp: a sliding planted foot held still, the knee re-solved with the bone
// lengths kept, the fades around an interval, short intervals and gaps, labels from features,
// bad input; the clean-up umf generate uses (held height, swings that lift, a long slide cut
// into steps, contacts without labels, a runner's faster planted foot, long flights landed, a
// swing at the clip's end lifted, a body gliding on both feet held back);
// and the real HumanML3D kick with its own contact labels.
#include "umf/motion/foot_lock.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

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

// ---- the clean-up (hold_height, swing_clearance_m, use_labels, pelvis_speed_fraction,
// max_flight_s) ----

// A standing pose with deeply bent knees (the leg reaches 20 cm ahead of the hip), metres.
std::array<Vector3d, kNumJoints> deep_knee_pose() {
  std::array<Vector3d, kNumJoints> p = bent_knee_pose();
  for (const double side : {1.0, -1.0}) {
    const bool left = side > 0;
    p[left ? kLeftHip : kRightHip] = {0, 0.09 * side, 0.80};
    p[left ? kLeftKnee : kRightKnee] = {0.12, 0.10 * side, 0.45};
  }
  return p;
}

// The deep-knee pose standing still, its left foot (ankle and toe base) skimming 0.2 m forward
// along the floor over frames 10..20 (toe base 1 cm up) and standing there after.
Motion skimming_step() {
  const auto pose = deep_knee_pose();
  Motion m(30, kFps);
  for (int64_t t = 0; t < 30; ++t) {
    const double x = 0.2 * std::clamp((t - 10) / 10.0, 0.0, 1.0);
    for (int j = 0; j < kNumJoints; ++j) {
      Vector3d p = pose[j];
      if (j == kLeftAnkle || j == kLeftFoot) p += Vector3d(x, 0, 0.01);
      m.joint(t, j) = p.cast<float>();
    }
  }
  return m;
}

FootLockOptions clean_up() {
  FootLockOptions o;
  o.rest_toe_height_m = 0.02;
  o.hold_height = true;
  o.swing_clearance_m = 0.065;
  return o;
}

double horizontal_step(const Motion& m, int64_t t, int j) {
  return (m.joint_d(t + 1, j) - m.joint_d(t, j)).head<2>().norm();
}

TEST(FootLockTest, HoldHeightPutsAPlantedToeBaseAtTheRestHeight) {
  const int64_t T = 30;
  const Motion before = gliding(T, 0.3);  // the toe base at z = 0
  Motion after = before;
  FootLockOptions o;
  o.rest_toe_height_m = 0.02;
  o.hold_height = true;
  lock_feet(after, contacts(T, {{10, 19}}), o);
  for (int64_t t = 10; t <= 19; ++t) {
    EXPECT_NEAR(after.joint(t, kLeftFoot).z(), 0.02, 1e-6) << t;
    EXPECT_NEAR(after.joint(t, kLeftAnkle).z(), before.joint(t, kLeftAnkle).z() + 0.02, 1e-6) << t;
    EXPECT_NEAR((after.joint_d(t, kLeftFoot) - after.joint_d(10, kLeftFoot)).head<2>().norm(), 0.0,
                1e-6);
  }
  // the height fades in and out like the spot, and is untouched beyond the 4 frames of fade
  EXPECT_GT(after.joint(9, kLeftFoot).z(), after.joint(7, kLeftFoot).z());
  EXPECT_GT(after.joint(7, kLeftFoot).z(), 0.f);
  EXPECT_EQ(after.joint(5, kLeftFoot).z(), 0.f);
  expect_leg_lengths_kept(before, after);
}

TEST(FootLockTest, ASwingBetweenContactsLiftsTravelsClearAndSetsDown) {
  const Motion before = skimming_step();
  Motion after = before;
  lock_feet(after, contacts(30, {{0, 9}, {21, 29}}), clean_up());
  const Vector3d spot_a = after.joint_d(9, kLeftFoot), spot_b = after.joint_d(21, kLeftFoot);
  EXPECT_NEAR(spot_a.x(), 0.12, 1e-6);
  EXPECT_NEAR(spot_b.x(), 0.32, 1e-6);
  // 11 swing frames: two to lift on the first spot, two to land on the next
  for (const int64_t t : {10, 11})
    EXPECT_NEAR((after.joint_d(t, kLeftFoot) - spot_a).head<2>().norm(), 0.0, 1e-6) << t;
  for (const int64_t t : {19, 20})
    EXPECT_NEAR((after.joint_d(t, kLeftFoot) - spot_b).head<2>().norm(), 0.0, 1e-6) << t;
  EXPECT_NEAR(after.joint(10, kLeftFoot).z(), 0.02 + 0.045 / 2, 1e-6);  // half way up
  for (int64_t t = 11; t <= 19; ++t) EXPECT_GE(after.joint(t, kLeftFoot).z(), 0.065 - 1e-6) << t;
  // so the toe base never moves while it is within 5 cm of the floor, where it skimmed before
  MetricsOptions low;
  low.contact_height_m = 0.05;
  EXPECT_GT(motion_metrics(before, low).skate_mm, 2.0);
  EXPECT_LT(motion_metrics(after, low).skate_mm, 1e-3);
  // and it moves forward monotonically, smoothly (no step over 2.5 times the even 2 cm)
  for (int64_t t = 0; t + 1 < 30; ++t) {
    EXPECT_GE(after.joint(t + 1, kLeftFoot).x(), after.joint(t, kLeftFoot).x() - 1e-6) << t;
    EXPECT_LE(horizontal_step(after, t, kLeftFoot), 0.05) << t;
  }
  expect_leg_lengths_kept(before, after);
}

// Feet labelled planted while they slide 1.8 m: a leg cannot hold one spot (a 2 s lock's ends
// are 1.8 m apart), so each takes steps, and every step's spot is within reach.
TEST(FootLockTest, ASlideTooLongToHoldBecomesSteps) {
  const int64_t T = 60;
  const Motion before = gliding(T, 0.9);
  Motion after = before;
  FootContacts both = contacts(T, {{0, 59}});
  both[1] = both[0];
  lock_feet(after, both, clean_up());
  for (float v : after.p_W) ASSERT_TRUE(std::isfinite(v));
  expect_leg_lengths_kept(before, after);
  int spots = 1;
  for (int64_t t = 0; t + 1 < T; ++t)  // lift-offs from the rest height
    spots += after.joint(t, kLeftFoot).z() < 0.021f && after.joint(t + 1, kLeftFoot).z() > 0.021f;
  EXPECT_GE(spots, 3);
  MetricsOptions low;
  low.contact_height_m = 0.05;
  EXPECT_LT(motion_metrics(after, low).skate_mm, 1e-3);  // the steps are lifted
  EXPECT_GT(motion_metrics(before, low).skate_mm, 25.0);
}

TEST(FootLockTest, WithoutLabelsALowSlowFootIsPlanted) {
  const int64_t T = 10;
  const Motion before = gliding(T, 0.3);  // 1 cm per frame, on the floor
  FootLockOptions o;
  o.use_labels = false;
  Motion after = before;
  lock_feet(after, contacts(T, {}), o);  // no label anywhere
  for (int64_t t = 1; t < T; ++t)
    EXPECT_NEAR((after.joint_d(t, kLeftFoot) - after.joint_d(0, kLeftFoot)).head<2>().norm(), 0.0,
                1e-6)
        << t;
  Motion labelled = before;
  lock_feet(labelled, contacts(T, {}));
  EXPECT_EQ(labelled.p_W, before.p_W);
}

// A runner's planted foot can move faster than a walker's 0.95 m/s and still be slower than
// its body: the pelvis' speed raises the limit.
TEST(FootLockTest, AFootSlowerThanItsPelvisIsPlanted) {
  const int64_t T = 20;
  Motion before = gliding(T, 1.3);  // the body at 1.3 m/s
  for (int64_t t = 0; t < T; ++t)
    for (const int j : {kLeftAnkle, kLeftFoot})
      before.joint(t, j).x() -= static_cast<float>(0.1 * t / kFps);  // the left foot at 1.2 m/s
  FootLockOptions o;
  Motion walker = before;
  lock_feet(walker, contacts(T, {{5, 10}}), o);
  EXPECT_EQ(walker.p_W, before.p_W);
  o.pelvis_speed_fraction = 1.0;
  Motion runner = before;
  lock_feet(runner, contacts(T, {{5, 10}}), o);
  EXPECT_NEAR(horizontal_step(runner, 6, kLeftFoot), 0.0, 1e-6);
  EXPECT_NEAR(horizontal_step(runner, 7, kLeftFoot), 0.0, 1e-6);
}

TEST(FootLockTest, AHoverLongerThanAFlightIsLandedAndAHopIsNot) {
  const int64_t T = 60;
  FootLockOptions o;
  o.max_flight_s = 0.5;
  const Motion standing = gliding(T, 0.0);  // the toe bases at z = 0
  Motion hover = standing;
  motion_shift_z(hover, 0.10f);
  lock_feet(hover, contacts(T, {}), o);
  for (size_t i = 0; i < hover.p_W.size(); ++i)
    ASSERT_NEAR(hover.p_W[i], standing.p_W[i], 1e-6) << i;
  Motion hop = standing;  // 0.2 s in the air
  for (int64_t t = 20; t < 26; ++t)
    for (int j = 0; j < kNumJoints; ++j) hop.joint(t, j).z() += 0.10f;
  const Motion hop_before = hop;
  lock_feet(hop, contacts(T, {}), o);
  EXPECT_EQ(hop.p_W, hop_before.p_W);
}

// A jump slowed down, as a decoder can make one: a crouch (the pelvis 0.25 m down over frames
// 10-19), then the whole body 0.10 m up for 24 frames (0.8 s, where a fall from 0.10 m takes
// 0.29 s). The landings bring the float down but keep the flight of a throw to its apex: about
// 0.29 s in the air with the lowest joint 0.10 m up at the top, in the spell's middle.
TEST(FootLockTest, AJumpSlowedDownKeepsAFlightToItsApex) {
  const int64_t T = 60;
  FootLockOptions o;
  o.max_flight_s = 0.5;
  Motion jump = gliding(T, 0.0);  // the toe bases at z = 0
  for (int64_t t = 10; t < 20; ++t) jump.joint(t, kPelvis).z() -= 0.25f * (t - 9) / 10.f;
  for (int64_t t = 20; t < 44; ++t)
    for (int j = 0; j < kNumJoints; ++j) jump.joint(t, j).z() += 0.10f;
  lock_feet(jump, contacts(T, {}), o);
  const auto lowest = [&](int64_t t) {
    float z = jump.joint(t, 0).z();
    for (int j = 1; j < kNumJoints; ++j) z = std::min(z, jump.joint(t, j).z());
    return z;
  };
  int airborne = 0;
  float top = 0;
  int64_t top_frame = -1;
  for (int64_t t = 0; t < T; ++t) {
    EXPECT_GE(lowest(t), -1e-6f) << t;
    if (lowest(t) > 0.01f) ++airborne;
    if (lowest(t) > top) top = lowest(t), top_frame = t;
  }
  EXPECT_NEAR(top, 0.10f, 0.005f);
  EXPECT_NEAR(static_cast<double>(top_frame), 31.5, 1.0);  // the middle of frames 20-43
  // 2 sqrt(2 (0.10 - 0.01) / g) = 0.27 s: 8 frames above 1 cm, and the long-flight landing's
  // running mean leaves 2 frames at each edge a few centimetres up (a short hop, as before)
  EXPECT_GE(airborne, 7 + 4);
  EXPECT_LE(airborne, 10 + 4);
  for (int64_t t : {23, 24, 25, 26, 37, 38, 39, 40}) EXPECT_LT(lowest(t), 0.002f) << t;
  // without the crouch it is a float (the pelvis rising 8 cm with the rest): its middle comes
  // down whole
  Motion float_up = gliding(T, 0.0);
  for (int64_t t = 20; t < 44; ++t)
    for (int j = 0; j < kNumJoints; ++j) float_up.joint(t, j).z() += 0.08f;
  lock_feet(float_up, contacts(T, {}), o);
  for (int64_t t = 23; t <= 40; ++t)
    for (int j = 0; j < kNumJoints; ++j)
      EXPECT_NEAR(float_up.joint(t, j).z(), gliding(1, 0.0).joint(0, j).z(), 1e-6) << t;
}

// The deep-knee pose standing still, then from frame 20 its left foot moving forward along the
// floor (toe base at clean_up's 2 cm rest height) by `step` metres a frame to the clip's end.
Motion foot_moving_at_the_end(double step) {
  const auto pose = deep_knee_pose();
  Motion m(30, kFps);
  for (int64_t t = 0; t < 30; ++t)
    for (int j = 0; j < kNumJoints; ++j) {
      Vector3d p = pose[j];
      if (j == kLeftAnkle || j == kLeftFoot)
        p += Vector3d(step * std::max<int64_t>(0, t - 19), 0, 0.02);
      m.joint(t, j) = p.cast<float>();
    }
  return m;
}

// No contact follows the last one, so no swing reaches these frames: a foot still moving like a
// swing there lifts off; one shuffling slower than a swing stays on the floor.
TEST(FootLockTest, AFootSwingingAtTheClipsEndLiftsOff) {
  const Motion before = foot_moving_at_the_end(0.02);  // 0.6 m/s
  Motion after = before;
  lock_feet(after, contacts(30, {{0, 19}}), clean_up());
  EXPECT_NEAR(after.joint(19, kLeftFoot).z(), 0.02, 1e-6);
  // the first frame lifts on the spot (at least half way up), then the foot travels clear
  EXPECT_NEAR((after.joint_d(20, kLeftFoot) - after.joint_d(19, kLeftFoot)).head<2>().norm(), 0.0,
              1e-6);
  EXPECT_GE(after.joint(20, kLeftFoot).z(), 0.02 + 0.045 / 2 - 1e-6);
  for (int64_t t = 21; t < 30; ++t) EXPECT_NEAR(after.joint(t, kLeftFoot).z(), 0.065, 1e-6) << t;
  MetricsOptions low;
  low.contact_height_m = 0.05;
  EXPECT_GT(motion_metrics(before, low).skate_mm, 2.0);
  EXPECT_LT(motion_metrics(after, low).skate_mm, 1e-3);
  expect_leg_lengths_kept(before, after);

  const Motion shuffle = foot_moving_at_the_end(0.005);  // 0.15 m/s
  Motion kept = shuffle;
  lock_feet(kept, contacts(30, {{0, 19}}), clean_up());
  for (int64_t t = 20; t < 30; ++t) EXPECT_NEAR(kept.joint(t, kLeftFoot).z(), 0.02, 1e-6) << t;
}

// A standing body drifting on both planted feet (0.15 m/s, slower than a swing) is held back:
// the pelvis stays and the feet with it. Without the option the drift stays.
TEST(FootLockTest, ABodyGlidingOnBothFeetIsHeldBack) {
  const int64_t T = 40;
  const Motion before = gliding(T, 0.15);
  FootLockOptions o = clean_up();
  o.use_labels = false;
  o.anchor_double_support = true;
  Motion after = before;
  lock_feet(after, contacts(T, {}), o);
  for (int64_t t = 1; t < T; ++t) {
    for (const int j : {kPelvis, kLeftFoot, kRightFoot})
      ASSERT_NEAR((after.joint_d(t, j) - after.joint_d(0, j)).head<2>().norm(), 0.0, 1e-6)
          << "frame " << t << " joint " << j;
  }
  o.anchor_double_support = false;
  Motion drifting = before;
  lock_feet(drifting, contacts(T, {}), o);
  EXPECT_NEAR(drifting.joint(T - 1, kPelvis).x() - drifting.joint(0, kPelvis).x(),
              0.15 * (T - 1) / kFps, 1e-5);
}

// What travels on its steps is not held back: a pelvis moving over still feet, and feet sliding
// forward under a pelvis going back (a decoded squat's), keep the pelvis' path.
TEST(FootLockTest, ABodyMovingOverItsFeetIsNotHeldBack) {
  const int64_t T = 30;
  FootLockOptions o = clean_up();
  o.use_labels = false;
  o.anchor_double_support = true;
  Motion over = gliding(T, 0.3);
  Motion against = gliding(T, -0.1);
  for (int64_t t = 0; t < T; ++t)
    for (const int j : {kLeftAnkle, kLeftFoot, kRightAnkle, kRightFoot}) {
      over.joint(t, j).x() -= static_cast<float>(0.3 * t / kFps);     // the feet stay
      against.joint(t, j).x() += static_cast<float>(0.2 * t / kFps);  // the feet go forward
    }
  for (Motion before : {over, against}) {
    Motion after = before;
    lock_feet(after, contacts(T, {}), o);
    for (int64_t t = 0; t < T; ++t)
      ASSERT_NEAR(after.joint(t, kPelvis).x(), before.joint(t, kPelvis).x(), 1e-6) << t;
  }
}

// A crouched left leg (the knee 0.2 m ahead over the ankle) whose foot is held 0.37 m ahead of
// where it was decoded in frames 5..9, past the line from the hip through the knee (frames 0..4
// decode foot and knee 0.37 m further still): the knee bends forward, as it did off the decoded
// leg's line, not backwards as it would off the moved line alone.
TEST(FootLockTest, TheKneeBendsForwardWhenTheFootMovesPastIt) {
  std::array<Vector3d, kNumJoints> pose = bent_knee_pose();
  pose[kLeftHip] = {0, 0.09, 0.63};
  pose[kLeftKnee] = {0.2, 0.09, 0.33};
  pose[kLeftAnkle] = {0, 0.09, 0.08};
  pose[kLeftFoot] = {0.12, 0.09, 0.0};
  Motion before(10, kFps);
  for (int64_t t = 0; t < 10; ++t)
    for (int j = 0; j < kNumJoints; ++j) {
      const bool foot = j == kLeftAnkle || j == kLeftFoot;
      const double ahead = t >= 5 ? 0.0 : foot ? 0.74 : j == kLeftKnee ? 0.37 : 0.0;
      before.joint(t, j) = (pose[j] + Vector3d(ahead, 0, 0)).cast<float>();
    }
  FootLockOptions o;
  o.max_speed_mps = 30.0;  // the decoded foot jumps between frames 4 and 5
  Motion after = before;
  lock_feet(after, contacts(10, {{0, 9}}), o);
  for (int64_t t = 0; t < 10; ++t) {
    const Vector3d hip = after.joint_d(t, kLeftHip), ankle = after.joint_d(t, kLeftAnkle);
    const Vector3d axis = (ankle - hip).normalized(), knee = after.joint_d(t, kLeftKnee) - hip;
    EXPECT_NEAR(ankle.x(), 0.37, 1e-6) << t;
    EXPECT_GT((knee - knee.dot(axis) * axis).x(), 0.05) << t;
  }
  expect_leg_lengths_kept(before, after);
}

// The knee of a leg with 0.4 m thigh and shin from `hip` to `ankle`, bending forward (+X).
Vector3d knee_between(const Vector3d& hip, const Vector3d& ankle) {
  const double bone = 0.4, reach = (ankle - hip).norm();
  const Vector3d axis = (ankle - hip) / reach;
  const Vector3d bend = (Vector3d::UnitX() - axis.x() * axis).normalized();
  return hip + 0.5 * reach * axis + std::sqrt(bone * bone - 0.25 * reach * reach) * bend;
}

// A swing whose next spot the leg cannot reach yet in the frame before landing (the body
// catches up only at frame 10, as a runner's does at touch-down; the spot is 0.345 m ahead of
// the hip, 1.2 cm beyond a straight leg at that frame's half-lifted height): that frame stays
// at the swing clearance, where the leg reaches the spot, instead of coming down short of it
// and sliding to it along the floor.
TEST(FootLockTest, ASwingShortOfItsSpotStaysClear) {
  Motion before(15, kFps);
  for (int64_t t = 0; t < 15; ++t) {
    const double body_x = t >= 10 ? 0.2 : 0.0;  // the body jumps ahead at frame 10
    for (int j = 0; j < kNumJoints; ++j) before.joint(t, j) = Eigen::Vector3f(body_x, 0, 1.2f);
    const double u = std::clamp((t - 4) / 6.0, 0.0, 1.0);  // the foot skims forward 5..9
    const Vector3d hip(body_x, 0.09, 0.85), ankle(t >= 10 ? 0.345 : 0.2 * u, 0.09, 0.08);
    before.joint(t, kPelvis) = Eigen::Vector3f(body_x, 0, 0.9f);
    before.joint(t, kLeftHip) = hip.cast<float>();
    before.joint(t, kLeftKnee) = knee_between(hip, ankle).cast<float>();
    before.joint(t, kLeftAnkle) = ankle.cast<float>();
    before.joint(t, kLeftFoot) = (ankle + Vector3d(0.12, 0, -0.08)).cast<float>();
    before.joint(t, kRightHip) = Eigen::Vector3f(body_x, -0.09, 0.85f);  // the right leg up
    before.joint(t, kRightKnee) = Eigen::Vector3f(body_x + 0.3, -0.09, 0.7f);
    before.joint(t, kRightAnkle) = Eigen::Vector3f(body_x + 0.3, -0.09, 0.3f);
    before.joint(t, kRightFoot) = Eigen::Vector3f(body_x + 0.42, -0.09, 0.3f);
  }
  Motion after = before;
  lock_feet(after, contacts(15, {{0, 4}, {10, 14}}), clean_up());
  EXPECT_NEAR(after.joint(10, kLeftFoot).z(), 0.02, 1e-6);
  EXPECT_GE(after.joint(9, kLeftFoot).z(), 0.065 - 1e-6);  // not set down short of the spot
  EXPECT_NEAR(after.joint(9, kLeftFoot).x(), after.joint(10, kLeftFoot).x(), 1e-6);
  MetricsOptions low;
  low.contact_height_m = 0.05;
  EXPECT_LT(motion_metrics(after, low).skate_mm, 1e-3);
  expect_leg_lengths_kept(before, after);
}

TEST(FootLockTest, BadCleanUpOptionsAreRefused) {
  Motion m = gliding(10, 0.3);
  const auto refused = [&](const FootLockOptions& o) {
    try {
      lock_feet(m, contacts(10, {}), o);
    } catch (const Error& e) {
      return std::string(e.what()).find("lock_feet") != std::string::npos;
    }
    return false;
  };
  FootLockOptions o = clean_up();
  o.rest_toe_height_m = -0.01;
  EXPECT_TRUE(refused(o));
  o = clean_up();
  o.swing_clearance_m = 0.01;  // below the rest height
  EXPECT_TRUE(refused(o));
  o = clean_up();
  o.max_flight_s = -1;
  EXPECT_TRUE(refused(o));
  o = clean_up();
  o.pelvis_speed_fraction = std::nan("");
  EXPECT_TRUE(refused(o));
  EXPECT_FALSE(refused(clean_up()));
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
