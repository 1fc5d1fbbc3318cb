// Procedural locomotion for the motion corpus: a footstep planner and gait synthesizer on the rig.
//
// A root path (straight, curved, backward, sideways, turning in place, or standing) is sampled at
// fps; each foot alternates stance and swing on a phase clock (stride period = 2 step lengths /
// speed, duty factor per gait; jog and run have a flight phase). Footsteps are planned where the
// pelvis path is at mid-stance, offset laterally by half the stance width, the foot turned along
// the heading. During stance the toe joint is fixed exactly; the ankle is at its foot-flat height
// in mid-stance and the foot pitches about the toe (heel-off at the end of stance, toe-first
// landing when walking backward) as much as the leg's reach needs (hip-ankle distance <= 0.99 of
// the leg, 0.93 at toe-off so the knee is bent when the foot leaves the ground), with quintic
// profiles. During swing the toe follows a smooth arc (zero velocity and acceleration at both
// ends; it rises before it moves and is over its footstep before it comes down) with the gait's
// clearance; beyond 0.99 of the leg a swing foot's target is drawn in softly (soft IK). The pelvis
// height is fitted to the footsteps (stance leg at a gait-specific fraction of its length at
// mid-stance; walking bobs down as far as the landing foot needs, running rises in flight as far
// as touch-down allows) with lateral sway, anterior tilt and yaw; arms swing opposite to the legs;
// the torso leans with speed and into curves. Legs are placed by two-bone IK, so bone lengths are
// the skeleton's (fk_frame) and the feet never go below their foot-flat heights.
// Backward, sideways, turn-in-place and idle use walking parameters (gait is ignored for them).
//
// Starting and stopping (start_standing, end_standing): the clip may begin in the neutral
// standing pose of actions.h (action_standing_pose at the start placement) and/or end in it (at
// end_placement). Starting: the path speed (turn rate for turn in place) rises from rest with a
// quintic ramp, the gait (bob, sway, pelvis yaw, arm swing, lean, elbows) blends in from the
// standing posture, the lead foot lifts off its standing spot after about 0.3 s and the first
// steps are short. Stopping: the speed ramps down to zero so that the pelvis comes to rest over
// the final placement; the last step of each foot lands on its standing spot there (the feet
// come together, facing the final heading), the gait blends out and the last 0.25 s hold the
// standing pose exactly. Jog and run start and stop with walking-like double support (the duty
// factor and swing clearance follow the speed). Every profile is C2, so the joins with a
// standing action have no velocity or acceleration jump.
//
// Heights (height factor 1, they scale with it): ankle 0.09 m and toe joint 0.035 m above the
// floor when the foot is flat (kAnkleHeight_m, kToeHeight_m in rig.h).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "umf/generator/corpus/rig.h"
#include "umf/generator/nn/rng.h"
#include "umf/motion/kinematics.h"
#include "umf/motion/motion.h"

