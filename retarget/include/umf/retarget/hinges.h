// The humanoid's joint table: three hinges on each of the 21 non-root SMPL joints.
//
// Frames: every body's frame is aligned with the world frame W (Z-up, X forward, Y left) in the
// rest pose (qpos0), so the hinge axes x, y, z of a joint are W's axes at rest. The hinges of
// joint j sit at j and turn j's body and everything below it (SMPL / BVH convention: a joint's
// rotation moves its child bones).
//
// Order: MuJoCo composes the hinges of one body in the order they are listed (intrinsic
// rotations), so joint j's local rotation is
//   q_local = R_first(a_first) * R_middle(a_middle) * R_last(a_last).
// The middle hinge is the joint's twist axis, the axis its child bone points along at rest (z for
// bones that hang or rise, x for the neck, head, ankles and toes, which point forward); the other
// two follow in alphabetical order:
//   twist z: (x, z, y)   spine1-3, collars, shoulders, elbows, wrists, hips, knees
//   twist x: (y, x, z)   neck, head, ankles, toes (left_foot / right_foot)
// The decomposition is singular only where the middle angle is +-90 deg, and every rotation has
// one decomposition with the middle angle in [-90, 90] deg; with the twist in the middle the
// singular poses (a bone twisted 90 deg about itself) are rare, unlike x-y-z order, which is
// singular at 90 deg of knee, elbow or shoulder flexion.
//
// Body order: MuJoCo numbers bodies depth first, so bodies, sites, hinges (qpos) and actuators go
// in humanoid_body_order(): pelvis, left leg (hip, knee, ankle, foot), right leg, spine1, spine2,
// spine3, neck, head, left arm (collar, shoulder, elbow, wrist), right arm. Site i (body i + 1)
// is joint humanoid_body_order()[i].
//
// Names: hinge "<joint>_<axis>" (e.g. "left_knee_y"), in qpos order joint by joint (body order)
// and within a joint in the order above. Angles in radians.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <string>
#include <vector>

#include "umf/motion/skeleton.h"

namespace umf {

inline constexpr int kNumHinges = 3 * (kNumJoints - 1);  // 63
inline constexpr int kFreeJointQpos = 7;                 // x y z qw qx qy qz
inline constexpr int kFreeJointQvel = 6;                 // vx vy vz wx wy wz
inline constexpr int kHumanoidNq = kFreeJointQpos + kNumHinges;  // 70
inline constexpr int kHumanoidNv = kFreeJointQvel + kNumHinges;  // 69

struct Hinge {
  int joint = 0;        // umf joint index, 1..21
  int axis = 0;         // 0 = x, 1 = y, 2 = z (body frame = W at rest)
  double lo_rad = 0.0;  // lower limit, radians (< 0)
  double hi_rad = 0.0;  // upper limit, radians (> 0)
};

// The umf joint index of MuJoCo body i + 1 and site i (depth-first order of the SMPL tree).
const std::array<int, kNumJoints>& humanoid_body_order();

// The 63 hinges in qpos order (hinge h is qpos[7 + h], qvel[6 + h], actuator h).
const std::array<Hinge, kNumHinges>& humanoid_hinges();

// The three axes (0 = x, 1 = y, 2 = z) of joint j (1..21) in composition order.
std::array<int, 3> hinge_axis_order(int joint);

// "<prefix><joint>_<axis>", e.g. "p0_left_knee_y".
std::string hinge_name(const Hinge& hinge, const std::string& prefix = "");

// Names of qpos entries: "<prefix>root_x", root_y, root_z, root_qw, root_qx, root_qy, root_qz
// (the pelvis free joint "<prefix>root": position in W, metres; orientation quaternion w first),
// then the 63 hinge names. 70 entries.
std::vector<std::string> humanoid_qpos_names(const std::string& prefix = "");

// Names of qvel entries: root_vx, root_vy, root_vz (linear velocity of the pelvis in W, m/s),
// root_wx, root_wy, root_wz (angular velocity in the pelvis frame, rad/s; MuJoCo's convention),
// then the 63 hinge names (rad/s). 69 entries.
std::vector<std::string> humanoid_qvel_names(const std::string& prefix = "");

// Actuator names: one per hinge, named like the hinge, in hinge order. 63 entries.
std::vector<std::string> humanoid_actuator_names(const std::string& prefix = "");

// Local rotation of joint j from its three hinge angles (indexed by axis: x, y, z; radians).
Eigen::Quaterniond hinge_rotation(int joint, const Eigen::Vector3d& angles_xyz_rad);

// The hinge angles (indexed by axis: x, y, z; radians) of a local rotation of joint j: the
// decomposition in j's hinge order with the middle angle in [-pi/2, pi/2] and the others in
// (-pi, pi]. hinge_rotation(j, hinge_angles(j, q)) == q (up to sign).
Eigen::Vector3d hinge_angles(int joint, const Eigen::Quaterniond& q_local);

}  // namespace umf
