// `umf info FILE`: a scene's summary.
#include <cstdio>
#include <iostream>

#include "commands.h"
#include "umf/motion/motion.h"
#include "umf/motion/scene_io.h"

namespace umf::cli {
namespace {

struct InfoOptions {
  std::string path;
  bool json = false;
};

nlohmann::json scene_summary(const Scene& scene) {
  nlohmann::json people = nlohmann::json::array();
  for (const Motion& m : scene.people) {
    people.push_back({{"height_m", motion_height_m(m)}, {"lowest_z_m", motion_lowest_z(m)}});
  }
  nlohmann::json arrays = nlohmann::json::array();
  for (const auto& [name, array] : scene.extra_arrays) arrays.push_back(name);
  return {{"people", scene.num_people()},
          {"frames", scene.num_frames()},
          {"fps", scene.fps()},
          {"duration_s", scene.people.front().duration_s()},
          {"texts", scene.texts},
          {"seed", scene.seed ? nlohmann::json(*scene.seed) : nlohmann::json(nullptr)},
          {"model", scene.model},
          {"source", scene.source},
          {"persons", people},
          {"extra_arrays", arrays}};
}

// "bvh /path/01_01.bvh (profile cmu)": the kind, the file(s) and the skeleton when known.
std::string describe_source(const nlohmann::json& source) {
  auto text = [&source](const char* key) {
    return source.contains(key) && source[key].is_string() ? source[key].get<std::string>() : "";
  };
  std::string out = text("kind").empty() ? "unknown" : text("kind");
  if (!text("path").empty()) out += " " + text("path");
  if (source.contains("paths") && source["paths"].is_array())
    for (const auto& p : source["paths"])
      if (p.is_string()) out += " " + p.get<std::string>();
  if (!text("profile").empty()) out += " (profile " + text("profile") + ")";
  return out;
}

void print_summary(const std::string& path, const nlohmann::json& s) {
  std::printf("%s\n", path.c_str());
  std::printf("  people    %d\n", s["people"].get<int>());
  std::printf("  frames    %lld at %g fps (%.2f s)\n", s["frames"].get<long long>(),
              s["fps"].get<double>(), s["duration_s"].get<double>());
  std::printf("  source    %s\n", describe_source(s["source"]).c_str());
  if (!s["model"].get<std::string>().empty())
    std::printf("  model     %s\n", s["model"].get<std::string>().c_str());
  if (!s["seed"].is_null()) std::printf("  seed      %llu\n", s["seed"].get<unsigned long long>());
  for (size_t i = 0; i < s["persons"].size(); ++i)
    std::printf("  person %zu  height %.3f m (head joint above lowest foot joint), lowest point z = %.3f m\n",
                i, s["persons"][i]["height_m"].get<double>(), s["persons"][i]["lowest_z_m"].get<double>());
  if (s["texts"].empty()) std::printf("  texts     (none)\n");
  for (const auto& text : s["texts"]) std::printf("  text      %s\n", text.get<std::string>().c_str());
  for (const auto& name : s["extra_arrays"]) std::printf("  array     %s\n", name.get<std::string>().c_str());
}

}  // namespace

void register_info(Registry& registry) {
  auto options = std::make_shared<InfoOptions>();
  CLI::App* cmd = registry.add(registry.app(), "info", "Print a scene file's summary", [options] {
    const Scene scene = scene_read(options->path);
    const nlohmann::json summary = scene_summary(scene);
    if (options->json)
      std::cout << summary.dump() << "\n";
    else
      print_summary(options->path, summary);
    return kExitOk;
  });
  cmd->add_option("file", options->path, "Scene file (.npz)")->required();
  cmd->add_flag("--json", options->json, "Print the summary as one JSON object");
}

}  // namespace umf::cli
