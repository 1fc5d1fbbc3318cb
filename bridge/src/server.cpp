// The bridge server (server.h): one loop over the control, data and ZAP sockets.
#include "umf/bridge/server.h"

#include <algorithm>
#include <cctype>
#include <map>
#include <thread>
#include <vector>
#include <zmq.hpp>
#ifdef __linux__
#include <sys/prctl.h>
#endif

#include "sockets.h"
#include "umf/bridge/protocol.h"
#include "umf/motion/error.h"
#include "umf/motion/scene_io.h"

namespace umf::bridge {

using detail::view_of;
using nlohmann::json;

namespace {

constexpr auto kMaxIdleWait = std::chrono::milliseconds(100);  // how often stop() is noticed
constexpr int kMaxMessagesPerPoll = 256;  // per socket, so frames stay on time under a flood
constexpr int64_t kMaxSubscriptionBytes = 1024;
constexpr const char* kZapEndpoint = "inproc://zeromq.zap.01";  // fixed by ZMQ RFC 27

struct LoadedScene {
  LoadedScene(Scene s, std::string scene_id)
      : id(std::move(scene_id)),
        scene(std::move(s)),
        playback(scene.num_frames(), scene.fps()) {}

  std::string id;
  Scene scene;
  std::optional<SceneTrajectories> trajectories;
  SceneHeader header;
  std::string header_text;  // the umf.scene.<id> message
  json header_json;
  std::string frame_topic, scene_topic, end_topic;
  Playback playback;
  uint64_t playback_frames = 0;  // frame messages since the last play
  std::optional<uint64_t> last_sequence;

  bool running() const {
    return playback.state() == PlaybackState::kPlaying || playback.state() == PlaybackState::kPaused;
  }
  std::string state() const {
    return playback.state() == PlaybackState::kStopped ? "loaded"
                                                       : playback_state_name(playback.state());
  }
};

std::vector<zmq::message_t> take_message(zmq::socket_t& socket) {
  std::vector<zmq::message_t> parts;
  detail::receive_parts(socket, parts);
  return parts;
}

json scene_summary(const LoadedScene& s) {
  return {{"scene", s.id},
          {"num_people", s.scene.num_people()},
          {"num_frames", s.scene.num_frames()},
          {"fps", s.scene.fps()},
          {"retargeted", s.trajectories && s.trajectories->nq > 0}};
}

}  // namespace

std::string scene_id_from_path(const std::filesystem::path& path) {
  std::string id = path.stem().string().substr(0, kMaxSceneIdLength);
  for (char& c : id)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-')) c = '_';
  return id.empty() ? "scene" : id;
}

struct Server::Impl {
  ServerOptions options;
  int64_t generated = 0;  // scenes made by `generate` without an id: generated_1, generated_2, ...
  zmq::context_t context{1};
  zmq::socket_t zap, pub, ctl;
  std::string pub_endpoint, ctl_endpoint;
  std::map<std::string, std::unique_ptr<LoadedScene>> scenes;  // ordered: stable listings
  std::atomic<bool> stopping{false};
  Clock::time_point started = Clock::now();
  Clock::time_point next_heartbeat = Clock::now();
  std::vector<DueFrame> due;
  EncodedFrame encoded;
  std::string zap_client_key;  // the accepted client's public key, 32 raw bytes

  std::atomic<uint64_t> frames_sent{0}, dropped{0}, requests{0}, request_errors{0},
      subscriptions{0}, zap_accepted{0}, zap_rejected{0};

  explicit Impl(ServerOptions o) : options(std::move(o)) {
    if (options.curve) start_zap();
    pub = zmq::socket_t(context, zmq::socket_type::xpub);
    pub.set(zmq::sockopt::xpub_verbose, 1);  // every subscription, not only a topic's first
    pub.set(zmq::sockopt::sndhwm, options.send_hwm);
    pub.set(zmq::sockopt::maxmsgsize, kMaxSubscriptionBytes);
    pub.set(zmq::sockopt::linger, options.linger_ms);
    ctl = zmq::socket_t(context, zmq::socket_type::router);
    ctl.set(zmq::sockopt::maxmsgsize, options.max_message_bytes);
    ctl.set(zmq::sockopt::linger, options.linger_ms);
    if (options.curve) {
      detail::set_server_curve(pub, *options.curve);
      detail::set_server_curve(ctl, *options.curve);
    }
    pub_endpoint = detail::bind_endpoint(pub, options.pub_endpoint);
    ctl_endpoint = detail::bind_endpoint(ctl, options.ctl_endpoint);
  }

