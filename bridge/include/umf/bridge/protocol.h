// The bridge's wire protocol, version 1 (docs/PROTOCOL.md is the language-neutral description;
// this header and that document must agree byte for byte, and tests pin the layout).
//
// Data messages go out on a PUB socket as three parts [topic][header][payload]:
//   umf.scene.<id>  header: UTF-8 JSON (SceneHeader)             payload: empty
//   umf.frame.<id>  header: 48 bytes, little-endian (FrameHeader) payload: float32 LE values
//   umf.end.<id>    header: UTF-8 JSON (EndMessage)              payload: empty
//   umf.status      header: UTF-8 JSON (StatusMessage)           payload: empty
// Topics carry no terminator: ZeroMQ matches subscriptions by prefix, so a subscription to
// "umf.frame.s1" also delivers "umf.frame.s10"; receivers compare the whole topic (topic_scene_id).
//
// Frame payload (N = people, J = 22 joints, nq / nv = 0 unless flag kFrameHasQpos):
//   joints (N, J, 3)  positions in the world frame W (Z-up, X forward, Y left), metres
//   qpos   (N, nq)    each person's humanoid coordinates (retarget/hinges.h order)
//   qvel   (N, nv)    their velocities
//   then, with flag kFrameHasArrays, the scene's further per-frame arrays (the scene header's
//   frame_arrays, e.g. retarget_error_m): for each, N x prod(shape) float32 values.
//
// Decoders throw umf::Error("<where>: <what>") for anything malformed; encoders assert their
// inputs (they come from validated scenes).
#pragma once

#include <array>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "umf/motion/motion.h"

namespace umf::bridge {

inline constexpr int kProtocolVersion = 1;

// Topics: prefix + scene id for per-scene streams.
inline constexpr std::string_view kSceneTopicPrefix = "umf.scene.";
inline constexpr std::string_view kFrameTopicPrefix = "umf.frame.";
inline constexpr std::string_view kEndTopicPrefix = "umf.end.";
inline constexpr std::string_view kStatusTopic = "umf.status";

// Scene ids become topic suffixes: 1..64 characters of [A-Za-z0-9_-].
inline constexpr size_t kMaxSceneIdLength = 64;
bool valid_scene_id(std::string_view id);
// Throws Error("<where>: ...") naming the bad id.
void check_scene_id(std::string_view id, std::string_view where);

std::string scene_topic(std::string_view id);  // "umf.scene.<id>"
std::string frame_topic(std::string_view id);  // "umf.frame.<id>"
std::string end_topic(std::string_view id);    // "umf.end.<id>"

// The scene id of a per-scene topic with the given prefix, or nullopt when the topic is not
// prefix + a valid id (so "umf.frame.s10" is not a frame topic of scene "s1").
std::optional<std::string> topic_scene_id(std::string_view topic, std::string_view prefix);

// ---- frame messages -------------------------------------------------------------------------

inline constexpr std::array<char, 4> kFrameMagic = {'U', 'M', 'F', 'F'};
inline constexpr size_t kFrameHeaderBytes = 48;
inline constexpr uint16_t kFrameHasQpos = 1;  // flag bit 0: qpos and qvel follow the joints
inline constexpr uint16_t kFrameHasArrays = 2;  // flag bit 1: frame arrays follow (see above)
inline constexpr uint32_t kMaxDofs = 1024;    // sanity bound on nq and nv

struct FrameHeader {
  uint16_t version = kProtocolVersion;
  uint16_t flags = 0;        // kFrameHasQpos | kFrameHasArrays; other bits reserved (0)
  uint64_t sequence = 0;     // per scene stream, +1 per frame message (gaps = lost messages)
  uint64_t frame_index = 0;  // frame of the scene, 0 .. T-1
  double time_s = 0.0;       // frame_index / fps: the frame's time in the scene, seconds
  uint32_t num_people = 0;   // N
  uint32_t num_joints = kNumJoints;
  uint32_t nq = 0;  // per-person qpos size (70 for umf's humanoid), 0 without
  uint32_t nv = 0;  // per-person qvel size (69), 0 without

