// Scene files: reader and writer (the format is described in umf/motion/scene_io.h).
//
// N = people, T = frames, J = 22 joints.
#include "umf/motion/scene_io.h"

#include <cmath>
#include <limits>

#include "umf/motion/error.h"
#include "umf/motion/npz.h"

namespace umf {
namespace {

using nlohmann::json;

constexpr std::string_view kJointsMember = "joints.npy";
constexpr std::string_view kFpsMember = "fps.npy";
constexpr std::string_view kMetaMember = "meta.json";
constexpr std::string_view kNpySuffix = ".npy";
// meta.json keys this file owns; extra_meta may not use them.
const char* const kMetaKeys[] = {"format",      "version", "texts",  "seed", "model",
                                 "joint_names", "parents", "source", "frame"};

bool is_meta_key(const std::string& key) {
  for (const char* k : kMetaKeys)
    if (key == k) return true;
  return false;
}

bool is_array_member(const std::string& member) {
  return member.size() > kNpySuffix.size() && member.ends_with(kNpySuffix);
}

const std::vector<uint8_t>& require_member(const ZipMembers& members, std::string_view member,
                                           const std::string& where, const std::string& what) {
  const auto it = members.find(std::string(member));
  if (it == members.end()) fail(where, "missing member " + std::string(member) + " (" + what + ")");
  return it->second;
}

// ---- reading ----

// joints.npy (N, T, 22, 3) into N motions (fps set later).
std::vector<Motion> read_joints(const ZipMembers& members, const std::string& where) {
  const std::string name = where + ":" + std::string(kJointsMember);
  const auto& bytes =
      require_member(members, kJointsMember, where, "joint positions, float32 (N, T, 22, 3)");
  // non-finite values are let through here so that scene_validate names the frame and joint
  const NpyArray a = npy_parse(bytes, name, /*allow_non_finite=*/true);
  const auto& s = a.shape;
  if (s.size() != 4 || s[2] != kNumJoints || s[3] != 3)
    fail(name, "shape " + npy_shape_text(s) + ", expected (N, T, 22, 3)");
  if (s[0] < 1) fail(name, "shape " + npy_shape_text(s) + " holds no people");
  if (s[0] > kMaxPeople)
    fail(name, "shape " + npy_shape_text(s) + " holds " + std::to_string(s[0]) +
                   " people, more than the limit of " + std::to_string(kMaxPeople));
  if (s[1] < 1) fail(name, "shape " + npy_shape_text(s) + " holds no frames");
  if (s[1] > kMaxFrames)
    fail(name, "shape " + npy_shape_text(s) + " holds " + std::to_string(s[1]) +
                   " frames, more than the limit of " + std::to_string(kMaxFrames));
  const size_t per_person = static_cast<size_t>(s[1]) * kNumJoints * 3;
  std::vector<Motion> people(static_cast<size_t>(s[0]));
  for (size_t i = 0; i < people.size(); ++i) {
    const auto first = a.data.begin() + static_cast<std::ptrdiff_t>(i * per_person);
    people[i].p_W.assign(first, first + static_cast<std::ptrdiff_t>(per_person));
  }
  return people;
}

double read_fps(const ZipMembers& members, const std::string& where) {
  const std::string name = where + ":" + std::string(kFpsMember);
  const NpyArray a =
      npy_parse(require_member(members, kFpsMember, where, "frames per second, float32 ()"), name);
  if (a.size() != 1) fail(name, "shape " + npy_shape_text(a.shape) + ", expected a scalar ()");
  return a.data.front();
}

json parse_meta(const ZipMembers& members, const std::string& where, const std::string& name) {
  const auto& bytes = require_member(members, kMetaMember, where, "JSON object");
  json meta;
  try {
    meta = json::parse(bytes.begin(), bytes.end());
  } catch (const json::exception& e) {
    fail(name, std::string("invalid JSON: ") + e.what());
  }
  if (!meta.is_object()) fail(name, "not a JSON object");
  return meta;
}

void check_format(const json& meta, const std::string& name) {
  if (!meta.contains("format")) fail(name, "missing key 'format' (expected \"umf.scene\")");
  if (meta["format"] != kSceneFormat)
    fail(name, "format is " + meta["format"].dump() + ", expected \"umf.scene\"");
  if (!meta.contains("version")) fail(name, "missing key 'version'");
  const json& v = meta["version"];
  if (!v.is_number_integer()) fail(name, "'version' must be an integer, got " + v.dump());
  if (v.get<int64_t>() > kSceneVersion)
    fail(name, "version " + v.dump() + " is newer than this reader (version " +
                   std::to_string(kSceneVersion) + ")");
  if (v.get<int64_t>() < 1) fail(name, "unsupported version " + v.dump());
}

// joint_names, parents and frame must be ours when present: data on another skeleton or in
// another frame would be silently misread.
void check_skeleton(const json& meta, const std::string& name) {
  if (meta.contains("joint_names")) {
    const json& names = meta["joint_names"];
    if (!names.is_array() || names.size() != kNumJoints)
      fail(name, "'joint_names' must be an array of 22 strings");
    for (int j = 0; j < kNumJoints; ++j)
      if (names[j] != kJointNames[j])
        fail(name, "joint_names differ from this library's skeleton: entry " + std::to_string(j) +
                       " is " + names[j].dump() + ", expected \"" + std::string(kJointNames[j]) +
                       "\"");
  }
  if (meta.contains("parents")) {
    const json& parents = meta["parents"];
    if (!parents.is_array() || parents.size() != kNumJoints)
      fail(name, "'parents' must be an array of 22 integers");
    for (int j = 0; j < kNumJoints; ++j)
      if (parents[j] != kParents[j])
        fail(name, "parents differ from this library's skeleton: entry " + std::to_string(j) +
                       " is " + parents[j].dump() + ", expected " + std::to_string(kParents[j]));
  }
  if (meta.contains("frame") && meta["frame"] != kSceneFrame)
    fail(name,
         "frame is " + meta["frame"].dump() + ", expected \"" + std::string(kSceneFrame) + "\"");
}

void read_descriptions(const json& meta, const std::string& name, Scene& scene) {
  if (meta.contains("texts")) {
    const json& texts = meta["texts"];
    if (!texts.is_array()) fail(name, "'texts' must be an array of strings");
    for (const json& t : texts) {
      if (!t.is_string()) fail(name, "'texts' must be an array of strings, found " + t.dump());
      scene.texts.push_back(t.get<std::string>());
    }
  }
  if (meta.contains("seed") && !meta["seed"].is_null()) {
    const json& seed = meta["seed"];
    if (!seed.is_number_unsigned() && !(seed.is_number_integer() && seed.get<int64_t>() >= 0))
      fail(name, "'seed' must be a non-negative integer or null, got " + seed.dump());
    scene.seed = seed.get<uint64_t>();
  }
  if (meta.contains("model") && !meta["model"].is_null()) {
    if (!meta["model"].is_string())
      fail(name, "'model' must be a string or null, got " + meta["model"].dump());
    scene.model = meta["model"].get<std::string>();
  }
  if (meta.contains("source")) {
    if (!meta["source"].is_object())
      fail(name, "'source' must be a JSON object, got " + meta["source"].dump());
    scene.source = meta["source"];
  }
  for (const auto& [key, value] : meta.items())
    if (!is_meta_key(key)) scene.extra_meta[key] = value;
}

void read_meta(const ZipMembers& members, const std::string& where, Scene& scene) {
  const std::string name = where + ":" + std::string(kMetaMember);
  const json meta = parse_meta(members, where, name);
  check_format(meta, name);
  check_skeleton(meta, name);
  read_descriptions(meta, name, scene);
}

void read_extra_arrays(const ZipMembers& members, const std::string& where, Scene& scene) {
  for (const auto& [member, bytes] : members) {
    if (member == kJointsMember || member == kFpsMember || member == kMetaMember) continue;
    if (!is_array_member(member))
      fail(where,
           "unexpected member '" + member + "' (a scene holds meta.json and .npy arrays only)");
    const std::string key = member.substr(0, member.size() - kNpySuffix.size());
    scene.extra_arrays[key] = npy_parse(bytes, where + ":" + member);
  }
}

// ---- writing ----

NpyArray joints_array(const Scene& scene) {
  NpyArray a;
  a.shape = {scene.num_people(), scene.num_frames(), kNumJoints, 3};
  a.dtype = DType::kFloat32;
  a.data.reserve(static_cast<size_t>(a.size()));
  for (const Motion& m : scene.people) a.data.insert(a.data.end(), m.p_W.begin(), m.p_W.end());
  return a;
}

void check_extras(const Scene& scene, const std::string& where) {
  if (!scene.extra_meta.is_object()) fail(where, "extra_meta is not a JSON object");
  for (const auto& [key, value] : scene.extra_meta.items())
    if (is_meta_key(key)) fail(where, "extra_meta key '" + key + "' is reserved for meta.json");
  if (!scene.source.is_object()) fail(where, "source is not a JSON object");
  for (const auto& [key, array] : scene.extra_arrays) {
    const std::string member = key + std::string(kNpySuffix);
    if (key.empty() || member == kJointsMember || member == kFpsMember)
      fail(where, "extra array name '" + key + "' is empty or reserved");
    for (size_t i = 0; i < array.data.size(); ++i)
      if (!std::isfinite(array.data[i]))
        fail(where,
             "extra array '" + key + "' has a non-finite value at flat index " + std::to_string(i));
  }
}

std::string meta_text(const Scene& scene, const std::string& where) {
  json meta = scene.extra_meta;
  meta["format"] = kSceneFormat;
  meta["version"] = kSceneVersion;
  meta["texts"] = scene.texts;
  meta["seed"] = scene.seed ? json(*scene.seed) : json(nullptr);
  meta["model"] = scene.model.empty() ? json(nullptr) : json(scene.model);
  meta["joint_names"] = kJointNames;
  meta["parents"] = kParents;
  meta["source"] = scene.source;
  meta["frame"] = kSceneFrame;
  try {
    return meta.dump(2) + "\n";
  } catch (const json::exception& e) {
    fail(where, std::string("cannot write meta.json: ") + e.what());  // e.g. invalid UTF-8
  }
}

std::vector<uint8_t> as_bytes(const std::string& s) { return {s.begin(), s.end()}; }

}  // namespace

Scene scene_read(const std::filesystem::path& path) {
  const std::string where = path.string();
  const ZipMembers members = zip_read_members(path);
  Scene scene;
  scene.people = read_joints(members, where);
  const double fps = read_fps(members, where);
  for (Motion& m : scene.people) m.fps = fps;
  read_meta(members, where, scene);
  read_extra_arrays(members, where, scene);
  scene_validate(scene, where);
  return scene;
}

void scene_write(const std::filesystem::path& path, const Scene& scene) {
  const std::string where = path.string();
  scene_validate(scene, where);
  check_extras(scene, where);
  ZipMembers members;
  members[std::string(kJointsMember)] = npy_serialize(joints_array(scene));
  members[std::string(kFpsMember)] = npy_serialize(NpyArray{{}, DType::kFloat32, {scene.fps()}});
  members[std::string(kMetaMember)] = as_bytes(meta_text(scene, where));
  for (const auto& [key, array] : scene.extra_arrays) {
    try {
      members[key + std::string(kNpySuffix)] = npy_serialize(array);
    } catch (const Error& e) {
      fail(where + ":" + key + std::string(kNpySuffix), e.what());
    }
  }
  zip_write_members(path, members);
}

}  // namespace umf
