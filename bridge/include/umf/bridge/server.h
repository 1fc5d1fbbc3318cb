// The bridge server (`umf serve`): plays loaded scenes to subscribers on an XPUB socket and
// answers control requests on a ROUTER socket (docs/PROTOCOL.md).
//
// One thread runs everything (run()): control requests, subscriptions, frames due, heartbeats
// and, with CurveZMQ, the ZAP handler. Frames are paced against absolute deadlines (playback.h):
// the loop polls its sockets until less than a millisecond is left, then sleeps and spins the
// last 100 us, so a frame leaves close to its deadline (docs/BENCHMARKS.md measures how close)
// while control stays responsive.
// As-fast playbacks send in bursts of kBurstFrames per scene between polls.
//
// Never blocking: data messages are sent with ZMQ_DONTWAIT; a subscriber whose queue is full
// (ZMQ_SNDHWM) loses messages (libzmq drops them for that subscriber alone and silently: the
// subscriber sees the gap in the sequence numbers), and a message the socket refuses outright is
// counted in `dropped_messages`.
//
// Late joiners: the XPUB socket (ZMQ_XPUB_VERBOSE) reports every subscription; the server
// answers each by publishing the header of every scene whose umf.scene.<id> topic it matches.
#pragma once

#include <atomic>
#include <chrono>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "umf/bridge/control.h"
#include "umf/bridge/keys.h"
#include "umf/bridge/playback.h"
#include "umf/bridge/protocol.h"
#include "umf/motion/motion.h"

namespace umf::bridge {

inline constexpr const char* kDefaultPubEndpoint = "tcp://127.0.0.1:5556";
inline constexpr const char* kDefaultCtlEndpoint = "tcp://127.0.0.1:5555";
inline constexpr int64_t kBurstFrames = 64;

struct ServerOptions {
  std::string pub_endpoint = kDefaultPubEndpoint;  // "tcp://127.0.0.1:*": an ephemeral port
  std::string ctl_endpoint = kDefaultCtlEndpoint;
  std::optional<ServerCurveKeys> curve;           // CurveZMQ on both sockets; nullopt: none
  size_t max_request_bytes = kMaxControlBytes;    // larger requests get an error reply
  int64_t max_message_bytes = 1 << 20;            // ZMQ_MAXMSGSIZE: larger ones cut the peer off
  int send_hwm = 10000;                           // ZMQ_SNDHWM of the data socket, per subscriber
  double heartbeat_s = 1.0;                       // umf.status period; 0: no heartbeats
  int linger_ms = 200;                            // how long shutdown waits for queued messages
  // The `generate` command's model: the scene for a request's text, people, seed and duration
  // (throws umf::Error on what it cannot make, which becomes the error reply). The bridge knows no
  // generator: the caller (umf serve) composes one. Empty: `generate` answers
  // kGeneratorUnavailable. It runs on the serving thread, so playbacks wait while it works.
  std::function<Scene(const ControlRequest&)> generate;
  // Called after each frame message is handed to the socket (benchmarks measure latency with it).
  std::function<void(std::string_view scene, uint64_t sequence, Clock::time_point deadline,
                     Clock::time_point sent)>
      on_frame_sent;
};

struct ServerCounters {
  uint64_t frames_sent = 0;        // frame messages handed to the data socket
  uint64_t dropped_messages = 0;   // data messages it refused
  uint64_t requests = 0;           // control requests answered
  uint64_t request_errors = 0;     // of which with an error reply
  uint64_t subscriptions = 0;      // subscriptions seen on the data socket
  uint64_t zap_accepted = 0, zap_rejected = 0;  // CurveZMQ handshakes
};

class Server {
 public:
  // Binds both sockets. Throws Error("serve: <endpoint>: ...") when an endpoint cannot be bound.
  explicit Server(ServerOptions options);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  // The endpoints as bound (an ephemeral "*" port resolved).
  const std::string& pub_endpoint() const;
  const std::string& ctl_endpoint() const;

  // Loads a scene under `id` ("" = from the file name) before or between runs, as the `load`
  // command does; returns the id. Throws Error naming the file or scene.
  std::string load_file(const std::filesystem::path& path, std::string id = "");
  std::string load_scene(Scene scene, std::string id);

  // The header a loaded scene is published with (nullptr when no such scene). Not thread-safe
  // while run() goes on.
  const SceneHeader* header_of(std::string_view id) const;

  // Serves until stop() is called (from any thread or a signal handler), then publishes
  // umf.end (reason "stopped") for every playback still running.
  void run();
  void stop() noexcept;  // async-signal-safe

  // Handles one control request (what run() does with each ROUTER message); public for tests.
  std::string handle_request(std::string_view bytes);

  ServerCounters counters() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// A scene id from a file name: the stem with characters outside [A-Za-z0-9_-] replaced by '_',
// at most 64 characters ("walk 01.npz" -> "walk_01").
std::string scene_id_from_path(const std::filesystem::path& path);

}  // namespace umf::bridge