  // ---- CurveZMQ authentication (ZAP, RFC 27): only the client.pub key gets in ---------------

  void start_zap() {
    zap_client_key.resize(32);
    if (!zmq_z85_decode(reinterpret_cast<uint8_t*>(zap_client_key.data()),
                        options.curve->client_public.c_str()))
      fail("serve", "the client public key is not a Z85 CurveZMQ key");
    zap = zmq::socket_t(context, zmq::socket_type::rep);
    zap.bind(kZapEndpoint);
  }

  void answer_zap() {
    std::vector<zmq::message_t> request = take_message(zap);
    if (request.empty()) return;
    // [version][request id][domain][address][identity][mechanism][credentials...]
    const bool accepted = request.size() == 7 && view_of(request[0]) == "1.0" &&
                          view_of(request[5]) == "CURVE" && view_of(request[6]) == zap_client_key;
    (accepted ? zap_accepted : zap_rejected)++;
    const std::string_view version = "1.0";
    const std::string_view id = request.size() > 1 ? view_of(request[1]) : "";
    zap.send(zmq::buffer(version), zmq::send_flags::sndmore);
    zap.send(zmq::buffer(id.data(), id.size()), zmq::send_flags::sndmore);
    zap.send(zmq::buffer(std::string_view(accepted ? "200" : "400")), zmq::send_flags::sndmore);
    zap.send(zmq::buffer(std::string_view(accepted ? "OK" : "unknown client key")),
             zmq::send_flags::sndmore);
    zap.send(zmq::buffer(std::string_view(accepted ? "client" : "")), zmq::send_flags::sndmore);
    zap.send(zmq::message_t(), zmq::send_flags::none);
  }

  // ---- data socket --------------------------------------------------------------------------

  void publish(std::string_view topic, std::string_view header, std::string_view payload = {}) {
    constexpr auto more = zmq::send_flags::dontwait | zmq::send_flags::sndmore;
    // ZeroMQ queues a multipart message whole or not at all, so only the first part can fail.
    if (!pub.send(zmq::buffer(topic.data(), topic.size()), more)) {
      ++dropped;
      return;
    }
    (void)pub.send(zmq::buffer(header.data(), header.size()), more);
    (void)pub.send(zmq::buffer(payload.data(), payload.size()), zmq::send_flags::dontwait);
  }

  void publish_header(const LoadedScene& s) { publish(s.scene_topic, s.header_text); }

  void publish_end(LoadedScene& s, const char* reason) {
    EndMessage end;
    end.scene = s.id;
    end.frames_sent = s.playback_frames;
    end.last_sequence = s.playback_frames > 0 ? s.last_sequence : std::nullopt;
    end.reason = reason;
    publish(s.end_topic, end_message_text(end));
  }

  void publish_status() { publish(kStatusTopic, status_message_text(status())); }

  void send_frames(LoadedScene& s, Clock::time_point now) {
    due.clear();
    if (s.playback.take_due(now, kBurstFrames, due) == 0) return;
    const double fps = s.scene.fps();
    const SceneTrajectories* trajectories = s.trajectories ? &*s.trajectories : nullptr;
    for (const DueFrame& d : due) {
      encode_frame(s.scene, trajectories, d.frame, d.sequence, static_cast<double>(d.frame) / fps,
                   encoded);
      const std::string_view header(reinterpret_cast<const char*>(encoded.header.data()),
                                    encoded.header.size());
      const std::string_view payload(reinterpret_cast<const char*>(encoded.payload.data()),
                                     encoded.payload.size());
      publish(s.frame_topic, header, payload);
      ++frames_sent;
      ++s.playback_frames;
      s.last_sequence = d.sequence;
      if (options.on_frame_sent) options.on_frame_sent(s.id, d.sequence, d.deadline, Clock::now());
    }
    if (s.playback.state() == PlaybackState::kFinished) publish_end(s, "finished");
  }

