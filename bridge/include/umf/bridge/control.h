// Control requests and replies (JSON over ROUTER; docs/PROTOCOL.md, "Control").
//
// A request is one UTF-8 JSON object whose key "cmd" names the command; every reply is one
// object {"ok": true, ...} or {"ok": false, "error": "<one line>"}. Parsing never throws: a
// malformed request (too large, not UTF-8, not JSON, nested deeper than 8 levels, not an
// object, missing or unknown cmd, a missing or wrongly typed key, a value out of range, a bad
// scene id, or any key the command does not define) gives an error string to send back.
// Unknown keys are rejected rather than ignored so that a typo ("rat": 2) cannot silently play
// at the default rate. The optional keys "protocol" (must be 1) and "request_id" (a string of at
// most 64 bytes or an integer, echoed in the reply) are allowed on every command.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>

namespace umf::bridge {

inline constexpr size_t kMaxControlBytes = 65536;  // default bound on a request
inline constexpr double kMaxRate = 100.0;          // playback rate limit: 0 < rate <= 100
inline constexpr size_t kMaxPathBytes = 4096;
inline constexpr size_t kMaxTextBytes = 4096;
inline constexpr double kMaxGenerateDurationS = 600.0;

// What a server without a text-to-motion model answers to `generate`.
inline constexpr std::string_view kGeneratorUnavailable =
    "generate: this server has no text-to-motion model (start umf serve with a model, or load a "
    "scene file instead)";

enum class Command {
  kLoad,
  kGenerate,
  kPlay,
  kPause,
  kResume,
  kSeek,
  kStop,
  kStatus,
  kList,
  kSnapshot
};

// "load", "generate", ...
std::string_view command_name(Command cmd);

// One request; the fields a command does not use keep their defaults.
struct ControlRequest {
  Command cmd = Command::kStatus;
  std::string scene;                 // play, pause, resume, seek, stop, snapshot; optional
                                     // for load and generate (the id to give the new scene)
  std::string path;                  // load: a scene file (.npz) on the server's machine
  std::string text;                  // generate: the prompt
  std::optional<int> people;         // generate: 1..64, nullopt = the model decides
  std::optional<uint64_t> seed;      // generate
  std::optional<double> duration_s;  // generate: (0, 600] seconds, nullopt = the model's
  double rate = 1.0;                 // play: playback rate multiplier, (0, 100]
  bool loop = false;                 // play: start again after the last frame
  bool paced = true;                 // play: false = as fast as possible
  int64_t frame = 0;                 // play: "from" (first frame); seek: "frame"
  nlohmann::json request_id;         // null, or the client's token echoed in the reply

  bool operator==(const ControlRequest&) const = default;
};

struct ParsedControl {
  std::optional<ControlRequest> request;  // set when the request is valid
  std::string error;                      // otherwise: one line for error_reply
  nlohmann::json request_id;              // echoed even for invalid requests when readable
};

// Parses a request of at most max_bytes bytes. Scene ids and frame numbers are checked for
// form and range here; whether the scene exists and the frame is < T is the server's check.
ParsedControl parse_control_request(std::string_view bytes,
                                    size_t max_bytes = kMaxControlBytes) noexcept;

// The request as compact JSON (what a client sends); parse_control_request reads it back equal.
std::string control_request_text(const ControlRequest& request);

// Replies as compact UTF-8 JSON. ok_reply merges `fields` (an object) after "ok": true; both add
// "request_id" when it is not null. Never throw (invalid UTF-8 in strings is replaced).
std::string ok_reply(const nlohmann::json& fields = nlohmann::json::object(),
                     const nlohmann::json& request_id = nullptr) noexcept;
std::string error_reply(std::string_view message,
                        const nlohmann::json& request_id = nullptr) noexcept;

// A client's view of a reply: the object when "ok" is true; throws Error("<where>: <error>")
// when it is false and Error("<where>: ...") when the reply is malformed.
nlohmann::json parse_reply(std::string_view bytes, std::string_view where);

}  // namespace umf::bridge
