// Tests for corpus/rig: height scaling, anatomical joint rotations (directions and round trip),
// two-bone leg and arm IK (exact when reachable, clamped otherwise), foot IK and joint ranges.
#include "umf/generator/corpus/rig.h"

#include <gtest/gtest.h>

#include <cmath>

#include "umf/generator/nn/rng.h"
#include "umf/motion/error.h"

namespace umf::corpus {
namespace {

using Eigen::Vector3d;
constexpr double kDeg = 3.14159265358979323846 / 180.0;

Pose standing_pose(const Character& c) {
  Pose pose = pose_rest();
  pose_set_root(pose, Vector3d(0, 0, c.ankle_height_m + c.thigh_m[0] + c.shank_m[0]), 0.0);
  return pose;
}

TEST(CorpusRigTest, HeightFactorScalesEveryBone) {
  const Character unit = character_make(1.0);
  for (double hf : {0.85, 0.93, 1.15}) {
    const Character c = character_make(hf);
    for (int j = 1; j < kNumJoints; ++j)
      EXPECT_NEAR(c.skeleton.offsets[j].norm(), hf * unit.skeleton.offsets[j].norm(), 1e-12);
    EXPECT_NEAR(c.ankle_height_m, hf * kAnkleHeight_m, 1e-12);
    EXPECT_NEAR(c.toe_height_m, hf * kToeHeight_m, 1e-12);
  }
  EXPECT_THROW(character_make(0.8), Error);
  EXPECT_THROW(character_make(1.2), Error);
}

TEST(CorpusRigTest, FootFlatPitchPutsAnkleAndToeAtTheirHeights) {
  const Character c = character_make(1.0);
  for (int s = 0; s < 2; ++s)
    EXPECT_NEAR(c.foot_m[s] * std::sin(c.foot_flat_pitch_rad[s]), kAnkleHeight_m - kToeHeight_m,
                1e-12);
  EXPECT_GT(c.foot_flat_pitch_rad[0], 15 * kDeg);
  EXPECT_LT(c.foot_flat_pitch_rad[0], 30 * kDeg);
}

TEST(CorpusRigTest, JointAnglesRotateTheExpectedWay) {
  const Character c = character_make(1.0);
  const Pose rest = standing_pose(c);
  const auto p0 = fk_frame(c.skeleton, rest);
  const auto moved = [&](int joint, JointAngles a) {
    Pose pose = rest;
    pose_set_angles(pose, joint, a);
    return fk_frame(c.skeleton, pose);
  };
  // hip flexion: knee forward (+X) and up
  auto p = moved(kLeftHip, {40 * kDeg, 0, 0});
  EXPECT_GT(p[kLeftKnee].x(), p0[kLeftKnee].x() + 0.1);
  EXPECT_GT(p[kLeftKnee].z(), p0[kLeftKnee].z() + 0.02);
  // hip abduction moves each leg outward
  p = moved(kLeftHip, {0, 20 * kDeg, 0});
  EXPECT_GT(p[kLeftKnee].y(), p0[kLeftKnee].y() + 0.05);
  p = moved(kRightHip, {0, 20 * kDeg, 0});
  EXPECT_LT(p[kRightKnee].y(), p0[kRightKnee].y() - 0.05);
  // knee flexion moves the ankle backward (-X) and up
  p = moved(kRightKnee, {60 * kDeg, 0, 0});
  EXPECT_LT(p[kRightAnkle].x(), p0[kRightAnkle].x() - 0.2);
  EXPECT_GT(p[kRightAnkle].z(), p0[kRightAnkle].z() + 0.1);
  // ankle dorsiflexion raises the toes; abduction turns them outward
  p = moved(kLeftAnkle, {20 * kDeg, 0, 0});
  EXPECT_GT(p[kLeftFoot].z(), p0[kLeftFoot].z() + 0.03);
  p = moved(kRightAnkle, {0, 20 * kDeg, 0});
  EXPECT_LT(p[kRightFoot].y(), p0[kRightFoot].y() - 0.03);
  // elbow flexion brings the wrist forward and up; shoulder abduction raises the arm sideways
  p = moved(kLeftElbow, {90 * kDeg, 0, 0});
  EXPECT_GT(p[kLeftWrist].x(), p0[kLeftWrist].x() + 0.2);
  EXPECT_GT(p[kLeftWrist].z(), p0[kLeftWrist].z() + 0.2);
  p = moved(kRightShoulder, {0, 90 * kDeg, 0});
  EXPECT_LT(p[kRightElbow].y(), p0[kRightElbow].y() - 0.2);
  EXPECT_NEAR(p[kRightElbow].z(), p0[kRightShoulder].z(), 1e-9);
  // shoulder flexion raises the arm forward
  p = moved(kLeftShoulder, {90 * kDeg, 0, 0});
  EXPECT_GT(p[kLeftElbow].x(), p0[kLeftShoulder].x() + 0.2);
  // spine flexion bends forward, lateral bend to the left, twist turns left
  p = moved(kSpine1, {30 * kDeg, 0, 0});
  EXPECT_GT(p[kHead].x(), p0[kHead].x() + 0.1);
  p = moved(kSpine1, {0, 20 * kDeg, 0});
  EXPECT_GT(p[kHead].y(), p0[kHead].y() + 0.1);
  p = moved(kSpine1, {0, 0, 30 * kDeg});
  EXPECT_GT(p[kHead].y(), p0[kHead].y() + 0.03);  // the head (ahead of the neck) turns left
  // heading turns the body about +Z: facing +Y at 90 degrees
  Pose turned = rest;
  pose_set_root(turned, rest.p_root, 90 * kDeg);
  p = fk_frame(c.skeleton, turned);
  EXPECT_GT(p[kHead].y(), p[kNeck].y() + 0.05);
  EXPECT_LT(p[kLeftHip].x(), p[kPelvis].x() - 0.05);  // the left hip is now at -X
}

TEST(CorpusRigTest, JointAnglesRoundTrip) {
  nn::Rng rng(7);
  for (int j = 0; j < kNumJoints; ++j) {
    for (int i = 0; i < 20; ++i) {
      const JointAngles a{rng.uniform(-2.5f, 2.5f), rng.uniform(-1.4f, 1.4f),
                          rng.uniform(-2.5f, 2.5f)};
      const JointAngles b = joint_angles(j, joint_rotation(j, a));
      EXPECT_NEAR(b.flexion_rad, a.flexion_rad, 1e-9) << j;
      EXPECT_NEAR(b.abduction_rad, a.abduction_rad, 1e-9) << j;
      EXPECT_NEAR(b.twist_rad, a.twist_rad, 1e-9) << j;
    }
  }
}

TEST(CorpusRigTest, LegIkReachesReachableTargetsExactly) {
  nn::Rng rng(3);
  const Character c = character_make(1.07);
  for (int i = 0; i < 200; ++i) {
    Pose pose = standing_pose(c);
    pose_set_root(pose, pose.p_root, rng.uniform(-3.f, 3.f), {0.1 * rng.normal(), 0.05 * rng.normal(), 0.1 * rng.normal()});
    const Side side = i % 2 ? Side::kRight : Side::kLeft;
    const int s = static_cast<int>(side);
    const int hip = s == 0 ? kLeftHip : kRightHip;
    const auto p0 = fk_frame(c.skeleton, pose);
    const double heading = rng.uniform(-3.f, 3.f);
    const Vector3d pole(std::cos(heading), std::sin(heading), 0);
    // a target at 40%..99% of the leg's reach, below the hip
    const double l = c.thigh_m[s] + c.shank_m[s];
    Vector3d dir(rng.normal() * 0.4, rng.normal() * 0.4, -1.0);
    dir.normalize();
    const Vector3d target = p0[hip] + rng.uniform(0.4f, 0.99f) * l * dir;
    const IkResult r = pose_leg_ik(c, pose, side, target, pole);
    EXPECT_TRUE(r.reached);
    const auto p = fk_frame(c.skeleton, pose);
    EXPECT_LT((p[s == 0 ? kLeftAnkle : kRightAnkle] - target).norm(), 1e-6);
    EXPECT_LT(r.error_m, 1e-6);
    // pure knee flexion in range; the knee is on the pole's side of the hip-ankle line
    const JointAngles knee = joint_angles(s == 0 ? kLeftKnee : kRightKnee,
                                          pose.q_local[s == 0 ? kLeftKnee : kRightKnee]);
    EXPECT_GE(knee.flexion_rad, 0.0);
    EXPECT_NEAR(knee.abduction_rad, 0.0, 1e-9);
    const Vector3d u = (target - p[hip]).normalized();
    const Vector3d k = p[s == 0 ? kLeftKnee : kRightKnee] - p[hip];
    const Vector3d k_perp = k - k.dot(u) * u;
    if (k_perp.norm() > 1e-3) {
      EXPECT_GT(k_perp.dot(pole - pole.dot(u) * u), 0.0);
    }
  }
}

TEST(CorpusRigTest, LegIkClampsUnreachableTargets) {
  const Character c = character_make(1.0);
  Pose pose = standing_pose(c);
  const auto p0 = fk_frame(c.skeleton, pose);
  const double l = c.thigh_m[0] + c.shank_m[0];
  const Vector3d dir = Vector3d(0.3, 0.1, -1).normalized();
  const Vector3d far = p0[kLeftHip] + 1.5 * l * dir;
  const IkResult r = pose_leg_ik(c, pose, Side::kLeft, far, Vector3d::UnitX());
  EXPECT_FALSE(r.reached);
  const auto p = fk_frame(c.skeleton, pose);
  // fully extended, pointing at the target
  EXPECT_NEAR((p[kLeftAnkle] - p[kLeftHip]).norm(), l, 1e-9);
  EXPECT_NEAR((p[kLeftAnkle] - p[kLeftHip]).normalized().dot(dir), 1.0, 1e-9);
  EXPECT_NEAR(r.error_m, 0.5 * l, 1e-9);
  // too close: the knee stops at its 150 degree limit
  const IkResult near = pose_leg_ik(c, pose, Side::kLeft, p0[kLeftHip] + 0.02 * dir, Vector3d::UnitX());
  EXPECT_FALSE(near.reached);
  EXPECT_NEAR(joint_angles(kLeftKnee, pose.q_local[kLeftKnee]).flexion_rad, 150 * kDeg, 1e-9);
}

TEST(CorpusRigTest, FootIkPlacesTheToe) {
  const Character c = character_make(1.0);
  Pose pose = standing_pose(c);
  pose.p_root.z() -= 0.05;
  const Vector3d ankle(0.05, 0.1, c.ankle_height_m);
  ASSERT_TRUE(pose_leg_ik(c, pose, Side::kLeft, ankle, Vector3d::UnitX()).reached);
  const double pitch = c.foot_flat_pitch_rad[0];
  const Vector3d toe = ankle + c.foot_m[0] * Vector3d(std::cos(pitch), 0, -std::sin(pitch));
  const IkResult r = pose_foot_ik(c, pose, Side::kLeft, toe);
  EXPECT_TRUE(r.reached);
  const auto p = fk_frame(c.skeleton, pose);
  EXPECT_LT((p[kLeftFoot] - toe).norm(), 1e-6);
  EXPECT_NEAR(p[kLeftFoot].z(), kToeHeight_m, 1e-6);
  EXPECT_TRUE(pose_range_violations(pose).empty());
}

TEST(CorpusRigTest, ArmIkReachesAndPointsTheElbow) {
  const Character c = character_make(0.9);
  nn::Rng rng(11);
  for (int i = 0; i < 100; ++i) {
    Pose pose = standing_pose(c);
    pose_set_angles(pose, kSpine2, {0.2 * rng.normal(), 0.1 * rng.normal(), 0.2 * rng.normal()});
    const Side side = i % 2 ? Side::kRight : Side::kLeft;
    const int s = static_cast<int>(side);
    const int shoulder = s == 0 ? kLeftShoulder : kRightShoulder;
    const int elbow = s == 0 ? kLeftElbow : kRightElbow;
    const int wrist = s == 0 ? kLeftWrist : kRightWrist;
    const auto p0 = fk_frame(c.skeleton, pose);
    const double l = c.upper_arm_m[s] + c.forearm_m[s];
    const Vector3d dir = Vector3d(rng.normal(), rng.normal(), rng.normal()).normalized();
    const Vector3d target = p0[shoulder] + rng.uniform(0.4f, 0.99f) * l * dir;
    const Vector3d pole(-1, s == 0 ? 0.5 : -0.5, -0.5);
    const IkResult r = pose_arm_ik(c, pose, side, target, pole);
    EXPECT_TRUE(r.reached);
    const auto p = fk_frame(c.skeleton, pose);
    EXPECT_LT((p[wrist] - target).norm(), 1e-6);
    const Vector3d u = (target - p[shoulder]).normalized();
    const Vector3d e = p[elbow] - p[shoulder];
    const Vector3d e_perp = e - e.dot(u) * u;
    if (e_perp.norm() > 1e-3) {
      EXPECT_GT(e_perp.dot(pole - pole.dot(u) * u), 0.0);
    }
    const JointAngles ea = joint_angles(elbow, pose.q_local[elbow]);
    EXPECT_GE(ea.flexion_rad, 0.0);
    EXPECT_LE(ea.flexion_rad, 150 * kDeg + 1e-9);
  }
  // out of reach: straight arm towards the target
  Pose pose = standing_pose(c);
  const auto p0 = fk_frame(c.skeleton, pose);
  const IkResult r = pose_arm_ik(c, pose, Side::kLeft, p0[kLeftShoulder] + Vector3d(2, 0, 0),
                                 -Vector3d::UnitZ());
  EXPECT_FALSE(r.reached);
  const auto p = fk_frame(c.skeleton, pose);
  EXPECT_NEAR(p[kLeftWrist].x() - p[kLeftShoulder].x(), c.upper_arm_m[0] + c.forearm_m[0], 1e-9);
}

TEST(CorpusRigTest, JointRangesFlagOutOfRangePoses) {
  const Character c = character_make(1.0);
  Pose pose = standing_pose(c);
  EXPECT_TRUE(pose_range_violations(pose).empty());
  pose_set_angles(pose, kLeftKnee, {-10 * kDeg, 0, 0});  // hyperextended knee
  pose_set_angles(pose, kRightElbow, {160 * kDeg, 0, 0});
  const std::vector<int> v = pose_range_violations(pose);
  ASSERT_EQ(v.size(), 2u);
  EXPECT_EQ(v[0], kLeftKnee);
  EXPECT_EQ(v[1], kRightElbow);
  EXPECT_TRUE(pose_range_violations(pose, 11.0).empty());
  EXPECT_FALSE(joint_limits(kPelvis).limited);
  EXPECT_EQ(joint_limits(kLeftKnee).flexion_deg[1], 150.0);
}

TEST(CorpusRigTest, MotionFromPosesKeepsBoneLengths) {
  const Character c = character_make(1.1);
  nn::Rng rng(5);
  std::vector<Pose> poses;
  for (int t = 0; t < 10; ++t) {
    Pose pose = standing_pose(c);
    for (int j = 1; j < kNumJoints; ++j)
      pose_set_angles(pose, j, {0.3 * rng.normal(), 0.3 * rng.normal(), 0.3 * rng.normal()});
    poses.push_back(pose);
  }
  const Motion m = motion_from_poses(c, poses, 30.0);
  ASSERT_EQ(m.num_frames(), 10);
  for (int t = 0; t < 10; ++t)
    for (int j = 1; j < kNumJoints; ++j)
      EXPECT_NEAR((m.joint_d(t, j) - m.joint_d(t, kParents[j])).norm(),
                  c.skeleton.offsets[j].norm(), 1e-5);
}

}  // namespace
}  // namespace umf::corpus
