// The character rig of the procedural motion corpus: a scaled HumanML3D skeleton, pose building in
// anatomical terms, analytic two-bone IK for legs and arms, and joint-range checks.
//
// Frames: W = world, Z-up, the person faces +X in the rest pose, +Y = the person's left, metres,
// ground at z = 0. A Pose is {p_root, q_local[22]} as in umf/motion/kinematics.h: the local
// rotation of joint j rotates j's children (G_j = G_parent * q_local[j]). Every position comes out
// of fk_frame, so bone lengths are exactly the skeleton's.
//
// Anatomical angles (JointAngles: flexion, abduction, twist, radians) are rotations about axes
// fixed in the rest pose of joint j's parent frame; q_local[j] = R(f, flexion) * R(a, abduction) *
// R(t, twist). With s = +1 for left joints and -1 for right joints:
//   pelvis, spine1..3, neck   f = +Y (bend forward), a = -X (bend to the left), t = +Z (turn left)
//   hips, collars, shoulders   f = -Y (limb swings forward), a = +X s (limb moves outward),
//                              t = -Z s (internal rotation: the front of the limb turns inward)
//   knees                      f = +Y (the shank swings backward: positive bends the knee)
//                              a = +X s, t = -Z s (tiny in a healthy knee)
//   elbows                     f = -Y (the forearm swings forward and up), a = +X s, t = -Z s
//   ankles                     f = -Y (dorsiflexion: the toes rise), a = +Z s (toes turn outward),
//                              t = +X s (eversion: the sole turns outward)
//   feet, head, wrists         leaves: their rotation moves no joint (kept at identity)
// The rest skeleton has the foot bone (ankle -> toe base) horizontal; standing foot-flat needs a
// plantarflexion of Character::foot_flat_pitch_rad (ankle kAnkleHeight_m, toe kToeHeight_m).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <vector>

#include "umf/motion/kinematics.h"
#include "umf/motion/motion.h"
#include "umf/motion/skeleton.h"

