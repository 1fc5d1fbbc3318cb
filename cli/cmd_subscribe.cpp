// `umf subscribe [--pub EP] [--ctl EP] [--scene ID] [--play [--rate R]] [--print]
// [--record OUT.npz]`:
// a bridge client (bridge/include/umf/bridge/client.h) that receives a stream, prints it and
// records it.
//
// With --scene it waits for the scene's header (the server sends it to every new subscription,
// so after it nothing of the playback can be missed), sends `play` when --play is given, and
// ends at the scene's umf.end message. --record writes the received scene (.npz, atomically);
// a full playback records to the source file bit for bit. A recording with frames missing is
// an error, and nothing is written. Without --scene it follows every scene until --frames,
// --timeout or Ctrl-C.
#include <csignal>
#include <cstdio>
#include <memory>

#include "cli_util.h"
#include "commands.h"
#include "umf/bridge/client.h"
#include "umf/bridge/recorder.h"
#include "umf/bridge/server.h"
#include "umf/motion/error.h"

namespace umf::cli {
namespace {

using namespace std::chrono_literals;

struct SubscribeCommandOptions {
  std::string pub = bridge::kDefaultPubEndpoint;
  std::string ctl = bridge::kDefaultCtlEndpoint;
  std::string scene;
  bool play = false;
  double rate = 1.0;
  bool print = false;
  std::string record;
  std::string curve;
  int64_t max_frames = 0;
  double timeout_s = 10.0;
  std::string generate;  // ask the server to generate this prompt, then follow and play it
  int people = 0;        // with generate: 0 = the server's default
  int64_t seed = -1;     // with generate: -1 = the server's default
};

volatile std::sig_atomic_t g_interrupted = 0;
extern "C" void interrupt(int) { g_interrupted = 1; }

void print_frame(const bridge::StreamMessage& m) {
  const bridge::FrameHeader& f = m.frame.header;
  std::printf("%s frame %llu t %.3f seq %llu", m.scene.c_str(),
              static_cast<unsigned long long>(f.frame_index), f.time_s,
              static_cast<unsigned long long>(f.sequence));
  for (uint32_t n = 0; n < f.num_people; ++n) {
    const Eigen::Vector3f p = bridge::frame_joint(m.frame, static_cast<int>(n), 0);
    std::printf("  p%u pelvis (%.3f, %.3f, %.3f)", n, p.x(), p.y(), p.z());
  }
  if (m.missed > 0) std::printf("  [%llu missed]", static_cast<unsigned long long>(m.missed));
  std::printf("\n");
}

std::chrono::milliseconds wait_of(const SubscribeCommandOptions& o) {
  return o.timeout_s > 0 ? std::chrono::milliseconds(static_cast<int64_t>(o.timeout_s * 1e3))
                         : std::chrono::milliseconds(24h);
}

// Sends `generate` and returns the id of the scene the server made (the server loads it, so a
// subscription made after this still receives its header).
std::string request_generate(const SubscribeCommandOptions& o, const bridge::ClientOptions& client) {
  nlohmann::json request = {{"cmd", "generate"}, {"text", o.generate}};
  if (o.people > 0) request["people"] = o.people;
  if (o.seed >= 0) request["seed"] = o.seed;
  if (!o.scene.empty()) request["scene"] = o.scene;
  bridge::ControlClient control(o.ctl, client);
  const nlohmann::json reply = control.request(request);
  const std::string id = reply.at("scene").get<std::string>();
  std::fprintf(stderr, "generated scene '%s' from \"%s\"\n", id.c_str(), o.generate.c_str());
  return id;
}

int run_subscribe(const SubscribeCommandOptions& given) {
  bridge::ClientOptions client;
  if (!given.curve.empty()) client.curve = bridge::read_client_keys(given.curve);
  SubscribeCommandOptions o = given;
  if (!o.generate.empty()) {
    o.scene = request_generate(o, client);
    o.play = true;
  }
  if ((o.play || !o.record.empty()) && o.scene.empty())
    fail(o.play ? "--play" : "--record " + o.record, "needs --scene ID");
  bridge::Subscriber sub(o.pub, client);
  std::optional<bridge::SceneRecorder> recorder;
  if (o.scene.empty()) {
    sub.subscribe_all_scenes();
  } else {
    sub.subscribe_scene(o.scene);
    const bridge::SceneHeader header = sub.wait_for_header(o.scene, wait_of(o));
    std::fprintf(stderr, "scene '%s': %d people, %lld frames at %g fps%s\n", o.scene.c_str(),
                 header.num_people, static_cast<long long>(header.num_frames), header.fps,
                 header.nq > 0 ? ", retargeted" : "");
    if (!o.record.empty()) recorder.emplace(header, o.pub + " scene " + o.scene);
    if (o.play) {
      bridge::ControlClient control(o.ctl, client);
      control.request(nlohmann::json{{"cmd", "play"}, {"scene", o.scene}, {"rate", o.rate}});
    }
  }
  std::signal(SIGINT, interrupt);
  std::signal(SIGTERM, interrupt);
  bridge::StreamMessage m;
  int64_t frames = 0;
  bool ended = false;
  auto last_message = bridge::Clock::now();
  while (!g_interrupted && !ended && (o.max_frames == 0 || frames < o.max_frames)) {
    if (!sub.receive(m, std::min(wait_of(o), std::chrono::milliseconds(200)))) {
      if (bridge::Clock::now() - last_message < wait_of(o)) continue;
      if (recorder) {
        char seconds[32];
        std::snprintf(seconds, sizeof seconds, "%g", o.timeout_s);
        fail(o.pub, std::string("no message for ") + seconds + " s; nothing recorded");
      }
      break;
    }
    last_message = m.received;
    if (m.kind == bridge::MessageKind::kFrame) {
      ++frames;
      if (o.print) print_frame(m);
      if (recorder) recorder->add(m.frame);
    } else if (m.kind == bridge::MessageKind::kScene && recorder &&
               bridge::scene_header_text(m.header) !=
                   bridge::scene_header_text(recorder->header())) {
      recorder.emplace(m.header, o.pub + " scene " + o.scene);  // loaded anew: start over
    } else if (m.kind == bridge::MessageKind::kEnd) {
      if (o.print)
        std::printf("%s end (%s): %llu frames sent\n", m.scene.c_str(), m.end.reason.c_str(),
                    static_cast<unsigned long long>(m.end.frames_sent));
      ended = !o.scene.empty();
    }
  }
  std::fflush(stdout);
  const uint64_t missed = o.scene.empty() ? 0 : sub.missed_messages(o.scene);
  std::fprintf(stderr, "received %lld frame messages%s\n", static_cast<long long>(frames),
               o.scene.empty() ? "" : (", " + std::to_string(missed) + " missed").c_str());
  if (recorder) {
    if (!recorder->complete())
      fail("--record " + o.record, std::to_string(recorder->frames_missing()) + " of " +
                                       std::to_string(recorder->header().num_frames) +
                                       " frames never arrived; nothing written");
    write_scene_and_report(o.record, recorder->scene());
  }
  return kExitOk;
}

}  // namespace

void register_subscribe(Registry& registry) {
  auto o = std::make_shared<SubscribeCommandOptions>();
  CLI::App* cmd = registry.add(registry.app(), "subscribe",
                               "Receive a `umf serve` stream: print it, record it to a scene file",
                               [o] { return run_subscribe(*o); });
  cmd->add_option("--pub", o->pub, "Data endpoint of the server")
      ->default_val(bridge::kDefaultPubEndpoint);
  cmd->add_option("--ctl", o->ctl, "Control endpoint of the server (for --play)")
      ->default_val(bridge::kDefaultCtlEndpoint);
  cmd->add_option("--scene", o->scene, "Follow one scene and stop at its end (default: all)");
  CLI::Option* play = cmd->add_flag("--play", o->play, "With --scene: ask the server to play it once subscribed");
  cmd->add_option("--rate", o->rate, "With --play: the playback rate multiplier")
      ->default_val(1.0)
      ->check(CLI::Range(0.001, 100.0))
      ->needs(play);
  cmd->add_flag("--print", o->print, "Print a line per frame (and per end message)");
  cmd->add_option("--record", o->record,
                  "With --scene: write the received scene (.npz) when its playback ends");
  cmd->add_option("--curve", o->curve, "CurveZMQ key folder (server.pub, client.pub, client.key)")
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--frames", o->max_frames, "Stop after this many frame messages (0: no limit)")
      ->check(CLI::Range(int64_t{0}, int64_t{1} << 40));
  cmd->add_option("--timeout", o->timeout_s,
                  "Stop after this many seconds without a message (0: never); with --record an "
                  "error")
      ->default_val(10.0)
      ->check(CLI::Range(0.0, 86400.0));
  CLI::Option* generate = cmd->add_option(
      "--generate", o->generate,
      "Ask the server to generate a scene from this prompt (under --scene's id when given), then "
      "follow and play it");
  cmd->add_option("--people", o->people, "With --generate: number of people")
      ->check(CLI::Range(1, 64))
      ->needs(generate);
  cmd->add_option("--seed", o->seed, "With --generate: the random seed")
      ->check(CLI::Range(int64_t{0}, int64_t{1} << 62))
      ->needs(generate);
}

}  // namespace umf::cli
