// `umf bench bridge`: the bridge's data path on loopback, in one run (issue 7's targets), with a
// 2-person retargeted-like scene (synthetic joints, qpos (2, T, 70), qvel (2, T, 69) and
// retarget_error_m (2, T, 22), float32: a 1816-byte frame payload, as `umf retarget` makes it):
//   raw:      a plain cppzmq PUB socket sends the bridge's 3-part frame messages ([topic][48-byte
//             header][payload], encoded per message) as fast as it can to one SUB thread, with
//             the server's SNDHWM and the Subscriber's RCVHWM, until that has received the
//             run's count: what the transport alone does;
//   server:   umf::bridge::Server plays the same scene unpaced and looping to one Subscriber
//             (decoding every frame); target >= 100,000 frames/s and >= 0.75 of raw;
//   fan-out:  16 copies of the scene (90 frames, 3 s) played at 30 Hz at once to 8 Subscriber
//             threads of every scene; target: every subscriber gets every frame;
//   latency:  one scene at 30 Hz; one-way latency = Subscriber's receive time - the time the
//             server handed the frame to its socket (ServerOptions::on_frame_sent), and the
//             same from the frame's deadline (pacing lateness included); target p99 <= 300 us.
// Throughput: frames received / time from the first to the last received of a run's 200,000;
// loss: the sequence gaps among them (both senders outrun one receiver on two cores, and PUB drops
// past the high-water marks, so both lose most of what they send; the receiver's rate is the
// figure). Throughputs are medians over `repeats` runs; fan-out and latency take real time (about
// 3.5 s and 5 s a run), so they run min(repeats, 3) times: fan-out is lossless only when every
// run is, latency percentiles pool every run's frames.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstring>
#include <exception>
#include <mutex>
#include <random>
#include <thread>
#include <zmq.hpp>

#include "umf/bench/bench.h"
#include "umf/bridge/client.h"
#include "umf/bridge/protocol.h"
#include "umf/bridge/server.h"
#include "umf/motion/error.h"
#include "umf/retarget/hinges.h"

namespace umf::bench {
namespace {

using bridge::Clock;
using nlohmann::json;
using namespace std::chrono_literals;

constexpr int64_t kThroughputMessages = 200000;  // per throughput run
constexpr int kFanoutSubscribers = 8;
constexpr int kFanoutScenes = 16;
constexpr int64_t kFanoutFrames = 90;    // 3 s at 30 fps
constexpr int64_t kLatencyFrames = 150;  // 5 s at 30 fps
constexpr int kMaxSlowRuns = 3;          // fan-out and latency runs at most
constexpr double kThroughputTarget = 100000.0;
constexpr double kRatioTarget = 0.75;
constexpr double kLatencyTargetUs = 300.0;

double seconds_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

double micros_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::micro>(b - a).count();
}

// The q-quantile (0..1) of sorted values, nearest rank.
double quantile(const std::vector<double>& sorted, double q) {
  const size_t i = static_cast<size_t>(q * static_cast<double>(sorted.size() - 1) + 0.5);
  return sorted[std::min(i, sorted.size() - 1)];
}

// Two people, T frames at 30 fps, shaped as a retargeted scene: joints, qpos (2, T, 70), qvel
// (2, T, 69), retarget_error_m (2, T, 22) and the humanoid's qpos / qvel names.
Scene pair_scene(int64_t T) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-1.f, 1.f);
  Scene scene;
  for (int n = 0; n < 2; ++n) {
    Motion m(T, 30.0);
    for (float& x : m.p_W) x = u(rng) + 1.f;  // within 2 m of the origin, above the ground
    scene.people.push_back(std::move(m));
  }
  scene.texts = {"two people shake hands"};
  scene.source = {{"kind", "synthetic"}, {"benchmark", "bridge"}};
  const auto add = [&](const char* name, int64_t per_frame, double scale) {
    NpyArray a;
    a.shape = {2, T, per_frame};
    a.data.resize(static_cast<size_t>(a.size()));
    for (double& x : a.data) x = scale * u(rng);
    scene.extra_arrays[name] = std::move(a);
  };
  add("qpos", kHumanoidNq, 1.0);
  add("qvel", kHumanoidNv, 3.0);
  add("retarget_error_m", kNumJoints, 1e-4);
  scene.extra_meta["qpos_names"] = humanoid_qpos_names();
  scene.extra_meta["qvel_names"] = humanoid_qvel_names();
  return scene;
}

