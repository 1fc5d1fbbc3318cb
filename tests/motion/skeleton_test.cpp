// Tests for skeleton.cpp and motion.cpp: the SMPL-22 tables and Motion/Scene checks.
#include "umf/motion/skeleton.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <set>

#include "umf/motion/error.h"
#include "umf/motion/motion.h"

namespace umf {
namespace {

using ::testing::HasSubstr;

TEST(SkeletonTest, ParentsPrecedeChildren) {
  EXPECT_EQ(kParents[0], -1);
  for (int j = 1; j < kNumJoints; ++j) {
    EXPECT_GE(kParents[j], 0);
    EXPECT_LT(kParents[j], j) << kJointNames[j];
  }
}

TEST(SkeletonTest, NamesAreUniqueAndFound) {
  std::set<std::string_view> names(kJointNames.begin(), kJointNames.end());
  EXPECT_EQ(names.size(), static_cast<size_t>(kNumJoints));
  EXPECT_EQ(joint_index("left_wrist"), kLeftWrist);
  EXPECT_EQ(joint_index("pelvis"), kPelvis);
  EXPECT_FALSE(joint_index("tail").has_value());
}

TEST(SkeletonTest, ChainsFollowParents) {
  for (size_t c = 0; c < kKinematicChains.size(); ++c)
    for (int i = 1; i < kKinematicChainLengths[c]; ++i)
      EXPECT_EQ(kParents[kKinematicChains[c][i]], kKinematicChains[c][i - 1]);
}

TEST(SkeletonTest, MirrorSwapsLeftAndRight) {
  for (int j = 0; j < kNumJoints; ++j) {
    EXPECT_EQ(kMirror[kMirror[j]], j);
    const std::string name(kJointNames[j]);
    const std::string mirrored(kJointNames[kMirror[j]]);
    if (name.rfind("left_", 0) == 0) EXPECT_EQ(mirrored, "right_" + name.substr(5));
    else if (name.rfind("right_", 0) == 0) EXPECT_EQ(mirrored, "left_" + name.substr(6));
    else EXPECT_EQ(mirrored, name);
  }
}

TEST(SkeletonTest, LeftRestDirectionsPointToThePersonsLeft) {
  // In H the person's left is +X; in W it is +Y.
  EXPECT_GT(kRestDirections_H[kLeftHip].x(), 0);
  EXPECT_GT(yup_to_zup(kRestDirections_H[kLeftCollar]).y(), 0);
  EXPECT_GT(yup_to_zup(kRestDirections_H[kSpine1]).z(), 0);
  EXPECT_GT(yup_to_zup(kRestDirections_H[kLeftFoot]).x(), 0);  // toes point forward (+X in W)
}

TEST(SkeletonTest, FrameConversionsAreInverseRotations) {
  const Eigen::Vector3d p(0.1, -2.0, 3.5);
  EXPECT_TRUE(zup_to_yup(yup_to_zup(p)).isApprox(p));
  const Eigen::Vector3d ex = yup_to_zup({1, 0, 0}), ey = yup_to_zup({0, 1, 0}), ez = yup_to_zup({0, 0, 1});
  EXPECT_NEAR(ex.cross(ey).dot(ez), 1.0, 1e-12);  // right-handed: det = +1
}

Motion standing_motion(int64_t frames) {
  Motion m(frames, 30.0);
  for (int64_t t = 0; t < frames; ++t)
    for (int j = 0; j < kNumJoints; ++j) m.joint(t, j) = Eigen::Vector3f(0, 0, 0.5f);
  for (int64_t t = 0; t < frames; ++t) {
    for (int j : {kLeftAnkle, kRightAnkle}) m.joint(t, j).z() = 0.08f;
    for (int j : {kLeftFoot, kRightFoot}) m.joint(t, j).z() = 0.02f;
    m.joint(t, kHead).z() = 1.6f;
  }
  return m;
}

TEST(MotionTest, HeightIsHeadAboveLowestFootJoint) {
  EXPECT_NEAR(motion_height_m(standing_motion(10)), 1.58, 1e-6);
}

TEST(MotionTest, ValidateRejectsBadMotions) {
  Motion nan = standing_motion(3);
  nan.joint(1, kHead).y() = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THAT([&] { motion_validate(nan, "x"); }, ::testing::ThrowsMessage<Error>(HasSubstr("non-finite")));
  Motion empty(0, 30.0);
  EXPECT_THAT([&] { motion_validate(empty, "x"); }, ::testing::ThrowsMessage<Error>(HasSubstr("zero frames")));
  Motion bad_fps = standing_motion(2);
  bad_fps.fps = 0;
  EXPECT_THAT([&] { motion_validate(bad_fps, "x"); }, ::testing::ThrowsMessage<Error>(HasSubstr("fps")));
}

TEST(MotionTest, SceneNeedsEqualLengths) {
  Scene scene;
  EXPECT_THAT([&] { scene_validate(scene, "s"); }, ::testing::ThrowsMessage<Error>(HasSubstr("no people")));
  scene.people = {standing_motion(4), standing_motion(5)};
  EXPECT_THAT([&] { scene_validate(scene, "s"); }, ::testing::ThrowsMessage<Error>(HasSubstr("frames")));
  scene.people = std::vector<Motion>(kMaxPeople + 1, standing_motion(1));
  EXPECT_THAT([&] { scene_validate(scene, "s"); }, ::testing::ThrowsMessage<Error>(HasSubstr("limit")));
  scene.people = {standing_motion(4), standing_motion(4)};
  EXPECT_NO_THROW(scene_validate(scene, "s"));
}

}  // namespace
}  // namespace umf
