// `umf retarget SCENE.npz --out OUT.npz`: every person of a scene onto its own MuJoCo humanoid
// (retarget/include/umf/retarget/ik.h). The output is the input scene (joints, texts, source and
// every earlier extra kept) plus the members
//   qpos.npy              float32 (N, T, 70)  root position (m, W), root quaternion (w first),
//   hinges (rad) qvel.npy              float32 (N, T, 69)  root velocity (m/s, W), angular velocity
//   (rad/s,
//                                              pelvis frame), hinges (rad/s)
//   retarget_error_m.npy  float32 (N, T, 22)  |site - joint| per joint, metres
// and the meta.json keys "humanoids" (N MJCF documents, person i's names prefixed "p<i>_"),
// "humanoid_recipes" (N recipes they are built from: fitted skeleton offsets and foot shape, ik.h),
// "qpos_names" and "qvel_names" (70 / 69 names without the prefix: the same for every person).
// Retargeting again replaces them. Warnings (joint limits) go to stderr.
#include <cstdio>
#include <memory>

#include "cli_util.h"
#include "commands.h"
#include "umf/motion/scene_io.h"
#include "umf/retarget/hinges.h"
#include "umf/retarget/ik.h"

namespace umf::cli {
namespace {

struct RetargetCommandOptions {
  std::string in;
  std::string out;
  int iterations = RetargetOptions{}.iterations;
};

int run_retarget(const RetargetCommandOptions& o) {
  Scene scene = scene_read(o.in);
  RetargetOptions options;
  options.iterations = o.iterations;
  const std::filesystem::path templates =
      bundled_model_path("humanoid/humanoid.json").parent_path();
  const std::vector<RetargetResult> results = retarget_scene(scene, options, templates, o.in);

  const int64_t N = scene.num_people(), T = scene.num_frames();
  NpyArray qpos, qvel, error;
  qpos.shape = {N, T, kHumanoidNq};
  qvel.shape = {N, T, kHumanoidNv};
  error.shape = {N, T, kNumJoints};
  nlohmann::json humanoids = nlohmann::json::array(), recipes = nlohmann::json::array();
  double sum = 0.0, worst = 0.0;
  for (const RetargetResult& r : results) {
    qpos.data.insert(qpos.data.end(), r.qpos.begin(), r.qpos.end());
    qvel.data.insert(qvel.data.end(), r.qvel.begin(), r.qvel.end());
    error.data.insert(error.data.end(), r.error_m.begin(), r.error_m.end());
    humanoids.push_back(r.humanoid.mjcf);
    recipes.push_back(recipe_json(r.recipe));
    sum += r.mean_error_m;
    worst = std::max(worst, r.max_error_m);
    for (const std::string& w : r.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  }
  scene.extra_arrays["qpos"] = std::move(qpos);
  scene.extra_arrays["qvel"] = std::move(qvel);
  scene.extra_arrays["retarget_error_m"] = std::move(error);
  scene.extra_meta["humanoids"] = std::move(humanoids);
  scene.extra_meta["humanoid_recipes"] = std::move(recipes);
  scene.extra_meta["qpos_names"] = humanoid_qpos_names();
  scene.extra_meta["qvel_names"] = humanoid_qvel_names();
  std::printf("retargeted %lld person(s) x %lld frames: mean error %.2f mm, max %.2f mm\n",
              static_cast<long long>(N), static_cast<long long>(T), 1e3 * sum / N, 1e3 * worst);
  write_scene_and_report(o.out, scene);
  return kExitOk;
}

}  // namespace

void register_retarget(Registry& registry) {
  auto o = std::make_shared<RetargetCommandOptions>();
  CLI::App* cmd = registry.add(registry.app(), "retarget",
                               "Solve joint angles (qpos, qvel) of every person's MuJoCo humanoid",
                               [o] { return run_retarget(*o); });
  cmd->add_option("scene", o->in, "Scene file (.npz)")->required();
  cmd->add_option("--out", o->out,
                  "Output scene file (.npz): the input plus qpos, qvel, "
                  "retarget_error_m and the humanoids")
      ->required();
  cmd->add_option("--iterations", o->iterations, "Damped least-squares steps per frame (default 3)")
      ->check(CLI::Range(1, 100));
}

}  // namespace umf::cli
