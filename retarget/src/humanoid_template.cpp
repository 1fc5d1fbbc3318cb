// Reading the humanoid template folder.
#include "humanoid_template.h"

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "umf/motion/error.h"

namespace umf::retarget_detail {
namespace {

std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path.string(), "cannot open (humanoid template)");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

double positive_number(const nlohmann::json& object, const std::string& key,
                       const std::string& where, bool allow_zero) {
  if (!object.is_object() || !object.contains(key) || !object[key].is_number())
    fail(where, "expected a number at '" + key + "'");
  const double v = object[key].get<double>();
  if (!std::isfinite(v) || v < 0.0 || (!allow_zero && v == 0.0))
    fail(where, "'" + key + "' must be " + (allow_zero ? "non-negative" : "positive") +
                    ", got " + std::to_string(v));
  return v;
}

}  // namespace

HumanoidTemplate template_read(const std::filesystem::path& dir) {
  HumanoidTemplate t;
  const std::filesystem::path json_path = dir / "humanoid.json";
  const std::string where = json_path.string();
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(read_text(json_path));
  } catch (const nlohmann::json::parse_error& e) {
    fail(where, std::string("bad JSON: ") + e.what());
  }
  if (!j.is_object() || j.value("format", "") != "umf-humanoid-template")
    fail(where, "expected \"format\": \"umf-humanoid-template\"");
  if (!j.contains("version") || !j["version"].is_number_integer() || j["version"].get<int>() != 1)
    fail(where, "expected version 1");
  if (!j.contains("joint_groups") || !j["joint_groups"].is_object())
    fail(where, "expected an object 'joint_groups'");
  for (const char* group : kJointGroups) {
    const std::string w = where + ": joint_groups." + group;
    if (!j["joint_groups"].contains(group)) fail(w, "missing");
    const nlohmann::json& g = j["joint_groups"][group];
    t.gains[group] = {positive_number(g, "kp", w, true), positive_number(g, "kd", w, true),
                      positive_number(g, "armature", w, true),
                      positive_number(g, "force_nm", w, false)};
  }
  if (!j.contains("density_kg_m3") || !j["density_kg_m3"].is_object())
    fail(where, "expected an object 'density_kg_m3'");
  for (const char* part : kBodyParts)
    t.density[part] = positive_number(j["density_kg_m3"], part, where + ": density_kg_m3", false);
  t.defaults_xml = read_text(dir / "defaults.xml");
  t.assets_xml = read_text(dir / "assets.xml");
  if (t.defaults_xml.find("class=\"{prefix}humanoid\"") == std::string::npos)
    fail((dir / "defaults.xml").string(), "expected a <default class=\"{prefix}humanoid\">");
  return t;
}

std::string with_prefix(const std::string& text, const std::string& prefix) {
  static const std::string key = "{prefix}";
  std::string out;
  out.reserve(text.size());
  size_t pos = 0;
  for (size_t hit; (hit = text.find(key, pos)) != std::string::npos; pos = hit + key.size())
    out.append(text, pos, hit - pos).append(prefix);
  out.append(text, pos, std::string::npos);
  return out;
}

}  // namespace umf::retarget_detail
