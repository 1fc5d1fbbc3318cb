// The JSON data messages: scene header, end of playback, status heartbeat (protocol.h).
#include <algorithm>

#include "json_fields.h"
#include "umf/bridge/protocol.h"
#include "umf/motion/error.h"

namespace umf::bridge {
namespace {

using nlohmann::json;
using namespace detail;

// Received data messages are small objects; anything deeper than this is not ours.
constexpr int kMaxDataDepth = 32;

std::string at(std::string_view where, std::string_view what) {
  return std::string(where).append(": ").append(what);
}

json names_or_null(const std::vector<std::string>& names) {
  return names.empty() ? json(nullptr) : json(names);
}

// Names of extra_meta[key] when they are nq strings; empty when absent.
std::vector<std::string> meta_names(const Scene& scene, const char* key, uint32_t count,
                                    std::string_view where) {
  const json* names = optional(scene.extra_meta, key);
  if (!names || count == 0) return {};
  std::vector<std::string> out = as_strings(*names, key, where);
  if (out.size() != count)
    fail(std::string(where), std::string(key) + ": " + std::to_string(out.size()) + " names for " +
                                 std::to_string(count) + " values");
  return out;
}

void check_protocol(const json& j, std::string_view where) {
  const int64_t version = as_int(required(j, "protocol", where), "protocol", 0, 65535, where);
  if (version != kProtocolVersion)
    fail(std::string(where),
         "protocol version " + std::to_string(version) + ", this build reads 1");
}

void check_skeleton(const json& j, std::string_view where) {
  const std::vector<std::string> names =
      as_strings(required(j, "joint_names", where), "joint_names", where);
  const bool names_ok =
      std::equal(names.begin(), names.end(), kJointNames.begin(), kJointNames.end());
  if (!names_ok) fail(std::string(where), "joint_names are not the 22 SMPL joints in order");
  const json& parents = required(j, "parents", where);
  if (parents != json(kParents)) fail(std::string(where), "parents are not the SMPL-22 tree");
}

void read_dofs(const json& j, SceneHeader& h, std::string_view where) {
  h.nq = static_cast<uint32_t>(as_int(required(j, "nq", where), "nq", 0, kMaxDofs, where));
  h.nv = static_cast<uint32_t>(as_int(required(j, "nv", where), "nv", 0, kMaxDofs, where));
  if ((h.nq == 0) != (h.nv == 0))
    fail(std::string(where), "nq " + std::to_string(h.nq) + " and nv " + std::to_string(h.nv) +
                                 ": both or neither must be 0");
  if (const json* q = optional(j, "qpos_names")) h.qpos_names = as_strings(*q, "qpos_names", where);
  if (const json* v = optional(j, "qvel_names")) h.qvel_names = as_strings(*v, "qvel_names", where);
  if (!h.qpos_names.empty() && h.qpos_names.size() != h.nq)
    fail(std::string(where), "qpos_names: " + std::to_string(h.qpos_names.size()) +
                                 " names, nq is " + std::to_string(h.nq));
  if (!h.qvel_names.empty() && h.qvel_names.size() != h.nv)
    fail(std::string(where), "qvel_names: " + std::to_string(h.qvel_names.size()) +
                                 " names, nv is " + std::to_string(h.nv));
}

json frame_arrays_json(const std::vector<FrameArray>& arrays) {
  json out = json::array();
  for (const FrameArray& a : arrays) out.push_back({{"name", a.name}, {"shape", a.shape}});
  return out;
}

// Names like extra arrays ("retarget_error_m"), shapes of at most 8 dimensions of 1..1024 values
// and at most 65536 floats per person and frame.
std::vector<FrameArray> frame_arrays_from_json(const json& j, std::string_view where) {
  if (!j.is_array() || j.size() > 64) fail(std::string(where), "key 'frame_arrays': expected a list of at most 64 arrays");
  std::vector<FrameArray> out;
  for (const json& entry : j) {
    FrameArray a;
    a.name = as_string(required(entry, "name", where), "name", 64, where);
    const json& shape = required(entry, "shape", where);
    if (a.name.empty() || !shape.is_array() || shape.size() > 8)
      fail(std::string(where), "key 'frame_arrays': expected {\"name\", \"shape\": up to 8 sizes}");
    for (const json& d : shape) a.shape.push_back(as_int(d, "shape", 1, 1024, where));
    if (a.floats() > 65536) fail(std::string(where), "frame array '" + a.name + "' is too large");
    out.push_back(std::move(a));
  }
  return out;
}

SceneStatus scene_status_from_json(const json& j, std::string_view where) {
  SceneStatus s;
  s.scene = as_string(required(j, "scene", where), "scene", kMaxSceneIdLength, where);
  check_scene_id(s.scene, where);
  s.state = as_string(required(j, "state", where), "state", 64, where);
  s.frame = as_int(required(j, "frame", where), "frame", 0, kMaxFrames, where);
  s.num_frames = as_int(required(j, "num_frames", where), "num_frames", 1, kMaxFrames, where);
  s.rate = as_double(required(j, "rate", where), "rate", 0.0, 100.0, true, where);
  s.loop = as_bool(required(j, "loop", where), "loop", where);
  s.paced = as_bool(required(j, "paced", where), "paced", where);
  s.next_sequence = as_uint64(required(j, "next_sequence", where), "next_sequence", where);
  return s;
}

}  // namespace

SceneHeader scene_header(const Scene& scene, std::string_view id, const SceneTrajectories* tr,
                         std::string_view where) {
  check_scene_id(id, where);
  SceneHeader h;
  h.scene = std::string(id);
  h.num_people = scene.num_people();
  h.num_frames = scene.num_frames();
  h.fps = scene.fps();
  h.nq = tr ? tr->nq : 0;
  h.nv = tr ? tr->nv : 0;
  h.qpos_names = meta_names(scene, "qpos_names", h.nq, where);
  h.qvel_names = meta_names(scene, "qvel_names", h.nv, where);
  h.texts = scene.texts;
  h.seed = scene.seed;
  h.model = scene.model;
  h.source = scene.source;
  if (const json* recipes = optional(scene.extra_meta, "humanoid_recipes"))
    h.humanoid_recipes = *recipes;
  for (const auto& [key, value] : scene.extra_meta.items())
    if (key != "qpos_names" && key != "qvel_names" && key != "humanoid_recipes")
      h.extra_meta[key] = value;
  if (tr) {
    h.frame_arrays = tr->arrays;
    h.not_streamed = tr->not_streamed;
  }
  return h;
}

json scene_header_json(const SceneHeader& h) {
  return json{{"protocol", h.protocol},
              {"scene", h.scene},
              {"num_people", h.num_people},
              {"num_frames", h.num_frames},
              {"fps", h.fps},
              {"joint_names", kJointNames},
              {"parents", kParents},
              {"nq", h.nq},
              {"nv", h.nv},
              {"qpos_names", names_or_null(h.qpos_names)},
              {"qvel_names", names_or_null(h.qvel_names)},
              {"texts", h.texts},
              {"seed", h.seed ? json(*h.seed) : json(nullptr)},
              {"model", h.model.empty() ? json(nullptr) : json(h.model)},
              {"source", h.source},
              {"humanoid_recipes", h.humanoid_recipes},
              {"extra_meta", h.extra_meta},
              {"frame_arrays", frame_arrays_json(h.frame_arrays)},
              {"not_streamed", h.not_streamed}};
}

std::string scene_header_text(const SceneHeader& header) {
  return dump_compact(scene_header_json(header));
}

SceneHeader scene_header_from_json(const json& j, std::string_view where) {
  const std::string w = at(where, "scene header");
  check_protocol(j, w);
  SceneHeader h;
  h.scene = as_string(required(j, "scene", w), "scene", kMaxSceneIdLength, w);
  check_scene_id(h.scene, w);
  h.num_people =
      static_cast<int>(as_int(required(j, "num_people", w), "num_people", 1, kMaxPeople, w));
  h.num_frames = as_int(required(j, "num_frames", w), "num_frames", 1, kMaxFrames, w);
  h.fps = as_double(required(j, "fps", w), "fps", 0.0, kMaxFps, true, w);
  check_skeleton(j, w);
  read_dofs(j, h, w);
  if (const json* t = optional(j, "texts")) h.texts = as_strings(*t, "texts", w);
  if (const json* s = optional(j, "seed")) h.seed = as_uint64(*s, "seed", w);
  if (const json* m = optional(j, "model")) h.model = as_string(*m, "model", 4096, w);
  if (const json* s = optional(j, "source")) {
    if (!s->is_object()) fail(w, "key 'source': expected an object");
    h.source = *s;
  }
  if (const json* r = optional(j, "humanoid_recipes")) {
    if (!r->is_array() || static_cast<int>(r->size()) != h.num_people)
      fail(w, "key 'humanoid_recipes': expected one recipe per person");
    h.humanoid_recipes = *r;
  }
  if (const json* m = optional(j, "extra_meta")) {
    if (!m->is_object()) fail(w, "key 'extra_meta': expected an object");
    h.extra_meta = *m;
  }
  if (const json* a = optional(j, "frame_arrays")) h.frame_arrays = frame_arrays_from_json(*a, w);
  if (const json* n = optional(j, "not_streamed")) h.not_streamed = as_strings(*n, "not_streamed", w);
  return h;
}

SceneHeader parse_scene_header(std::string_view text, std::string_view where) {
  return scene_header_from_json(parse_json_text(text, at(where, "scene header"), kMaxDataDepth),
                                where);
}

std::string end_message_text(const EndMessage& e) {
  return dump_compact(json{{"protocol", e.protocol},
                           {"scene", e.scene},
                           {"frames_sent", e.frames_sent},
                           {"last_sequence", e.last_sequence ? json(*e.last_sequence) : json()},
                           {"reason", e.reason}});
}

EndMessage parse_end_message(std::string_view text, std::string_view where) {
  const std::string w = at(where, "end message");
  const json j = parse_json_text(text, w, kMaxDataDepth);
  check_protocol(j, w);
  EndMessage e;
  e.scene = as_string(required(j, "scene", w), "scene", kMaxSceneIdLength, w);
  check_scene_id(e.scene, w);
  e.frames_sent = as_uint64(required(j, "frames_sent", w), "frames_sent", w);
  if (const json* s = optional(j, "last_sequence"))
    e.last_sequence = as_uint64(*s, "last_sequence", w);
  e.reason = as_string(required(j, "reason", w), "reason", 64, w);
  return e;
}

json status_json(const StatusMessage& s) {
  json scenes = json::array();
  for (const SceneStatus& c : s.scenes)
    scenes.push_back({{"scene", c.scene},
                      {"state", c.state},
                      {"frame", c.frame},
                      {"num_frames", c.num_frames},
                      {"rate", c.rate},
                      {"loop", c.loop},
                      {"paced", c.paced},
                      {"next_sequence", c.next_sequence}});
  return json{{"protocol", s.protocol},
              {"time_s", s.time_s},
              {"uptime_s", s.uptime_s},
              {"dropped_messages", s.dropped_messages},
              {"scenes", std::move(scenes)}};
}

std::string status_message_text(const StatusMessage& status) {
  return dump_compact(status_json(status));
}

StatusMessage status_from_json(const json& j, std::string_view where) {
  const std::string w = at(where, "status");
  check_protocol(j, w);
  StatusMessage s;
  s.time_s = as_double(required(j, "time_s", w), "time_s", 0.0, 1e12, false, w);
  s.uptime_s = as_double(required(j, "uptime_s", w), "uptime_s", 0.0, 1e12, false, w);
  s.dropped_messages = as_uint64(required(j, "dropped_messages", w), "dropped_messages", w);
  const json& scenes = required(j, "scenes", w);
  if (!scenes.is_array()) fail(w, "key 'scenes': expected an array");
  for (const json& c : scenes) s.scenes.push_back(scene_status_from_json(c, w));
  return s;
}

StatusMessage parse_status_message(std::string_view text, std::string_view where) {
  return status_from_json(parse_json_text(text, at(where, "status"), kMaxDataDepth), where);
}

}  // namespace umf::bridge
