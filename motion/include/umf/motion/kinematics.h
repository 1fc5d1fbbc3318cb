// Forward and inverse kinematics of the 22-joint skeleton.
//
// A Skeleton holds each joint's rest offset from its parent (the bone vector in the rest pose,
// expressed in the parent's frame, which in the rest pose is aligned with the frame the offsets
// are given in). A Pose holds the root position and every joint's local rotation.
//
// Rotation convention (as SMPL and BVH): the local rotation of joint j rotates j's children.
// Forward kinematics, with G_j the global rotation of joint j:
//   G_root = q_local[root];  G_j = G_parent(j) * q_local[j]
//   p_j    = p_parent(j) + G_parent(j) * offset_j
// Inverse kinematics (ik_solve_frame), joint by joint from the root:
//   - a joint with one child c: the smallest rotation (swing, no twist) relative to the parent's
//     global rotation that aligns G_parent * offset_c with p_c - p_j (twist is thus always chosen
//     the same way, and never flips between frames);
//   - a joint with several children (pelvis, spine3): the rotation that best aligns all child
//     offsets with the observed child vectors in the least-squares sense (Kabsch / Horn);
//   - a leaf: identity local rotation.
// When bone vectors of the positions equal the skeleton's offsets up to rotation (rigid data
// with a fitted skeleton), fk(ik(p)) reproduces p exactly (to rounding).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <vector>

#include "umf/motion/motion.h"
#include "umf/motion/skeleton.h"

namespace umf {

struct Skeleton {
  std::array<Eigen::Vector3d, kNumJoints> offsets;  // rest offset from the parent, metres (root: 0)
};

struct Pose {
  Eigen::Vector3d p_root = Eigen::Vector3d::Zero();  // root (pelvis) position, metres
  std::array<Eigen::Quaterniond, kNumJoints> q_local;  // local rotation of every joint (unit)
};

// The HumanML3D rest skeleton (kRestDirections_H x kRestBoneLengths_m) in frame H (Y-up) or,
// with zup = true, in the world frame W (Z-up). `scale` multiplies every length.
Skeleton humanml3d_skeleton(bool zup, double scale = 1.0);

// A skeleton fitted to a motion, in W: bone lengths are the mean over frames; for joints with
// several children the child offsets keep the motion's own relative geometry (averaged over
// frames in the parent's frame), so that ik/fk reproduce rigid motion exactly.
Skeleton skeleton_fit(const Motion& motion);

// The motion on one rigid skeleton: skeleton_fit, then fk(ik(p)) frame by frame, so that every
// bone keeps one length (as HumanML3D's uniform skeleton does). Joint maps from other skeletons
// (BVH) place SMPL joints between source joints, which lets bone lengths drift by centimetres;
// after this step exporters and the features see a consistent skeleton.
Motion motion_rigidify(const Motion& motion);

// Joint positions of a pose (22 x 3, same frame and units as the skeleton).
std::array<Eigen::Vector3d, kNumJoints> fk_frame(const Skeleton& skeleton, const Pose& pose);

// Pose whose fk best matches positions p (22 joints), as described above.
Pose ik_solve_frame(const Skeleton& skeleton, const std::array<Eigen::Vector3d, kNumJoints>& p);

// Rotation helpers.
// 6D rotation representation: the first two columns of the rotation matrix (HumanML3D's cont6d),
// stored as (c0.x, c0.y, c0.z, c1.x, c1.y, c1.z).
Eigen::Matrix<double, 6, 1> rotation_to_6d(const Eigen::Quaterniond& q);
Eigen::Quaterniond rotation_from_6d(const Eigen::Matrix<double, 6, 1>& r6);  // Gram-Schmidt

// The smallest rotation taking direction a to direction b (both non-zero).
Eigen::Quaterniond rotation_between(const Eigen::Vector3d& a, const Eigen::Vector3d& b);

}  // namespace umf