// A Server on ephemeral loopback ports, run() on its own thread until destruction.
class RunningServer {
 public:
  RunningServer(std::vector<std::pair<std::string, Scene>> scenes, bridge::ServerOptions options)
      : server_([&] {
          options.pub_endpoint = "tcp://127.0.0.1:*";
          options.ctl_endpoint = "tcp://127.0.0.1:*";
          return std::move(options);
        }()) {
    for (auto& [id, scene] : scenes) server_.load_scene(std::move(scene), id);
    thread_ = std::thread([this] {
      try {
        server_.run();
      } catch (const std::exception& e) {
        error_ = e.what();
      }
    });
  }
  ~RunningServer() {
    server_.stop();
    thread_.join();
  }
  RunningServer(const RunningServer&) = delete;
  RunningServer& operator=(const RunningServer&) = delete;

  bridge::Server& server() { return server_; }
  const std::string& pub() const { return server_.pub_endpoint(); }
  const std::string& ctl() const { return server_.ctl_endpoint(); }

 private:
  bridge::Server server_;
  std::thread thread_;
  std::string error_;  // what run() threw (the benchmark then fails on a missing message)
};

struct Throughput {
  double frames_per_s = 0.0;
  uint64_t received = 0;
  uint64_t lost = 0;
};

// ---- raw cppzmq PUB / SUB -------------------------------------------------------------------

Throughput raw_run(const Scene& scene, const bridge::SceneTrajectories& tr, int64_t messages) {
  const std::string topic = bridge::frame_topic("pair");
  const std::string probe_topic = "umf.probe";
  zmq::context_t pub_context(1), sub_context(1);
  zmq::socket_t pub(pub_context, zmq::socket_type::pub);
  pub.set(zmq::sockopt::sndhwm, bridge::ServerOptions{}.send_hwm);
  pub.set(zmq::sockopt::linger, 0);
  pub.bind("tcp://127.0.0.1:*");
  const std::string endpoint = pub.get(zmq::sockopt::last_endpoint);

  std::atomic<bool> ready{false}, done{false}, pub_closed{false};
  Throughput result;
  Clock::time_point first{}, last{};
  uint64_t first_sequence = 0, last_sequence = 0;
  std::string error;
  std::thread receiver([&] {
    try {
      zmq::socket_t sub(sub_context, zmq::socket_type::sub);
      sub.set(zmq::sockopt::rcvhwm, bridge::ClientOptions{}.receive_hwm);
      sub.set(zmq::sockopt::linger, 0);
      sub.set(zmq::sockopt::rcvtimeo, 2000);
      sub.set(zmq::sockopt::subscribe, topic);
      sub.set(zmq::sockopt::subscribe, probe_topic);
      sub.connect(endpoint);
      zmq::message_t parts[3];
      while (result.received < static_cast<uint64_t>(messages)) {
        if (!sub.recv(parts[0])) {
          if (ready.load()) fail(endpoint, "no frame within 2 s of the raw stream");
          continue;  // the sender gives up probing after 5 s
        }
        for (int i = 1; i < 3 && parts[i - 1].more(); ++i) (void)sub.recv(parts[i]);
        const std::string_view got(static_cast<const char*>(parts[0].data()), parts[0].size());
        if (got == probe_topic) {
          ready.store(true);
          continue;
        }
        if (got != topic || parts[1].size() != bridge::kFrameHeaderBytes) continue;
        std::memcpy(&last_sequence, static_cast<const uint8_t*>(parts[1].data()) + 8, 8);
        last = Clock::now();
        if (result.received++ == 0) {
          first = last;
          first_sequence = last_sequence;
        }
      }
      // close only after the PUB socket: libzmq 4.3.4 can abort (errno_assert in
      // session_base.cpp, libzmq issue 3442) when a peer disconnects mid-stream
      done.store(true);
      while (!pub_closed.load()) std::this_thread::sleep_for(1ms);
    } catch (const std::exception& e) {
      error = e.what();
    }
    done.store(true);
  });

  // the slow joiner: probe until the subscription has reached the PUB socket
  const auto give_up = Clock::now() + 5s;
  while (!ready.load() && !done.load() && Clock::now() < give_up) {
    pub.send(zmq::buffer(probe_topic), zmq::send_flags::sndmore);
    pub.send(zmq::message_t(), zmq::send_flags::sndmore);
    pub.send(zmq::message_t(), zmq::send_flags::none);
    std::this_thread::sleep_for(1ms);
  }
  // as the server's looping unpaced playback does: send until the subscriber has its count
  bridge::EncodedFrame encoded;
  const int64_t T = scene.num_frames();
  for (int64_t i = 0; ready.load() && !done.load(); ++i) {
    const int64_t t = i % T;
    bridge::encode_frame(scene, &tr, t, static_cast<uint64_t>(i), t / scene.fps(), encoded);
    // PUB never blocks: past the high-water mark the message is dropped (as the server's are)
    pub.send(zmq::buffer(topic), zmq::send_flags::sndmore);
    pub.send(zmq::buffer(encoded.header.data(), encoded.header.size()), zmq::send_flags::sndmore);
    pub.send(zmq::buffer(encoded.payload.data(), encoded.payload.size()), zmq::send_flags::none);
  }
  pub.close();
  pub_closed.store(true);
  receiver.join();
  if (!ready.load() && error.empty()) error = "the subscription never reached the PUB socket";
  if (!error.empty()) fail("bench bridge: raw", error);
  result.frames_per_s = static_cast<double>(result.received - 1) / seconds_between(first, last);
  result.lost = last_sequence - first_sequence + 1 - result.received;  // gaps, as the server's
  return result;
}