  // A subscription message: byte 1 (subscribe) or 0 (unsubscribe), then the topic prefix.
  void answer_subscription() {
    std::vector<zmq::message_t> parts = take_message(pub);
    if (parts.size() != 1 || parts[0].size() == 0) return;
    const std::string_view message = view_of(parts[0]);
    if (message[0] != 1) return;
    ++subscriptions;
    const std::string_view prefix = message.substr(1);
    for (const auto& [id, s] : scenes)
      if (s->scene_topic.starts_with(prefix)) publish_header(*s);
    if (options.heartbeat_s > 0 && std::string_view(kStatusTopic).starts_with(prefix) &&
        !prefix.empty())
      publish_status();  // a new status subscriber need not wait a whole period
  }

  // ---- control ------------------------------------------------------------------------------

  void answer_control() {
    std::vector<zmq::message_t> parts = take_message(ctl);
    if (parts.size() < 2) return;  // no identity: cannot answer
    // [identity][empty delimiter (REQ, DEALER as documented)][request]; a DEALER that sends no
    // delimiter gets its reply without one.
    const bool delimited = parts[1].size() == 0;
    const size_t body = delimited ? 2 : 1;
    std::string reply;
    if (parts.size() != body + 1) {
      ++requests;
      ++request_errors;
      reply = error_reply("request: expected one message part holding the JSON request, got " +
                          std::to_string(parts.size() - body));
    } else {
      reply = handle(view_of(parts[body]));
    }
    constexpr auto more = zmq::send_flags::dontwait | zmq::send_flags::sndmore;
    if (!ctl.send(parts[0], more)) return;  // the client is gone or not reading its replies
    if (delimited) (void)ctl.send(zmq::message_t(), more);
    (void)ctl.send(zmq::buffer(reply), zmq::send_flags::dontwait);
  }

  std::string handle(std::string_view bytes) {
    ++requests;
    const ParsedControl parsed = parse_control_request(bytes, options.max_request_bytes);
    if (!parsed.request) {
      ++request_errors;
      return error_reply(parsed.error, parsed.request_id);
    }
    try {
      return ok_reply(execute(*parsed.request), parsed.request->request_id);
    } catch (const std::exception& e) {  // umf::Error from the checks below, bad_alloc, ...
      ++request_errors;
      return error_reply(e.what(), parsed.request->request_id);
    }
  }

  LoadedScene& find(const ControlRequest& r) {
    const auto it = scenes.find(r.scene);
    if (it == scenes.end())
      fail(std::string(command_name(r.cmd)),
           r.scene.empty() ? "key 'scene' is required"
                           : "no scene '" + r.scene + "' (loaded: " + loaded_ids() + ")");
    return *it->second;
  }

  std::string loaded_ids() const {
    std::string ids;
    for (const auto& [id, s] : scenes) ids += (ids.empty() ? "" : ", ") + id;
    return ids.empty() ? "none" : ids;
  }

  void check_frame(const LoadedScene& s, int64_t frame, const char* cmd) const {
    if (frame >= s.scene.num_frames())
      fail(cmd, "frame " + std::to_string(frame) + " beyond the " +
                    std::to_string(s.scene.num_frames()) + " frames of '" + s.id + "'");
  }

  json playback_fields(const LoadedScene& s) const {
    return {{"scene", s.id}, {"state", s.state()}, {"frame", s.playback.next_frame()},
            {"next_sequence", s.playback.frames_emitted()}};
  }

