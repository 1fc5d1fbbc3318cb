// The SMPL 22-joint body skeleton as HumanML3D and InterHuman use it.
//
// Joint order, parents, kinematic chains, left/right mirror map, foot joints and the HumanML3D
// rest skeleton (bone directions x bone lengths). Directions are given in two frames:
//   H = HumanML3D / InterHuman frame: Y-up, the person faces +Z, +X is the person's left.
//   W = this project's world frame: Z-up, the person faces +X, +Y is the person's left
//       (ROS REP-103), metres, ground at z = 0.
// A point (x, y, z) in H is (z, x, y) in W (see yup_to_zup).
#pragma once

#include <Eigen/Core>
#include <array>
#include <optional>
#include <string_view>

namespace umf {

inline constexpr int kNumJoints = 22;

enum Joint : int {
  kPelvis = 0,
  kLeftHip = 1,
  kRightHip = 2,
  kSpine1 = 3,
  kLeftKnee = 4,
  kRightKnee = 5,
  kSpine2 = 6,
  kLeftAnkle = 7,
  kRightAnkle = 8,
  kSpine3 = 9,
  kLeftFoot = 10,
  kRightFoot = 11,
  kNeck = 12,
  kLeftCollar = 13,
  kRightCollar = 14,
  kHead = 15,
  kLeftShoulder = 16,
  kRightShoulder = 17,
  kLeftElbow = 18,
  kRightElbow = 19,
  kLeftWrist = 20,
  kRightWrist = 21,
};

// Joint names in order ("pelvis", "left_hip", ...); controllers address joints by these names.
extern const std::array<std::string_view, kNumJoints> kJointNames;

// Parent of every joint; -1 for the pelvis (root). A parent always precedes its children.
extern const std::array<int, kNumJoints> kParents;

// HumanML3D kinematic chains: right leg, left leg, spine to head, right arm, left arm.
extern const std::array<std::array<int, 6>, 5> kKinematicChains;  // -1 padded
extern const std::array<int, 5> kKinematicChainLengths;

// Index of the mirrored joint (left <-> right; centre joints map to themselves).
extern const std::array<int, kNumJoints> kMirror;

// Foot joints: ankle then foot (toe base), as in HumanML3D (fid_l = [7, 10], fid_r = [8, 11]).
inline constexpr std::array<int, 2> kLeftFootJoints = {kLeftAnkle, kLeftFoot};
inline constexpr std::array<int, 2> kRightFootJoints = {kRightAnkle, kRightFoot};

// Joints that define the facing direction: right hip, left hip, right shoulder, left shoulder.
inline constexpr std::array<int, 4> kFaceJoints = {kRightHip, kLeftHip, kRightShoulder,
                                                   kLeftShoulder};

// Rest-pose unit bone directions (parent -> joint) of HumanML3D (t2m_raw_offsets), frame H.
extern const std::array<Eigen::Vector3d, kNumJoints> kRestDirections_H;

// Bone lengths (parent -> joint) of the HumanML3D reference skeleton in metres (0 for the pelvis);
// from the first 22 rows of skeleton_example_h3d.npy (HumanML3D uses one skeleton for every clip).
extern const std::array<double, kNumJoints> kRestBoneLengths_m;

// Frame conversions between H (Y-up) and W (Z-up). Both are rotations (det = +1).
inline Eigen::Vector3d yup_to_zup(const Eigen::Vector3d& p_H) { return {p_H.z(), p_H.x(), p_H.y()}; }
inline Eigen::Vector3d zup_to_yup(const Eigen::Vector3d& p_W) { return {p_W.y(), p_W.z(), p_W.x()}; }

// Returns the index of a joint name, or nothing.
std::optional<int> joint_index(std::string_view name);

}  // namespace umf