// ---- the server, unpaced, to one Subscriber -------------------------------------------------

Throughput server_run(const Scene& scene, int64_t messages) {
  RunningServer rs({{"pair", scene}}, bridge::ServerOptions{});
  Throughput result;
  {
    bridge::Subscriber sub(rs.pub());
    sub.subscribe_scene("pair");
    sub.wait_for_header("pair", 5000ms);
    bridge::ControlClient control(rs.ctl());
    control.request(json{{"cmd", "play"}, {"scene", "pair"}, {"paced", false}, {"loop", true}});
    bridge::StreamMessage m;
    Clock::time_point first{}, last{};
    while (result.received < static_cast<uint64_t>(messages)) {
      if (!sub.receive(m, 2000ms)) fail(rs.pub(), "no frame within 2 s of unpaced playback");
      if (m.kind != bridge::MessageKind::kFrame) continue;
      last = m.received;
      if (result.received++ == 0) first = last;
    }
    result.lost = sub.missed_messages("pair");
    control.request(json{{"cmd", "stop"}, {"scene", "pair"}});
    result.frames_per_s = static_cast<double>(result.received - 1) / seconds_between(first, last);
  }
  return result;
}

// ---- fan-out: 16 scenes at 30 Hz to 8 subscribers -------------------------------------------

struct FanoutRun {
  std::vector<uint64_t> frames;  // per subscriber, all scenes
  uint64_t missed = 0;           // sequence gaps, all subscribers and scenes
  uint64_t short_ends = 0;       // (subscriber, scene) pairs with fewer frames than frames_sent
  uint64_t dropped = 0;          // the server's dropped_messages
};

