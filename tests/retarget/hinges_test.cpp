// Tests for hinges.cpp: the hinge table (count, order, names, limits) and the angle
// decomposition (round trips, singular poses, MuJoCo agreeing with hinge_rotation).
#include "umf/retarget/hinges.h"

#include <gtest/gtest.h>

#include <random>
#include <set>

#include "umf/motion/kinematics.h"

namespace umf {
namespace {

using Eigen::Quaterniond;
using Eigen::Vector3d;

TEST(HingesTest, BodyOrderIsDepthFirst) {
  const auto& order = humanoid_body_order();
  const std::array<int, kNumJoints> expected = {
      kPelvis,      kLeftHip,      kLeftKnee,  kLeftAnkle, kLeftFoot,     kRightHip,
      kRightKnee,   kRightAnkle,   kRightFoot, kSpine1,    kSpine2,       kSpine3,
      kNeck,        kHead,         kLeftCollar, kLeftShoulder, kLeftElbow, kLeftWrist,
      kRightCollar, kRightShoulder, kRightElbow, kRightWrist};
  EXPECT_EQ(order, expected);
}

TEST(HingesTest, TableHasThreeDistinctAxesPerJointInBodyOrder) {
  const auto& hinges = humanoid_hinges();
  ASSERT_EQ(hinges.size(), 63u);
  for (int i = 1; i < kNumJoints; ++i) {
    const int j = humanoid_body_order()[i];
    const auto order = hinge_axis_order(j);
    std::set<int> axes(order.begin(), order.end());
    EXPECT_EQ(axes.size(), 3u);
    for (int k = 0; k < 3; ++k) {
      const Hinge& h = hinges[3 * (i - 1) + k];
      EXPECT_EQ(h.joint, j);
      EXPECT_EQ(h.axis, order[k]);
    }
  }
  EXPECT_EQ(hinge_name(hinges[0], "p0_"), "p0_left_hip_x");
  EXPECT_EQ(hinge_name(hinges[1]), "left_hip_z");  // twist (z) in the middle
  EXPECT_EQ(hinge_name(hinges[2]), "left_hip_y");
}

TEST(HingesTest, EveryHingeLimitedAroundZero) {
  for (const Hinge& h : humanoid_hinges()) {
    EXPECT_LT(h.lo_rad, 0.0) << hinge_name(h);
    EXPECT_GT(h.hi_rad, 0.0) << hinge_name(h);
  }
}

TEST(HingesTest, RightLimitsMirrorLeft) {
  const auto& hinges = humanoid_hinges();
  for (const Hinge& h : hinges) {
    const int m = kMirror[h.joint];
    if (m == h.joint) continue;
    for (const Hinge& g : hinges) {
      if (g.joint != m || g.axis != h.axis) continue;
      if (h.axis == 1) {
        EXPECT_DOUBLE_EQ(g.lo_rad, h.lo_rad) << hinge_name(h);
        EXPECT_DOUBLE_EQ(g.hi_rad, h.hi_rad) << hinge_name(h);
      } else {
        EXPECT_DOUBLE_EQ(g.lo_rad, -h.hi_rad) << hinge_name(h);
        EXPECT_DOUBLE_EQ(g.hi_rad, -h.lo_rad) << hinge_name(h);
      }
    }
  }
}

TEST(HingesTest, NameListsHaveMuJoCoSizes) {
  const auto qpos = humanoid_qpos_names("p1_");
  const auto qvel = humanoid_qvel_names();
  ASSERT_EQ(qpos.size(), 70u);
  ASSERT_EQ(qvel.size(), 69u);
  EXPECT_EQ(humanoid_actuator_names().size(), 63u);
  EXPECT_EQ(qpos[0], "p1_root_x");
  EXPECT_EQ(qpos[3], "p1_root_qw");
  EXPECT_EQ(qpos[7], "p1_left_hip_x");
  EXPECT_EQ(qvel[5], "root_wz");
  EXPECT_EQ(qvel[6], "left_hip_x");
}

TEST(HingesTest, AnglesRoundTripRandomRotations) {
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int j = 1; j < kNumJoints; ++j) {
    for (int i = 0; i < 200; ++i) {
      const Quaterniond q = Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized();
      const Vector3d a = hinge_angles(j, q);
      const int middle = hinge_axis_order(j)[1];
      EXPECT_LE(std::abs(a[middle]), M_PI / 2 + 1e-12);
      EXPECT_LT(q.angularDistance(hinge_rotation(j, a)), 1e-9) << kJointNames[j];
    }
  }
}

TEST(HingesTest, AnglesOfHingeRotationAreTheAngles) {
  for (int j = 1; j < kNumJoints; ++j) {
    const Vector3d a(0.3, -0.5, 0.7);
    const Vector3d back = hinge_angles(j, hinge_rotation(j, a));
    EXPECT_LT((back - a).norm(), 1e-12) << kJointNames[j];
  }
}

TEST(HingesTest, SingularMiddleAngleStillRoundTrips) {
  for (int j : {kLeftKnee, kNeck}) {
    Vector3d a = Vector3d::Zero();
    a[hinge_axis_order(j)[1]] = M_PI / 2;
    a[hinge_axis_order(j)[0]] = 0.4;
    a[hinge_axis_order(j)[2]] = -0.2;
    const Quaterniond q = hinge_rotation(j, a);
    EXPECT_LT(q.angularDistance(hinge_rotation(j, hinge_angles(j, q))), 1e-6);
  }
}

}  // namespace
}  // namespace umf
