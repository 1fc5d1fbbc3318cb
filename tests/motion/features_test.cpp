// Tests for features.cpp: the InterGen 262-dim feature, canonical frame, inverse and mirror.
#include "umf/motion/features.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "fixtures.h"
#include "test_paths.h"
#include "umf/motion/error.h"
#include "umf/motion/kinematics.h"
#include "umf/motion/npy.h"

namespace umf {
namespace {

using Eigen::AngleAxisd;
using Eigen::Quaterniond;
using Eigen::Vector3d;
using JointPositions = std::array<Vector3d, kNumJoints>;  // (J, 3)

using test::humanml3d_fixture_W;

// Parameters of a synthetic person on the rest skeleton in W.
struct WalkParams {
  Vector3d start_W = Vector3d(0.0, 0.0, 0.92);  // pelvis at frame 0, metres
  double heading_rad = 0.0;                     // facing at frame 0, about +Z (0 = facing +X)
  double turn_rad_per_frame = 0.0;              // yaw rate
  double speed_m_per_frame = 0.0;               // along the facing direction
  double swing_rad = 0.0;                       // leg and arm swing amplitude
  double left_hip_lift_rad = 0.0;               // constant left hip flexion (raises the leg)
};

// A person walking (and turning) on the HumanML3D rest skeleton, in W, 30 fps.
Motion synthetic_walk(int64_t T, const WalkParams& w) {
  const Skeleton skeleton = humanml3d_skeleton(true);
  Motion motion(T, 30.0);
  Vector3d p_root_W = w.start_W;
  for (int64_t t = 0; t < T; ++t) {
    const double heading = w.heading_rad + w.turn_rad_per_frame * t;
    const double phase = 0.25 * t;
    Pose pose;
    pose.q_local.fill(Quaterniond::Identity());
    pose.p_root = p_root_W;
    pose.q_local[kPelvis] = AngleAxisd(heading, Vector3d::UnitZ());
    // W's lateral axis is Y: rotations about it swing limbs forward and back
    const double s = w.swing_rad * std::sin(phase);
    pose.q_local[kLeftHip] = AngleAxisd(-w.left_hip_lift_rad + s, Vector3d::UnitY());
    pose.q_local[kRightHip] = AngleAxisd(-s, Vector3d::UnitY());
    pose.q_local[kLeftKnee] = AngleAxisd(0.5 * std::abs(s), Vector3d::UnitY());
    pose.q_local[kRightKnee] = AngleAxisd(0.5 * std::abs(s), Vector3d::UnitY());
    pose.q_local[kLeftShoulder] = AngleAxisd(-s, Vector3d::UnitY());
    pose.q_local[kRightShoulder] = AngleAxisd(s, Vector3d::UnitY());
    pose.q_local[kSpine2] = AngleAxisd(0.3 * s, Vector3d::UnitZ());
    const JointPositions p_W = fk_frame(skeleton, pose);
    for (int j = 0; j < kNumJoints; ++j) motion.joint(t, j) = p_W[j].cast<float>();
    p_root_W += w.speed_m_per_frame * Vector3d(std::cos(heading), std::sin(heading), 0.0);
  }
  return motion;
}

WalkParams turning_walk() {
  WalkParams w;
  w.start_W = Vector3d(3.0, -2.0, 0.95);
  w.heading_rad = 2.5;
  w.turn_rad_per_frame = 0.03;
  w.speed_m_per_frame = 0.04;
  w.swing_rad = 0.5;
  return w;
}

double max_motion_error(const Motion& a, const Motion& b) {
  EXPECT_EQ(a.num_frames(), b.num_frames());
  double err = 0.0;
  for (int64_t t = 0; t < std::min(a.num_frames(), b.num_frames()); ++t)
    for (int j = 0; j < kNumJoints; ++j)
      err = std::max(err, (a.joint_d(t, j) - b.joint_d(t, j)).norm());
  return err;
}

// The contact block of one row, in kContactJoints order.
Eigen::Vector4f contacts(const FeatureMatrix& f, int64_t row) {
  return f.row(row).segment<kFeatureContactDim>(kFeatureContactOffset).transpose();
}

TEST(FeaturesTest, LayoutConstants) {
  EXPECT_EQ(kFeatureDim, 262);
  EXPECT_EQ(kFeatureVelOffset, 66);
  EXPECT_EQ(kFeatureRotOffset, 132);
  EXPECT_EQ(kFeatureContactOffset, 258);
  EXPECT_EQ(kFeatureRotDim, 126);
}

TEST(FeaturesTest, CanonicalFrameFloorOriginAndFacing) {
  const Motion motion = synthetic_walk(40, turning_walk());
  const CanonicalFrame frame = canonical_frame(motion);
  const FeatureMatrix f = features_from_motion(motion, frame);
  ASSERT_EQ(f.rows(), 39);
  // floor at y = 0: the lowest height over every frame and joint
  double lowest = 1e9;
  for (int64_t t = 0; t < motion.num_frames(); ++t)
    for (int j = 0; j < kNumJoints; ++j)
      lowest = std::min(lowest, canonical_from_world(frame, motion.joint_d(t, j)).y());
  EXPECT_NEAR(lowest, 0.0, 1e-6);
  // frame-0 pelvis on the Y axis
  const JointPositions p0 = feature_positions(f, 0);
  EXPECT_NEAR(p0[kPelvis].x(), 0.0, 1e-6);
  EXPECT_NEAR(p0[kPelvis].z(), 0.0, 1e-6);
  // facing +Z: the person's left (+X in H) is where the left hip and shoulder are
  const Vector3d across = (p0[kRightHip] - p0[kLeftHip]) + (p0[kRightShoulder] - p0[kLeftShoulder]);
  EXPECT_LT(std::abs(across.z()), 1e-6);
  EXPECT_LT(across.x(), 0.0);
  EXPECT_GT(p0[kLeftFoot].z(), p0[kLeftAnkle].z());  // toes point forward
}

// A person facing -X in W faces -Z in H: the half-turn must be about +Y (heights unchanged).
TEST(FeaturesTest, CanonicalFrameHalfTurnIsAYaw) {
  WalkParams w;
  w.heading_rad = std::numbers::pi;
  const Motion motion = synthetic_walk(5, w);
  const CanonicalFrame frame = canonical_frame(motion);
  for (int j = 0; j < kNumJoints; ++j) {
    const Vector3d p_C = canonical_from_world(frame, motion.joint_d(0, j));
    EXPECT_NEAR(p_C.y(), zup_to_yup(motion.joint_d(0, j)).y() - frame.origin_H.y(), 1e-9);
  }
  const Vector3d forward_C = canonical_direction_from_world(frame, Vector3d(-1, 0, 0));
  EXPECT_LT((forward_C - Vector3d::UnitZ()).norm(), 1e-9);
}

TEST(FeaturesTest, RoundTripHumanMl3dFixture) {
  UMF_REQUIRE_SHARED_DATA();
  const Motion motion = humanml3d_fixture_W();
  const CanonicalFrame frame = canonical_frame(motion);
  const FeatureMatrix f = features_from_motion(motion, frame);
  ASSERT_EQ(f.rows(), motion.num_frames() - 1);
  ASSERT_TRUE(f.allFinite());
  const Motion back = motion_from_features(f, frame, motion.fps);
  const double err = max_motion_error(motion, back);
  EXPECT_LT(err, 1e-5);
  std::printf("[ measure  ] features -> positions, HumanML3D fixture: max error %.3g m\n", err);
}

TEST(FeaturesTest, RoundTripTurningMotion) {
  const Motion motion = synthetic_walk(120, turning_walk());
  const CanonicalFrame frame = canonical_frame(motion);
  const FeatureMatrix f = features_from_motion(motion, frame);
  const Motion back = motion_from_features(f, frame, 30.0);
  ASSERT_EQ(back.num_frames(), 120);
  EXPECT_LT(max_motion_error(motion, back), 1e-5);
}

TEST(FeaturesTest, VelocityIsPositionDifference) {
  const FeatureMatrix f = features_from_motion(synthetic_walk(30, turning_walk()),
                                               canonical_frame(synthetic_walk(30, turning_walk())));
  for (int64_t t = 0; t + 1 < f.rows(); ++t) {
    const auto step = f.row(t + 1).segment<kFeaturePosDim>(kFeaturePosOffset) -
                      f.row(t).segment<kFeaturePosDim>(kFeaturePosOffset);
    EXPECT_LT((step - f.row(t).segment<kFeatureVelDim>(kFeatureVelOffset)).cwiseAbs().maxCoeff(),
              1e-6);
  }
}

// The rotation block drives the rest skeleton in H back onto the (rigid) canonical positions.
TEST(FeaturesTest, RotationBlockReproducesPositions) {
  const Motion motion = synthetic_walk(60, turning_walk());
  const FeatureMatrix f = features_from_motion(motion, canonical_frame(motion));
  const Skeleton rest_H = humanml3d_skeleton(false);
  double worst = 0.0;
  for (int64_t t = 0; t < f.rows(); ++t) {
    const JointPositions p_C = feature_positions(f, t);
    Pose pose;
    pose.p_root = p_C[kPelvis];
    pose.q_local[kPelvis] = ik_solve_frame(rest_H, p_C).q_local[kPelvis];  // not in the features
    for (int j = 1; j < kNumJoints; ++j)
      pose.q_local[j] = rotation_from_6d(
          f.row(t).segment<6>(kFeatureRotOffset + 6 * (j - 1)).transpose().cast<double>());
    const JointPositions p_fk = fk_frame(rest_H, pose);
    for (int j = 0; j < kNumJoints; ++j) worst = std::max(worst, (p_fk[j] - p_C[j]).norm());
  }
  EXPECT_LT(worst, 1e-5);
}

TEST(FeaturesTest, FootContactsStanding) {
  const Motion motion = synthetic_walk(10, WalkParams{});
  const FeatureMatrix f = features_from_motion(motion, canonical_frame(motion));
  for (int64_t t = 0; t < f.rows(); ++t) EXPECT_EQ(contacts(f, t), Eigen::Vector4f::Ones()) << t;
}

TEST(FeaturesTest, FootContactsSlidingFeetAreZero) {
  WalkParams w;
  w.speed_m_per_frame = 0.1;  // 3 m/s, feet on the floor: too fast for contact
  const Motion motion = synthetic_walk(10, w);
  const FeatureMatrix f = features_from_motion(motion, canonical_frame(motion));
  for (int64_t t = 0; t < f.rows(); ++t) EXPECT_EQ(contacts(f, t), Eigen::Vector4f::Zero()) << t;
}

TEST(FeaturesTest, FootContactsLiftedLegIsZero) {
  WalkParams w;
  w.left_hip_lift_rad = 1.2;  // left leg held up, right leg on the floor
  const Motion motion = synthetic_walk(10, w);
  const FeatureMatrix f = features_from_motion(motion, canonical_frame(motion));
  for (int64_t t = 0; t < f.rows(); ++t)
    EXPECT_EQ(contacts(f, t), Eigen::Vector4f(0, 0, 1, 1)) << t;
}

TEST(FeaturesTest, SecondPersonUsesFirstPersonsFrame) {
  WalkParams wb = turning_walk();
  wb.start_W = Vector3d(5.0, 1.0, 0.95);
  wb.heading_rad = -1.0;
  Scene scene;
  scene.people = {synthetic_walk(50, turning_walk()), synthetic_walk(50, wb)};
  CanonicalFrame frame;
  const std::vector<FeatureMatrix> f = scene_features(scene, &frame);
  ASSERT_EQ(f.size(), 2u);
  const CanonicalFrame frame_a = canonical_frame(scene.people[0]);
  EXPECT_LT((frame.origin_H - frame_a.origin_H).norm(), 1e-12);
  EXPECT_EQ(f[1], features_from_motion(scene.people[1], frame_a));
  // the second person is not re-centred on itself
  const FeatureMatrix f_own =
      features_from_motion(scene.people[1], canonical_frame(scene.people[1]));
  EXPECT_GT(
      (f[1].leftCols<kFeaturePosDim>() - f_own.leftCols<kFeaturePosDim>()).cwiseAbs().maxCoeff(),
      1.0);
  // the people keep their distance, and both come back in W from the shared frame
  const JointPositions pa = feature_positions(f[0], 0), pb = feature_positions(f[1], 0);
  const double d_W =
      (scene.people[0].joint_d(0, kPelvis) - scene.people[1].joint_d(0, kPelvis)).norm();
  EXPECT_NEAR((pa[kPelvis] - pb[kPelvis]).norm(), d_W, 1e-5);
  for (int i = 0; i < 2; ++i)
    EXPECT_LT(max_motion_error(scene.people[i], motion_from_features(f[i], frame, 30.0)), 1e-5);
}

TEST(FeaturesTest, RejectsBadInput) {
  EXPECT_THROW(features_from_motion(Motion(1, 30.0), CanonicalFrame{}), Error);
  EXPECT_THROW(motion_from_features(FeatureMatrix(0, kFeatureDim), CanonicalFrame{}, 30.0), Error);
  EXPECT_THROW(motion_from_features(FeatureMatrix::Zero(3, kFeatureDim), CanonicalFrame{}, 0.0),
               Error);
  EXPECT_THROW(canonical_frame(Motion()), Error);
}

TEST(FeaturesTest, MirrorTwiceIsIdentity) {
  const Motion motion = synthetic_walk(40, turning_walk());
  const Motion twice = motion_mirror(motion_mirror(motion));
  EXPECT_EQ(twice.p_W, motion.p_W);
  EXPECT_EQ(twice.fps, motion.fps);
}

TEST(FeaturesTest, MirrorSwapsSidesAndReflects) {
  const Motion motion = synthetic_walk(40, turning_walk());
  const Motion mirrored = motion_mirror(motion);
  const Eigen::Vector3f reflect(1.f, -1.f, 1.f);
  for (int64_t t = 0; t < motion.num_frames(); ++t) {
    EXPECT_EQ(Eigen::Vector3f(mirrored.joint(t, kLeftFoot)),
              Eigen::Vector3f(motion.joint(t, kRightFoot).cwiseProduct(reflect)));
    EXPECT_EQ(Eigen::Vector3f(mirrored.joint(t, kPelvis)),
              Eigen::Vector3f(motion.joint(t, kPelvis).cwiseProduct(reflect)));
  }
  // the mirror image is a proper person, not a reflected one: left x up points forward
  auto handedness = [](const Motion& m, int64_t t) {
    const Vector3d left = m.joint_d(t, kLeftHip) - m.joint_d(t, kRightHip);
    const Vector3d up = m.joint_d(t, kNeck) - m.joint_d(t, kPelvis);
    const Vector3d forward = m.joint_d(t, kLeftFoot) - m.joint_d(t, kLeftAnkle);
    return left.cross(up).dot(forward);
  };
  for (int64_t t = 0; t < motion.num_frames(); ++t) {
    EXPECT_GT(handedness(motion, t), 0.0);
    EXPECT_GT(handedness(mirrored, t), 0.0);
  }
}

}  // namespace
}  // namespace umf
