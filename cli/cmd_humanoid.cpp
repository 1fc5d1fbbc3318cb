// `umf humanoid [--height M] [--from SCENE [--person N]] [--prefix P] [--floor] --out OUT.xml`:
// writes the MuJoCo humanoid (MJCF) of a skeleton.
#include <cstdio>
#include <memory>

#include "cli_util.h"
#include "commands.h"
#include "umf/motion/error.h"
#include "umf/motion/io.h"
#include "umf/motion/kinematics.h"
#include "umf/motion/scene_io.h"
#include "umf/retarget/humanoid.h"
#include "umf/retarget/ik.h"
#include "umf/retarget/mujoco_load.h"

namespace umf::cli {
namespace {

struct HumanoidCommandOptions {
  double height_m = 0.0;  // 0: the skeleton's own size
  std::string from;  // scene file whose person's skeleton to use ("" = HumanML3D rest skeleton)
  int person = 0;
  std::string prefix;
  bool floor = false;
  std::string out;
};

int run_humanoid(const HumanoidCommandOptions& o) {
  Skeleton skeleton = humanml3d_skeleton(/*zup=*/true);
  HumanoidOptions options;
  if (!o.from.empty()) {
    const Scene scene = scene_read(o.from);
    if (o.person < 0 || o.person >= scene.num_people())
      fail(o.from, "--person " + std::to_string(o.person) + ": the scene has " +
                       std::to_string(scene.num_people()) + " person(s)");
    const HumanoidRecipe recipe = retarget_recipe(scene.people[o.person]);  // as retarget does
    skeleton = recipe.skeleton;
    options.foot_pitch_rad = recipe.foot_pitch_rad;
    options.toe_height_m = recipe.toe_height_m;
  }
  options.height_m = o.height_m;
  options.prefix = o.prefix;
  options.floor = o.floor;
  const std::filesystem::path templates =
      bundled_model_path("humanoid/humanoid.json").parent_path();
  Humanoid humanoid;
  try {
    humanoid = humanoid_build(skeleton, options, templates);
  } catch (const Error& e) {
    if (o.from.empty()) throw;
    fail(o.from + " person " + std::to_string(o.person), e.what());
  }
  // check that MuJoCo compiles it before anything is written
  const MjModelPtr model = mj_load_xml_text(humanoid.mjcf, o.out);
  double mass_kg = 0.0;
  for (int b = 0; b < model->nbody; ++b) mass_kg += model->body_mass[b];
  make_parent_dirs(o.out);
  write_file_atomic(o.out, humanoid.mjcf);
  std::printf("wrote %s: stature %.3f m, mass %.1f kg, %d bodies, %d hinges, %d actuators%s\n",
              o.out.c_str(), humanoid.stature_m, mass_kg, model->nbody - 1, model->njnt - 1,
              model->nu, o.floor ? ", with a floor" : "");
  return kExitOk;
}

}  // namespace

void register_humanoid(Registry& registry) {
  auto o = std::make_shared<HumanoidCommandOptions>();
  CLI::App* cmd =
      registry.add(registry.app(), "humanoid", "Write the MuJoCo humanoid (MJCF) of a skeleton",
                   [o] { return run_humanoid(*o); });
  cmd->add_option(
      "--height", o->height_m,
      "Stature in metres, sole to top of head, in [0.5, 2.5] (default: the skeleton's own)");
  cmd->add_option("--from", o->from,
                  "Scene file (.npz) whose person's fitted skeleton to use "
                  "(default: the HumanML3D rest skeleton)");
  cmd->add_option("--person", o->person, "Person of --from (default 0)");
  cmd->add_option("--prefix", o->prefix, "Prefix for every name, e.g. p0_");
  cmd->add_flag("--floor", o->floor, "Add a ground plane and a light (a standalone scene)");
  cmd->add_option("--out", o->out, "Output MJCF file (.xml)")->required();
}

}  // namespace umf::cli
