// `umf import humanml3d|interhuman|bvh ...`: real motion into a scene .npz.
#include <memory>
#include <optional>

#include "cli_util.h"
#include "commands.h"
#include "umf/motion/importers.h"

namespace umf::cli {
namespace {

struct ImportOptions {
  std::vector<std::string> inputs;
  std::string texts;
  std::string out;
  double fps = 30.0;
  std::optional<double> scale;
  bool no_ground = false;
};

std::optional<std::filesystem::path> optional_path(const std::string& s) {
  if (s.empty()) return std::nullopt;
  return std::filesystem::path(s);
}

void add_humanml3d(Registry& registry, CLI::App& group) {
  auto o = std::make_shared<ImportOptions>();
  CLI::App* cmd = registry.add(group, "humanml3d", "HumanML3D new_joints (T, 22, 3) at 20 fps", [o] {
    write_scene_and_report(o->out, import_humanml3d(o->inputs.at(0), optional_path(o->texts)));
    return kExitOk;
  });
  cmd->add_option("file", o->inputs, "new_joints/<id>.npy")->required()->expected(1);
  cmd->add_option("--texts", o->texts, "texts/<id>.txt (caption#tokens#start#end per line)");
  cmd->add_option("--out", o->out, "Scene file to write (.npz)")->required();
}

void add_interhuman(Registry& registry, CLI::App& group) {
  auto o = std::make_shared<ImportOptions>();
  CLI::App* cmd = registry.add(group, "interhuman", "InterHuman raw person files (T, 492) at 30 fps", [o] {
    std::vector<std::filesystem::path> paths(o->inputs.begin(), o->inputs.end());
    write_scene_and_report(o->out, import_interhuman(paths, optional_path(o->texts)));
    return kExitOk;
  });
  cmd->add_option("files", o->inputs, "person1/<id>.npy [person2/<id>.npy]")->required()->expected(1, 2);
  cmd->add_option("--texts", o->texts, "Captions, one per line (annots/<id>.txt)");
  cmd->add_option("--out", o->out, "Scene file to write (.npz)")->required();
}

void add_bvh(Registry& registry, CLI::App& group) {
  auto o = std::make_shared<ImportOptions>();
  CLI::App* cmd = registry.add(group, "bvh", "BVH motion capture (CMU, 21-joint mocap, or umf's own SMPL-22 export)", [o] {
    BvhImportOptions options;
    options.fps = o->fps;
    options.scale_m_per_unit = o->scale;
    options.ground = !o->no_ground;
    write_scene_and_report(o->out, import_bvh(o->inputs.at(0), options));
    return kExitOk;
  });
  cmd->add_option("file", o->inputs, "BVH file")->required()->expected(1);
  cmd->add_option("--fps", o->fps, "Frame rate to resample to")->default_val(30.0)->check(CLI::Range(1.0, 1000.0));
  cmd->add_option("--scale", o->scale, "Metres per BVH unit (default: from the detected skeleton)")
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--no-ground", o->no_ground, "Keep the file's heights (default: lowest joint to z = 0)");
  cmd->add_option("--out", o->out, "Scene file to write (.npz)")->required();
}

}  // namespace

void register_import(Registry& registry) {
  CLI::App* group = registry.add_group(registry.app(), "import", "Import real motion into a scene file");
  add_humanml3d(registry, *group);
  add_interhuman(registry, *group);
  add_bvh(registry, *group);
}

}  // namespace umf::cli
