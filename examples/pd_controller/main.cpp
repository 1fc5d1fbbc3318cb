// umf_pd_controller: an example controller on the umf bridge. It subscribes to one scene of a
// running `umf serve`, drives the scene's people as MuJoCo humanoids with PD tracking of the
// streamed qpos (pd_tracker.h) and prints how closely they follow, once per second of scene time
// and at the scene's end message. It uses only the public client API (umf/bridge/client.h).
//
//   umf_pd_controller --scene pair --play
//
// Exit codes: 0 at the scene's end message, after --frames frames, or on SIGINT / SIGTERM;
// 1 for bad input (no header within 5 s, a scene that is not retargeted, an error reply), with
// one line "umf_pd_controller: ..." on stderr; 2 for a bad command line.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "pd_tracker.h"
#include "umf/bridge/client.h"
#include "umf/bridge/keys.h"
#include "umf/motion/error.h"

namespace {

using namespace std::chrono_literals;
using umf::bridge::MessageKind;

constexpr double kRadToDeg = 180.0 / M_PI;
constexpr auto kHeaderTimeout = 5s;
constexpr auto kPollInterval = 200ms;  // how often the receive loop looks at the stop flag

struct ControllerOptions {
  std::string pub = "tcp://127.0.0.1:5556";
  std::string ctl = "tcp://127.0.0.1:5555";
  std::string scene;
  bool play = false;
  std::string curve_dir;  // empty: plain TCP
  std::string scene_file = UMF_EXAMPLE_SCENES_DIR "/flat.xml";
  std::string template_dir = UMF_EXAMPLE_MODELS_DIR "/humanoid";
  int64_t max_frames = 0;  // 0: until the end message
  bool no_harness = false;
  bool quiet = false;
};

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

// Running figures of one person over the frames received, for the summary.
struct PersonTotals {
  double site_sum_m = 0.0, site_max_m = 0.0, hinge_sum_rad = 0.0, root_sum_m = 0.0;
  double harness_sum = 0.0, harness_peak = 0.0;  // body weights
};

struct Totals {
  int64_t frames = 0;
  std::vector<PersonTotals> persons;