FanoutRun fanout_run(const Scene& scene) {
  std::vector<std::pair<std::string, Scene>> scenes;
  std::vector<std::string> ids;
  for (int k = 0; k < kFanoutScenes; ++k) {
    ids.push_back((k < 10 ? "s0" : "s") + std::to_string(k));
    scenes.emplace_back(ids.back(), scene);
  }
  RunningServer rs(std::move(scenes), bridge::ServerOptions{});
  FanoutRun run;
  run.frames.assign(kFanoutSubscribers, 0);
  std::atomic<int> ready{0};
  std::atomic<bool> go{false};
  std::atomic<uint64_t> missed{0}, short_ends{0};
  std::mutex error_mutex;
  std::string error;
  std::vector<std::thread> threads;
  for (int i = 0; i < kFanoutSubscribers; ++i) {
    threads.emplace_back([&, i] {
      bool counted_ready = false;
      try {
        bridge::Subscriber sub(rs.pub());
        sub.subscribe_all_scenes();
        bridge::StreamMessage m;
        // every scene's header (the server answers the subscription with all 16)
        const auto headers_by = Clock::now() + 10s;
        while (std::any_of(ids.begin(), ids.end(),
                           [&](const std::string& id) { return !sub.header_of(id); })) {
          if (Clock::now() > headers_by) fail(rs.pub(), "not every scene header within 10 s");
          sub.receive(m, 100ms);
        }
        ++ready;
        counted_ready = true;
        while (!go.load()) std::this_thread::sleep_for(1ms);
        int ends = 0;
        const auto end_by = Clock::now() + 15s;
        while (ends < kFanoutScenes) {
          if (Clock::now() > end_by) fail(rs.pub(), "not every end message within 15 s");
          if (!sub.receive(m, 100ms)) continue;
          if (m.kind == bridge::MessageKind::kFrame) {
            ++run.frames[i];
          } else if (m.kind == bridge::MessageKind::kEnd) {
            ++ends;
            if (sub.frames_received(m.scene) < m.end.frames_sent) ++short_ends;
          }
        }
        for (const std::string& id : ids) missed += sub.missed_messages(id);
      } catch (const std::exception& e) {
        const std::lock_guard<std::mutex> lock(error_mutex);
        error = e.what();
        if (!counted_ready) ++ready;
      }
    });
  }
  while (ready.load() < kFanoutSubscribers) std::this_thread::sleep_for(1ms);
  {
    std::lock_guard<std::mutex> lock(error_mutex);
    if (error.empty()) {
      bridge::ControlClient control(rs.ctl());
      for (const std::string& id : ids) control.request(json{{"cmd", "play"}, {"scene", id}});
    }
  }
  go.store(true);
  for (std::thread& t : threads) t.join();
  if (!error.empty()) fail("bench bridge: fan-out", error);
  run.missed = missed;
  run.short_ends = short_ends;
  run.dropped = rs.server().counters().dropped_messages;
  return run;
}

// ---- latency: one scene at 30 Hz ------------------------------------------------------------

struct LatencySamples {
  std::vector<double> sent_us;      // received - sent, per frame received
  std::vector<double> deadline_us;  // received - deadline
  std::vector<double> lateness_us;  // sent - deadline: how late the server sent each frame
  double max_send_lateness_us = 0;  // sent - deadline, largest
  uint64_t missed = 0;
};

void latency_run(const Scene& scene, LatencySamples& out) {
  const size_t T = static_cast<size_t>(scene.num_frames());
  struct Sent {
    Clock::time_point deadline, sent;
    bool set = false;
  };
  std::vector<Sent> sent(T);
  std::mutex sent_mutex;
  bridge::ServerOptions options;
  options.on_frame_sent = [&](std::string_view, uint64_t sequence, Clock::time_point deadline,
                              Clock::time_point at) {
    const std::lock_guard<std::mutex> lock(sent_mutex);
    if (sequence < sent.size()) sent[sequence] = {deadline, at, true};
  };
  std::vector<Clock::time_point> received(T);
  std::vector<bool> got(T, false);
  {
    RunningServer rs({{"lat", scene}}, std::move(options));
    bridge::Subscriber sub(rs.pub());
    sub.subscribe_scene("lat");
    sub.wait_for_header("lat", 5000ms);
    bridge::ControlClient control(rs.ctl());
    control.request(json{{"cmd", "play"}, {"scene", "lat"}});
    bridge::StreamMessage m;
    const auto end_by = Clock::now() + std::chrono::seconds(static_cast<int>(T / 30) + 5);
    for (;;) {
      if (Clock::now() > end_by) fail(rs.pub(), "no end of the latency playback");
      if (!sub.receive(m, 100ms)) continue;
      if (m.kind == bridge::MessageKind::kEnd) break;
      if (m.kind != bridge::MessageKind::kFrame || m.frame.header.sequence >= T) continue;
      received[m.frame.header.sequence] = m.received;
      got[m.frame.header.sequence] = true;
    }
    out.missed += sub.missed_messages("lat");
  }
  const std::lock_guard<std::mutex> lock(sent_mutex);
  for (size_t s = 0; s < T; ++s) {
    if (!got[s] || !sent[s].set) continue;
    out.sent_us.push_back(micros_between(sent[s].sent, received[s]));
    out.deadline_us.push_back(micros_between(sent[s].deadline, received[s]));
    out.lateness_us.push_back(micros_between(sent[s].deadline, sent[s].sent));
    out.max_send_lateness_us = std::max(out.max_send_lateness_us, out.lateness_us.back());
  }
}

