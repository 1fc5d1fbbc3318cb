// The bridge's control client and subscriber (client.h).
#include "umf/bridge/client.h"

#include <unordered_map>
#include <vector>
#include <zmq.hpp>

#include "sockets.h"
#include "umf/motion/error.h"

namespace umf::bridge {

using detail::view_of;

// ---- ControlClient --------------------------------------------------------------------------

struct ControlClient::Impl {
  std::string endpoint;
  ClientOptions options;
  zmq::context_t context{1};
  zmq::socket_t socket;

  void open() {
    socket = zmq::socket_t(context, zmq::socket_type::dealer);
    socket.set(zmq::sockopt::linger, 0);
    if (options.curve) detail::set_client_curve(socket, *options.curve);
    detail::connect_endpoint(socket, endpoint);
  }

  std::string exchange(std::string_view bytes) {
    socket.send(zmq::message_t(), zmq::send_flags::sndmore);  // the REQ-style empty delimiter
    socket.send(zmq::buffer(bytes.data(), bytes.size()), zmq::send_flags::none);
    const auto deadline = Clock::now() + options.timeout;
    for (;;) {
      zmq::pollitem_t item{socket.handle(), 0, ZMQ_POLLIN, 0};
      zmq::poll(&item, 1, std::chrono::milliseconds(detail::poll_ms(deadline - Clock::now())));
      if (!(item.revents & ZMQ_POLLIN)) {
        if (Clock::now() < deadline) continue;
        open();  // a late reply must not be read as the answer to the next request
        fail(endpoint, "no reply within " + std::to_string(options.timeout.count()) +
                           " ms (is `umf serve` running there, with the same --curve keys?)");
      }
      std::vector<zmq::message_t> parts;
      detail::receive_parts(socket, parts);
      // [empty delimiter][reply]; anything else is not from a umf server: keep waiting
      if (parts.size() == 2 && parts[0].size() == 0) return std::string(view_of(parts[1]));
    }
  }
};

ControlClient::ControlClient(std::string endpoint, ClientOptions options)
    : impl_(std::make_unique<Impl>()) {
  impl_->endpoint = std::move(endpoint);
  impl_->options = std::move(options);
  impl_->open();
}
ControlClient::~ControlClient() = default;
ControlClient::ControlClient(ControlClient&&) noexcept = default;
ControlClient& ControlClient::operator=(ControlClient&&) noexcept = default;

const std::string& ControlClient::endpoint() const { return impl_->endpoint; }

std::string ControlClient::request_text(std::string_view bytes) { return impl_->exchange(bytes); }

nlohmann::json ControlClient::request(const nlohmann::json& request) {
  const std::string cmd = request.is_object() && request.contains("cmd") && request["cmd"].is_string()
                              ? request["cmd"].get<std::string>()
                              : "request";
  return parse_reply(impl_->exchange(request.dump()), impl_->endpoint + ": " + cmd);
}

nlohmann::json ControlClient::request(const ControlRequest& request) {
  return parse_reply(impl_->exchange(control_request_text(request)),
                     impl_->endpoint + ": " + std::string(command_name(request.cmd)));
}

SceneHeader ControlClient::snapshot_header(std::string_view scene) {
  const nlohmann::json reply = request(nlohmann::json{{"cmd", "snapshot"}, {"scene", scene}});
  if (!reply.contains("header"))
    fail(impl_->endpoint + ": snapshot", "the reply has no scene header");
  return scene_header_from_json(reply["header"], impl_->endpoint + ": snapshot");
}

// ---- Subscriber -----------------------------------------------------------------------------

namespace {

struct SceneTrack {
  std::optional<SceneHeader> header;
  std::optional<uint64_t> last_sequence;
  uint64_t missed = 0;
  uint64_t frames = 0;
};

}  // namespace

struct Subscriber::Impl {
  std::string endpoint;
  zmq::context_t context{1};
  zmq::socket_t socket;
  bool all_scenes = false;
  bool status = false;
  std::vector<std::string> scenes;  // subscribed one by one
  std::unordered_map<std::string, SceneTrack> tracks;
  std::vector<zmq::message_t> parts;

  void subscribe(std::string_view prefix) {
    socket.set(zmq::sockopt::subscribe, std::string(prefix));
  }

  bool wanted(const std::string& id) const {
    if (all_scenes) return true;
    for (const std::string& s : scenes)
      if (s == id) return true;
    return false;
  }

  // Reads one multipart message; false when none is waiting.
  bool read_message() { return detail::receive_parts(socket, parts); }

  // Decodes parts into out; false for a message of a scene (prefix match) not subscribed.
  bool decode(StreamMessage& out) {
    const std::string topic(view_of(parts[0]));
    const std::string where = endpoint + " " + topic;
    if (parts.size() != 3) fail(where, "expected 3 message parts, got " + std::to_string(parts.size()));
    const std::string_view head = view_of(parts[1]);
    if (topic == kStatusTopic) {
      if (!status) return false;
      out.kind = MessageKind::kStatus;
      out.scene.clear();
      out.status = parse_status_message(head, where);
      return true;
    }
    if (auto id = topic_scene_id(topic, kFrameTopicPrefix)) {
      if (!wanted(*id)) return false;
      decode_frame_into(*id, where, out);
      return true;
    }
    if (auto id = topic_scene_id(topic, kSceneTopicPrefix)) {
      if (!wanted(*id)) return false;
      out.kind = MessageKind::kScene;
      out.scene = *id;
      out.header = parse_scene_header(head, where);
      if (out.header.scene != *id) fail(where, "header of scene '" + out.header.scene + "'");
      tracks[*id].header = out.header;
      return true;
    }
    if (auto id = topic_scene_id(topic, kEndTopicPrefix)) {
      if (!wanted(*id)) return false;
      out.kind = MessageKind::kEnd;
      out.scene = *id;
      out.end = parse_end_message(head, where);
      return true;
    }
    return false;  // a topic of a later protocol version under a subscribed prefix
  }