  void add(const umf::example::TrackingStep& step) {
    ++frames;
    for (size_t i = 0; i < persons.size(); ++i) {
      const umf::example::PersonTracking& r = step.persons[i];
      PersonTotals& t = persons[i];
      t.site_sum_m += r.site_error_m;
      t.site_max_m = std::max(t.site_max_m, r.site_error_m);
      t.hinge_sum_rad += r.hinge_error_rad;
      t.root_sum_m += r.root_error_m;
      t.harness_sum += r.harness_force_ratio;
      t.harness_peak = std::max(t.harness_peak, r.harness_force_ratio);
    }
  }
};

umf::example::PdTrackerOptions tracker_options(const ControllerOptions& o) {
  umf::example::PdTrackerOptions t;
  t.scene_file = o.scene_file;
  t.template_dir = o.template_dir;
  t.harness = !o.no_harness;
  return t;
}

void print_start(const umf::bridge::SceneHeader& h, const umf::example::PdTracker& tracker) {
  std::printf("tracking scene '%s': %d person(s) (", h.scene.c_str(), h.num_people);
  for (int i = 0; i < tracker.num_people(); ++i)
    std::printf("%s%.1f kg", i ? ", " : "", tracker.mass_kg(i));
  std::printf("), %lld frames at %g fps, %d steps of %.2f ms per frame\n",
              static_cast<long long>(h.num_frames), h.fps, tracker.steps_per_frame(),
              1e3 * tracker.timestep_s());
  std::fflush(stdout);
}

// One line: frame, then per person joint / hinge / root error and the harness force.
void print_step(const umf::example::TrackingStep& step, double time_s, uint64_t missed) {
  std::printf("frame %5llu %7.2f s", static_cast<unsigned long long>(step.frame_index), time_s);
  for (size_t i = 0; i < step.persons.size(); ++i) {
    const umf::example::PersonTracking& r = step.persons[i];
    std::printf(" | p%zu joints %5.1f mm hinges %4.1f deg root %5.1f mm harness %.2f bw", i,
                1e3 * r.site_error_m, kRadToDeg * r.hinge_error_rad, 1e3 * r.root_error_m,
                r.harness_force_ratio);
  }
  std::printf(" | missed %llu\n", static_cast<unsigned long long>(missed));
  std::fflush(stdout);
}

void print_summary(const std::string& why, const Totals& totals, uint64_t missed) {
  std::printf("%s: %lld frames tracked, %llu missed\n", why.c_str(),
              static_cast<long long>(totals.frames), static_cast<unsigned long long>(missed));
  if (totals.frames == 0) return;
  const double n = static_cast<double>(totals.frames);
  for (size_t i = 0; i < totals.persons.size(); ++i) {
    const PersonTotals& t = totals.persons[i];
    std::printf(
        "  p%zu: joints mean %.1f mm (max %.1f), hinges mean %.2f deg, root mean %.1f mm, "
        "harness mean %.3f (peak %.3f) body weights\n",
        i, 1e3 * t.site_sum_m / n, 1e3 * t.site_max_m, kRadToDeg * t.hinge_sum_rad / n,
        1e3 * t.root_sum_m / n, t.harness_sum / n, t.harness_peak);
  }
  std::fflush(stdout);
}

// Receives one message, or none within the poll interval. A signal interrupts zmq_poll (EINTR,
// thrown by cppzmq): that is the way out, not an error.
bool receive_or_stop(umf::bridge::Subscriber& sub, umf::bridge::StreamMessage& m) {
  try {
    return sub.receive(m, kPollInterval);
  } catch (const umf::Error&) {
    throw;
  } catch (const std::exception&) {
    if (g_stop) return false;
    throw;
  }
}

// The tracking loop: one scene's messages in, one tracker stepped, lines out.
class Controller {
 public:
  Controller(const ControllerOptions& o, umf::bridge::Subscriber& sub,
             umf::bridge::SceneHeader header)
      : o_(o), sub_(sub), header_(std::move(header)) {
    rebuild();
    print_start(header_, *tracker_);
  }

  // With --play, messages of an earlier playback may still be queued (its last frames, the end
  // that our play caused by restarting it): until our first frame they are told apart by
  // sequence numbers below the reply's next_sequence.
  void expect_playback_from(uint64_t sequence) { first_sequence_ = sequence; }

  // Receives until the end message, --frames, or a signal; returns the exit code.
  int run() {
    umf::bridge::StreamMessage m;
    while (!g_stop) {
      if (!receive_or_stop(sub_, m)) continue;
      if (m.kind == MessageKind::kScene) on_header(m.header);
      if (m.kind == MessageKind::kFrame && on_frame(m)) return finish(stop_reason_);
      if (m.kind == MessageKind::kEnd && !stale(m.end.last_sequence.value_or(0)))
        return finish("end of '" + o_.scene + "' (" + m.end.reason + ", " +
                      std::to_string(m.end.frames_sent) + " frames sent)");
    }
    return finish("interrupted");
  }

 private:
  void rebuild() {
    tracker_ = std::make_unique<umf::example::PdTracker>(header_, tracker_options(o_));
    totals_ = Totals{};
    totals_.persons.resize(tracker_->num_people());
    last_frame_ = -1;
  }

  // Headers are re-sent to every late joiner and before every playback; only a different scene
  // under the same id (reloaded) needs new humanoids.
  void on_header(const umf::bridge::SceneHeader& header) {
    if (header.humanoid_recipes == header_.humanoid_recipes) return;
    header_ = header;
    first_sequence_ = 0;  // a reloaded scene counts its sequence from 0 again
    rebuild();
  }

  bool stale(uint64_t sequence) const { return !started_ && sequence < first_sequence_; }