namespace umf::corpus {

inline constexpr double kMinHeightFactor = 0.85;
inline constexpr double kMaxHeightFactor = 1.15;

// Foot-flat heights above the floor at height factor 1 (they scale with it), metres: the SMPL ankle
// joint centre and the toe joint (left_foot / right_foot: the ball of the foot, metatarsal heads).
inline constexpr double kAnkleHeight_m = 0.09;
inline constexpr double kToeHeight_m = 0.035;

enum class Side : int { kLeft = 0, kRight = 1 };

struct Character {
  double height_factor = 1.0;          // multiplies every bone of the HumanML3D rest skeleton
  Skeleton skeleton;                   // rest offsets in W, metres
  double ankle_height_m = 0.0;         // ankle joint above the floor, foot flat
  double toe_height_m = 0.0;           // toe joint above the floor, foot flat
  std::array<double, 2> thigh_m{};     // hip -> knee length, [left, right]
  std::array<double, 2> shank_m{};     // knee -> ankle length
  std::array<double, 2> foot_m{};      // ankle -> toe joint length
  std::array<double, 2> foot_flat_pitch_rad{};  // foot bone below horizontal when flat
  std::array<double, 2> upper_arm_m{};  // shoulder -> elbow
  std::array<double, 2> forearm_m{};    // elbow -> wrist
};

// The HumanML3D rest skeleton in W scaled by height_factor; throws Error outside
// [kMinHeightFactor, kMaxHeightFactor].
Character character_make(double height_factor);

struct JointAngles {
  double flexion_rad = 0.0;
  double abduction_rad = 0.0;
  double twist_rad = 0.0;
};

// Anatomical axes of a joint (see the header comment), unit vectors in the parent's rest frame.
struct JointAxes {
  Eigen::Vector3d flexion, abduction, twist;
};
JointAxes joint_axes(int joint);

// q = R(flexion) * R(abduction) * R(twist) about joint_axes(joint).
Eigen::Quaterniond joint_rotation(int joint, const JointAngles& angles);

// The inverse of joint_rotation (Euler decomposition in the same order; |abduction| <= pi/2).
JointAngles joint_angles(int joint, const Eigen::Quaterniond& q_local);

// All joints at identity, root at the origin.
Pose pose_rest();

// Sets q_local[joint] = joint_rotation(joint, angles).
void pose_set_angles(Pose& pose, int joint, const JointAngles& angles);

// Places the pelvis at p_root_W (metres) facing heading_rad (yaw about +Z from +X), then tilts it
// by pelvis_angles (pelvis axes, applied in the heading frame).
void pose_set_root(Pose& pose, const Eigen::Vector3d& p_root_W, double heading_rad,
                   const JointAngles& pelvis_angles = {});

// Global rotation G_j of every joint.
std::array<Eigen::Quaterniond, kNumJoints> pose_global_rotations(const Pose& pose);

struct IkResult {
  bool reached = true;   // false when the target was out of reach and the chain was clamped
  double error_m = 0.0;  // distance from the end joint to its target after solving
};

// Two-bone leg IK: sets hip and knee so the ankle reaches p_ankle_W (pure knee flexion, the knee
// pointing towards knee_pole_W, a direction in W, e.g. the heading). The rest of the pose (root,
// pelvis) must be set first. Out of reach: the leg points at the target, fully extended (or bent
// to the knee's limit when too close).
IkResult pose_leg_ik(const Character& character, Pose& pose, Side side,
                     const Eigen::Vector3d& p_ankle_W, const Eigen::Vector3d& knee_pole_W);

// Foot IK (after the leg): rotates the ankle so the toe joint points at p_toe_W, the foot without
// roll (its lateral axis horizontal). Exact when |p_toe - p_ankle| equals the foot length.
IkResult pose_foot_ik(const Character& character, Pose& pose, Side side,
                      const Eigen::Vector3d& p_toe_W);

// Two-bone arm IK: sets shoulder and elbow so the wrist reaches p_wrist_W (pure elbow flexion, the
// elbow pointing towards elbow_pole_W, e.g. backward-down). Spine and collars must be set first.
IkResult pose_arm_ik(const Character& character, Pose& pose, Side side,
                     const Eigen::Vector3d& p_wrist_W, const Eigen::Vector3d& elbow_pole_W);

// Joint ranges in degrees, [min, max] per anatomical angle (leaves and the pelvis: unlimited):
//   spine1..3 each  flexion -25..40, lateral bend -25..25, twist -30..30
//   neck            flexion -50..60, lateral bend -40..40, twist -70..70
//   hips            flexion -30..125, abduction -30..50, twist -45..45
//   knees           flexion 0..150, abduction -5..5, twist -10..10
//   ankles          flexion -85..35 (rest-relative: foot flat is about -23), abduction -35..35,
//                   twist -30..30
//   collars         flexion -25..25, abduction -20..35, twist -30..30
//   shoulders       flexion -60..180, abduction -30..180, twist -90..90
//   elbows          flexion 0..150, abduction -10..10, twist -90..90
struct JointLimits {
  std::array<double, 2> flexion_deg{-180.0, 180.0};
  std::array<double, 2> abduction_deg{-90.0, 90.0};
  std::array<double, 2> twist_deg{-180.0, 180.0};
  bool limited = false;  // false for the pelvis and the leaves
};
const JointLimits& joint_limits(int joint);

// Joints whose angles leave their limits by more than tolerance_deg (empty when all are inside).
std::vector<int> pose_range_violations(const Pose& pose, double tolerance_deg = 0.0);

// Joint positions of every pose through fk_frame: a Motion (T = poses.size()) at fps.
Motion motion_from_poses(const Character& character, const std::vector<Pose>& poses, double fps);

}  // namespace umf::corpus
