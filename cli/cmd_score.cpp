// `umf score SCENE.npz [--physics [--unassisted]] [--json R.json] [--csv F.csv] [--out S.npz]`:
// physical plausibility of a scene (sim/include/umf/sim/report.h). Every person is put on their
// humanoid (the stored qpos of `umf retarget`, or retargeted here), played kinematically in the
// scene file's arena (kinematic.h) and, with --physics, simulated tracking the motion
// (physics.h). Prints a table of every check against its threshold and the verdict; exit code 0
// whatever the verdict (a score is not an error), 1 for bad input.
//
// --out writes the physics-corrected scene: the input's texts, source and extras, with the joints
// replaced by the simulated humanoids' sites and qpos / qvel by the simulated ones; meta.json
// "physics" says how it was made.
#include <cstdio>
#include <memory>

#include "cli_util.h"
#include "commands.h"
#include "umf/motion/error.h"
#include "umf/motion/io.h"
#include "umf/motion/scene_io.h"
#include "umf/retarget/hinges.h"
#include "umf/sim/report.h"
#include "umf/sim/sim_input.h"

namespace umf::cli {
namespace {

namespace fs = std::filesystem;

struct ScoreCommandOptions {
  std::string in;
  bool physics = false;
  bool unassisted = false;
  std::string json;
  std::string csv;
  std::string out;
  std::string scene_file;
  double timestep_s = PhysicsOptions{}.timestep_s;
};

// The simulated trajectory as a scene: joints = sites, qpos / qvel simulated.
Scene corrected_scene(const Scene& input, const SimScene& sim, const PhysicsResult& physics,
                      const SimInput& in) {
  Scene out = sites_as_scene(sim, physics.qpos, input.fps());
  out.texts = input.texts;
  out.seed = input.seed;
  out.model = input.model;
  out.source = input.source;
  out.extra_meta = input.extra_meta;
  out.extra_arrays = input.extra_arrays;
  out.extra_arrays.erase("retarget_error_m");  // of the input's joints, not these
  const int64_t N = input.num_people(), T = input.num_frames();
  NpyArray qpos, qvel;
  qpos.shape = {N, T, kHumanoidNq};
  qvel.shape = {N, T, kHumanoidNv};
  nlohmann::json humanoids = nlohmann::json::array(), recipes = nlohmann::json::array();
  for (int64_t i = 0; i < N; ++i) {
    recipes.push_back(recipe_json(in.recipes[i]));
    qpos.data.insert(qpos.data.end(), physics.qpos[i].begin(), physics.qpos[i].end());
    qvel.data.insert(qvel.data.end(), physics.qvel[i].begin(), physics.qvel[i].end());
    humanoids.push_back(in.humanoids[i].mjcf);
  }
  out.extra_arrays["qpos"] = std::move(qpos);
  out.extra_arrays["qvel"] = std::move(qvel);
  out.extra_meta["humanoids"] = std::move(humanoids);
  out.extra_meta["humanoid_recipes"] = std::move(recipes);
  out.extra_meta["qpos_names"] = humanoid_qpos_names();
  out.extra_meta["qvel_names"] = humanoid_qvel_names();
  out.extra_meta["physics"] = {{"assisted", physics.assisted},
                               {"timestep_s", physics.timestep_s},
                               {"steps_per_frame", physics.steps_per_frame}};
  return out;
}

int run_score(const ScoreCommandOptions& o) {
  if (!o.out.empty() && !o.physics)
    fail("--out " + o.out, "the corrected scene comes from the simulation: add --physics");
  const Scene scene = scene_read(o.in);
  const SimInput in = sim_input_from_scene(scene, humanoid_templates(), o.in);
  for (const std::string& w : in.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  if (in.retargeted)
    std::printf("retargeted %d person(s) (the scene had no qpos)\n", scene.num_people());
  const fs::path scene_file =
      o.scene_file.empty() ? bundled_scene_path("flat.xml") : fs::path(o.scene_file);
  const SimScene sim = build_sim_scene(in.humanoids, scene_file);
  KinematicScore kinematic = score_kinematic(sim, in.qpos, scene.fps(), &scene, {}, o.in);
  std::optional<PhysicsResult> physics;
  if (o.physics) {
    PhysicsOptions po;
    po.assisted = !o.unassisted;
    po.timestep_s = o.timestep_s;
    physics = simulate_tracking(sim, in.qpos, scene.fps(), po, o.in);
    std::printf("physics: %s tracking, dt %.3g ms, %.2f s simulated in %.2f s\n",
                po.assisted ? "assisted" : "unassisted", 1e3 * physics->timestep_s,
                (scene.num_frames() - 1) / scene.fps(), physics->wall_s);
  }
  const PlausibilityReport report = make_report(o.in, std::move(kinematic), std::move(physics));
  std::printf("%s", report_table(report).c_str());
  if (!o.json.empty()) {
    make_parent_dirs(o.json);
    write_file_atomic(o.json, report_json(report).dump(2) + "\n");
    std::printf("wrote %s\n", o.json.c_str());
  }
  if (!o.csv.empty()) {
    make_parent_dirs(o.csv);
    write_frames_csv(report, o.csv);
    std::printf("wrote %s\n", o.csv.c_str());
  }
  if (!o.out.empty())
    write_scene_and_report(o.out, corrected_scene(scene, sim, *report.physics, in));
  return kExitOk;
}

}  // namespace

void register_score(Registry& registry) {
  auto o = std::make_shared<ScoreCommandOptions>();
  CLI::App* cmd = registry.add(registry.app(), "score",
                               "Score the physical plausibility of a scene (kinematic metrics; "
                               "--physics: tracking in MuJoCo)",
                               [o] { return run_score(*o); });
  cmd->add_option("scene", o->in, "Scene file (.npz); retargeted first when it has no qpos")
      ->required();
  CLI::Option* physics =
      cmd->add_flag("--physics", o->physics,
                    "Also simulate the humanoids tracking the motion and report the residual "
                    "force it needs (default assisted)");
  cmd->add_flag("--unassisted", o->unassisted,
                "With --physics: no residual force; report survival time and success")
      ->needs(physics);
  cmd->add_option("--json", o->json, "Write the report as JSON");
  cmd->add_option("--csv", o->csv, "Write per-frame values as CSV");
  cmd->add_option("--out", o->out, "With --physics: write the physics-corrected scene (.npz)");
  cmd->add_option("--scene-file", o->scene_file,
                  "MuJoCo arena (default the bundled scenes/flat.xml)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--timestep", o->timestep_s,
                  "Physics step in seconds (default 1/450; rounded to divide a frame)")
      ->check(CLI::Range(1e-4, 0.05));
}

}  // namespace umf::cli
