// Internal to the corpus generators (not installed): the pose-control rig that actions,
// interactions and group activities share. A frame is described by its departures from the
// neutral standing pose (Ctl: pelvis offset and tilt, spine, neck, arms by angles or by wrist IK,
// toes lifted from their planted spots) and built into a Pose by build_pose at a Placement.
//
// Frames: W = Z-up world; H = the heading frame at the placement (x forward, y left, z up, origin
// at the placement's ground point). Metres, seconds, radians.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <vector>

#include "umf/generator/corpus/actions.h"
#include "umf/generator/corpus/rig.h"
#include "umf/generator/nn/rng.h"
#include "umf/motion/kinematics.h"

namespace umf::corpus::ctl {

using Eigen::AngleAxisd;
using Eigen::Matrix3d;
using Eigen::Vector3d;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
constexpr double kGravity = 9.81;
constexpr double kStandReach = 0.97;      // hip -> ankle distance standing, fraction of the leg
constexpr double kHalfWidth = 0.12;       // foot half stance width at height factor 1, metres
constexpr double kPelvisTilt = 4 * kDeg;  // neutral anterior pelvic tilt

constexpr double kSitPelvisZ = 0.16;  // pelvis joint seated on the floor, metres at height factor 1
constexpr double kJumpDepth = 0.16;   // crouch before and after a jump, metres at height factor 1

struct ArmCtl {
  JointAngles collar, shoulder, elbow;  // added to the neutral angles
  double ik_w = 0.0;                    // 0: angles only, 1: wrist on target by IK (blended)
  Vector3d wrist_H = Vector3d::Zero();  // wrist target in H (origin at the placement), metres
  Vector3d pole_H = Vector3d(-0.3, 0.0, -1.0);  // elbow direction in H (y mirrored per side)
};

struct LegCtl {
  Vector3d lift_H = Vector3d::Zero();  // toe target offset from its planted spot, H, metres
  double heel_rad = 0.0;               // extra foot pitch about the toe (heel raise)
  double knee_out = 0.0;               // knee pole outward (lateral part of the pole)
  JointAngles hip, knee, ankle;        // added after IK (a free leg)
};

struct Ctl {
  Vector3d pelvis_H = Vector3d::Zero();  // pelvis offset, H, metres
  JointAngles pelvis;                    // added to the neutral tilt
  JointAngles spine;                     // total over spine1..3
  JointAngles neck;
  std::array<ArmCtl, 2> arm;  // [left, right]
  std::array<LegCtl, 2> leg;
};

// per-clip constants of the character at the placement
struct Ctx {
  const Character* ch = nullptr;
  ActionParams p;
  double hf = 1.0;  // height factor
  double duration_s = 0.0;
  double pelvis_z = 0.0;               // standing pelvis height, metres
  double arm_m = 0.0;                  // shorter arm, shoulder -> wrist
  double half_width = 0.0;             // foot half stance width, metres
  std::array<Vector3d, 2> shoulder_H;  // standing shoulders in H (origin at the placement)
  std::array<Vector3d, 2> toe_H;       // planted toes in H
  double style = 0.0;  // per-clip random style in [-1, 1]: torso and head involvement
};

struct JumpPlan {
  double t0 = 0.0;        // crouch starts
  double crouch_s = 0.0;  // crouch down (smoothstep)
  double depth = 0.0;     // crouch and landing depth, metres
  double push_s = 0.0;    // push-off (constant acceleration up to v0)
  double v0 = 0.0;        // take-off speed, m/s
  double flight_s = 0.0;  // 2 v0 / g
  double absorb_s = 0.0;  // landing (constant deceleration)
  double rise_s = 0.0;    // back to standing (smoothstep)
  double end() const { return t0 + crouch_s + push_s + flight_s + absorb_s + rise_s; }
};

struct JumpState {
  double pelvis_dz = 0.0, flight = 0.0, tuck = 0.0, heel_m = 0.0;
};

// ---- profiles (time in seconds) ----
double s5(double u);  // quintic smoothstep of u clamped to [0, 1]
double ramp(double t, double t0, double d);  // 0 before t0, rising to 1 over d
double pulse(double t, double t0, double rise, double hold, double fall);  // up, hold, down

// ---- sides and angles ----
double side_sign(int s);  // +1 left (+Y), -1 right; s = 0 left, 1 right
std::vector<int> limb_sides(Limb limb);  // arms an action uses: the limb, or both
int limb_side(Limb limb);
JointAngles operator+(const JointAngles& a, const JointAngles& b);
JointAngles lerp(const JointAngles& a, const JointAngles& b, double w);
JointAngles deg(double flexion, double abduction = 0.0, double twist = 0.0);  // from degrees
JointAngles scaled(const JointAngles& a, double w);

// ---- the frame builder ----
Matrix3d heading_rotation(double heading_rad);  // R_WH
// the flat-foot ankle from the toe, the foot yaw and its pitch below horizontal
Vector3d ankle_from_toe(const Character& ch, int s, const Vector3d& p_toe, double yaw,
                        double pitch);
Vector3d toe_H_of(const Character& ch, int s);  // planted toe of the standing pose, H
double standing_pelvis_z(const Character& ch);  // neutral standing pelvis height, metres
// The per-clip constants for a character (duration_s and style as given).
Ctx ctx_make(const Character& ch, const ActionParams& p, double duration_s, double style = 0.0);
// The pose of one frame from its controls.
Pose build_pose(const Ctx& c, const Placement& pl, const Ctl& d);

// ---- jumps ----
JumpPlan jump_plan(double t0, double apex_m, double depth_m, double tempo);
JumpState jump_state(const JumpPlan& j, double t);
double heel_pitch(const Character& ch, int s, double rise_m);  // extra foot pitch raising the ankle

// ---- sampling ----
double uni(nn::Rng& rng, double lo, double hi);  // uniform in [lo, hi)
int uni_int(nn::Rng& rng, int lo, int hi);       // integer in [lo, hi]

}  // namespace umf::corpus::ctl
