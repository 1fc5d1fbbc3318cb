// `umf export bvh|json SCENE --out FILE`: a scene for other tools.
#include <cstdio>
#include <memory>

#include "cli_util.h"
#include "commands.h"
#include "umf/motion/bvh.h"
#include "umf/motion/io.h"
#include "umf/motion/scene_io.h"
#include "umf/motion/scene_json.h"

namespace umf::cli {
namespace {

struct ExportOptions {
  std::string scene;
  std::string out;
};

// One BVH per person: OUT itself for one person, OUT with _p0, _p1, ... before the extension
// for several.
std::vector<std::filesystem::path> bvh_paths(const std::filesystem::path& out, int people) {
  if (people == 1) return {out};
  std::vector<std::filesystem::path> paths;
  for (int i = 0; i < people; ++i) {
    std::filesystem::path p = out;
    p.replace_filename(out.stem().string() + "_p" + std::to_string(i) + out.extension().string());
    paths.push_back(p);
  }
  return paths;
}

int export_bvh(const ExportOptions& o) {
  const Scene scene = scene_read(o.scene);
  // Every file's text first: a failure in any person writes nothing.
  std::vector<std::string> texts;
  for (const Motion& motion : scene.people) texts.push_back(bvh_from_motion(motion));
  const auto paths = bvh_paths(o.out, scene.num_people());
  make_parent_dirs(o.out);
  for (size_t i = 0; i < paths.size(); ++i) {
    write_file_atomic(paths[i], texts[i]);
    std::printf("wrote %s: person %zu, %lld frames at %g fps\n", paths[i].string().c_str(), i,
                static_cast<long long>(scene.num_frames()), scene.fps());
  }
  return kExitOk;
}

int export_json(const ExportOptions& o) {
  const Scene scene = scene_read(o.scene);
  make_parent_dirs(o.out);
  write_file_atomic(o.out, scene_to_json(scene));
  std::printf("wrote %s: %d person(s), %lld frames\n", o.out.c_str(), scene.num_people(),
              static_cast<long long>(scene.num_frames()));
  return kExitOk;
}

void add_export(Registry& registry, CLI::App& group, const std::string& name,
                const std::string& description, int (*run)(const ExportOptions&)) {
  auto o = std::make_shared<ExportOptions>();
  CLI::App* cmd = registry.add(group, name, description, [o, run] { return run(*o); });
  cmd->add_option("scene", o->scene, "Scene file (.npz)")->required();
  cmd->add_option("--out", o->out, "File to write")->required();
}

}  // namespace

void register_export(Registry& registry) {
  CLI::App* group = registry.add_group(registry.app(), "export", "Export a scene for other tools");
  add_export(registry, *group, "bvh",
             "BVH, one file per person (SMPL-22 hierarchy, Y-up, metres; OUT_p<i>.bvh for several)",
             export_bvh);
  add_export(registry, *group, "json", "One JSON document with every joint position", export_json);
}

}  // namespace umf::cli
