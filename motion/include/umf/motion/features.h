// The InterGen 262-dim per-person motion feature, its inverse, and the canonical frame.
//
// Legend: T = frames of a motion, F = T - 1 feature rows, J = 22 joints.
// Frames:
//   W = world (Z-up, X forward, Y left, metres), as in Motion.
//   H = HumanML3D / InterHuman axes (Y-up, +Z forward, +X left); p_H = zup_to_yup(p_W).
//   C = canonical frame: H axes, shifted and turned so that the floor is at y = 0, the first
//       person's pelvis at frame 0 is at x = z = 0, and that person faces +Z at frame 0.
//       p_C = q_CH * (p_H - origin_H).
//
// Feature row t (t = 0 .. T-2), all in C, metres, motion at 30 fps (InterGen's rate; the contact
// thresholds assume it):
//   [0:66)    p_C[t]                    joint positions, joint-major (x, y, z per joint)
//   [66:132)  p_C[t+1] - p_C[t]         velocities, metres per frame (not per second)
//   [132:258) 6D local rotations (rotation_to_6d) of joints 1..21, from ik_solve_frame(p_C[t])
//             against the HumanML3D rest skeleton in H (humanml3d_skeleton(false))
//   [258:262) foot contacts, left ankle, left foot, right ankle, right foot: 1 when
//             |p[t+1] - p[t]|^2 < 0.001 m^2 and height y[t] < 0.12 m (ankles) / 0.05 m (feet)
// Later persons of a scene are expressed in the FIRST person's canonical frame, so the relative
// placement of the people survives.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <vector>

#include "umf/motion/motion.h"
#include "umf/motion/skeleton.h"

namespace umf {

// Block layout of a feature row.
inline constexpr int kFeatureDim = 262;
inline constexpr int kFeaturePosOffset = 0;  // joint positions (22 x 3)
inline constexpr int kFeaturePosDim = kNumJoints * 3;
inline constexpr int kFeatureVelOffset = 66;  // joint velocities (22 x 3), metres per frame
inline constexpr int kFeatureVelDim = kNumJoints * 3;
inline constexpr int kFeatureRotOffset = 132;  // 6D local rotations of joints 1..21 (21 x 6)
inline constexpr int kFeatureRotDim = (kNumJoints - 1) * 6;
inline constexpr int kFeatureContactOffset = 258;  // foot contacts (4), 0 or 1
inline constexpr int kFeatureContactDim = 4;
static_assert(kFeatureVelOffset == kFeaturePosOffset + kFeaturePosDim);
static_assert(kFeatureRotOffset == kFeatureVelOffset + kFeatureVelDim);
static_assert(kFeatureContactOffset == kFeatureRotOffset + kFeatureRotDim);
static_assert(kFeatureDim == kFeatureContactOffset + kFeatureContactDim);

// Joints of the contact channels, in order, and their height thresholds (InterGen foot_detect).
inline constexpr std::array<int, kFeatureContactDim> kContactJoints = {kLeftAnkle, kLeftFoot,
                                                                       kRightAnkle, kRightFoot};
inline constexpr std::array<double, kFeatureContactDim> kContactMaxHeight_m = {0.12, 0.05, 0.12,
                                                                               0.05};
inline constexpr double kContactMaxSquaredStep_m2 = 0.001;  // |p[t+1] - p[t]|^2, per frame

// Features of one person, one row per frame pair; rows are contiguous (like the .npy layout).
using FeatureMatrix =
    Eigen::Matrix<float, Eigen::Dynamic, kFeatureDim, Eigen::RowMajor>;  // (F, 262)

// Where the canonical frame C sits in H: p_C = q_CH * (p_H - origin_H).
// origin_H = (x of the frame-0 pelvis, floor height, z of the frame-0 pelvis), metres.
struct CanonicalFrame {
  Eigen::Vector3d origin_H = Eigen::Vector3d::Zero();        // C's origin in H, metres
  Eigen::Quaterniond q_CH = Eigen::Quaterniond::Identity();  // yaw about +Y: H -> C directions
};

// The canonical frame of a motion (use the first person of a scene): floor = the lowest y over
// all frames and joints; origin = the frame-0 pelvis x, z; yaw such that frame 0's forward
// = normalize(cross(+Y, across)) maps to +Z, with across = (p_rhip - p_lhip) + (p_rshoulder -
// p_lshoulder) projected on the XZ plane (HumanML3D face joints). A degenerate across leaves the
// yaw at identity. Throws Error on a motion with zero frames.
CanonicalFrame canonical_frame(const Motion& motion);

// Points (metres) between W and C, and directions (or velocities) from W to C.
Eigen::Vector3d canonical_from_world(const CanonicalFrame& frame, const Eigen::Vector3d& p_W);
Eigen::Vector3d world_from_canonical(const CanonicalFrame& frame, const Eigen::Vector3d& p_C);
Eigen::Vector3d canonical_direction_from_world(const CanonicalFrame& frame,
                                               const Eigen::Vector3d& v_W);

// Features (T-1, 262) of a motion (T >= 2 frames, expected at 30 fps) in a given canonical frame.
// Throws Error when the motion has fewer than 2 frames.
FeatureMatrix features_from_motion(const Motion& motion, const CanonicalFrame& frame);

// Features of every person of a scene, all in person 0's canonical frame (returned in `frame`
// when not null).
std::vector<FeatureMatrix> scene_features(const Scene& scene, CanonicalFrame* frame = nullptr);

// Inverse: the motion (T = F + 1 frames, in W) whose features are `features`: frames 0..T-2 from
// the position block, frame T-1 = last position + last velocity. Rotations and contacts are not
// read. Throws Error when there are no rows or fps is not in (0, kMaxFps].
Motion motion_from_features(const FeatureMatrix& features, const CanonicalFrame& frame, double fps);

// Joint positions of one feature row in C (22 x 3, metres).
std::array<Eigen::Vector3d, kNumJoints> feature_positions(const FeatureMatrix& features,
                                                          int64_t row);

// The left/right mirror image of a motion in W: joints swap with kMirror and the lateral axis
// (W's Y) is reflected, p'_j = diag(1, -1, 1) p_{mirror(j)}. Mirroring twice is the identity.
// Mirror every person of a scene this way to keep their placement consistent.
Motion motion_mirror(const Motion& motion);

}  // namespace umf
