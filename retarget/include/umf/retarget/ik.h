// Inverse kinematics onto the umf MuJoCo humanoid: joint positions (Motion) -> qpos / qvel.
//
// Dimensions: T = frames, nq = 70, nv = 69 (hinges.h), 22 = joints / sites.
//
// Per person, the humanoid is built from the motion's own skeleton (skeleton_fit, its own size)
// and every frame is solved in two steps:
//   1. analytic guess: the root at the pelvis, the root orientation from the pelvis' children
//      (hips, spine1) by least squares, every other joint's local rotation from its bone
//      direction(s) (ik_solve_frame), converted to hinge angles (hinge_angles); the twist of hips
//      and shoulders is chosen so that the knee / elbow bends in its flexion hinge (y), i.e. the
//      thigh's / upper arm's y axis is normal to the limb's plane; where the limb is nearly
//      straight that plane is undefined and the previous frame's twist is kept (blended in
//      between), so the twist never flips between frames. Used for frame 0 and as a fallback.
//   2. damped least squares on all 22 sites (mj_jacSite after mj_kinematics + mj_comPos): a few
//      Gauss-Newton steps dq = (J^T J + lambda I + M)^-1 (J^T r - M (q - q_ref)) with Eigen LDLT,
//      integrated with mj_integratePos, hinges clamped to jnt_range; warm-started from the
//      previous frame's solution (root from the analytic guess); M pulls every hinge gently
//      toward the previous frame (temporal smoothness) and the hinges that positions cannot
//      decide or that real knees / elbows barely use (knee x / z, elbow x / z, wrist, head, toe,
//      collar and spine twists, ankle x) toward 0. When a warm-started frame ends with an error
//      above fallback_error_m, it is solved again from the analytic guess and the better kept.
//
// Velocities: qvel[t] = mj_differentiatePos(qpos[t], qpos[t+1]) * fps for t < T - 1 (forward
// difference over one frame step); the last frame repeats qvel[T - 2]; a 1-frame motion has
// qvel = 0.
//
// Units: metres, radians, seconds; world frame W (Z-up, X forward, Y left).
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "umf/motion/motion.h"
#include "umf/retarget/humanoid.h"
#include "umf/retarget/mujoco_load.h"

namespace umf {

struct RetargetOptions {
  std::string prefix;         // name prefix of the humanoid ("p0_" ...; retarget_scene sets it)
  int iterations = 3;         // DLS steps per warm-started frame
  int first_iterations = 20;  // DLS steps for frame 0 and fallback solves
  double damping = 1e-4;      // lambda, m^2 / rad^2 (Levenberg damping of every dof)
  double smooth = 1e-5;       // weight of (q - q_prev)^2 per hinge, m^2 / rad^2
  double prefer_zero = 2e-4;  // weight of q^2 on the hinges listed above, m^2 / rad^2
  double fallback_error_m = 0.02;  // re-solve from the analytic guess above this max site error
  double warn_error_m = 0.02;  // warn when a frame's max error exceeds this with a hinge at a limit
};

// How retarget_motion builds a person's humanoid: the skeleton fitted to the joints and the foot
// shape measured on them (HumanoidOptions foot_pitch_rad / toe_height_m, unset when the clip has
// no flat-foot frames). Retargeted scenes store it (meta.json "humanoid_recipes"), so a later
// stage rebuilds exactly the model the qpos were solved on even after the joints change (a
// physics-corrected scene's joints are the simulated ones).
struct HumanoidRecipe {
  Skeleton skeleton;
  std::optional<double> foot_pitch_rad;
  std::optional<double> toe_height_m;
};

struct RetargetResult {
  Humanoid humanoid;       // the humanoid solved for (its mjcf is the model)
  HumanoidRecipe recipe;   // what it was built from (retarget_recipe of the motion)
  int64_t num_frames = 0;  // T
  double fps = 0.0;
  std::vector<double> qpos;             // (T, nq)
  std::vector<double> qvel;             // (T, nv)
  std::vector<double> error_m;          // (T, 22) |site - joint|, metres, umf joint order
  std::vector<std::string> qpos_names;  // nq names (with prefix)
  std::vector<std::string> qvel_names;  // nv names (with prefix)
  std::vector<std::string> warnings;    // "frame 12: left_knee_x at its limit (error 31 mm)"
  double mean_error_m = 0.0;            // over every frame and joint
  double max_error_m = 0.0;
};

// Retargets one person. `where` names the input in errors and warnings. Throws Error("<where>:
// ...") for: no frames, non-finite positions, a bone shorter than 1 mm, a skeleton whose stature
// lies outside [0.5, 2.5] m, a missing template. A motion that leaves joint limits is solved
// within them (the error grows) and reported in warnings, never thrown.
RetargetResult retarget_motion(const Motion& motion, const RetargetOptions& options,
                               const std::filesystem::path& template_dir,
                               const std::string& where = "motion");

// Every person of a scene, person i with prefix "p<i>_" (its own humanoid).
std::vector<RetargetResult> retarget_scene(const Scene& scene, const RetargetOptions& options,
                                           const std::filesystem::path& template_dir,
                                           const std::string& where = "scene");

HumanoidRecipe retarget_recipe(const Motion& motion);

// humanoid_build of a recipe with the prefix and the model name "umf_humanoid_<prefix>".
Humanoid humanoid_from_recipe(const HumanoidRecipe& recipe, const std::string& prefix,
                              const std::filesystem::path& template_dir, const std::string& where);

// humanoid_from_recipe(retarget_recipe(motion), ...): deterministic.
Humanoid retarget_humanoid(const Motion& motion, const std::string& prefix,
                           const std::filesystem::path& template_dir, const std::string& where);

// {"offsets": 22 x [x, y, z] (m), "foot_pitch_rad": r | null, "toe_height_m": h | null}.
nlohmann::json recipe_json(const HumanoidRecipe& recipe);
// Throws Error("<where>: ...") for a malformed recipe.
HumanoidRecipe recipe_from_json(const nlohmann::json& json, const std::string& where);

// Site positions (umf joint order) of a qpos on a humanoid model (mj_kinematics).
std::vector<Eigen::Vector3d> retarget_fk(const mjModel& model, const double* qpos);

}  // namespace umf
