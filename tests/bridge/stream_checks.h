// Checks of a running bridge server that the in-process tests (server_test.cpp: a Server on a
// thread) and the cross-process tests (serve_process_test.cpp: a `umf serve` child) share.
// Each takes the server's endpoints and the id of a scene it has loaded.
#pragma once

#include <gtest/gtest.h>

#include <chrono>
#include <random>
#include <string>
#include <thread>
#include <vector>
#include <zmq.hpp>

#include "umf/bridge/client.h"
#include "umf/bridge/recorder.h"
#include "umf/motion/scene_io.h"

namespace umf::bridge::test_checks {

using namespace std::chrono_literals;
using nlohmann::json;

struct Endpoints {
  std::string pub, ctl;
  std::optional<ClientCurveKeys> curve;
};

inline ClientOptions client_options(const Endpoints& e,
                                    std::chrono::milliseconds timeout = 5000ms) {
  ClientOptions o;
  o.curve = e.curve;
  o.timeout = timeout;
  return o;
}

// A scene of N people and T frames at 30 fps with distinct float32 values and, with
// `retargeted`, qpos / qvel / retarget_error_m and the metadata `umf retarget` writes.
inline Scene synthetic_scene(int N, int64_t T, bool retargeted, uint32_t seed = 11) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-2.f, 2.f);
  Scene scene;
  for (int n = 0; n < N; ++n) {
    Motion m(T, 30.0);
    for (float& x : m.p_W) x = u(rng);
    scene.people.push_back(std::move(m));
  }
  scene.texts = {"two people shake hands"};
  scene.source = {{"kind", "synthetic"}, {"seed", seed}};
  if (!retargeted) return scene;
  for (const auto& [name, k] : {std::pair{"qpos", 70}, std::pair{"qvel", 69},
                                std::pair{"retarget_error_m", 22}}) {
    NpyArray a;
    a.shape = {N, T, k};
    a.data.resize(static_cast<size_t>(N) * T * k);
    for (double& x : a.data) x = u(rng);  // float32 values
    scene.extra_arrays[name] = std::move(a);
  }
  json qpos_names = json::array(), qvel_names = json::array();
  for (int i = 0; i < 70; ++i) qpos_names.push_back(std::string("q").append(std::to_string(i)));
  for (int i = 0; i < 69; ++i) qvel_names.push_back(std::string("v").append(std::to_string(i)));
  scene.extra_meta["qpos_names"] = qpos_names;
  scene.extra_meta["qvel_names"] = qvel_names;
  scene.extra_meta["humanoid_recipes"] = json::array();
  for (int n = 0; n < N; ++n)
    scene.extra_meta["humanoid_recipes"].push_back({{"foot_pitch_rad", 0.1 * n}});
  scene.extra_meta["humanoids"] = json::array({"<mujoco/>"});
  return scene;
}

// CurveZMQ client keys on a raw socket (the tests' own sockets beside the client library).
inline void set_client_curve(zmq::socket_t& socket, const Endpoints& e) {
  if (!e.curve) return;
  socket.set(zmq::sockopt::curve_serverkey, e.curve->server_public);
  socket.set(zmq::sockopt::curve_publickey, e.curve->client_public);
  socket.set(zmq::sockopt::curve_secretkey, e.curve->client_secret);
}

inline json play(ControlClient& control, const std::string& id, double rate, bool loop = false) {
  return control.request(json{{"cmd", "play"}, {"scene", id}, {"rate", rate}, {"loop", loop}});
}

// Receives the next frame of `id` (other messages skipped); false on timeout.
inline bool next_frame(Subscriber& sub, const std::string& id, StreamMessage& m,
                       std::chrono::milliseconds timeout = 5000ms) {
  const auto deadline = Clock::now() + timeout;
  while (Clock::now() < deadline) {
    if (!sub.receive(m, 100ms)) continue;
    if (m.kind == MessageKind::kFrame && m.scene == id) return true;
  }
  return false;
}

// Subscribes, plays the whole scene at `rate` and records it: frames must come in order, with
// consecutive sequence numbers, then the end message. Returns the recorded scene.
inline Scene play_and_record(const Endpoints& e, const std::string& id, double rate) {
  Subscriber sub(e.pub, client_options(e));
  sub.subscribe_scene(id);
  const SceneHeader header = sub.wait_for_header(id, 5s);
  ControlClient control(e.ctl, client_options(e));
  const json reply = play(control, id, rate);
  EXPECT_EQ(reply["state"], "playing");
  uint64_t sequence = reply["next_sequence"].get<uint64_t>();
  SceneRecorder recorder(header, "test");
  StreamMessage m;
  int64_t expected_frame = 0;
  for (;;) {
    if (!sub.receive(m, 5s)) {
      ADD_FAILURE() << "stream of '" << id << "' stopped at frame " << expected_frame;
      break;
    }
    if (m.kind == MessageKind::kFrame) {
      EXPECT_EQ(m.frame.header.frame_index, static_cast<uint64_t>(expected_frame));
      EXPECT_EQ(m.frame.header.sequence, sequence);
      ++expected_frame;
      ++sequence;
      recorder.add(m.frame);
    } else if (m.kind == MessageKind::kEnd) {
      EXPECT_EQ(m.end.reason, "finished");
      EXPECT_EQ(m.end.frames_sent, static_cast<uint64_t>(header.num_frames));
      break;
    }
  }
  EXPECT_EQ(expected_frame, header.num_frames);
  EXPECT_EQ(sub.missed_messages(id), 0u);
  return recorder.scene();
}

