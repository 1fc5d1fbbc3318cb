// What the simulator needs from a scene file: each person's humanoid and joint-angle trajectory.
//
// A scene written by `umf retarget` holds qpos (N, T, 70) and qvel (N, T, 69) and, in meta.json,
// each person's humanoid MJCF ("humanoids") and the recipe it was built from ("humanoid_recipes",
// ik.h). The humanoid is rebuilt from the recipe (or, for files without recipes, from the
// person's joints the way retarget_motion builds it) and must equal the stored MJCF; a scene
// without qpos (or whose stored humanoid no longer matches, e.g. retargeted by an older version)
// is retargeted here, with a warning in the second case.
//
// Layout (per person i, frame t): qpos[i][t * 70 + k], qvel[i][t * 69 + k], as retarget_motion.
// Units: metres, radians, seconds; world frame W (Z-up), ground at z = 0.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "umf/motion/motion.h"
#include "umf/retarget/humanoid.h"
#include "umf/retarget/ik.h"

namespace umf {

struct SimInput {
  std::vector<Humanoid> humanoids;        // N, person i prefixed "p<i>_"
  std::vector<HumanoidRecipe> recipes;    // N: what each humanoid was built from
  std::vector<std::vector<double>> qpos;  // N x (T * 70)
  std::vector<std::vector<double>> qvel;  // N x (T * 69)
  bool retargeted = false;                // true: solved here (the scene had no usable qpos)
  std::vector<std::string> warnings;      // retargeting warnings, stale humanoids
};

// Whether the scene carries retargeted joint angles (a "qpos" member).
bool scene_has_qpos(const Scene& scene);

// Humanoids and trajectories of every person. Throws Error("<where>: ...") for qpos / qvel of the
// wrong shape (not (N, T, 70) / (N, T, 69)), qpos without qvel or humanoids, and whatever
// retargeting throws.
SimInput sim_input_from_scene(const Scene& scene, const std::filesystem::path& template_dir,
                              const std::string& where, const RetargetOptions& options = {});

}  // namespace umf
