// Scene -> JSON text (see scene_json.h). Written by hand rather than through nlohmann::json so
// that long clips do not build a tree of millions of nodes and numbers keep a fixed precision.
#include "umf/motion/scene_json.h"

#include <cstdio>
#include <sstream>

namespace umf {
namespace {

nlohmann::ordered_json scene_header(const Scene& scene) {
  nlohmann::json names = nlohmann::json::array();
  for (auto n : kJointNames) names.push_back(std::string(n));
  return {{"format", "umf.scene.json"},
          {"version", 1},
          {"fps", scene.fps()},
          {"num_people", scene.num_people()},
          {"num_frames", scene.num_frames()},
          {"frame", "world: Z-up, X forward, Y left, metres, ground z = 0"},
          {"joint_names", names},
          {"parents", kParents},
          {"texts", scene.texts},
          {"seed", scene.seed ? nlohmann::json(*scene.seed) : nlohmann::json(nullptr)},
          {"model", scene.model.empty() ? nlohmann::json(nullptr) : nlohmann::json(scene.model)},
          {"source", scene.source}};
}

void append_motion(std::string& out, const Motion& motion) {
  char number[48];
  out += "{\"joints\":[";
  for (int64_t t = 0; t < motion.num_frames(); ++t) {
    out += t ? ",\n[" : "\n[";
    for (int j = 0; j < kNumJoints; ++j) {
      const auto p = motion.joint(t, j);
      std::snprintf(number, sizeof number, "%s[%.6f,%.6f,%.6f]", j ? "," : "", p.x(), p.y(), p.z());
      out += number;
    }
    out += "]";
  }
  out += "]}";
}

}  // namespace

std::string scene_to_json(const Scene& scene) {
  std::string header = scene_header(scene).dump(2);
  // Insert "people" before the header's closing brace.
  header.erase(header.find_last_of('}'));
  while (!header.empty() && (header.back() == '\n' || header.back() == ' ')) header.pop_back();
  std::string out = header + ",\n  \"people\": [";
  for (int i = 0; i < scene.num_people(); ++i) {
    if (i) out += ",";
    append_motion(out, scene.people[i]);
  }
  out += "]\n}\n";
  return out;
}

}  // namespace umf