  json execute(const ControlRequest& r) {
    const Clock::time_point now = Clock::now();
    switch (r.cmd) {
      case Command::kLoad: {
        const std::string id = load(scene_read_for_load(r.path), r.scene.empty()
                                                                      ? scene_id_from_path(r.path)
                                                                      : r.scene);
        return scene_summary(*scenes.at(id));
      }
      case Command::kGenerate: {
        if (!options.generate) throw Error(std::string(kGeneratorUnavailable));
        const std::string id =
            r.scene.empty() ? "generated_" + std::to_string(generated + 1) : r.scene;
        check_scene_id(id, "generate");
        const std::string loaded = load(options.generate(r), id);
        if (r.scene.empty()) ++generated;
        return scene_summary(*scenes.at(loaded));
      }
      case Command::kPlay: {
        LoadedScene& s = find(r);
        check_frame(s, r.frame, "play");
        if (s.running()) publish_end(s, "stopped");
        publish_header(s);
        s.playback.play(now, r.rate, r.loop, r.frame, !r.paced);
        s.playback_frames = 0;
        return playback_fields(s);
      }
      case Command::kPause: {
        LoadedScene& s = find(r);
        if (s.playback.state() != PlaybackState::kPlaying)
          fail("pause", "scene '" + s.id + "' is not playing (" + s.state() + ")");
        s.playback.pause();
        return playback_fields(s);
      }
      case Command::kResume: {
        LoadedScene& s = find(r);
        if (s.playback.state() != PlaybackState::kPaused)
          fail("resume", "scene '" + s.id + "' is not paused (" + s.state() + ")");
        s.playback.resume(now);
        return playback_fields(s);
      }
      case Command::kSeek: {
        LoadedScene& s = find(r);
        check_frame(s, r.frame, "seek");
        s.playback.seek(now, r.frame);
        return playback_fields(s);
      }
      case Command::kStop: {
        LoadedScene& s = find(r);
        if (s.running()) publish_end(s, "stopped");
        s.playback.stop();
        return playback_fields(s);
      }
      case Command::kStatus:
        return status_json(status());
      case Command::kList: {
        json list = json::array();
        for (const auto& [id, s] : scenes) {
          json entry = scene_summary(*s);
          entry["state"] = s->state();
          list.push_back(std::move(entry));
        }
        return {{"scenes", std::move(list)}};
      }
      case Command::kSnapshot: {
        LoadedScene& s = find(r);
        json fields = playback_fields(s);
        fields["header"] = s.header_json;
        return fields;
      }
    }
    fail("request", "unhandled command");
  }

  static Scene scene_read_for_load(const std::string& path) {
    try {
      return scene_read(path);
    } catch (const Error& e) {
      fail("load", e.what());
    }
  }

  std::string load(Scene scene, const std::string& id) {
    check_scene_id(id, "load");
    const std::string where = "load: scene '" + id + "'";
    scene_validate(scene, where);
    auto s = std::make_unique<LoadedScene>(std::move(scene), id);
    s->trajectories = scene_trajectories(s->scene, where);
    s->header = scene_header(s->scene, id, s->trajectories ? &*s->trajectories : nullptr, where);
    s->header_json = scene_header_json(s->header);
    s->header_text = scene_header_text(s->header);
    s->frame_topic = frame_topic(id);
    s->scene_topic = scene_topic(id);
    s->end_topic = end_topic(id);
    // Replacing a scene ends its playback; its sequence numbers start again at 0.
    const auto old = scenes.find(id);
    if (old != scenes.end() && old->second->running()) publish_end(*old->second, "stopped");
    publish_header(*s);
    scenes[id] = std::move(s);
    return id;
  }

  StatusMessage status() const {
    StatusMessage m;
    m.time_s = std::chrono::duration<double>(
                   std::chrono::system_clock::now().time_since_epoch()).count();
    m.uptime_s = std::chrono::duration<double>(Clock::now() - started).count();
    m.dropped_messages = dropped;
    for (const auto& [id, s] : scenes) {
      SceneStatus line;
      line.scene = id;
      line.state = s->state();
      line.frame = s->playback.next_frame();
      line.num_frames = s->scene.num_frames();
      line.rate = s->playback.rate();
      line.loop = s->playback.loop();
      line.paced = !s->playback.as_fast();
      line.next_sequence = s->playback.frames_emitted();
      m.scenes.push_back(std::move(line));
    }
    return m;
  }

  // ---- the loop -----------------------------------------------------------------------------

  Clock::time_point next_wake(Clock::time_point now) const {
    Clock::time_point wake = now + kMaxIdleWait;
    if (options.heartbeat_s > 0) wake = std::min(wake, next_heartbeat);
    for (const auto& [id, s] : scenes)
      if (auto deadline = s->playback.next_deadline()) wake = std::min(wake, *deadline);
    return wake;
  }

  // Polls the sockets for at most `wait` and answers what came; true when anything did.
  bool serve_sockets(std::chrono::nanoseconds wait) {
    std::vector<zmq::pollitem_t> items = {{ctl.handle(), 0, ZMQ_POLLIN, 0},
                                          {pub.handle(), 0, ZMQ_POLLIN, 0}};
    if (zap) items.push_back({zap.handle(), 0, ZMQ_POLLIN, 0});
    try {
      if (zmq::poll(items, std::chrono::milliseconds(detail::poll_ms(wait))) == 0) return false;
    } catch (const zmq::error_t& e) {
      if (e.num() == EINTR) return false;  // a signal: the loop looks at stopping next
      throw;
    }
    for (int i = 0; i < kMaxMessagesPerPoll && (items[0].revents & ZMQ_POLLIN); ++i) {
      if (!(ctl.get(zmq::sockopt::events) & ZMQ_POLLIN)) break;
      answer_control();
    }
    for (int i = 0; i < kMaxMessagesPerPoll && (items[1].revents & ZMQ_POLLIN); ++i) {
      if (!(pub.get(zmq::sockopt::events) & ZMQ_POLLIN)) break;
      answer_subscription();
    }
    if (zap && (items[2].revents & ZMQ_POLLIN)) answer_zap();
    return true;
  }

