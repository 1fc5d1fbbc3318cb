// Control requests and replies (control.h).
#include "umf/bridge/control.h"

#include <algorithm>
#include <array>
#include <span>

#include "json_fields.h"
#include "umf/bridge/protocol.h"
#include "umf/motion/error.h"

namespace umf::bridge {
namespace {

using nlohmann::json;
using namespace detail;

// Requests are flat objects; the only nesting is none at all, so a small bound costs nothing.
constexpr int kMaxRequestDepth = 8;
constexpr size_t kMaxRequestIdBytes = 64;

constexpr std::array<std::pair<Command, std::string_view>, 10> kCommandNames = {{
    {Command::kLoad, "load"},
    {Command::kGenerate, "generate"},
    {Command::kPlay, "play"},
    {Command::kPause, "pause"},
    {Command::kResume, "resume"},
    {Command::kSeek, "seek"},
    {Command::kStop, "stop"},
    {Command::kStatus, "status"},
    {Command::kList, "list"},
    {Command::kSnapshot, "snapshot"},
}};

// The keys each command defines besides cmd, protocol and request_id.
constexpr const char* kLoadKeys[] = {"path", "scene"};
constexpr const char* kGenerateKeys[] = {"text", "people", "seed", "duration_s", "scene"};
constexpr const char* kPlayKeys[] = {"scene", "rate", "loop", "paced", "from"};
constexpr const char* kSeekKeys[] = {"scene", "frame"};
constexpr const char* kSceneKeys[] = {"scene"};

using Keys = std::span<const char* const>;

Keys command_keys(Command cmd) {
  switch (cmd) {
    case Command::kLoad:
      return kLoadKeys;
    case Command::kGenerate:
      return kGenerateKeys;
    case Command::kPlay:
      return kPlayKeys;
    case Command::kSeek:
      return kSeekKeys;
    case Command::kPause:
    case Command::kResume:
    case Command::kStop:
    case Command::kSnapshot:
      return kSceneKeys;
    case Command::kStatus:
    case Command::kList:
      return {};
  }
  return {};
}

Command command_of(const json& j) {
  const json& cmd = required(j, "cmd", "request");
  if (!cmd.is_string())
    fail("request", "key 'cmd': expected a string, got " + std::string(cmd.type_name()));
  for (const auto& [c, name] : kCommandNames)
    if (cmd.get_ref<const std::string&>() == name) return c;
  // The name may be anything the client sent: say how long it was, not what it held.
  fail("request", "unknown cmd of " + std::to_string(cmd.get_ref<const std::string&>().size()) +
                      " bytes; expected load, generate, play, pause, resume, seek, stop, "
                      "status, list or snapshot");
}

std::string key_list(Keys keys) {
  std::string list = "cmd, protocol, request_id";
  for (const char* k : keys) list.append(", ").append(k);
  return list;
}

void check_keys(const json& j, Command cmd, const std::string& where) {
  const auto keys = command_keys(cmd);
  for (const auto& [key, value] : j.items()) {
    if (key == "cmd" || key == "protocol" || key == "request_id") continue;
    const bool known =
        std::any_of(keys.begin(), keys.end(), [&](const char* k) { return key == k; });
    if (known) continue;
    // Show the key when it is short and plain; it may be anything the client sent.
    const std::string shown =
        valid_scene_id(key) ? "'" + key + "'" : "of " + std::to_string(key.size()) + " bytes";
    fail(where, "unknown key " + shown + " (keys: " + key_list(keys) + ")");
  }
  if (const json* p = optional(j, "protocol"))
    if (as_int(*p, "protocol", 0, 65535, where) != kProtocolVersion)
      fail(where, "key 'protocol': this server speaks protocol 1");
}

std::string scene_id(const json& v, const std::string& where) {
  const std::string id = as_string(v, "scene", 4 * kMaxSceneIdLength, where);
  check_scene_id(id, where + ": key 'scene'");
  return id;
}

void read_load(const json& j, ControlRequest& r, const std::string& w) {
  r.path = as_string(required(j, "path", w), "path", kMaxPathBytes, w);
  if (r.path.empty()) fail(w, "key 'path': empty");
  if (const json* s = optional(j, "scene")) r.scene = scene_id(*s, w);
}

void read_generate(const json& j, ControlRequest& r, const std::string& w) {
  r.text = as_string(required(j, "text", w), "text", kMaxTextBytes, w);
  if (r.text.empty()) fail(w, "key 'text': empty");
  if (const json* p = optional(j, "people"))
    r.people = static_cast<int>(as_int(*p, "people", 1, kMaxPeople, w));
  if (const json* s = optional(j, "seed")) r.seed = as_uint64(*s, "seed", w);
  if (const json* d = optional(j, "duration_s"))
    r.duration_s = as_double(*d, "duration_s", 0.0, kMaxGenerateDurationS, true, w);
  if (const json* s = optional(j, "scene")) r.scene = scene_id(*s, w);
}

void read_play(const json& j, ControlRequest& r, const std::string& w) {
  r.scene = scene_id(required(j, "scene", w), w);
  if (const json* v = optional(j, "rate")) r.rate = as_double(*v, "rate", 0.0, kMaxRate, true, w);
  if (const json* v = optional(j, "loop")) r.loop = as_bool(*v, "loop", w);
  if (const json* v = optional(j, "paced")) r.paced = as_bool(*v, "paced", w);
  if (const json* v = optional(j, "from")) r.frame = as_int(*v, "from", 0, kMaxFrames - 1, w);
}

ControlRequest read_request(const json& j, Command cmd) {
  const std::string w(command_name(cmd));
  check_keys(j, cmd, w);
  ControlRequest r;
  r.cmd = cmd;
  switch (cmd) {
    case Command::kLoad:
      read_load(j, r, w);
      break;
    case Command::kGenerate:
      read_generate(j, r, w);
      break;
    case Command::kPlay:
      read_play(j, r, w);
      break;
    case Command::kSeek:
      r.scene = scene_id(required(j, "scene", w), w);
      r.frame = as_int(required(j, "frame", w), "frame", 0, kMaxFrames - 1, w);
      break;
    case Command::kPause:
    case Command::kResume:
    case Command::kStop:
    case Command::kSnapshot:
      r.scene = scene_id(required(j, "scene", w), w);
      break;
    case Command::kStatus:
    case Command::kList:
      break;
  }
  return r;
}

// The request_id when it is well-formed (a short string or an integer), else null.
json readable_request_id(const json& j) {
  if (!j.is_object()) return nullptr;
  const auto it = j.find("request_id");
  if (it == j.end()) return nullptr;
  if (it->is_number_integer()) return *it;
  if (it->is_string() && it->get_ref<const std::string&>().size() <= kMaxRequestIdBytes) return *it;
  return nullptr;
}

void check_request_id(const json& j) {
  const auto it = j.find("request_id");
  if (it != j.end() && readable_request_id(j).is_null())
    fail("request", "key 'request_id': expected an integer or a string of at most 64 bytes");
}

}  // namespace

std::string_view command_name(Command cmd) {
  for (const auto& [c, name] : kCommandNames)
    if (c == cmd) return name;
  return "?";
}

ParsedControl parse_control_request(std::string_view bytes, size_t max_bytes) noexcept {
  ParsedControl out;
  try {
    if (bytes.size() > max_bytes)
      fail("request", std::to_string(bytes.size()) + " bytes, over the " +
                          std::to_string(max_bytes) + "-byte limit");
    const json j = parse_json_text(bytes, "request", kMaxRequestDepth);
    if (!j.is_object())
      fail("request", std::string("expected a JSON object, got ") + j.type_name());
    out.request_id = readable_request_id(j);
    check_request_id(j);
    ControlRequest r = read_request(j, command_of(j));
    r.request_id = out.request_id;
    out.request = std::move(r);
  } catch (const std::exception& e) {
    // Error for bad input; anything else (bad_alloc) is reported the same way, never thrown.
    out.error = e.what();
  }
  return out;
}

std::string control_request_text(const ControlRequest& r) {
  json j{{"cmd", command_name(r.cmd)}};
  const auto keys = command_keys(r.cmd);
  const auto has = [&](std::string_view k) {
    return std::any_of(keys.begin(), keys.end(), [&](const char* key) { return k == key; });
  };
  if (has("scene") && !r.scene.empty()) j["scene"] = r.scene;
  if (has("path")) j["path"] = r.path;
  if (has("text")) j["text"] = r.text;
  if (has("people") && r.people) j["people"] = *r.people;
  if (has("seed") && r.seed) j["seed"] = *r.seed;
  if (has("duration_s") && r.duration_s) j["duration_s"] = *r.duration_s;
  if (has("rate")) j["rate"] = r.rate;
  if (has("loop")) j["loop"] = r.loop;
  if (has("paced")) j["paced"] = r.paced;
  if (has("from")) j["from"] = r.frame;
  if (has("frame")) j["frame"] = r.frame;
  if (!r.request_id.is_null()) j["request_id"] = r.request_id;
  return dump_compact(j);
}

std::string ok_reply(const json& fields, const json& request_id) noexcept {
  json j{{"ok", true}};
  if (fields.is_object()) {
    for (const auto& [key, value] : fields.items())
      if (key != "ok") j[key] = value;
  } else if (!fields.is_null()) {
    j["result"] = fields;
  }
  if (!request_id.is_null()) j["request_id"] = request_id;
  return dump_compact(j);
}

std::string error_reply(std::string_view message, const json& request_id) noexcept {
  // One line: a reply is read by people too, and newlines would split their log lines.
  std::string line(message);
  std::replace(line.begin(), line.end(), '\n', ' ');
  json j{{"ok", false}, {"error", line}};
  if (!request_id.is_null()) j["request_id"] = request_id;
  return dump_compact(j);
}

json parse_reply(std::string_view bytes, std::string_view where) {
  const std::string w = std::string(where) + ": reply";
  json j = parse_json_text(bytes, w, 64);
  const json& ok = required(j, "ok", w);
  if (!ok.is_boolean()) fail(w, "key 'ok': expected true or false");
  if (ok.get<bool>()) return j;
  const json* error = optional(j, "error");
  fail(std::string(where), "server: " + (error && error->is_string() ? error->get<std::string>()
                                                                     : std::string("error")));
}

}  // namespace umf::bridge