  // Steps the tracker, prints once per second of scene time; true when --frames is reached.
  bool on_frame(const umf::bridge::StreamMessage& m) {
    const umf::bridge::FrameHeader& h = m.frame.header;
    if (stale(h.sequence)) return false;
    started_ = true;
    // a seek, loop or replay jumps: start again on the reference instead of chasing it
    const auto f = static_cast<int64_t>(h.frame_index);
    if (last_frame_ >= 0 && f != last_frame_ + 1 + static_cast<int64_t>(m.missed)) {
      tracker_->reset();
      next_print_s_ = 0.0;
    }
    last_frame_ = f;
    const umf::example::TrackingStep step = tracker_->step(m.frame);
    totals_.add(step);
    if (!o_.quiet && h.time_s + 1e-9 >= next_print_s_) {
      print_step(step, h.time_s, sub_.missed_messages(o_.scene));
      next_print_s_ = std::floor(h.time_s + 1e-9) + 1.0;
    }
    return o_.max_frames > 0 && totals_.frames >= o_.max_frames;
  }

  int finish(const std::string& why) {
    print_summary(why, totals_, sub_.missed_messages(o_.scene));
    return 0;
  }

  const ControllerOptions& o_;
  umf::bridge::Subscriber& sub_;
  umf::bridge::SceneHeader header_;
  std::unique_ptr<umf::example::PdTracker> tracker_;
  Totals totals_;
  int64_t last_frame_ = -1;  // frame index of the last frame tracked, -1: none
  double next_print_s_ = 0.0;
  uint64_t first_sequence_ = 0;
  bool started_ = false;  // a frame of our playback arrived
  std::string stop_reason_ =
      "stopped after " + std::to_string(o_.max_frames) + " frames (--frames)";
};

// Connects, waits for the scene's header, builds the tracker, plays; returns the exit code.
int run(const ControllerOptions& o) {
  umf::bridge::ClientOptions client;
  if (!o.curve_dir.empty()) client.curve = umf::bridge::read_client_keys(o.curve_dir);
  umf::bridge::Subscriber sub(o.pub, client);
  sub.subscribe_scene(o.scene);
  Controller controller(o, sub, sub.wait_for_header(o.scene, kHeaderTimeout));
  if (o.play) {
    // after the header: our subscription has reached the server, so no frame is lost
    umf::bridge::ControlClient control(o.ctl, client);
    const nlohmann::json reply = control.request({{"cmd", "play"}, {"scene", o.scene}});
    controller.expect_playback_from(reply.value("next_sequence", uint64_t{0}));
  }
  return controller.run();
}

void add_options(CLI::App& app, ControllerOptions& o) {
  app.add_option("--pub", o.pub, "the server's data endpoint")->capture_default_str();
  app.add_option("--ctl", o.ctl, "the server's control endpoint (for --play)")
      ->capture_default_str();
  app.add_option("--scene", o.scene, "id of the scene to track (as `umf serve` lists it)")
      ->required()
      ->check([](const std::string& id) {
        return umf::bridge::valid_scene_id(id) ? std::string()
                                               : "a scene id is 1 to 64 of A-Z a-z 0-9 _ -";
      });
  app.add_flag("--play", o.play, "ask the server to play the scene once subscribed");
  app.add_option("--curve", o.curve_dir,
                 "CurveZMQ key folder (`umf keys generate`): server.pub, client.pub, client.key")
      ->check(CLI::ExistingDirectory);
  app.add_option("--scene-file", o.scene_file, "MuJoCo arena the humanoids stand in")
      ->capture_default_str()
      ->check(CLI::ExistingFile);
  app.add_option("--templates", o.template_dir, "humanoid template folder (models/humanoid)")
      ->capture_default_str()
      ->check(CLI::ExistingDirectory);
  app.add_option("--frames", o.max_frames, "stop after this many frames (0: at the end message)")
      ->check(CLI::NonNegativeNumber);
  app.add_flag("--no-harness", o.no_harness,
               "no wrench on the pelvises: hinge PD alone (the humanoids fall)");
  app.add_flag("--quiet", o.quiet, "print only the start line and the summary");
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"umf_pd_controller: PD tracking of a streamed umf scene on MuJoCo humanoids",
               "umf_pd_controller"};
  ControllerOptions o;
  add_options(app, o);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  try {
    return run(o);
  } catch (const std::exception& e) {
    if (g_stop) return 0;  // interrupted while waiting for the header
    std::cerr << "umf_pd_controller: " << e.what() << "\n";
    return 1;
  }
}
