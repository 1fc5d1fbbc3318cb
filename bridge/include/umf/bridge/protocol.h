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
inline constexpr uint32_t kMaxDofs = 1024;    // sanity bound on nq and nv

struct FrameHeader {
  uint16_t version = kProtocolVersion;
  uint16_t flags = 0;        // kFrameHasQpos or 0; other bits reserved (0)
  uint64_t sequence = 0;     // per scene stream, +1 per frame message (gaps = lost messages)
  uint64_t frame_index = 0;  // frame of the scene, 0 .. T-1
  double time_s = 0.0;       // frame_index / fps: the frame's time in the scene, seconds
  uint32_t num_people = 0;   // N
  uint32_t num_joints = kNumJoints;
  uint32_t nq = 0;  // per-person qpos size (70 for umf's humanoid), 0 without
  uint32_t nv = 0;  // per-person qvel size (69), 0 without

  bool has_qpos() const { return (flags & kFrameHasQpos) != 0; }
  // Floats in the payload: N * (22 * 3 + nq + nv).
  size_t payload_floats() const;
  size_t payload_bytes() const { return payload_floats() * sizeof(float); }
};

// The 48 header bytes (layout in docs/PROTOCOL.md: '<4sHHQQdIIII' in Python's struct).
std::array<uint8_t, kFrameHeaderBytes> encode_frame_header(const FrameHeader& header);

// Parses and checks a header: size, magic, version, reserved flags, joint count, people in
// 1..kMaxPeople, nq / nv zero exactly when the flag is clear, frame index and time in range.
FrameHeader decode_frame_header(std::span<const uint8_t> bytes, std::string_view where);

// qpos (N, T, nq) and qvel (N, T, nv) of a retargeted scene as float32, C order: converted once
// from the scene's extra arrays so that encoding a frame only copies.
struct SceneTrajectories {
  int num_people = 0;      // N
  int64_t num_frames = 0;  // T
  uint32_t nq = 0;
  uint32_t nv = 0;
  std::vector<float> qpos;  // (N, T, nq)
  std::vector<float> qvel;  // (N, T, nv)
};

// The scene's extra arrays "qpos" (N, T, nq) and "qvel" (N, T, nv), or nullopt when it has
// neither. Throws Error("<where>: ...") when only one is there or the shapes do not fit.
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