  // Linux wakes a sleeping thread up to its timer slack (50 us by default) late, to batch
  // wake-ups; the loop's sub-millisecond sleeps want their deadline, so run() asks for 1 ns and
  // gives the caller's thread its slack back afterwards.
  struct PreciseSleeps {
#ifdef __linux__
    int previous = prctl(PR_GET_TIMERSLACK, 0, 0, 0, 0);
    PreciseSleeps() { prctl(PR_SET_TIMERSLACK, 1UL, 0, 0, 0); }
    ~PreciseSleeps() {
      if (previous > 0) prctl(PR_SET_TIMERSLACK, static_cast<unsigned long>(previous), 0, 0, 0);
    }
#endif
  };

  // Under a millisecond to go: zmq_poll cannot wait that precisely. A sleep wakes some tens of
  // microseconds late on a busy or virtual machine, so it aims kSpinWindow early and the rest
  // is spun (at 30 Hz that is well under 1 % of a core).
  static void sleep_until_precisely(Clock::time_point wake) {
    constexpr auto kSpinWindow = std::chrono::microseconds(100);
    if (wake - Clock::now() > kSpinWindow) std::this_thread::sleep_until(wake - kSpinWindow);
    while (Clock::now() < wake) {
    }
  }

  void run() {
    const PreciseSleeps precise;
    next_heartbeat = Clock::now();
    while (!stopping.load()) {
      Clock::time_point now = Clock::now();
      for (auto& [id, s] : scenes)
        if (s->playback.state() == PlaybackState::kPlaying) send_frames(*s, now);
      if (options.heartbeat_s > 0 && now >= next_heartbeat) {
        publish_status();
        next_heartbeat = now + std::chrono::duration_cast<Clock::duration>(
                                   std::chrono::duration<double>(options.heartbeat_s));
      }
      now = Clock::now();
      const Clock::time_point wake = next_wake(now);
      if (wake - now >= std::chrono::milliseconds(1)) {
        serve_sockets(wake - now);
      } else if (!serve_sockets(std::chrono::nanoseconds(0))) {
        sleep_until_precisely(wake);
      }
    }
    for (auto& [id, s] : scenes)
      if (s->running()) {
        publish_end(*s, "stopped");
        s->playback.stop();
      }
  }
};

Server::Server(ServerOptions options) : impl_(std::make_unique<Impl>(std::move(options))) {}
Server::~Server() = default;

const std::string& Server::pub_endpoint() const { return impl_->pub_endpoint; }
const std::string& Server::ctl_endpoint() const { return impl_->ctl_endpoint; }

std::string Server::load_file(const std::filesystem::path& path, std::string id) {
  return impl_->load(scene_read(path), id.empty() ? scene_id_from_path(path) : id);
}

std::string Server::load_scene(Scene scene, std::string id) {
  return impl_->load(std::move(scene), id);
}

const SceneHeader* Server::header_of(std::string_view id) const {
  const auto it = impl_->scenes.find(std::string(id));
  return it == impl_->scenes.end() ? nullptr : &it->second->header;
}

void Server::run() { impl_->run(); }
void Server::stop() noexcept { impl_->stopping.store(true); }

std::string Server::handle_request(std::string_view bytes) { return impl_->handle(bytes); }

ServerCounters Server::counters() const {
  ServerCounters c;
  c.frames_sent = impl_->frames_sent;
  c.dropped_messages = impl_->dropped;
  c.requests = impl_->requests;
  c.request_errors = impl_->request_errors;
  c.subscriptions = impl_->subscriptions;
  c.zap_accepted = impl_->zap_accepted;
  c.zap_rejected = impl_->zap_rejected;
  return c;
}

}  // namespace umf::bridge
