// The bridge server in process: a Server on a thread, ephemeral loopback ports, real sockets.
#include "umf/bridge/server.h"

#include <gtest/gtest.h>

#include <fstream>
#include <thread>

#include "errors.h"
#include "stream_checks.h"
#include "test_paths.h"
#include "umf/bridge/keys.h"

namespace umf::bridge {
namespace {

using namespace test_checks;
using test::error_of;

std::string file_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// A server on its own thread, stopped and joined by the destructor.
class RunningServer {
 public:
  explicit RunningServer(ServerOptions options = {}) {
    options.pub_endpoint = "tcp://127.0.0.1:*";
    options.ctl_endpoint = "tcp://127.0.0.1:*";
    server_ = std::make_unique<Server>(std::move(options));
  }
  ~RunningServer() { stop(); }
  Server& server() { return *server_; }
  void start() {
    thread_ = std::thread([this] { server_->run(); });
  }
  void stop() {
    server_->stop();
    if (thread_.joinable()) thread_.join();
  }
  Endpoints endpoints(std::optional<ClientCurveKeys> curve = std::nullopt) const {
    return {server_->pub_endpoint(), server_->ctl_endpoint(), std::move(curve)};
  }

 private:
  std::unique_ptr<Server> server_;
  std::thread thread_;
};

TEST(BridgeServer, SceneIdsFromFileNames) {
  EXPECT_EQ(scene_id_from_path("out/walk 01.npz"), "walk_01");
  EXPECT_EQ(scene_id_from_path("pair.qpos.npz"), "pair_qpos");
  EXPECT_EQ(scene_id_from_path(".npz"), "_npz");
  EXPECT_EQ(scene_id_from_path(std::string(100, 'a') + ".npz").size(), kMaxSceneIdLength);
}

TEST(BridgeServer, BindErrorsNameTheEndpoint) {
  ServerOptions o;
  o.pub_endpoint = "tcp://no-such-host-xyz:1";
  o.ctl_endpoint = "tcp://127.0.0.1:*";
  EXPECT_NE(error_of([&] { Server s(o); }).find("serve: tcp://no-such-host-xyz:1: cannot bind"),
            std::string::npos);
}

TEST(BridgeServer, PlaybackArrivesInOrderAndRecordsTheSourceFileBitForBit) {
  const auto dir = test::scratch_dir();
  scene_write(dir / "pair.npz", synthetic_scene(2, 90, true));
  RunningServer s;
  EXPECT_EQ(s.server().load_file(dir / "pair.npz"), "pair");
  ASSERT_NE(s.server().header_of("pair"), nullptr);
  EXPECT_EQ(s.server().header_of("pair")->frame_arrays.size(), 1u);  // retarget_error_m
  EXPECT_EQ(s.server().header_of("nope"), nullptr);
  s.start();
  const Scene recorded = play_and_record(s.endpoints(), "pair", 100.0);
  scene_write(dir / "recorded.npz", recorded);
  EXPECT_EQ(file_bytes(dir / "recorded.npz"), file_bytes(dir / "pair.npz"));
  // a second playback continues the sequence numbers and records the same
  scene_write(dir / "again.npz", play_and_record(s.endpoints(), "pair", 100.0));
  EXPECT_EQ(file_bytes(dir / "again.npz"), file_bytes(dir / "pair.npz"));
}

TEST(BridgeServer, AsFastAsPossiblePlaybackIsComplete) {
  RunningServer s;
  s.server().load_scene(synthetic_scene(1, 2000, false), "fast");
  s.start();
  const Endpoints e = s.endpoints();
  Subscriber sub(e.pub, client_options(e));
  sub.subscribe_scene("fast");
  sub.wait_for_header("fast", 5s);
  ControlClient control(e.ctl, client_options(e));
  control.request(json{{"cmd", "play"}, {"scene", "fast"}, {"paced", false}});
  StreamMessage m;
  int64_t frames = 0;
  while (sub.receive(m, 5s) && m.kind != MessageKind::kEnd)
    if (m.kind == MessageKind::kFrame) {
      EXPECT_EQ(m.frame.header.frame_index, frames++);
    }
  EXPECT_EQ(frames, 2000);
  EXPECT_EQ(sub.missed_messages("fast"), 0u);
}

TEST(BridgeServer, LateJoinerGetsTheHeader) {
  RunningServer s;
  s.server().load_scene(synthetic_scene(2, 300, true), "long");
  s.start();
  check_late_joiner(s.endpoints(), "long");
}

TEST(BridgeServer, PauseSeekResumeRateStop) {
  RunningServer s;
  s.server().load_scene(synthetic_scene(1, 400, false), "long");
  s.start();
  check_pause_seek_rate(s.endpoints(), "long");
}

TEST(BridgeServer, MalformedRequestsAreAnsweredWhileServing) {
  RunningServer s;
  s.server().load_scene(synthetic_scene(2, 60, true), "pair");
  s.start();
  check_malformed_requests(s.endpoints(), "pair");
  EXPECT_GE(s.server().counters().request_errors, 15u);
}

TEST(BridgeServer, OversizedMessagesCutTheSenderOffButNotTheServer) {
  ServerOptions o;
  o.max_message_bytes = 200000;
  RunningServer s(o);
  s.server().load_scene(synthetic_scene(1, 30, false), "one");
  s.start();
  const Endpoints e = s.endpoints();
  ControlClient big(e.ctl, client_options(e, 500ms));
  EXPECT_NE(error_of([&] { big.request_text(std::string(300000, ' ')); }).find("no reply"),
            std::string::npos);
  ControlClient other(e.ctl, client_options(e));
  EXPECT_EQ(other.request(json{{"cmd", "list"}})["scenes"][0]["scene"], "one");
}

TEST(BridgeServer, StalledSubscriberDoesNotSlowOthers) {
  ServerOptions o;
  o.send_hwm = 100;
  RunningServer s(o);
  s.server().load_scene(synthetic_scene(8, 3000, true), "big");
  s.start();
  check_stalled_subscriber(s.endpoints(), "big");
}

TEST(BridgeServer, SeveralScenesPlayAtOnce) {
  RunningServer s;
  s.server().load_scene(synthetic_scene(1, 120, false, 1), "a");
  s.server().load_scene(synthetic_scene(3, 120, true, 2), "b");
  s.start();
  const Endpoints e = s.endpoints();
  Subscriber sub(e.pub, client_options(e));
  sub.subscribe_all_scenes();
  sub.wait_for_header("a", 5s);
  sub.wait_for_header("b", 5s);
  ControlClient control(e.ctl, client_options(e));
  play(control, "a", 50.0);
  play(control, "b", 50.0);
  std::map<std::string, int64_t> frames;
  int ends = 0;
  StreamMessage m;
  while (ends < 2 && sub.receive(m, 5s)) {
    if (m.kind == MessageKind::kFrame) ++frames[m.scene];
    if (m.kind == MessageKind::kEnd) ++ends;
  }
  EXPECT_EQ(frames["a"], 120);
  EXPECT_EQ(frames["b"], 120);
  const json list = control.request(json{{"cmd", "list"}});
  ASSERT_EQ(list["scenes"].size(), 2u);
  EXPECT_EQ(list["scenes"][1]["num_people"], 3);
  EXPECT_EQ(list["scenes"][1]["retargeted"], true);
  EXPECT_EQ(list["scenes"][0]["state"], "finished");
}

TEST(BridgeServer, LoadsFilesOnRequestAndReplacesScenes) {
  const auto dir = test::scratch_dir();
  scene_write(dir / "walk.npz", synthetic_scene(1, 40, false));
  RunningServer s;
  s.start();
  const Endpoints e = s.endpoints();
  ControlClient control(e.ctl, client_options(e));
  json reply = control.request(json{{"cmd", "load"}, {"path", (dir / "walk.npz").string()}});
  EXPECT_EQ(reply["scene"], "walk");
  EXPECT_EQ(reply["num_frames"], 40);
  EXPECT_EQ(reply["retargeted"], false);
  reply = control.request(
      json{{"cmd", "load"}, {"path", (dir / "walk.npz").string()}, {"scene", "w2"}});
  EXPECT_EQ(reply["scene"], "w2");
  EXPECT_EQ(control.request(json{{"cmd", "list"}})["scenes"].size(), 2u);
  std::ofstream(dir / "bad.npz") << "not a zip";
  EXPECT_NE(error_of([&] {
              control.request(json{{"cmd", "load"}, {"path", (dir / "bad.npz").string()}});
            }).find("load: "),
            std::string::npos);
}

TEST(BridgeServer, HeartbeatsCarryTheStatus) {
  ServerOptions o;
  o.heartbeat_s = 0.2;
  RunningServer s(o);
  s.server().load_scene(synthetic_scene(1, 30, false), "one");
  s.start();
  Subscriber sub(s.endpoints().pub);
  sub.subscribe_status();
  StreamMessage m;
  int heartbeats = 0;
  while (heartbeats < 3 && sub.receive(m, 2s))
    if (m.kind == MessageKind::kStatus) {
      ++heartbeats;
      ASSERT_EQ(m.status.scenes.size(), 1u);
      EXPECT_EQ(m.status.scenes[0].state, "loaded");
    }
  EXPECT_EQ(heartbeats, 3);
}

TEST(BridgeServer, StoppingTheServerEndsRunningPlaybacks) {
  RunningServer s;
  s.server().load_scene(synthetic_scene(1, 3000, false), "long");
  s.start();
  const Endpoints e = s.endpoints();
  Subscriber sub(e.pub, client_options(e));
  sub.subscribe_scene("long");
  sub.wait_for_header("long", 5s);
  ControlClient control(e.ctl, client_options(e));
  play(control, "long", 1.0);
  StreamMessage m;
  ASSERT_TRUE(next_frame(sub, "long", m));
  s.stop();
  bool ended = false;
  while (!ended && sub.receive(m, 2s))
    ended = m.kind == MessageKind::kEnd && m.end.reason == "stopped";
  EXPECT_TRUE(ended);
}

TEST(BridgeServer, CurveAcceptsTheClientKeyAndNothingElse) {
  const auto dir = test::scratch_dir();
  write_curve_keys(dir / "keys");
  write_curve_keys(dir / "other");  // a second pair the server does not know
  ServerOptions o;
  o.curve = read_server_keys(dir / "keys");
  RunningServer s(o);
  s.server().load_scene(synthetic_scene(2, 60, true), "pair");
  s.start();
  const ClientCurveKeys right = read_client_keys(dir / "keys");
  const Scene recorded = play_and_record(s.endpoints(right), "pair", 100.0);
  EXPECT_EQ(recorded.num_frames(), 60);

  ClientCurveKeys unknown_client = read_client_keys(dir / "other");
  unknown_client.server_public = right.server_public;  // right server, unknown client key
  ClientCurveKeys wrong_server = right;
  wrong_server.server_public = read_client_keys(dir / "other").server_public;
  for (const ClientCurveKeys& keys : {unknown_client, wrong_server}) {
    const Endpoints e = s.endpoints(keys);
    Subscriber sub(e.pub, client_options(e));
    sub.subscribe_scene("pair");
    EXPECT_NE(error_of([&] { sub.wait_for_header("pair", 700ms); }).find("no header"),
              std::string::npos);
    ControlClient control(e.ctl, client_options(e, 500ms));
    EXPECT_NE(error_of([&] { control.request(json{{"cmd", "status"}}); }).find("no reply"),
              std::string::npos);
  }
  // and a client without CurveZMQ gets nothing either
  Subscriber plain(s.endpoints().pub);
  plain.subscribe_scene("pair");
  EXPECT_NE(error_of([&] { plain.wait_for_header("pair", 500ms); }).find("no header"),
            std::string::npos);
  EXPECT_GE(s.server().counters().zap_accepted, 2u);  // data and control sockets
  EXPECT_GE(s.server().counters().zap_rejected, 2u);
}

TEST(BridgeServer, GenerateLoadsTheModelsSceneAndPassesItsErrorsOn) {
  ServerOptions options;
  std::vector<ControlRequest> asked;
  options.generate = [&](const ControlRequest& r) {
    asked.push_back(r);
    if (r.text == "fly") throw Error("generate: cannot fly");
    return synthetic_scene(r.people.value_or(1), 30, false);
  };
  RunningServer s(std::move(options));
  json reply = json::parse(s.server().handle_request(
      R"({"cmd": "generate", "text": "two people wave", "people": 2, "seed": 7})"));
  ASSERT_EQ(reply["ok"], true) << reply.dump();
  EXPECT_EQ(reply["scene"], "generated_1");
  EXPECT_EQ(reply["num_people"], 2);
  EXPECT_EQ(reply["num_frames"], 30);
  ASSERT_EQ(asked.size(), 1u);
  EXPECT_EQ(asked[0].text, "two people wave");
  EXPECT_EQ(asked[0].seed, 7u);
  ASSERT_NE(s.server().header_of("generated_1"), nullptr);
  reply = json::parse(
      s.server().handle_request(R"({"cmd": "generate", "text": "a", "scene": "mine"})"));
  EXPECT_EQ(reply["scene"], "mine");
  reply = json::parse(s.server().handle_request(R"({"cmd": "generate", "text": "fly"})"));
  EXPECT_EQ(reply["ok"], false);
  EXPECT_EQ(reply["error"], "generate: cannot fly");
  EXPECT_EQ(s.server().header_of("generated_2"), nullptr);  // nothing loaded for a failure
}

TEST(BridgeServer, GenerateAnswersThatNoModelIsAvailable) {
  RunningServer s;
  const json reply = json::parse(s.server().handle_request(R"({"cmd": "generate", "text": "a"})"));
  EXPECT_EQ(reply["ok"], false);
  EXPECT_EQ(reply["error"], std::string(kGeneratorUnavailable));
}

}  // namespace
}  // namespace umf::bridge
