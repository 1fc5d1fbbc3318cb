// Tests for kinematics.cpp: rest skeleton, fk/ik round trips, skeleton_fit, rotation helpers.
#include "umf/motion/kinematics.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "fixtures.h"
#include "test_paths.h"
#include "umf/motion/error.h"
#include "umf/motion/npy.h"

namespace umf {
namespace {

using Eigen::Quaterniond;
using Eigen::Vector3d;
using JointPositions = std::array<Vector3d, kNumJoints>;  // (J, 3)

// A uniformly random unit quaternion (normalised 4D Gaussian).
Quaterniond random_rotation(std::mt19937& rng) {
  std::normal_distribution<double> normal;
  return Quaterniond(normal(rng), normal(rng), normal(rng), normal(rng)).normalized();
}

Vector3d random_unit(std::mt19937& rng) {
  std::normal_distribution<double> normal;
  return Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
}

// Angle in radians between two rotations.
double rotation_angle(const Quaterniond& a, const Quaterniond& b) {
  return 2.0 * std::acos(std::min(1.0, std::abs(a.normalized().dot(b.normalized()))));
}

double max_position_error(const JointPositions& a, const JointPositions& b) {
  double err = 0.0;
  for (int j = 0; j < kNumJoints; ++j) err = std::max(err, (a[j] - b[j]).norm());
  return err;
}

JointPositions motion_frame(const Motion& motion, int64_t t) {
  JointPositions p;
  for (int j = 0; j < kNumJoints; ++j) p[j] = motion.joint_d(t, j);
  return p;
}

using test::humanml3d_fixture_W;

// A pose with random local rotations of every joint and a random root position.
Pose random_pose(std::mt19937& rng) {
  std::uniform_real_distribution<double> uniform(-2.0, 2.0);
  Pose pose;
  pose.p_root = Vector3d(uniform(rng), uniform(rng), uniform(rng));
  for (Quaterniond& q : pose.q_local) q = random_rotation(rng);
  return pose;
}

TEST(KinematicsTest, BoneLengthsMatchExampleSkeleton) {
  UMF_REQUIRE_SHARED_DATA();
  const NpyArray array =
      npy_read(test::shared_data_dir() / "humanml3d" / "skeleton_example_h3d.npy");
  ASSERT_EQ(array.shape, (std::vector<int64_t>{52, 3}));
  auto row = [&](int j) {
    return Vector3d(array.data[3 * j], array.data[3 * j + 1], array.data[3 * j + 2]);
  };
  EXPECT_EQ(kRestBoneLengths_m[kPelvis], 0.0);
  for (int j = 1; j < kNumJoints; ++j)
    EXPECT_NEAR(kRestBoneLengths_m[j], (row(j) - row(kParents[j])).norm(), 1e-9) << kJointNames[j];
}

TEST(KinematicsTest, RestSkeletonInBothFrames) {
  const Skeleton sk_H = humanml3d_skeleton(false);
  const Skeleton sk_W = humanml3d_skeleton(true, 1.5);
  for (int j = 0; j < kNumJoints; ++j) {
    EXPECT_NEAR(sk_H.offsets[j].norm(), kRestBoneLengths_m[j], 1e-12);
    EXPECT_LT((sk_W.offsets[j] - 1.5 * yup_to_zup(sk_H.offsets[j])).norm(), 1e-12);
  }
  // in W the left hip is on the person's left (+Y) and the spine goes up (+Z)
  EXPECT_GT(sk_W.offsets[kLeftHip].y(), 0.0);
  EXPECT_GT(sk_W.offsets[kSpine1].z(), 0.0);
  EXPECT_GT(sk_W.offsets[kLeftFoot].x(), 0.0);  // toes point forward (+X)
}

TEST(KinematicsTest, IdentityPoseGivesRestSkeleton) {
  for (bool zup : {false, true}) {
    const Skeleton skeleton = humanml3d_skeleton(zup);
    Pose pose;
    pose.p_root = Vector3d(0.3, -0.2, 0.9);
    pose.q_local.fill(Quaterniond::Identity());
    const JointPositions p = fk_frame(skeleton, pose);
    EXPECT_LT((p[kPelvis] - pose.p_root).norm(), 1e-15);
    for (int j = 1; j < kNumJoints; ++j)
      EXPECT_LT((p[j] - p[kParents[j]] - skeleton.offsets[j]).norm(), 1e-12) << kJointNames[j];
    // the left ankle sits straight below the left hip: hip + knee + shin lengths down
    const Vector3d up = zup ? Vector3d::UnitZ() : Vector3d::UnitY();
    const double drop = kRestBoneLengths_m[kLeftKnee] + kRestBoneLengths_m[kLeftAnkle];
    EXPECT_NEAR((p[kLeftHip] - p[kLeftAnkle]).dot(up), drop, 1e-12);
  }
}

TEST(KinematicsTest, IkInvertsFkOnRandomPoses) {
  std::mt19937 rng(7);
  double worst = 0.0;
  for (const Skeleton& skeleton : {humanml3d_skeleton(false), humanml3d_skeleton(true, 1.2)}) {
    for (int trial = 0; trial < 500; ++trial) {
      const JointPositions p = fk_frame(skeleton, random_pose(rng));
      const Pose pose = ik_solve_frame(skeleton, p);
      worst = std::max(worst, max_position_error(fk_frame(skeleton, pose), p));
    }
  }
  EXPECT_LT(worst, 1e-9);
  std::printf("[ measure  ] fk(ik(p)) max error on 1000 random rigid poses: %.3g m\n", worst);
}

TEST(KinematicsTest, IkLeavesAreIdentity) {
  std::mt19937 rng(3);
  const Skeleton skeleton = humanml3d_skeleton(true);
  const Pose pose = ik_solve_frame(skeleton, fk_frame(skeleton, random_pose(rng)));
  for (int leaf : {kLeftFoot, kRightFoot, kHead, kLeftWrist, kRightWrist})
    EXPECT_LT(rotation_angle(pose.q_local[leaf], Quaterniond::Identity()), 1e-12);
}

TEST(KinematicsTest, IkOnDegeneratePositionsIsFinite) {
  const Skeleton skeleton = humanml3d_skeleton(true);
  JointPositions p;
  p.fill(Vector3d(1.0, 2.0, 3.0));         // every bone has zero length
  p[kLeftKnee] = Vector3d(1.0, 3.0, 3.0);  // one real bone among them, pointing left
  const Pose pose = ik_solve_frame(skeleton, p);
  for (const Quaterniond& q : pose.q_local) {
    EXPECT_TRUE(q.coeffs().allFinite());
    EXPECT_NEAR(q.norm(), 1.0, 1e-12);
  }
  // hip -> knee is matched; the rest keep their parents' rotation
  const JointPositions p_fk = fk_frame(skeleton, pose);
  EXPECT_LT(((p_fk[kLeftKnee] - p_fk[kLeftHip]).normalized() - Vector3d(0, 1, 0)).norm(), 1e-12);
}

TEST(KinematicsTest, IkInvertsFkOnHumanMl3dFixture) {
  UMF_REQUIRE_SHARED_DATA();
  const Motion motion = humanml3d_fixture_W();
  const Skeleton skeleton = skeleton_fit(motion);
  double worst = 0.0;
  for (int64_t t = 0; t < motion.num_frames(); ++t) {
    const JointPositions p = motion_frame(motion, t);
    worst = std::max(worst, max_position_error(fk_frame(skeleton, ik_solve_frame(skeleton, p)), p));
  }
  EXPECT_LT(worst, 1e-4);
  std::printf("[ measure  ] fk(ik(p)) max error on the HumanML3D fixture (%lld frames): %.3g m\n",
              static_cast<long long>(motion.num_frames()), worst);
  // HumanML3D's clips all use one skeleton: the fitted lengths are the reference lengths
  for (int j = 1; j < kNumJoints; ++j)
    EXPECT_NEAR(skeleton.offsets[j].norm(), kRestBoneLengths_m[j], 1e-4) << kJointNames[j];
}

// A skeleton whose multi-child geometry is not the rest directions (hips below and behind the
// pelvis, collars raised), moved rigidly: skeleton_fit must recover it so that ik/fk is exact up
// to the float rounding of Motion, while the rest directions alone are centimetres off.
TEST(KinematicsTest, SkeletonFitIsExactForRigidMotion) {
  std::mt19937 rng(11);
  Skeleton truth = humanml3d_skeleton(true);
  for (int j = 1; j < kNumJoints; ++j)
    truth.offsets[j] =
        (truth.offsets[j] + 0.03 * random_unit(rng)).normalized() * truth.offsets[j].norm();
  truth.offsets[kLeftHip] = Vector3d(-0.01, 0.09, -0.08);
  truth.offsets[kRightHip] = Vector3d(-0.015, -0.095, -0.075);
  truth.offsets[kLeftCollar] = Vector3d(-0.02, 0.07, 0.11);
  truth.offsets[kRightCollar] = Vector3d(-0.025, -0.075, 0.105);
  const int64_t T = 60;
  Motion motion(T, 30.0);
  for (int64_t t = 0; t < T; ++t) {
    const JointPositions p = fk_frame(truth, random_pose(rng));
    for (int j = 0; j < kNumJoints; ++j) motion.joint(t, j) = p[j].cast<float>();
  }
  const Skeleton fitted = skeleton_fit(motion);
  // the naive skeleton: the same lengths along the rest directions
  Skeleton naive = humanml3d_skeleton(true);
  for (int j = 1; j < kNumJoints; ++j)
    naive.offsets[j] = naive.offsets[j].normalized() * fitted.offsets[j].norm();
  double worst_fitted = 0.0, worst_naive = 0.0;
  for (int64_t t = 0; t < T; ++t) {
    const JointPositions p = motion_frame(motion, t);
    worst_fitted =
        std::max(worst_fitted, max_position_error(fk_frame(fitted, ik_solve_frame(fitted, p)), p));
    worst_naive =
        std::max(worst_naive, max_position_error(fk_frame(naive, ik_solve_frame(naive, p)), p));
  }
  EXPECT_LT(worst_fitted, 5e-6);  // float storage of Motion limits it to ~1e-7 relative
  EXPECT_GT(worst_naive, 1e-2);
  for (int j = 1; j < kNumJoints; ++j)
    EXPECT_NEAR(fitted.offsets[j].norm(), truth.offsets[j].norm(), 1e-6) << kJointNames[j];
  std::printf("[ measure  ] rigid random motion: fk(ik) max error %.3g m fitted, %.3g m naive\n",
              worst_fitted, worst_naive);
}

TEST(KinematicsTest, SkeletonFitRejectsEmptyMotion) { EXPECT_THROW(skeleton_fit(Motion()), Error); }

TEST(KinematicsTest, RotationBetweenEdgeCases) {
  std::mt19937 rng(5);
  // parallel: identity, also for different lengths
  EXPECT_LT(rotation_angle(rotation_between(Vector3d(0, 0, 2), Vector3d(0, 0, 0.5)),
                           Quaterniond::Identity()),
            1e-12);
  // antiparallel, along the axes and along random directions: half a turn, finite
  std::vector<Vector3d> dirs = {Vector3d::UnitX(), Vector3d::UnitY(), Vector3d::UnitZ(),
                                Vector3d(1, 1, 1).normalized()};
  for (int i = 0; i < 20; ++i) dirs.push_back(random_unit(rng));
  for (const Vector3d& a : dirs) {
    const Quaterniond q = rotation_between(a, -3.0 * a);
    ASSERT_TRUE(q.coeffs().allFinite());
    EXPECT_NEAR(q.norm(), 1.0, 1e-12);
    EXPECT_LT((q * a + a).norm(), 1e-12);
    EXPECT_NEAR(rotation_angle(q, Quaterniond::Identity()), std::numbers::pi, 1e-9);
  }
  // nearly antiparallel
  const Vector3d a = Vector3d::UnitZ();
  const Vector3d b = Vector3d(1e-9, 0, -1).normalized();
  const Quaterniond q = rotation_between(a, b);
  ASSERT_TRUE(q.coeffs().allFinite());
  EXPECT_LT((q * a - b).norm(), 1e-9);
  // zero vectors carry no direction: identity, never NaN
  EXPECT_LT(rotation_angle(rotation_between(Vector3d::Zero(), a), Quaterniond::Identity()), 1e-15);
  EXPECT_LT(rotation_angle(rotation_between(a, Vector3d::Zero()), Quaterniond::Identity()), 1e-15);
  // random pairs: maps a onto b by the smallest angle
  for (int i = 0; i < 100; ++i) {
    const Vector3d u = random_unit(rng), v = random_unit(rng);
    const Quaterniond r = rotation_between(2.0 * u, 0.3 * v);
    EXPECT_LT((r * u - v).norm(), 1e-12);
    EXPECT_NEAR(rotation_angle(r, Quaterniond::Identity()), std::acos(u.dot(v)), 1e-9);
  }
}

TEST(KinematicsTest, SixDRoundTrip) {
  std::mt19937 rng(9);
  // layout: the first two columns of the rotation matrix
  const Quaterniond z90(Eigen::AngleAxisd(std::numbers::pi / 2, Vector3d::UnitZ()));
  Eigen::Matrix<double, 6, 1> expected;
  expected << 0, 1, 0, -1, 0, 0;
  EXPECT_LT((rotation_to_6d(z90) - expected).norm(), 1e-12);
  for (int i = 0; i < 200; ++i) {
    const Quaterniond q = random_rotation(rng);
    const Quaterniond back = rotation_from_6d(rotation_to_6d(q));
    EXPECT_LT((back.toRotationMatrix() - q.toRotationMatrix()).norm(), 1e-12);
  }
  // Gram-Schmidt of a scaled, skewed pair keeps the first column's direction
  Eigen::Matrix<double, 6, 1> skewed;
  skewed << 2, 0, 0, 0.5, 3, 0;
  EXPECT_LT((rotation_from_6d(skewed).toRotationMatrix() - Eigen::Matrix3d::Identity()).norm(),
            1e-12);
  // degenerate input: a valid rotation, not NaN
  for (const auto& r6 : {Eigen::Matrix<double, 6, 1>::Zero().eval(),
                         (Eigen::Matrix<double, 6, 1>() << 1, 0, 0, 2, 0, 0).finished()}) {
    const Eigen::Matrix3d R = rotation_from_6d(r6).toRotationMatrix();
    ASSERT_TRUE(R.allFinite());
    EXPECT_LT((R * R.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-12);
    EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
  }
}

// Local rotations change smoothly when the motion does: swing-only ik never picks a different
// twist from one frame to the next.
TEST(KinematicsTest, IkHasNoFlipsOnSmoothMotion) {
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> phase(0.0, 2.0 * std::numbers::pi);
  const Skeleton skeleton = humanml3d_skeleton(true);
  std::array<Vector3d, kNumJoints> axis;
  std::array<double, kNumJoints> phi;
  for (int j = 0; j < kNumJoints; ++j) axis[j] = random_unit(rng), phi[j] = phase(rng);
  const int T = 300;
  const double amplitude_rad = 0.6, omega_rad = 0.05;  // at most 0.03 rad per frame per joint
  Pose previous;
  double worst_step = 0.0;
  for (int t = 0; t < T; ++t) {
    Pose truth;
    truth.p_root = Vector3d(0.01 * t, 0.0, 0.9);
    for (int j = 0; j < kNumJoints; ++j)
      truth.q_local[j] =
          Eigen::AngleAxisd(amplitude_rad * std::sin(omega_rad * t + phi[j]), axis[j]);
    const Pose pose = ik_solve_frame(skeleton, fk_frame(skeleton, truth));
    if (t > 0)
      for (int j = 0; j < kNumJoints; ++j)
        worst_step = std::max(worst_step, rotation_angle(pose.q_local[j], previous.q_local[j]));
    previous = pose;
  }
  EXPECT_LT(worst_step, 0.15);
  std::printf("[ measure  ] smooth motion: largest frame-to-frame local rotation change %.3g rad\n",
              worst_step);
}

TEST(KinematicsTest, IkHasNoFlipsOnHumanMl3dFixture) {
  UMF_REQUIRE_SHARED_DATA();
  const Motion motion = humanml3d_fixture_W();
  const Skeleton skeleton = skeleton_fit(motion);
  Pose previous = ik_solve_frame(skeleton, motion_frame(motion, 0));
  double worst_step = 0.0;
  for (int64_t t = 1; t < motion.num_frames(); ++t) {
    const Pose pose = ik_solve_frame(skeleton, motion_frame(motion, t));
    for (int j = 0; j < kNumJoints; ++j)
      worst_step = std::max(worst_step, rotation_angle(pose.q_local[j], previous.q_local[j]));
    previous = pose;
  }
  EXPECT_LT(worst_step, 1.0);  // no half-turn flips
  std::printf(
      "[ measure  ] HumanML3D fixture: largest frame-to-frame local rotation change %.3g rad\n",
      worst_step);
}

}  // namespace
}  // namespace umf
