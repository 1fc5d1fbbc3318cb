// Topics and the binary frame messages (protocol.h, docs/PROTOCOL.md).
#include "umf/bridge/protocol.h"

#include <bit>
#include <cassert>
#include <cmath>
#include <cstring>

#include "umf/motion/error.h"

namespace umf::bridge {
namespace {

constexpr size_t kJointFloats = kNumJoints * 3;  // per person

[[noreturn]] void fail_at(std::string_view where, const std::string& what) {
  fail(std::string(where), what);
}

// Little-endian scalars, byte by byte: correct on any host, and compilers turn them into
// single loads and stores on little-endian ones.
template <typename U>
void put_le(uint8_t* out, U value) {
  for (size_t i = 0; i < sizeof(U); ++i) out[i] = static_cast<uint8_t>(value >> (8 * i));
}

template <typename U>
U get_le(const uint8_t* in) {
  U value = 0;
  for (size_t i = 0; i < sizeof(U); ++i) value |= static_cast<U>(in[i]) << (8 * i);
  return value;
}

// float32 arrays: one memcpy on little-endian hosts (every machine we run on), a byte swap
// per value elsewhere.
void put_floats(uint8_t* out, const float* values, size_t count) {
  if (count == 0) return;  // an empty vector's data() may be null, which memcpy must not get
  if constexpr (std::endian::native == std::endian::little) {
    std::memcpy(out, values, count * sizeof(float));
  } else {
    for (size_t i = 0; i < count; ++i) put_le(out + 4 * i, std::bit_cast<uint32_t>(values[i]));
  }
}

void get_floats(float* out, const uint8_t* in, size_t count) {
  if (count == 0) return;
  if constexpr (std::endian::native == std::endian::little) {
    std::memcpy(out, in, count * sizeof(float));
  } else {
    for (size_t i = 0; i < count; ++i) out[i] = std::bit_cast<float>(get_le<uint32_t>(in + 4 * i));
  }
}

void check_counts(const FrameHeader& h, std::string_view where) {
  if (h.num_joints != kNumJoints)
    fail_at(where, "frame header: " + std::to_string(h.num_joints) + " joints, expected 22");
  if (h.num_people < 1 || h.num_people > kMaxPeople)
    fail_at(where, "frame header: " + std::to_string(h.num_people) + " people, expected 1.." +
                       std::to_string(kMaxPeople));
  if (!h.has_qpos() && (h.nq != 0 || h.nv != 0))
    fail_at(where, "frame header: nq " + std::to_string(h.nq) + ", nv " + std::to_string(h.nv) +
                       " without the qpos flag, expected 0");
  if (h.has_qpos() && (h.nq < 1 || h.nq > kMaxDofs || h.nv < 1 || h.nv > kMaxDofs))
    fail_at(where, "frame header: nq " + std::to_string(h.nq) + ", nv " + std::to_string(h.nv) +
                       " with the qpos flag, expected 1.." + std::to_string(kMaxDofs));
}

void check_position(const FrameHeader& h, std::string_view where) {
  if (h.frame_index >= static_cast<uint64_t>(kMaxFrames))
    fail_at(where, "frame header: frame index " + std::to_string(h.frame_index) + " beyond the " +
                       std::to_string(kMaxFrames) + "-frame limit");
  if (!std::isfinite(h.time_s) || h.time_s < 0.0)
    fail_at(where, "frame header: time " + std::to_string(h.time_s) + " s, expected >= 0");
}

// Copies a float NpyArray (N, T, k) into float32, checking its shape against the scene's.
std::vector<float> trajectory_floats(const NpyArray& a, const Scene& scene, const char* name,
                                     std::string_view where) {
  const bool fits = a.shape.size() == 3 && a.shape[0] == scene.num_people() &&
                    a.shape[1] == scene.num_frames() && a.shape[2] >= 1 &&
                    a.shape[2] <= static_cast<int64_t>(kMaxDofs);
  if (!fits)
    fail_at(where, std::string(name) + ": shape " + npy_shape_text(a.shape) + ", expected (" +
                       std::to_string(scene.num_people()) + ", " +
                       std::to_string(scene.num_frames()) + ", k) with k in 1..1024");
  // Scene files keep qpos / qvel as float32, so this conversion is exact for them.
  return std::vector<float>(a.data.begin(), a.data.end());
}

}  // namespace

bool valid_scene_id(std::string_view id) {
  if (id.empty() || id.size() > kMaxSceneIdLength) return false;
  for (char c : id) {
    const bool ok = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '-';
    if (!ok) return false;
  }
  return true;
}

void check_scene_id(std::string_view id, std::string_view where) {
  if (valid_scene_id(id)) return;
  // The id may hold anything (control input): show its length, not its bytes.
  fail_at(where, "scene id of " + std::to_string(id.size()) +
                     " bytes is not 1..64 characters of A-Z a-z 0-9 _ -");
}

std::string scene_topic(std::string_view id) { return std::string(kSceneTopicPrefix).append(id); }
std::string frame_topic(std::string_view id) { return std::string(kFrameTopicPrefix).append(id); }
std::string end_topic(std::string_view id) { return std::string(kEndTopicPrefix).append(id); }

std::optional<std::string> topic_scene_id(std::string_view topic, std::string_view prefix) {
  if (!topic.starts_with(prefix)) return std::nullopt;
  const std::string_view id = topic.substr(prefix.size());
  if (!valid_scene_id(id)) return std::nullopt;
  return std::string(id);
}

size_t FrameHeader::payload_floats() const {
  return static_cast<size_t>(num_people) * (3 * size_t{num_joints} + nq + nv);
}

std::array<uint8_t, kFrameHeaderBytes> encode_frame_header(const FrameHeader& h) {
  std::array<uint8_t, kFrameHeaderBytes> out{};
  std::memcpy(out.data(), kFrameMagic.data(), 4);
  put_le<uint16_t>(out.data() + 4, h.version);
  put_le<uint16_t>(out.data() + 6, h.flags);
  put_le<uint64_t>(out.data() + 8, h.sequence);
  put_le<uint64_t>(out.data() + 16, h.frame_index);
  put_le<uint64_t>(out.data() + 24, std::bit_cast<uint64_t>(h.time_s));
  put_le<uint32_t>(out.data() + 32, h.num_people);
  put_le<uint32_t>(out.data() + 36, h.num_joints);
  put_le<uint32_t>(out.data() + 40, h.nq);
  put_le<uint32_t>(out.data() + 44, h.nv);
  return out;
}

FrameHeader decode_frame_header(std::span<const uint8_t> bytes, std::string_view where) {
  if (bytes.size() != kFrameHeaderBytes)
    fail_at(where, "frame header: " + std::to_string(bytes.size()) + " bytes, expected 48");
  if (std::memcmp(bytes.data(), kFrameMagic.data(), 4) != 0)
    fail_at(where, "frame header: bad magic, expected \"UMFF\"");
  const uint8_t* b = bytes.data();
  FrameHeader h;
  h.version = get_le<uint16_t>(b + 4);
  h.flags = get_le<uint16_t>(b + 6);
  h.sequence = get_le<uint64_t>(b + 8);
  h.frame_index = get_le<uint64_t>(b + 16);
  h.time_s = std::bit_cast<double>(get_le<uint64_t>(b + 24));
  h.num_people = get_le<uint32_t>(b + 32);
  h.num_joints = get_le<uint32_t>(b + 36);
  h.nq = get_le<uint32_t>(b + 40);
  h.nv = get_le<uint32_t>(b + 44);
  if (h.version != kProtocolVersion)
    fail_at(where,
            "frame header: protocol version " + std::to_string(h.version) + ", this build reads 1");
  if ((h.flags & ~(kFrameHasQpos | kFrameHasArrays)) != 0)
    fail_at(where, "frame header: reserved flag bits set (flags " + std::to_string(h.flags) + ")");
  check_counts(h, where);
  check_position(h, where);
  return h;
}

size_t FrameArray::floats() const {
  size_t n = 1;
  for (int64_t d : shape) n *= static_cast<size_t>(d);
  return n;
}

size_t SceneTrajectories::array_floats() const {
  size_t n = 0;
  for (const FrameArray& a : arrays) n += a.floats();
  return n;
}

namespace {

// Float32 arrays of shape (N, T, ...) stream with the frames; float64 ones would lose bits.
bool streams_per_frame(const NpyArray& a, const Scene& scene) {
  return a.dtype == DType::kFloat32 && a.shape.size() >= 2 && a.shape[0] == scene.num_people() &&
         a.shape[1] == scene.num_frames() && a.size() > 0;
}

}  // namespace

std::optional<SceneTrajectories> scene_trajectories(const Scene& scene, std::string_view where) {
  const auto qpos = scene.extra_arrays.find("qpos");
  const auto qvel = scene.extra_arrays.find("qvel");
  const bool has_qpos = qpos != scene.extra_arrays.end();
  const bool has_qvel = qvel != scene.extra_arrays.end();
  if (has_qpos != has_qvel) fail_at(where, has_qpos ? "qpos without qvel" : "qvel without qpos");
  SceneTrajectories out;
  out.num_people = scene.num_people();
  out.num_frames = scene.num_frames();
  if (has_qpos) {
    out.qpos = trajectory_floats(qpos->second, scene, "qpos", where);
    out.qvel = trajectory_floats(qvel->second, scene, "qvel", where);
    out.nq = static_cast<uint32_t>(qpos->second.shape[2]);
    out.nv = static_cast<uint32_t>(qvel->second.shape[2]);
  }
  for (const auto& [name, array] : scene.extra_arrays) {  // std::map: a fixed, sorted order
    if (name == "qpos" || name == "qvel") continue;
    if (!streams_per_frame(array, scene)) {
      out.not_streamed.push_back(name);
      continue;
    }
    out.arrays.push_back({name, std::vector<int64_t>(array.shape.begin() + 2, array.shape.end())});
    out.array_values.emplace_back(array.data.begin(), array.data.end());  // exact: float32
  }
  if (!has_qpos && out.arrays.empty() && out.not_streamed.empty()) return std::nullopt;
  return out;
}

void encode_frame(const Scene& scene, const SceneTrajectories* tr, int64_t t, uint64_t sequence,
                  double time_s, EncodedFrame& out) {
  assert(t >= 0 && t < scene.num_frames());
  assert(!tr || (tr->num_people == scene.num_people() && tr->num_frames == scene.num_frames()));
  FrameHeader h;
  const bool qpos = tr && tr->nq > 0, arrays = tr && !tr->arrays.empty();
  h.flags = (qpos ? kFrameHasQpos : 0) | (arrays ? kFrameHasArrays : 0);
  h.sequence = sequence;
  h.frame_index = static_cast<uint64_t>(t);
  h.time_s = time_s;
  h.num_people = static_cast<uint32_t>(scene.num_people());
  h.nq = qpos ? tr->nq : 0;
  h.nv = qpos ? tr->nv : 0;
  out.header = encode_frame_header(h);
  const int N = scene.num_people();
  out.payload.resize(h.payload_bytes() + (arrays ? N * tr->array_floats() * sizeof(float) : 0));

  // Joints of every person, then (N, nq) qpos, then (N, nv) qvel, then each frame array's
  // (N, k) values: one copy per person and array.
  uint8_t* p = out.payload.data();
  for (const Motion& m : scene.people) {
    put_floats(p, m.p_W.data() + t * kJointFloats, kJointFloats);
    p += kJointFloats * sizeof(float);
  }
  const int64_t T = scene.num_frames();
  auto put_block = [&](const std::vector<float>& all, size_t k) {
    for (int n = 0; n < N; ++n, p += k * sizeof(float)) put_floats(p, all.data() + (n * T + t) * k, k);
  };
  if (qpos) {
    put_block(tr->qpos, h.nq);
    put_block(tr->qvel, h.nv);
  }
  if (arrays)
    for (size_t a = 0; a < tr->arrays.size(); ++a) put_block(tr->array_values[a], tr->arrays[a].floats());
}

EncodedFrame encode_frame(const Scene& scene, const SceneTrajectories* trajectories, int64_t t,
                          uint64_t sequence, double time_s) {
  EncodedFrame out;
  encode_frame(scene, trajectories, t, sequence, time_s, out);
  return out;
}

void decode_frame(std::span<const uint8_t> header, std::span<const uint8_t> payload,
                  std::string_view where, DecodedFrame& out) {
  out.header = decode_frame_header(header, where);
  const FrameHeader& h = out.header;
  // Frame arrays have no count in the header (the scene header has their shapes): they make the
  // payload longer by a whole number of floats per person.
  const size_t base = h.payload_bytes(), per_person = 4 * size_t{h.num_people};
  const bool fits = h.has_arrays() ? payload.size() > base && (payload.size() - base) % per_person == 0
                                   : payload.size() == base;
  if (!fits)
    fail_at(where, "frame " + std::to_string(h.frame_index) + ": payload of " +
                       std::to_string(payload.size()) + " bytes, the header announces " +
                       std::to_string(base) + (h.has_arrays() ? " plus frame arrays" : ""));
  const size_t joints = h.num_people * kJointFloats, qpos = h.num_people * h.nq;
  const size_t qvel = h.num_people * h.nv;
  out.joints.resize(joints);
  out.qpos.resize(qpos);
  out.qvel.resize(qvel);
  out.arrays.resize((payload.size() - base) / 4);
  get_floats(out.joints.data(), payload.data(), joints);
  get_floats(out.qpos.data(), payload.data() + 4 * joints, qpos);
  get_floats(out.qvel.data(), payload.data() + 4 * (joints + qpos), qvel);
  get_floats(out.arrays.data(), payload.data() + base, out.arrays.size());
  for (const std::vector<float>* v : {&out.joints, &out.qpos, &out.qvel, &out.arrays})
    for (float x : *v)
      if (!std::isfinite(x))
        fail_at(where, "frame " + std::to_string(h.frame_index) + ": non-finite value");
}

DecodedFrame decode_frame(std::span<const uint8_t> header, std::span<const uint8_t> payload,
                          std::string_view where) {
  DecodedFrame out;
  decode_frame(header, payload, where, out);
  return out;
}

}  // namespace umf::bridge