  bool has_qpos() const { return (flags & kFrameHasQpos) != 0; }
  bool has_arrays() const { return (flags & kFrameHasArrays) != 0; }
  // Floats of joints, qpos and qvel: N * (22 * 3 + nq + nv) (frame arrays come on top).
  size_t payload_floats() const;
  size_t payload_bytes() const { return payload_floats() * sizeof(float); }
};

// The 48 header bytes (layout in docs/PROTOCOL.md: '<4sHHQQdIIII' in Python's struct).
std::array<uint8_t, kFrameHeaderBytes> encode_frame_header(const FrameHeader& header);

// Parses and checks a header: size, magic, version, reserved flags, joint count, people in
// 1..kMaxPeople, nq / nv zero exactly when the flag is clear, frame index and time in range.
FrameHeader decode_frame_header(std::span<const uint8_t> bytes, std::string_view where);

// A further per-frame array of a scene: extra array `name` of shape (N, T, shape...), float32.
struct FrameArray {
  std::string name;
  std::vector<int64_t> shape;  // per person and frame; empty: one value
  size_t floats() const;       // prod(shape)
  bool operator==(const FrameArray&) const = default;
};

// What a scene streams besides its joints, as float32 in C order, converted once from the
// scene's extra arrays so that encoding a frame only copies: qpos (N, T, nq) and qvel (N, T, nv)
// of a retargeted scene, and every other float32 extra array of shape (N, T, ...) (a
// retargeted scene's retarget_error_m (N, T, 22)).
struct SceneTrajectories {
  int num_people = 0;      // N
  int64_t num_frames = 0;  // T
  uint32_t nq = 0;         // 0: no qpos / qvel
  uint32_t nv = 0;
  std::vector<float> qpos;  // (N, T, nq)
  std::vector<float> qvel;  // (N, T, nv)
  std::vector<FrameArray> arrays;
  std::vector<std::vector<float>> array_values;  // per array: (N, T, prod(shape))
  std::vector<std::string> not_streamed;  // extra arrays of another shape or dtype (named in
                                          // the header, absent from recordings)
  size_t array_floats() const;  // per person and frame, all arrays
};

// The scene's streamed extra arrays, or nullopt when it has none (joints only). Throws
// Error("<where>: ...") when only one of qpos / qvel is there or their shapes do not fit.
std::optional<SceneTrajectories> scene_trajectories(const Scene& scene, std::string_view where);

// One encoded frame message: header and payload parts. Reused between frames, the payload
// buffer keeps its capacity, so a stream encodes without heap allocation after the first frame.
struct EncodedFrame {
  std::array<uint8_t, kFrameHeaderBytes> header{};
  std::vector<uint8_t> payload;  // float32 LE values, FrameHeader::payload_bytes()
};

// Encodes frame t of a scene (with its qpos / qvel when trajectories is not null) into out.
void encode_frame(const Scene& scene, const SceneTrajectories* trajectories, int64_t t,
                  uint64_t sequence, double time_s, EncodedFrame& out);
EncodedFrame encode_frame(const Scene& scene, const SceneTrajectories* trajectories, int64_t t,
                          uint64_t sequence, double time_s);

struct DecodedFrame {
  FrameHeader header;
  std::vector<float> joints;  // (N, 22, 3) metres, world frame W
  std::vector<float> qpos;    // (N, nq), empty without
  std::vector<float> qvel;    // (N, nv), empty without
  std::vector<float> arrays;  // the frame arrays: for each, (N, prod(shape)); empty without
};

// Decodes a frame message into out (its vectors keep their capacity); checks the header, that
// the payload has exactly the size the header announces, and that every value is finite.
void decode_frame(std::span<const uint8_t> header, std::span<const uint8_t> payload,
                  std::string_view where, DecodedFrame& out);
DecodedFrame decode_frame(std::span<const uint8_t> header, std::span<const uint8_t> payload,
                          std::string_view where);

// ---- JSON messages --------------------------------------------------------------------------

// The umf.scene.<id> message: everything a receiver needs to interpret the frames.
struct SceneHeader {
  int protocol = kProtocolVersion;
  std::string scene;       // id
  int num_people = 0;      // N
  int64_t num_frames = 0;  // T
  double fps = 0.0;        // frames per second
  uint32_t nq = 0;         // 0 when not retargeted
  uint32_t nv = 0;
  std::vector<std::string> qpos_names;  // nq names, the same for every person; empty = unknown
  std::vector<std::string> qvel_names;  // nv names
  std::vector<std::string> texts;
  std::optional<uint64_t> seed;
  std::string model;  // "" = none (null on the wire)
  nlohmann::json source = nlohmann::json::object();
  nlohmann::json humanoid_recipes;  // N recipes (retarget/ik.h) or null
  // The rest of the scene file, so that a recording can rebuild it: its further meta.json keys
  // and the names and per-frame shapes of the arrays streamed after qpos / qvel.
  nlohmann::json extra_meta = nlohmann::json::object();
  std::vector<FrameArray> frame_arrays;
  std::vector<std::string> not_streamed;
};

// The header of a scene (with its qpos / qvel sizes from the trajectories, or none) and its
// JSON text. Names and recipes come from the scene's extra_meta ("qpos_names", "qvel_names",
// "humanoid_recipes", as `umf retarget` writes them); throws Error when they do not fit.
SceneHeader scene_header(const Scene& scene, std::string_view id,
                         const SceneTrajectories* trajectories, std::string_view where);
nlohmann::json scene_header_json(const SceneHeader& header);
std::string scene_header_text(const SceneHeader& header);  // compact UTF-8 JSON
// Parses and checks a scene message (unknown keys are ignored: later minor additions).
SceneHeader parse_scene_header(std::string_view json_text, std::string_view where);
SceneHeader scene_header_from_json(const nlohmann::json& json, std::string_view where);

// The umf.end.<id> message: a playback finished (reached its last frame) or was stopped.
struct EndMessage {
  int protocol = kProtocolVersion;
  std::string scene;
  uint64_t frames_sent = 0;               // frame messages of this playback
  std::optional<uint64_t> last_sequence;  // sequence of the last one; nullopt when none was sent
  std::string reason = "finished";        // "finished" or "stopped"
};
std::string end_message_text(const EndMessage& end);
EndMessage parse_end_message(std::string_view json_text, std::string_view where);

// One scene's line of a status heartbeat.
struct SceneStatus {
  std::string scene;
  std::string state;       // "loaded", "playing", "paused" or "finished"
  int64_t frame = 0;       // the frame sent next
  int64_t num_frames = 0;  // T
  double rate = 1.0;       // playback rate multiplier
  bool loop = false;
  bool paced = true;  // false: as fast as possible
  uint64_t next_sequence = 0;
};

// The umf.status heartbeat (and the body of the `status` reply).
struct StatusMessage {
  int protocol = kProtocolVersion;
  double time_s = 0.0;            // server clock: seconds since the Unix epoch
  double uptime_s = 0.0;          // seconds since the server started
  uint64_t dropped_messages = 0;  // data messages the PUB socket could not queue
  std::vector<SceneStatus> scenes;
};
nlohmann::json status_json(const StatusMessage& status);
std::string status_message_text(const StatusMessage& status);
StatusMessage parse_status_message(std::string_view json_text, std::string_view where);
StatusMessage status_from_json(const nlohmann::json& json, std::string_view where);

}  // namespace umf::bridge