namespace umf::corpus {

enum class Gait : int { kWalk = 0, kJog = 1, kRun = 2 };

enum class LocomotionKind : int {
  kStraight = 0,     // forward along the heading
  kCurved = 1,       // forward on a circle of turn_radius_m
  kBackward = 2,     // facing the heading, moving opposite to it
  kSideways = 3,     // facing the heading, moving along the person's lateral axis
  kTurnInPlace = 4,  // stepping on the spot while the heading turns at turn_rate_rps
  kIdle = 5,         // standing: breathing and weight shift, feet planted
};

struct LocomotionParams {
  LocomotionKind kind = LocomotionKind::kStraight;
  Gait gait = Gait::kWalk;
  double speed_mps = 0.0;      // path speed; 0 = the gait's default (walk 1.35, jog 2.5, run 3.7;
                               // backward walk 0.9, sideways 0.5)
  double step_length_m = 0.0;  // distance between successive footsteps; 0 = from speed and gait
  double turn_radius_m = 3.0;  // curved path radius, metres (> 1)
  bool turn_left = true;       // curved and turn-in-place: counter-clockwise seen from above
  bool move_left = true;       // sideways: towards the person's left (+Y of the heading frame)
  double turn_rate_rps = 1.0;  // turn in place: heading rate, rad/s
  double duration_s = 4.0;     // 2..10
  double fps = 30.0;
  double height_factor = 1.0;  // character size, kMinHeightFactor..kMaxHeightFactor
  double heading_rad = 0.0;    // initial facing (yaw about +Z from +X)
  Eigen::Vector2d start_xy = Eigen::Vector2d::Zero();  // initial pelvis ground position, metres
  bool start_standing = false;  // first frame = action_standing_pose at (start_xy, heading_rad)
  bool end_standing = false;    // last frames = action_standing_pose at end_placement
  // > 0 (straight, curved, backward, sideways): the pelvis path length, metres (0.2..50); the
  // duration is then derived (duration_s is ignored): the shortest clip that covers the distance
  // at speed_mps with the ramps, the speed lowered slightly so the path length is exact
  double distance_m = 0.0;
};

// Per-clip style drawn from the Rng (all multipliers are 1 and offsets 0 for the nominal style).
struct GaitStyle {
  double phase0 = 0.0;           // initial gait phase of the left foot, [0, 1)
  double stance_width_m = 0.0;   // extra half stance width
  double toe_out_rad = 0.0;      // foot yaw outward
  double arm_swing = 1.0;        // arm swing amplitude multiplier
  double bob = 1.0;              // vertical bob multiplier
  double sway = 1.0;             // lateral sway multiplier
  double lean_rad = 0.0;         // extra forward lean
  double clearance = 1.0;        // swing clearance multiplier
  double elbow_rad = 0.0;        // extra elbow flexion
};

// Where an action takes place: the pelvis ground point and the facing (also in actions.h).
struct Placement {
  Eigen::Vector2d p_W = Eigen::Vector2d::Zero();  // pelvis ground position in W, metres
  double heading_rad = 0.0;                       // facing, yaw about +Z from +X
};

struct LocomotionResult {
  Character character;
  std::vector<Pose> poses;  // (T) one pose per frame
  Motion motion;            // motion_from_poses(character, poses, fps)
  int ik_clamped = 0;       // stance-leg IK solves that missed their targets (0 when valid)
  double duration_s = 0.0;  // (T - 1) / fps
  double speed_mps = 0.0;   // path speed used (differs from params with distance_m)
  double distance_m = 0.0;  // pelvis path length over the clip (without sway), metres
  // the path point and heading at the first and the last frame; with start_standing /
  // end_standing the first / last pose is exactly action_standing_pose(character, placement)
  Placement start_placement;
  Placement end_placement;
};

// Default speed (m/s) and step length (m) of a gait for a locomotion kind at height factor 1.
double locomotion_default_speed(LocomotionKind kind, Gait gait);
double locomotion_default_step_length(LocomotionKind kind, Gait gait, double speed_mps);

// A random style (a few percent to tens of percent around nominal).
GaitStyle gait_style_sample(nn::Rng& rng);

// Random parameters for a kind and gait: speed within the gait's range, turn radius, turn
// direction, duration 2..10 s, height factor, heading and start position.
LocomotionParams locomotion_sample_params(LocomotionKind kind, Gait gait, nn::Rng& rng);

// The motion for params with a given style. Throws Error on invalid params, and on a broken
// synthesis (a non-finite or non-unit pose, a pelvis far off the standing height, a bone that
// changes length or a joint faster than 12 m/s plus 3 times the path speed) instead of
// returning it; callers that draw params at random draw again.
LocomotionResult locomotion_synthesize(const LocomotionParams& params, const GaitStyle& style);

// The motion for params with a style drawn from rng (same rng state -> identical motion).
LocomotionResult locomotion_generate(const LocomotionParams& params, nn::Rng& rng);

}  // namespace umf::corpus