// ---- the benchmark --------------------------------------------------------------------------

json bench_bridge(const BenchOptions& options, std::ostream& log) {
  const int repeats = std::max(1, options.repeats);
  const int slow_runs = std::min(repeats, kMaxSlowRuns);
  json out;

  // throughput: raw and server interleaved, so that machine noise hits both alike
  const Scene pair = pair_scene(300);
  const auto tr = bridge::scene_trajectories(pair, "bench bridge");
  if (!tr) fail("bench bridge", "the benchmark scene has no qpos");
  const size_t payload_bytes = bridge::encode_frame(pair, &*tr, 0, 0, 0.0).payload.size();
  log << "bridge: 2-person scene, " << payload_bytes << "-byte frame payload, "
      << kThroughputMessages << " messages per throughput run\n";
  std::vector<double> raw_fps, server_fps;
  uint64_t raw_lost = 0, server_lost = 0;
  for (int k = 0; k < repeats; ++k) {
    const Throughput raw = raw_run(pair, *tr, kThroughputMessages);
    const Throughput server = server_run(pair, kThroughputMessages);
    raw_fps.push_back(raw.frames_per_s);
    server_fps.push_back(server.frames_per_s);
    raw_lost += raw.lost;
    server_lost += server.lost;
    log << "  run " << k + 1 << ": raw " << raw.frames_per_s << " frames/s (" << raw.lost
        << " lost), server " << server.frames_per_s << " frames/s (" << server.lost
        << " missed)\n";
  }
  const double raw_median = median(raw_fps), server_median = median(server_fps);
  const double ratio = server_median / raw_median;
  log << "throughput: raw " << raw_median << " frames/s, server " << server_median
      << " frames/s, ratio " << ratio << " (targets >= " << kThroughputTarget << ", >= "
      << kRatioTarget << ")\n";
  out["payload_bytes"] = payload_bytes;
  out["throughput_messages"] = kThroughputMessages;
  out["raw_frames_per_s"] = raw_median;
  out["server_frames_per_s"] = server_median;
  out["throughput_ratio"] = ratio;
  out["raw_lost"] = raw_lost;        // all runs
  out["server_lost"] = server_lost;  // all runs (sequence gaps)
  out["throughput_target_met"] = server_median >= kThroughputTarget && ratio >= kRatioTarget;

  // fan-out
  const Scene short_pair = pair_scene(kFanoutFrames);
  const uint64_t expected = static_cast<uint64_t>(kFanoutScenes * kFanoutFrames);
  uint64_t fanout_missed = 0, fanout_short = 0, fanout_dropped = 0, fewest = expected;
  bool lossless = true;
  for (int k = 0; k < slow_runs; ++k) {
    const FanoutRun run = fanout_run(short_pair);
    const uint64_t least = *std::min_element(run.frames.begin(), run.frames.end());
    fewest = std::min(fewest, least);
    fanout_missed += run.missed;
    fanout_short += run.short_ends;
    fanout_dropped += run.dropped;
    lossless = lossless && run.missed == 0 && run.short_ends == 0 &&
               std::all_of(run.frames.begin(), run.frames.end(),
                           [&](uint64_t f) { return f == expected; });
    log << "fan-out run " << k + 1 << ": " << kFanoutScenes << " scenes x " << kFanoutFrames
        << " frames at 30 Hz to " << kFanoutSubscribers << " subscribers: fewest " << least
        << " of " << expected << " frames per subscriber, " << run.missed << " missed\n";
  }
  out["fanout_subscribers"] = kFanoutSubscribers;
  out["fanout_scenes"] = kFanoutScenes;
  out["fanout_frames_expected"] = expected;
  out["fanout_frames_per_subscriber"] = fewest;  // the fewest any subscriber got, any run
  out["fanout_missed"] = fanout_missed;
  out["fanout_server_dropped"] = fanout_dropped;
  out["fanout_runs"] = slow_runs;
  out["fanout_lossless"] = lossless && fanout_short == 0;

  // latency
  LatencySamples samples;
  const Scene latency_scene = pair_scene(kLatencyFrames);
  for (int k = 0; k < slow_runs; ++k) latency_run(latency_scene, samples);
  if (samples.sent_us.empty()) fail("bench bridge: latency", "no frame received");
  std::sort(samples.sent_us.begin(), samples.sent_us.end());
  std::sort(samples.deadline_us.begin(), samples.deadline_us.end());
  std::sort(samples.lateness_us.begin(), samples.lateness_us.end());
  const double p50 = quantile(samples.sent_us, 0.5), p99 = quantile(samples.sent_us, 0.99);
  const double max = samples.sent_us.back();
  log << "latency at 30 Hz (" << samples.sent_us.size() << " frames, " << slow_runs
      << " run(s)): sent -> received p50 " << p50 << " us, p99 " << p99 << " us, max " << max
      << " us; deadline -> received p50 " << quantile(samples.deadline_us, 0.5) << " us, p99 "
      << quantile(samples.deadline_us, 0.99) << " us (target p99 <= " << kLatencyTargetUs
      << " us)\n";
  const auto over = [&](double us) {
    return samples.sent_us.end() -
           std::upper_bound(samples.sent_us.begin(), samples.sent_us.end(), us);
  };
  log << "  frames over 300 us: " << over(300.0) << ", over 1 ms: " << over(1000.0)
      << "; the server sent frames p50 " << quantile(samples.lateness_us, 0.5) << " us, p99 "
      << quantile(samples.lateness_us, 0.99) << " us, at most " << samples.max_send_lateness_us
      << " us after their deadlines\n";
  out["latency_frames"] = samples.sent_us.size();
  out["latency_frames_over_1ms"] = over(1000.0);
  out["latency_runs"] = slow_runs;
  out["latency_missed"] = samples.missed;
  out["latency_p50_us"] = p50;
  out["latency_p99_us"] = p99;
  out["latency_max_us"] = max;
  out["latency_from_deadline_p50_us"] = quantile(samples.deadline_us, 0.5);
  out["latency_from_deadline_p99_us"] = quantile(samples.deadline_us, 0.99);
  out["latency_from_deadline_max_us"] = samples.deadline_us.back();
  out["send_lateness_p50_us"] = quantile(samples.lateness_us, 0.5);
  out["send_lateness_p99_us"] = quantile(samples.lateness_us, 0.99);
  out["send_lateness_max_us"] = samples.max_send_lateness_us;
  out["latency_target_met"] = p99 <= kLatencyTargetUs;
  out["throughput_target_frames_per_s"] = kThroughputTarget;
  out["throughput_ratio_target"] = kRatioTarget;
  out["latency_target_p99_us"] = kLatencyTargetUs;
  return out;
}

}  // namespace

const Benchmark& bridge_benchmark() {
  static const Benchmark b{"bridge",
                           "bridge throughput against raw cppzmq PUB/SUB, fan-out of 16 scenes "
                           "at 30 Hz to 8 subscribers, one-way latency at 30 Hz (loopback)",
                           bench_bridge};
  return b;
}

}  // namespace umf::bench