// A subscriber that connects while the scene is playing gets its header, then its frames.
inline void check_late_joiner(const Endpoints& e, const std::string& id) {
  ControlClient control(e.ctl, client_options(e));
  Subscriber early(e.pub, client_options(e));
  early.subscribe_scene(id);
  early.wait_for_header(id, 5s);
  play(control, id, 4.0, /*loop=*/true);
  StreamMessage m;
  for (int i = 0; i < 5; ++i) ASSERT_TRUE(next_frame(early, id, m));
  Subscriber late(e.pub, client_options(e));
  late.subscribe_scene(id);
  const SceneHeader header = late.wait_for_header(id, 5s);
  EXPECT_EQ(header.scene, id);
  ASSERT_TRUE(next_frame(late, id, m));
  EXPECT_EQ(m.frame.header.num_people, static_cast<uint32_t>(header.num_people));
  EXPECT_GT(m.frame.header.sequence, 4u);  // it joined mid-stream
  // and the snapshot command gives the same header
  EXPECT_EQ(scene_header_text(control.snapshot_header(id)), scene_header_text(header));
  control.request(json{{"cmd", "stop"}, {"scene", id}});
}

// pause stops the frames, seek moves the next one, resume continues the sequence numbers, play
// with a rate shows in status, stop ends the playback. `id` needs at least 300 frames.
inline void check_pause_seek_rate(const Endpoints& e, const std::string& id) {
  ControlClient control(e.ctl, client_options(e));
  Subscriber sub(e.pub, client_options(e));
  sub.subscribe_scene(id);
  sub.wait_for_header(id, 5s);
  play(control, id, 2.0);
  StreamMessage m;
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(next_frame(sub, id, m));
  const json paused = control.request(json{{"cmd", "pause"}, {"scene", id}});
  EXPECT_EQ(paused["state"], "paused");
  const int64_t paused_at = paused["frame"].get<int64_t>();
  uint64_t last_sequence = m.frame.header.sequence;
  // frames in flight when the pause was answered come before it; none after
  while (sub.receive(m, 300ms))
    if (m.kind == MessageKind::kFrame) {
      EXPECT_LT(m.frame.header.frame_index, static_cast<uint64_t>(paused_at));
      last_sequence = m.frame.header.sequence;
    }
  json status = control.request(json{{"cmd", "status"}});
  bool seen = false;
  for (const json& s : status["scenes"])
    if (s["scene"] == id) {
      seen = true;
      EXPECT_EQ(s["state"], "paused");
      EXPECT_EQ(s["frame"], paused_at);
      EXPECT_EQ(s["rate"], 2.0);
    }
  EXPECT_TRUE(seen);

  const json sought = control.request(json{{"cmd", "seek"}, {"scene", id}, {"frame", 200}});
  EXPECT_EQ(sought["frame"], 200);
  EXPECT_EQ(sought["state"], "paused");
  control.request(json{{"cmd", "resume"}, {"scene", id}});
  ASSERT_TRUE(next_frame(sub, id, m));
  EXPECT_EQ(m.frame.header.frame_index, 200u);
  EXPECT_EQ(m.frame.header.sequence, last_sequence + 1);  // sequence numbers never jump

  play(control, id, 4.0);
  status = control.request(json{{"cmd", "status"}});
  for (const json& s : status["scenes"])
    if (s["scene"] == id) {
      EXPECT_EQ(s["rate"], 4.0);
    }
  ASSERT_TRUE(next_frame(sub, id, m));
  control.request(json{{"cmd", "stop"}, {"scene", id}});
  bool stopped = false;
  while (!stopped && sub.receive(m, 2s))
    stopped = m.kind == MessageKind::kEnd && m.end.reason == "stopped";
  EXPECT_TRUE(stopped);
}

struct MalformedCase {
  std::string request;
  std::string error_part;  // a part of the expected error
};

