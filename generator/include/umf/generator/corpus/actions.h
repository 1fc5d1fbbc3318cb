// Single-person actions (wave, clap, punch, kick, squat, jump, ...) for the procedural motion
// corpus.
//
// Every action starts in the neutral standing pose (action_standing_pose) at a given placement
// and ends in it at action_end_placement: the same placement for the in-place actions, a new one
// for the two travelling actions (jump_forward lands further along the heading, spin ends facing
// a new heading). So actions can be sequenced with each other and with locomotion (whose
// start_standing / end_standing join the same pose). The feet stay planted exactly where they
// started (set by leg and foot IK every frame) unless the action lifts them (kick, lunge, hop,
// jump, jump_forward, spin), and a lifted foot comes back to the same spot (to its standing spot
// at the end placement for the travelling actions). Profiles are
// quintic smoothsteps (zero velocity and acceleration at both ends), with blends of >= 0.3 s.
//
// Actions (registry name: limb, variant, repetitions):
//   wave (left/right/both; waves), raise_arms (left/right/both; 0 overhead / 1 sideways),
//   clap (claps), punch (left/right/both alternating; 0 jab / 1 hook; punches), squat (squats),
//   crouch, bow, jump (both feet, parabolic flight, knees tuck; jumps), kick (left/right; kicks),
//   hop (on the left/right foot; hops), lunge (left/right front leg), stretch (side bends),
//   dance_sway (sway cycles), throw (overhand, left/right), pick_up (left/right/both hands; the
//   wrist comes down to about 0.1 m), sit_down (sit on the floor, knees up, and stand up),
//   jump_forward (both feet, distance_m 0.3..1 per jump; crouch, flight, landing on the new
//   spot; jumps), spin (left = counter-clockwise / right; 0 a full turn / 1 a half turn, on the
//   ball of the foot of the turning side, the other foot lifted and put down at the new facing).
//
// Frames: W = Z-up, the person faces +X at heading 0, +Y = the person's left, metres, ground at
// z = 0. H = the heading frame (x forward, y left, z up) at the placement. Time in seconds.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "umf/generator/corpus/locomotion.h"
#include "umf/generator/corpus/rig.h"
#include "umf/generator/nn/rng.h"
#include "umf/motion/kinematics.h"

namespace umf::corpus {

inline constexpr double kActionFps = 30.0;  // frames per second of every action

// Which limb performs a sided action.
enum class Limb : int { kLeft = 0, kRight = 1, kBoth = 2 };

// Parameters of one action instance (one flat struct for every action; unused fields keep their
// defaults). Serialisable with params_json / params_from_json.
struct ActionParams {
  std::string action;  // registry name, e.g. "wave"
  // performing limb of a sided action; kBoth where it makes sense (wave, raise_arms, punch:
  // alternating, pick_up); hop: the stance foot
  Limb limb = Limb::kRight;
  int variant = 0;         // 0..1: punch 0 jab / 1 hook; raise_arms 0 overhead / 1 sideways
  int repetitions = 1;     // 1..6: waves, claps, punches, squats, kicks, jumps, hops, cycles
  double tempo = 1.0;      // 0.7..1.4, speed multiplier (> 1 faster); samplers draw 0.75..1.3
  double amplitude = 1.0;  // 0.5..1, fraction of the full movement; samplers draw 0.65..1
  double hold_s = 0.0;     // 0..3, pause at the peak, seconds
  double distance_m = 0.0;  // jump_forward: 0.3..1, forward distance of each jump, metres
};

// Where an action takes place: Placement (the pelvis ground point and the facing) is declared in
// locomotion.h, which locomotion shares to report where a walk starts and ends.

// One action of the registry.
struct ActionInfo {
  std::string name;    // "wave", "clap", ...
  bool sided = false;  // whether the caption names the limb ("left" / "right")
  std::function<ActionParams(nn::Rng&)> sample_params;      // random parameters
  std::function<std::string(const ActionParams&)> caption;  // template of verb phrases
  // One pose per frame at kActionFps; the first and last are action_standing_pose(placement).
  std::function<std::vector<Pose>(const Character&, const ActionParams&, const Placement&,
                                  nn::Rng&)>
      generate;
  bool travels = false;  // whether the action ends at another placement (jump_forward, spin)
  // where the last pose stands: the start placement for in-place actions
  std::function<Placement(const Character&, const ActionParams&, const Placement&)> end_placement;
};

// Every single-person in-place action, in a fixed order.
const std::vector<ActionInfo>& single_actions();

// The registry entry of a name; throws Error when unknown.
const ActionInfo& single_action(std::string_view name);

// Generates params.action (a shortcut for single_action(params.action).generate). Throws Error on
// an unknown action or parameters out of the ranges of ActionParams (every generate does).
std::vector<Pose> action_generate(const Character& character, const ActionParams& params,
                                  const Placement& placement, nn::Rng& rng);

// The caption template of params.action (see captions.h for the syntax).
std::string action_caption(const ActionParams& params);

// The placement of the last pose of params.action started at `placement` (equal to it for the
// in-place actions). Throws Error on an unknown action.
Placement action_end_placement(const Character& character, const ActionParams& params,
                               const Placement& placement);

// The neutral standing pose: feet flat, 0.12 m (times the height factor) either side of the
// pelvis, each hip 0.97 of its leg's length from its ankle, arms down.
Pose action_standing_pose(const Character& character, const Placement& placement);

// The planted toe joint of a foot in the neutral standing pose, W, metres.
Eigen::Vector3d action_standing_toe(const Character& character, const Placement& placement,
                                    Side side);

// JSON of the parameters: {"action", "limb": "left"|"right"|"both", "variant", "repetitions",
// "tempo", "amplitude", "hold_s"} and, for jump_forward, "distance_m"; params_from_json is its
// inverse (distance_m defaults to 0; throws Error on bad input).
nlohmann::json params_json(const ActionParams& params);
ActionParams params_from_json(const nlohmann::json& json);

}  // namespace umf::corpus
