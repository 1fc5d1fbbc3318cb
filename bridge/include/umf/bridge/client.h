// The client side of the bridge (docs/PROTOCOL.md): a control client that sends JSON requests
// and waits for their replies, and a subscriber that receives and decodes the data stream.
//
//   umf::bridge::ControlClient control("tcp://127.0.0.1:5555");
//   umf::bridge::Subscriber sub("tcp://127.0.0.1:5556");
//   sub.subscribe_scene("pair");
//   const SceneHeader header = sub.wait_for_header("pair", 5s);  // also: the subscription is live
//   control.request({{"cmd", "play"}, {"scene", "pair"}});
//   StreamMessage m;
//   while (sub.receive(m, 1s))
//     if (m.kind == MessageKind::kFrame) use(m.frame);          // joints / qpos / qvel
//     else if (m.kind == MessageKind::kEnd) break;
//
// Neither class is thread-safe; use one per thread. Errors are umf::Error naming the endpoint.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>

#include "umf/bridge/control.h"
#include "umf/bridge/keys.h"
#include "umf/bridge/playback.h"
#include "umf/bridge/protocol.h"

namespace umf::bridge {

struct ClientOptions {
  std::optional<ClientCurveKeys> curve;          // CurveZMQ keys; nullopt: plain TCP
  std::chrono::milliseconds timeout{5000};       // control: how long to wait for a reply
  int receive_hwm = 100000;                      // subscriber: messages queued before dropping
};

// Requests over a DEALER socket (an empty delimiter part, then the JSON). After a timeout the
// socket is replaced, so a reply that arrives late can never be taken for the next one.
class ControlClient {
 public:
  explicit ControlClient(std::string endpoint, ClientOptions options = {});
  ~ControlClient();
  ControlClient(ControlClient&&) noexcept;
  ControlClient& operator=(ControlClient&&) noexcept;

  // Sends a request and returns the reply ({"ok": true, ...}). Throws Error("<endpoint>: <cmd>:
  // <the server's error>") for an error reply, Error("<endpoint>: no reply ...") on timeout.
  nlohmann::json request(const nlohmann::json& request);
  nlohmann::json request(const ControlRequest& request);

  // The header of a loaded scene (the `snapshot` command), checked.
  SceneHeader snapshot_header(std::string_view scene);

  // Sends raw bytes as the request and returns the reply text as received (for tests and
  // tools). Throws Error only on timeout.
  std::string request_text(std::string_view bytes);

  const std::string& endpoint() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

enum class MessageKind { kScene, kFrame, kEnd, kStatus };

// One received data message. The members that belong to other kinds keep their last values (the
// frame buffers keep their capacity, so a stream decodes without allocating).
struct StreamMessage {
  MessageKind kind = MessageKind::kStatus;
  std::string scene;          // the scene id; empty for status
  SceneHeader header;         // kScene
  DecodedFrame frame;         // kFrame
  uint64_t missed = 0;        // kFrame: messages of this scene lost just before this one
  EndMessage end;             // kEnd
  StatusMessage status;       // kStatus
  Clock::time_point received; // when receive() took it off the socket
};

// A SUB socket with exact-topic filtering (prefix matches of other scenes are dropped), decoding,
// per-scene gap counting by sequence number and the last header of each scene. Frames are checked
// against the scene's header when one was received.
class Subscriber {
 public:
  explicit Subscriber(std::string endpoint, ClientOptions options = {});
  ~Subscriber();
  Subscriber(Subscriber&&) noexcept;
  Subscriber& operator=(Subscriber&&) noexcept;

  void subscribe_scene(std::string_view id);  // its header, frames and end messages
  void subscribe_all_scenes();                // every scene's
  void subscribe_status();                    // heartbeats

  // Waits up to `timeout` for the next subscribed message; false when none came. Throws
  // Error("<endpoint> <topic>: ...") for a malformed message.
  bool receive(StreamMessage& out, std::chrono::milliseconds timeout);

  // Receives until the header of scene `id` arrives (the server sends it to every new
  // subscription, so its arrival also shows the subscription has reached the server); messages
  // received meanwhile are dropped. Throws Error when none comes within `timeout`.
  SceneHeader wait_for_header(std::string_view id, std::chrono::milliseconds timeout);

  // The last header received for a scene, or nullptr.
  const SceneHeader* header_of(std::string_view id) const;
  // Frame messages of a scene lost so far (sequence gaps; restarts when the scene is reloaded).
  uint64_t missed_messages(std::string_view id) const;
  uint64_t frames_received(std::string_view id) const;

  const std::string& endpoint() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Person n's joint j of a decoded frame (world frame W, metres).
inline Eigen::Vector3f frame_joint(const DecodedFrame& frame, int n, int j) {
  const float* p = &frame.joints[(static_cast<size_t>(n) * kNumJoints + j) * 3];
  return {p[0], p[1], p[2]};
}
// Person n's qpos / qvel (nq / nv values; the header's qpos_names / qvel_names say which).
inline const float* frame_qpos(const DecodedFrame& frame, int n) {
  return frame.qpos.data() + static_cast<size_t>(n) * frame.header.nq;
}
inline const float* frame_qvel(const DecodedFrame& frame, int n) {
  return frame.qvel.data() + static_cast<size_t>(n) * frame.header.nv;
}

}  // namespace umf::bridge
