// Tests for metrics.cpp: foot skating, PhysDiff-style ground metrics, planted-foot slide, jitter,
// bone lengths, ground, capsule separation; on synthetic motions with known answers and on the
// real HumanML3D kick and CMU walk.
#include "umf/motion/metrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <functional>
#include <iostream>

#include "fixtures.h"
#include "test_paths.h"
#include "umf/motion/error.h"
#include "umf/motion/importers.h"

namespace umf {
namespace {

using Eigen::Vector3d;

#define UMF_REQUIRE_FILE(path)                                                   \
  do {                                                                           \
    if (!std::filesystem::exists(path))                                          \
      GTEST_SKIP() << (path) << " not found (Debian package assimp-testmodels)"; \
  } while (0)

// A standing pose in W with every joint in the x = 0 plane (y left, z up), metres: toe bases on
// the ground, ankles at 8 cm, the rest of the body higher.
std::array<Vector3d, kNumJoints> standing_pose() {
  std::array<Vector3d, kNumJoints> p;
  p[kPelvis] = {0, 0, 0.92};
  p[kLeftHip] = {0, 0.09, 0.86};
  p[kRightHip] = {0, -0.09, 0.86};
  p[kSpine1] = {0, 0, 1.02};
  p[kLeftKnee] = {0, 0.10, 0.48};
  p[kRightKnee] = {0, -0.10, 0.48};
  p[kSpine2] = {0, 0, 1.15};
  p[kLeftAnkle] = {0, 0.11, 0.08};
  p[kRightAnkle] = {0, -0.11, 0.08};
  p[kSpine3] = {0, 0, 1.21};
  p[kLeftFoot] = {0, 0.12, 0.0};
  p[kRightFoot] = {0, -0.12, 0.0};
  p[kNeck] = {0, 0, 1.42};
  p[kLeftCollar] = {0, 0.08, 1.36};
  p[kRightCollar] = {0, -0.08, 1.36};
  p[kHead] = {0, 0, 1.62};
  p[kLeftShoulder] = {0, 0.18, 1.38};
  p[kRightShoulder] = {0, -0.18, 1.38};
  p[kLeftElbow] = {0, 0.24, 1.12};
  p[kRightElbow] = {0, -0.24, 1.12};
  p[kLeftWrist] = {0, 0.27, 0.88};
  p[kRightWrist] = {0, -0.27, 0.88};
  return p;
}

// The standing pose moved by offset(t) (metres) at every frame t.
Motion moving_pose(int64_t T, double fps, const std::function<Vector3d(int64_t)>& offset) {
  const auto pose = standing_pose();
  Motion m(T, fps);
  for (int64_t t = 0; t < T; ++t)
    for (int j = 0; j < kNumJoints; ++j) m.joint(t, j) = (pose[j] + offset(t)).cast<float>();
  return m;
}

// The standing pose sliding along +X at a constant speed.
Motion sliding_pose(int64_t T, double fps, double speed_m_per_s) {
  return moving_pose(T, fps, [&](int64_t t) { return Vector3d(speed_m_per_s * t / fps, 0, 0); });
}

void set_foot_heights(Motion& m, double z) {
  for (int64_t t = 0; t < m.num_frames(); ++t)
    for (int f : {kLeftFoot, kRightFoot}) m.joint(t, f).z() = static_cast<float>(z);
}

// ---- 1. foot skating ------------------------------------------------------------------

TEST(MetricsTest, FootSlidingAtOneMetrePerSecondOnTheGroundSkates) {
  const MotionMetrics r = motion_metrics(sliding_pose(30, 30.0, 1.0));
  EXPECT_EQ(r.skating_frames, 29);
  EXPECT_DOUBLE_EQ(r.skating_ratio, 1.0);
}

TEST(MetricsTest, FootSlidingAtPointThreeMetresPerSecondDoesNotSkate) {
  const MotionMetrics r = motion_metrics(sliding_pose(30, 30.0, 0.3));
  EXPECT_EQ(r.skating_frames, 0);
  EXPECT_DOUBLE_EQ(r.skating_ratio, 0.0);
}

TEST(MetricsTest, LiftedFootNeverCounts) {
  Motion m = sliding_pose(30, 30.0, 2.0);
  set_foot_heights(m, 0.06);  // above the 5 cm contact height
  const MotionMetrics r = motion_metrics(m);
  EXPECT_EQ(r.skating_frames, 0);
  EXPECT_EQ(r.skate_samples, 0);
  EXPECT_DOUBLE_EQ(r.skate_mm, 0.0);
  // a foot in contact in only one frame of each pair is not in contact either
  for (int64_t t = 0; t < m.num_frames(); t += 2)
    for (int f : {kLeftFoot, kRightFoot}) m.joint(t, f).z() = 0.0f;
  EXPECT_EQ(motion_metrics(m).skating_frames, 0);
}

TEST(MetricsTest, OneSkatingFootIsEnough) {
  Motion m = sliding_pose(30, 30.0, 1.0);
  for (int64_t t = 0; t < m.num_frames(); ++t) m.joint(t, kRightFoot).z() = 0.3f;
  EXPECT_DOUBLE_EQ(motion_metrics(m).skating_ratio, 1.0);
}

TEST(MetricsTest, ShortBurstIsSmoothedAway) {
  // the foot moves 5 cm (1.5 m/s at 30 fps) in one frame pair: v > 0.5, but v_bar = 0.3
  Motion m = moving_pose(20, 30.0, [](int64_t t) { return Vector3d(t > 10 ? 0.05 : 0.0, 0, 0); });
  const std::vector<bool> s = foot_skating_frames(m);
  ASSERT_EQ(s.size(), 19u);
  for (bool b : s) EXPECT_FALSE(b);
}

TEST(MetricsTest, FilterEdgeChoiceDecidesTheFirstFrame) {
  // only the first frame pair moves at 1.5 m/s: clamped v_bar[0] = (3 x 1.5) / 5 = 0.9 skates,
  // zero-padded v_bar[0] = 1.5 / 5 = 0.3 does not (the GMD code)
  Motion m = moving_pose(20, 30.0, [](int64_t t) { return Vector3d(t >= 1 ? 0.05 : 0.0, 0, 0); });
  MetricsOptions clamp, zero;
  zero.smoothing_edge = SmoothingEdge::kZero;
  const std::vector<bool> sc = foot_skating_frames(m, clamp);
  const std::vector<bool> sz = foot_skating_frames(m, zero);
  EXPECT_TRUE(sc[0]);
  EXPECT_FALSE(sz[0]);
  EXPECT_DOUBLE_EQ(motion_metrics(m, clamp).skating_ratio, 1.0 / 19.0);
  EXPECT_DOUBLE_EQ(motion_metrics(m, zero).skating_ratio, 0.0);
}

// ---- 2. PhysDiff-style ----------------------------------------------------------------

TEST(MetricsTest, SkateIsTheMeanInContactSlidePerFrame) {
  const MotionMetrics r = motion_metrics(sliding_pose(31, 30.0, 0.3));  // 10 mm per frame
  EXPECT_EQ(r.skate_samples, 60);                                       // 30 pairs x 2 feet
  EXPECT_NEAR(r.skate_mm, 10.0, 1e-3);
  EXPECT_NEAR(r.phys_err_mm, r.penetrate_mm + r.float_mm + r.skate_mm, 1e-12);
}

TEST(MetricsTest, PenetrateAndFloatCountBeyondTheTolerance) {
  // lowest joint 15 mm below the ground: 10 mm beyond the 5 mm tolerance
  Motion below = sliding_pose(10, 30.0, 0.0);
  set_foot_heights(below, -0.015);
  MotionMetrics r = motion_metrics(below);
  EXPECT_NEAR(r.penetrate_mm, 10.0, 1e-3);
  EXPECT_DOUBLE_EQ(r.float_mm, 0.0);
  EXPECT_DOUBLE_EQ(r.below_ground_fraction, 1.0);
  EXPECT_NEAR(r.min_z_m, -0.015, 1e-7);

  // within the tolerance: nothing
  Motion near = sliding_pose(10, 30.0, 0.0);
  set_foot_heights(near, 0.003);
  r = motion_metrics(near);
  EXPECT_DOUBLE_EQ(r.penetrate_mm, 0.0);
  EXPECT_DOUBLE_EQ(r.float_mm, 0.0);
  EXPECT_DOUBLE_EQ(r.below_ground_fraction, 0.0);

  // floating: feet at 10.5 cm, ankles at 8 cm are the lowest joints: 75 mm beyond tolerance
  Motion up = sliding_pose(10, 30.0, 0.0);
  set_foot_heights(up, 0.105);
  r = motion_metrics(up);
  EXPECT_NEAR(r.float_mm, 75.0, 1e-3);
  EXPECT_DOUBLE_EQ(r.penetrate_mm, 0.0);

  // half the frames 25 mm below: mean over all frames = 10 mm
  Motion half = sliding_pose(10, 30.0, 0.0);
  for (int64_t t = 0; t < 5; ++t) half.joint(t, kLeftFoot).z() = -0.025f;
  r = motion_metrics(half);
  EXPECT_NEAR(r.penetrate_mm, 10.0, 1e-3);
  EXPECT_DOUBLE_EQ(r.below_ground_fraction, 0.5);
}

// ---- 3. planted-foot slide --------------------------------------------------------------

TEST(MetricsTest, PlantedFootSlideMeanAndMax) {
  // feet at 5 mm, steps of 1, 2, 3, 1, 2, 3 ... mm per frame: mean 2, max 3
  Motion m = moving_pose(13, 30.0, [](int64_t t) {
    double x = 0.0;
    for (int64_t k = 0; k < t; ++k) x += 0.001 * (1 + k % 3);
    return Vector3d(x, 0, 0);
  });
  set_foot_heights(m, 0.005);
  MotionMetrics r = motion_metrics(m);
  EXPECT_EQ(r.planted_samples, 24);
  EXPECT_NEAR(r.planted_slide_mean_mm, 2.0, 1e-3);
  EXPECT_NEAR(r.planted_slide_max_mm, 3.0, 1e-3);

  // at 2 cm the feet are in contact (5 cm) but not planted (1 cm)
  set_foot_heights(m, 0.02);
  r = motion_metrics(m);
  EXPECT_EQ(r.planted_samples, 0);
  EXPECT_DOUBLE_EQ(r.planted_slide_mean_mm, 0.0);
  EXPECT_DOUBLE_EQ(r.planted_slide_max_mm, 0.0);
  EXPECT_EQ(r.skate_samples, 24);
  EXPECT_NEAR(r.skate_mm, 2.0, 1e-3);
}

// ---- 4. jitter -------------------------------------------------------------------------

TEST(MetricsTest, ConstantAccelerationHasNoJitter) {
  const double fps = 30.0;
  const MotionMetrics r = motion_metrics(moving_pose(31, fps, [&](int64_t t) {
    const double s = t / fps;
    return Vector3d(0.2 * s + 0.5 * 1.2 * s * s, -0.3 * s * s, 0.1 * s);
  }));
  // float positions: third differences carry rounding of ~1e-7 m x fps^3 = 0.003 m/s^3
  EXPECT_LT(r.jitter_mean_m_per_s3, 0.02);
  EXPECT_LT(r.jitter_max_m_per_s3, 0.1);
}

TEST(MetricsTest, CubicHasItsConstantJerk) {
  // x = c s^3 + d s^2: jerk = 6 c = 3 m/s^3 for every joint and frame
  const double fps = 30.0;
  const MotionMetrics r = motion_metrics(moving_pose(31, fps, [&](int64_t t) {
    const double s = t / fps;
    return Vector3d(0.5 * s * s * s + 0.1 * s * s, 0, 0);
  }));
  EXPECT_NEAR(r.jitter_mean_m_per_s3, 3.0, 0.02);
  EXPECT_NEAR(r.jitter_max_m_per_s3, 3.0, 0.1);
}

// ---- 5. and 6. bones, ground -------------------------------------------------------------

TEST(MetricsTest, BoneLengthRangeFindsTheStretchedBone) {
  Motion m = sliding_pose(20, 30.0, 1.0);
  EXPECT_LT(motion_metrics(m).bone_length_range_max_m, 1e-6);
  // stretch the left forearm (elbow -> wrist, a leaf bone) by 2 cm in frame 7
  const Vector3d dir = (m.joint_d(7, kLeftWrist) - m.joint_d(7, kLeftElbow)).normalized();
  m.joint(7, kLeftWrist) += (0.02 * dir).cast<float>();
  const MotionMetrics r = motion_metrics(m);
  EXPECT_NEAR(r.bone_length_range_max_m, 0.02, 1e-5);
  EXPECT_EQ(r.bone_length_range_max_joint, kLeftWrist);
  EXPECT_NEAR(r.bone_length_range_m[kLeftWrist], 0.02, 1e-5);
  EXPECT_LT(r.bone_length_range_m[kLeftElbow], 1e-6);
}

TEST(MetricsTest, GroundMinimumOverAllJointsAndFrames) {
  Motion m = sliding_pose(10, 30.0, 0.0);
  m.joint(4, kRightWrist).z() = -0.03f;
  const MotionMetrics r = motion_metrics(m);
  EXPECT_NEAR(r.min_z_m, -0.03, 1e-7);
  EXPECT_DOUBLE_EQ(r.below_ground_fraction, 0.1);
}

// ---- edge cases ------------------------------------------------------------------------

TEST(MetricsTest, ShortMotionsGiveDefinedValues) {
  for (int64_t T : {1, 2, 3}) {
    const MotionMetrics r = motion_metrics(sliding_pose(T, 30.0, 1.0));
    EXPECT_EQ(r.num_frames, T);
    EXPECT_DOUBLE_EQ(r.jitter_mean_m_per_s3, 0.0) << T;
    EXPECT_DOUBLE_EQ(r.jitter_max_m_per_s3, 0.0) << T;
    EXPECT_TRUE(std::isfinite(r.skating_ratio));
    EXPECT_TRUE(std::isfinite(r.skate_mm));
    EXPECT_TRUE(std::isfinite(r.planted_slide_mean_mm));
    EXPECT_TRUE(std::isfinite(r.penetrate_mm));
    EXPECT_TRUE(std::isfinite(r.float_mm));
    EXPECT_TRUE(std::isfinite(r.bone_length_range_max_m));
    EXPECT_DOUBLE_EQ(r.min_z_m, 0.0);
    if (T == 1) {
      EXPECT_DOUBLE_EQ(r.skating_ratio, 0.0);
      EXPECT_EQ(r.skate_samples, 0);
      EXPECT_TRUE(foot_skating_frames(sliding_pose(T, 30.0, 1.0)).empty());
    }
  }
  // four frames: exactly one jerk sample per joint, 6 c for x = c s^3 with c = 1
  const MotionMetrics r4 = motion_metrics(
      moving_pose(4, 10.0, [](int64_t t) { return Vector3d(std::pow(t / 10.0, 3), 0, 0); }));
  EXPECT_NEAR(r4.jitter_mean_m_per_s3, 6.0, 1e-3);
}

TEST(MetricsTest, RejectsBadInput) {
  EXPECT_THROW(motion_metrics(Motion(0, 30.0)), Error);
  Motion nan = sliding_pose(5, 30.0, 1.0);
  nan.joint(2, kHead).x() = std::nanf("");
  EXPECT_THROW(motion_metrics(nan), Error);
  MetricsOptions even;
  even.smoothing_window = 4;
  EXPECT_THROW(motion_metrics(sliding_pose(5, 30.0, 1.0), even), Error);
}

// ---- 7. separation ---------------------------------------------------------------------

TEST(MetricsTest, SegmentDistanceKnownCases) {
  const Vector3d o(0, 0, 0), x(1, 0, 0);
  // parallel, side by side
  EXPECT_NEAR(segment_segment_distance(o, x, {0, 0.3, 0}, {1, 0.3, 0}), 0.3, 1e-12);
  // parallel, reversed and overlapping half
  EXPECT_NEAR(segment_segment_distance(o, x, {1.5, 0, 0.4}, {0.5, 0, 0.4}), 0.4, 1e-12);
  // parallel, apart along the axis
  EXPECT_NEAR(segment_segment_distance(o, x, {2, 0.3, 0}, {3, 0.3, 0}), std::hypot(1.0, 0.3),
              1e-12);
  // collinear and touching
  EXPECT_NEAR(segment_segment_distance(o, x, {1, 0, 0}, {2, 0, 0}), 0.0, 1e-12);
  // crossing at right angles, 0.2 apart; and intersecting
  EXPECT_NEAR(segment_segment_distance({-1, 0, 0}, x, {0, -1, 0.2}, {0, 1, 0.2}), 0.2, 1e-12);
  EXPECT_NEAR(segment_segment_distance({-1, 0, 0}, x, {0, -1, 0}, {0, 1, 0}), 0.0, 1e-12);
  // skew, closest points at the ends
  EXPECT_NEAR(segment_segment_distance(o, x, {2, 1, 0}, {2, 2, 0}), std::hypot(1.0, 1.0), 1e-12);
  // points
  EXPECT_NEAR(segment_segment_distance(o, o, {0, 3, 4}, {0, 3, 4}), 5.0, 1e-12);
  EXPECT_NEAR(segment_segment_distance({0.5, 2, 0}, {0.5, 2, 0}, o, x), 2.0, 1e-12);
  EXPECT_NEAR(segment_segment_distance(o, x, {-2, 0, 0}, {-2, 0, 0}), 2.0, 1e-12);
  // symmetric
  EXPECT_NEAR(segment_segment_distance({0, -1, 0.2}, {0, 1, 0.2}, {-1, 0, 0}, x), 0.2, 1e-12);
}

// Two standing persons, the second moved by offset_W.
Scene two_people(const Vector3d& offset_W, int64_t T = 5) {
  Scene s;
  s.people.push_back(moving_pose(T, 30.0, [](int64_t) { return Vector3d::Zero(); }));
  s.people.push_back(moving_pose(T, 30.0, [&](int64_t) { return offset_W; }));
  return s;
}

TEST(MetricsTest, SideBySideCapsulesAtAKnownDistance) {
  // both bodies lie in parallel planes 1 m apart; the closest pair is head - head (radii 0.1011)
  const SceneSeparation s = scene_separation(two_people({1.0, 0, 0}));
  ASSERT_EQ(s.pairs.size(), 1u);
  const PairSeparation& p = s.pairs[0];
  ASSERT_EQ(p.clearance_m.size(), 5u);
  EXPECT_NEAR(p.clearance_m[2], 1.0 - 2 * 0.1011, 1e-6);
  EXPECT_STREQ(kBodyCapsules[p.capsule_a[2]].name, "head");
  EXPECT_STREQ(kBodyCapsules[p.capsule_b[2]].name, "head");
  EXPECT_NEAR(s.min_clearance_m, 1.0 - 2 * 0.1011, 1e-6);
  EXPECT_DOUBLE_EQ(s.penetrating_fraction, 0.0);
  EXPECT_DOUBLE_EQ(p.mean_penetration_m, 0.0);

  // without heads: the torso capsules, 0.1002 each
  SeparationOptions no_heads;
  no_heads.exclude_kinds = {CapsuleKind::kHead};
  EXPECT_NEAR(scene_separation(two_people({1.0, 0, 0}), no_heads).min_clearance_m,
              1.0 - 2 * 0.1002, 1e-6);
}

TEST(MetricsTest, CloseBodiesPenetrate) {
  // 15 cm apart: head spheres overlap by 2 x 0.1011 - 0.15
  const SceneSeparation s = scene_separation(two_people({0.15, 0, 0}));
  EXPECT_NEAR(s.min_clearance_m, 0.15 - 2 * 0.1011, 1e-6);
  EXPECT_DOUBLE_EQ(s.penetrating_fraction, 1.0);
  EXPECT_DOUBLE_EQ(s.pairs[0].penetrating_fraction, 1.0);
  EXPECT_NEAR(s.pairs[0].mean_penetration_m, 2 * 0.1011 - 0.15, 1e-6);
}

TEST(MetricsTest, CrossingForearmsPenetrateUnlessExcluded) {
  // person B is 60 cm to the side (+y) and reaches with its right forearm across A's left one
  Scene s = two_people({0, 0.6, 0}, 3);
  Motion& b = s.people[1];
  for (int64_t t = 0; t < 3; ++t) {
    // A's left forearm runs (0, 0.24, 1.12) -> (0, 0.27, 0.88); cross it horizontally along x
    b.joint(t, kRightElbow) = Eigen::Vector3f(-0.15f, 0.255f, 1.0f);
    b.joint(t, kRightWrist) = Eigen::Vector3f(0.15f, 0.255f, 1.0f);
  }
  const SceneSeparation crossed = scene_separation(s);
  EXPECT_NEAR(crossed.min_clearance_m, -2 * 0.0405, 1e-6);
  const PairSeparation& p = crossed.pairs[0];
  EXPECT_STREQ(kBodyCapsules[p.capsule_a[0]].name, "left_forearm");
  EXPECT_STREQ(kBodyCapsules[p.capsule_b[0]].name, "right_forearm");
  EXPECT_DOUBLE_EQ(crossed.penetrating_fraction, 1.0);

  // intended contact (a handshake): forearms excluded, the bodies are clear of each other
  SeparationOptions no_forearms;
  no_forearms.exclude_kinds = {CapsuleKind::kForearm};
  const SceneSeparation clear = scene_separation(s, no_forearms);
  EXPECT_GT(clear.min_clearance_m, 0.0);
  EXPECT_DOUBLE_EQ(clear.penetrating_fraction, 0.0);
}

TEST(MetricsTest, SeparationEdgeCases) {
  // one person: no pairs, infinite clearance, nothing penetrates
  Scene one;
  one.people.push_back(sliding_pose(4, 30.0, 0.0));
  const SceneSeparation s1 = scene_separation(one);
  EXPECT_TRUE(s1.pairs.empty());
  EXPECT_TRUE(std::isinf(s1.min_clearance_m));
  EXPECT_DOUBLE_EQ(s1.penetrating_fraction, 0.0);

  // three persons: pairs in order (0,1), (0,2), (1,2)
  Scene three = two_people({1, 0, 0});
  three.people.push_back(moving_pose(5, 30.0, [](int64_t) { return Vector3d(3, 0, 0); }));
  const SceneSeparation s3 = scene_separation(three);
  ASSERT_EQ(s3.pairs.size(), 3u);
  EXPECT_EQ(s3.pairs[1].person_a, 0);
  EXPECT_EQ(s3.pairs[1].person_b, 2);
  EXPECT_NEAR(s3.pairs[1].min_clearance_m, 3.0 - 2 * 0.1011, 1e-6);
  EXPECT_NEAR(s3.pairs[2].min_clearance_m, 2.0 - 2 * 0.1011, 1e-6);

  // every kind excluded: infinite clearance, no capsule
  SeparationOptions all;
  all.exclude_kinds = {CapsuleKind::kPelvis,  CapsuleKind::kTorso,   CapsuleKind::kHead,
                       CapsuleKind::kUpperArm, CapsuleKind::kForearm, CapsuleKind::kThigh,
                       CapsuleKind::kShin,     CapsuleKind::kFoot};
  const SceneSeparation none = scene_separation(two_people({0, 0, 0}), all);
  EXPECT_TRUE(std::isinf(none.min_clearance_m));
  EXPECT_EQ(none.pairs[0].capsule_a[0], -1);

  // unequal lengths are rejected
  Scene bad = two_people({1, 0, 0});
  bad.people[1] = sliding_pose(7, 30.0, 0.0);
  EXPECT_THROW(scene_separation(bad), Error);
}

// ---- real clips ------------------------------------------------------------------------

void print_metrics(const char* name, const MotionMetrics& r, double ratio_zero_edge) {
  std::cout << name << ": T " << r.num_frames << " at " << r.fps << " fps\n"
            << "  GMD skating ratio " << r.skating_ratio << " (" << r.skating_frames
            << " frames; zero-padded filter edge " << ratio_zero_edge << ")\n"
            << "  penetrate " << r.penetrate_mm << " mm, float " << r.float_mm << " mm, skate "
            << r.skate_mm << " mm/frame (" << r.skate_samples << " samples), phys_err "
            << r.phys_err_mm << " mm\n"
            << "  planted slide mean " << r.planted_slide_mean_mm << " max "
            << r.planted_slide_max_mm << " mm/frame (" << r.planted_samples << " samples)\n"
            << "  jitter mean " << r.jitter_mean_m_per_s3 << " max " << r.jitter_max_m_per_s3
            << " m/s^3\n"
            << "  bone range max " << r.bone_length_range_max_m << " m (joint "
            << kJointNames[r.bone_length_range_max_joint] << "), min z " << r.min_z_m
            << " m, below ground " << r.below_ground_fraction << "\n";
}

void expect_finite(const MotionMetrics& r) {
  for (double v : {r.skating_ratio, r.penetrate_mm, r.float_mm, r.skate_mm, r.phys_err_mm,
                   r.planted_slide_mean_mm, r.planted_slide_max_mm, r.jitter_mean_m_per_s3,
                   r.jitter_max_m_per_s3, r.bone_length_range_max_m, r.min_z_m,
                   r.below_ground_fraction})
    EXPECT_TRUE(std::isfinite(v));
}

TEST(MetricsTest, HumanMl3dKick) {
  UMF_REQUIRE_SHARED_DATA();
  const Motion m = test::humanml3d_fixture_W();
  ASSERT_EQ(m.num_frames(), 116);
  ASSERT_DOUBLE_EQ(m.fps, 20.0);
  const MotionMetrics r = motion_metrics(m);
  MetricsOptions zero;
  zero.smoothing_edge = SmoothingEdge::kZero;
  const MotionMetrics rz = motion_metrics(m, zero);
  print_metrics("HumanML3D 000000", r, rz.skating_ratio);
  expect_finite(r);
  // real capture: little skating, on the ground (HumanML3D puts the lowest joint at 0)
  EXPECT_LE(r.skating_ratio, 0.2);
  EXPECT_LE(rz.skating_ratio, r.skating_ratio);
  EXPECT_GT(r.min_z_m, -0.01);
  EXPECT_LT(r.penetrate_mm, 1.0);
  EXPECT_LT(r.float_mm, 50.0);
  EXPECT_LT(r.jitter_mean_m_per_s3, 100.0);
}

TEST(MetricsTest, CmuWalk) {
  UMF_REQUIRE_FILE(test::kCmuBvh);
  const Scene scene = import_bvh(test::kCmuBvh, BvhImportOptions{});
  ASSERT_EQ(scene.num_people(), 1);
  const Motion& m = scene.people[0];
  const MotionMetrics r = motion_metrics(m);
  MetricsOptions zero;
  zero.smoothing_edge = SmoothingEdge::kZero;
  print_metrics("CMU 01_01", r, motion_metrics(m, zero).skating_ratio);
  expect_finite(r);
  EXPECT_EQ(r.num_frames, m.num_frames());
  EXPECT_DOUBLE_EQ(r.fps, 30.0);
  // forward kinematics of a fixed skeleton: bones keep their length
  EXPECT_LT(r.bone_length_range_max_m, 1e-4);
  EXPECT_LE(r.skating_ratio, 0.2);
  EXPECT_GT(r.min_z_m, -0.01);
  // unsmoothed 120 Hz capture taken every 4th frame, with jumps: about 170 m/s^3 (a 6 mm third
  // difference at 30 fps); the first frame jumps (feet move ~15 cm), hence the max
  EXPECT_LT(r.jitter_mean_m_per_s3, 300.0);
}

}  // namespace
}  // namespace umf