// At least 15 malformed requests, each answered with {"ok": false, "error": ...}; then the
// server still plays `id`.
inline void check_malformed_requests(const Endpoints& e, const std::string& id) {
  const std::string nested = std::string(20, '[') + std::string(20, ']');
  const std::vector<MalformedCase> cases = {
      {"", "JSON"},
      {"not json", "JSON"},
      {"[1, 2]", "object"},
      {"{}", "cmd"},
      {R"({"cmd": "dance"})", "unknown cmd"},
      {R"({"cmd": 5})", "cmd"},
      {R"({"cmd": "play"})", "scene"},
      {R"({"cmd": "play", "scene": "no_such_scene"})", "no scene 'no_such_scene'"},
      {R"({"cmd": "play", "scene": "bad id!"})", "scene id"},
      {R"({"cmd": "play", "scene": ")" + id + R"(", "rate": 0})", "rate"},
      {R"({"cmd": "play", "scene": ")" + id + R"(", "rat": 2})", "unknown key 'rat'"},
      {R"({"cmd": "play", "scene": ")" + id + R"(", "rate": NaN})", "JSON"},
      {R"({"cmd": "seek", "scene": ")" + id + R"(", "frame": 99999})", "beyond"},
      {R"({"cmd": "seek", "scene": ")" + id + R"(", "frame": -1})", "frame"},
      {R"({"cmd": "pause", "scene": ")" + id + R"("})", "not playing"},
      {R"({"cmd": "resume", "scene": ")" + id + R"("})", "not paused"},
      {R"({"cmd": "load", "path": "/no/such/file.npz"})", "load"},
      {R"({"cmd": "generate", "text": "two people dance"})", "no text-to-motion model"},
      {R"({"cmd": "status", "protocol": 2})", "protocol"},
      {"{\"cmd\": \"\xff\xfe\"}", "UTF-8"},
      {nested, "deep"},
      {R"({"cmd": "status", "pad": ")" + std::string(100000, 'x') + R"("})", "bytes"},
  };
  ASSERT_GE(cases.size(), 15u);
  ControlClient control(e.ctl, client_options(e));
  for (const MalformedCase& c : cases) {
    const std::string text = control.request_text(c.request);
    const json reply = json::parse(text, nullptr, false);
    ASSERT_TRUE(reply.is_object()) << text;
    EXPECT_EQ(reply["ok"], false) << c.request.substr(0, 80);
    const std::string error = reply.value("error", "");
    EXPECT_NE(error.find(c.error_part), std::string::npos)
        << "request " << c.request.substr(0, 80) << " -> " << error;
    EXPECT_EQ(error.find('\n'), std::string::npos);
  }
  // two parts after the delimiter, from a raw DEALER
  zmq::context_t context(1);
  zmq::socket_t dealer(context, zmq::socket_type::dealer);
  dealer.set(zmq::sockopt::linger, 0);
  dealer.set(zmq::sockopt::rcvtimeo, 5000);
  set_client_curve(dealer, e);
  dealer.connect(e.ctl);
  dealer.send(zmq::message_t(), zmq::send_flags::sndmore);
  dealer.send(zmq::str_buffer(R"({"cmd": "status"})"), zmq::send_flags::sndmore);
  dealer.send(zmq::str_buffer("extra"), zmq::send_flags::none);
  zmq::message_t delimiter, reply;
  ASSERT_TRUE(dealer.recv(delimiter));
  ASSERT_TRUE(dealer.recv(reply));
  EXPECT_NE(reply.to_string().find("expected one message part"), std::string::npos)
      << reply.to_string();
  // still serving: a whole playback arrives
  const Scene recorded = play_and_record(e, id, 100.0);
  EXPECT_EQ(recorded.num_frames(), control.snapshot_header(id).num_frames);
}

// A subscriber that never reads does not hold the others up: they get every frame of a
// playback large enough to overflow the stalled one's queues, which loses messages.
inline void check_stalled_subscriber(const Endpoints& e, const std::string& id) {
  zmq::context_t context(1);
  zmq::socket_t stalled(context, zmq::socket_type::sub);
  stalled.set(zmq::sockopt::rcvhwm, 10);
  stalled.set(zmq::sockopt::linger, 0);
  set_client_curve(stalled, e);
  stalled.set(zmq::sockopt::subscribe, "umf.frame.");
  stalled.connect(e.pub);
  {
    // its subscription has reached the server once a second one, sent later, is answered
    Subscriber probe(e.pub, client_options(e));
    probe.subscribe_scene(id);
    probe.wait_for_header(id, 5s);
  }
  std::this_thread::sleep_for(200ms);
  // every frame, in order, at 25x real time (750 frames/s): the server queues 100 messages per
  // subscriber, 133 ms of slack for the healthy one when two test processes share the cores
  // (at 100x, 33 ms, a CI run once saw it lose a frame while descheduled)
  const Scene recorded = play_and_record(e, id, 25.0);
  EXPECT_GE(recorded.num_frames(), 1000);
  // now read what the stalled subscriber kept: far from everything
  int64_t kept = 0;
  zmq::message_t part;
  while (stalled.recv(part, zmq::recv_flags::dontwait))
    if (!part.more()) ++kept;
  EXPECT_LT(kept, recorded.num_frames());
}

}  // namespace umf::bridge::test_checks