  void decode_frame_into(const std::string& id, const std::string& where, StreamMessage& out) {
    const auto* h = static_cast<const uint8_t*>(parts[1].data());
    const auto* p = static_cast<const uint8_t*>(parts[2].data());
    decode_frame({h, parts[1].size()}, {p, parts[2].size()}, where, out.frame);
    out.kind = MessageKind::kFrame;
    out.scene = id;
    SceneTrack& track = tracks[id];
    const FrameHeader& f = out.frame.header;
    if (track.header) {
      const SceneHeader& s = *track.header;
      if (f.num_people != static_cast<uint32_t>(s.num_people) || f.nq != s.nq || f.nv != s.nv ||
          static_cast<int64_t>(f.frame_index) >= s.num_frames)
        fail(where, "frame " + std::to_string(f.frame_index) + " does not fit the scene header (" +
                        std::to_string(f.num_people) + " people, nq " + std::to_string(f.nq) +
                        "; header: " + std::to_string(s.num_people) + ", " + std::to_string(s.nq) +
                        ", " + std::to_string(s.num_frames) + " frames)");
    }
    // Sequence numbers restart only when the scene is loaded anew (docs/PROTOCOL.md, section 5).
    out.missed = 0;
    if (track.last_sequence && f.sequence > *track.last_sequence)
      out.missed = f.sequence - *track.last_sequence - 1;
    track.missed += out.missed;
    track.last_sequence = f.sequence;
    ++track.frames;
  }
};

Subscriber::Subscriber(std::string endpoint, ClientOptions options)
    : impl_(std::make_unique<Impl>()) {
  impl_->endpoint = std::move(endpoint);
  impl_->socket = zmq::socket_t(impl_->context, zmq::socket_type::sub);
  impl_->socket.set(zmq::sockopt::linger, 0);
  impl_->socket.set(zmq::sockopt::rcvhwm, options.receive_hwm);
  if (options.curve) detail::set_client_curve(impl_->socket, *options.curve);
  detail::connect_endpoint(impl_->socket, impl_->endpoint);
}
Subscriber::~Subscriber() = default;
Subscriber::Subscriber(Subscriber&&) noexcept = default;
Subscriber& Subscriber::operator=(Subscriber&&) noexcept = default;

const std::string& Subscriber::endpoint() const { return impl_->endpoint; }

void Subscriber::subscribe_scene(std::string_view id) {
  check_scene_id(id, impl_->endpoint + ": subscribe");
  impl_->scenes.emplace_back(id);
  // The header topic last: the server answers it with the header, and once that arrives the
  // frame and end subscriptions (sent before it on the same connection) are in place too.
  impl_->subscribe(frame_topic(id));
  impl_->subscribe(end_topic(id));
  impl_->subscribe(scene_topic(id));
}

void Subscriber::subscribe_all_scenes() {
  impl_->all_scenes = true;
  impl_->subscribe(kFrameTopicPrefix);
  impl_->subscribe(kEndTopicPrefix);
  impl_->subscribe(kSceneTopicPrefix);
}

void Subscriber::subscribe_status() {
  impl_->status = true;
  impl_->subscribe(kStatusTopic);
}

bool Subscriber::receive(StreamMessage& out, std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  for (;;) {
    while (impl_->read_message()) {
      if (impl_->decode(out)) {
        out.received = Clock::now();
        return true;
      }
    }
    const auto left = deadline - Clock::now();
    if (left <= Clock::duration::zero()) return false;
    zmq::pollitem_t item{impl_->socket.handle(), 0, ZMQ_POLLIN, 0};
    // at least 1 ms so that a sub-millisecond remainder still waits instead of spinning
    zmq::poll(&item, 1, std::chrono::milliseconds(std::max(1L, detail::poll_ms(left))));
  }
}

SceneHeader Subscriber::wait_for_header(std::string_view id, std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  StreamMessage message;
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    if (left.count() <= 0 || !receive(message, left))
      fail(impl_->endpoint, "no header of scene '" + std::string(id) + "' within " +
                                std::to_string(timeout.count()) +
                                " ms (is it loaded? `umf serve` lists its scenes at start)");
    if (message.kind == MessageKind::kScene && message.scene == id) return message.header;
  }
}

const SceneHeader* Subscriber::header_of(std::string_view id) const {
  const auto it = impl_->tracks.find(std::string(id));
  return it != impl_->tracks.end() && it->second.header ? &*it->second.header : nullptr;
}

uint64_t Subscriber::missed_messages(std::string_view id) const {
  const auto it = impl_->tracks.find(std::string(id));
  return it == impl_->tracks.end() ? 0 : it->second.missed;
}

uint64_t Subscriber::frames_received(std::string_view id) const {
  const auto it = impl_->tracks.find(std::string(id));
  return it == impl_->tracks.end() ? 0 : it->second.frames;
}

}  // namespace umf::bridge
