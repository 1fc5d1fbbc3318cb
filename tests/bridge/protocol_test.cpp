// Tests for protocol.h and recorder.h: topics, the binary frame message (its bytes pinned),
// the JSON scene / end / status messages, and rebuilding a scene from its frames.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <random>
#include <sstream>

#include "errors.h"
#include "test_paths.h"
#include "umf/bridge/protocol.h"
#include "umf/bridge/recorder.h"
#include "umf/motion/scene_io.h"

namespace umf::bridge {
namespace {

using nlohmann::json;
using test::error_of;
using Bytes = std::vector<uint8_t>;

constexpr uint32_t kNq = 70, kNv = 69;  // umf's humanoid (retarget/hinges.h)

std::vector<std::string> numbered_names(const char* stem, uint32_t count) {
  std::vector<std::string> names;
  for (uint32_t i = 0; i < count; ++i) names.push_back(std::string(stem).append(std::to_string(i)));
  return names;
}

// A scene of N people and T frames with distinct, non-round float32 values everywhere; with
// `retargeted`, qpos / qvel arrays and metadata shaped as `umf retarget` writes them.
Scene synthetic_scene(int N, int64_t T, bool retargeted, uint32_t seed = 7) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-2.f, 2.f);
  Scene scene;
  for (int n = 0; n < N; ++n) {
    Motion m(T, 30.0);
    for (float& x : m.p_W) x = u(rng);
    scene.people.push_back(std::move(m));
  }
  scene.texts = {"two people shake hands", "a greeting"};
  scene.seed = 12345678901234567ull;
  scene.model = "umf-test";
  scene.source = {{"kind", "synthetic"}, {"seed", seed}};
  if (!retargeted) return scene;
  for (const auto& [name, k] : {std::pair{"qpos", kNq}, std::pair{"qvel", kNv}}) {
    NpyArray a;
    a.shape = {N, T, k};
    for (int64_t i = 0; i < N * T * k; ++i) a.data.push_back(u(rng));  // float32 values
    scene.extra_arrays[name] = std::move(a);
  }
  scene.extra_meta["qpos_names"] = numbered_names("q", kNq);
  scene.extra_meta["qvel_names"] = numbered_names("v", kNv);
  scene.extra_meta["humanoid_recipes"] = json::array();
  for (int n = 0; n < N; ++n)
    scene.extra_meta["humanoid_recipes"].push_back({{"foot_pitch_rad", 0.1 * n}});
  return scene;
}

// The scene's frames as received: encoded, then decoded (sequence = frame index).
std::vector<DecodedFrame> stream_of(const Scene& scene) {
  const auto tr = scene_trajectories(scene, "test");
  std::vector<DecodedFrame> frames;
  EncodedFrame e;
  for (int64_t t = 0; t < scene.num_frames(); ++t) {
    encode_frame(scene, tr ? &*tr : nullptr, t, t, t / scene.fps(), e);
    frames.push_back(decode_frame(e.header, e.payload, "test"));
  }
  return frames;
}

SceneHeader header_of(const Scene& scene, const std::string& id) {
  const auto tr = scene_trajectories(scene, "test");
  return parse_scene_header(scene_header_text(scene_header(scene, id, tr ? &*tr : nullptr, "t")),
                            "test");
}

Bytes file_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return Bytes(std::istreambuf_iterator<char>(in), {});
}

// --- topics ---------------------------------------------------------------------------------

TEST(ProtocolTopics, NamesAndIds) {
  EXPECT_EQ(scene_topic("s1"), "umf.scene.s1");
  EXPECT_EQ(frame_topic("s1"), "umf.frame.s1");
  EXPECT_EQ(end_topic("s1"), "umf.end.s1");
  EXPECT_EQ(kStatusTopic, "umf.status");
  EXPECT_TRUE(valid_scene_id("walk_01-B"));
  EXPECT_TRUE(valid_scene_id(std::string(64, 'a')));
  for (const std::string bad : {"", "a.b", "a b", "s\xc3\xa9", "s/1"})
    EXPECT_FALSE(valid_scene_id(bad)) << bad;
  EXPECT_FALSE(valid_scene_id(std::string("a\0b", 3)));
  EXPECT_FALSE(valid_scene_id(std::string(65, 'a')));
  EXPECT_EQ(error_of([] { check_scene_id("a.b", "ctl"); }),
            "ctl: scene id of 3 bytes is not 1..64 characters of A-Z a-z 0-9 _ -");
}

TEST(ProtocolTopics, PrefixSubscriptionsAreResolvedByExactIds) {
  // ZeroMQ delivers umf.frame.s10 to a subscriber of "umf.frame.s1": the id tells them apart.
  EXPECT_EQ(topic_scene_id("umf.frame.s10", kFrameTopicPrefix), "s10");
  EXPECT_NE(topic_scene_id("umf.frame.s10", kFrameTopicPrefix), "s1");
  EXPECT_EQ(topic_scene_id("umf.frame.", kFrameTopicPrefix), std::nullopt);
  EXPECT_EQ(topic_scene_id("umf.scene.s1", kFrameTopicPrefix), std::nullopt);
  EXPECT_EQ(topic_scene_id("umf.frame.s1.x", kFrameTopicPrefix), std::nullopt);
}

// --- frame header ---------------------------------------------------------------------------

FrameHeader sample_header() {
  FrameHeader h;
  h.flags = kFrameHasQpos;
  h.sequence = 0x0102030405060708ull;
  h.frame_index = 5;
  h.time_s = 0.25;
  h.num_people = 2;
  h.nq = kNq;
  h.nv = kNv;
  return h;
}

TEST(ProtocolFrameHeader, RoundTrip) {
  const FrameHeader h = sample_header();
  const auto bytes = encode_frame_header(h);
  const FrameHeader back = decode_frame_header(bytes, "test");
  EXPECT_EQ(back.version, 1);
  EXPECT_EQ(back.flags, h.flags);
  EXPECT_EQ(back.sequence, h.sequence);
  EXPECT_EQ(back.frame_index, h.frame_index);
  EXPECT_EQ(back.time_s, h.time_s);
  EXPECT_EQ(back.num_people, 2u);
  EXPECT_EQ(back.num_joints, 22u);
  EXPECT_EQ(back.nq, kNq);
  EXPECT_EQ(back.nv, kNv);
  EXPECT_EQ(back.payload_bytes(), 4u * 2 * (66 + 70 + 69));
}

// The bytes of docs/PROTOCOL.md's worked example: 1 person, frame 5 at 0.25 s, sequence
// 0x0102030405060708, no qpos; joint 0 at (1, -2, 0), joint 21's z = 0.5, all else 0.
TEST(ProtocolFrameLayout, BytesArePinned) {
  Scene scene;
  scene.people.emplace_back(6, 20.0);
  Motion& m = scene.people[0];
  m.joint(5, 0) = Eigen::Vector3f(1.f, -2.f, 0.f);
  m.joint(5, 21).z() = 0.5f;
  const EncodedFrame e = encode_frame(scene, nullptr, 5, 0x0102030405060708ull, 0.25);

  const Bytes expected_header = {
      'U',  'M',  'F',  'F',                           // 0: magic
      0x01, 0x00,                                      // 4: version 1
      0x00, 0x00,                                      // 6: flags
      0x08, 0x07, 0x06, 0x05, 0x04, 0x03, 0x02, 0x01,  // 8: sequence
      0x05, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,  // 16: frame index 5
      0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xD0, 0x3F,  // 24: time 0.25 (f64)
      0x01, 0x00, 0x00, 0x00,                          // 32: N = 1
      0x16, 0x00, 0x00, 0x00,                          // 36: 22 joints
      0x00, 0x00, 0x00, 0x00,                          // 40: nq = 0
      0x00, 0x00, 0x00, 0x00,                          // 44: nv = 0
  };
  EXPECT_EQ(Bytes(e.header.begin(), e.header.end()), expected_header);

  Bytes expected_payload(264, 0);  // 22 x 3 float32
  const Bytes one = {0x00, 0x00, 0x80, 0x3F}, minus_two = {0x00, 0x00, 0x00, 0xC0},
              half = {0x00, 0x00, 0x00, 0x3F};
  std::copy(one.begin(), one.end(), expected_payload.begin() + 0);              // joint 0 x
  std::copy(minus_two.begin(), minus_two.end(), expected_payload.begin() + 4);  // joint 0 y
  std::copy(half.begin(), half.end(), expected_payload.begin() + 260);          // joint 21 z
  EXPECT_EQ(e.payload, expected_payload);
}

// docs/PROTOCOL.md's worked example shows the same 48 header bytes as hex: read them from there.
TEST(ProtocolFrameLayout, DocumentedExampleMatchesTheEncoder) {
  std::ifstream doc(test::source_dir() / "docs" / "PROTOCOL.md");
  ASSERT_TRUE(doc) << "docs/PROTOCOL.md not found";
  std::string line;
  while (std::getline(doc, line) && line != "header (48 bytes):") {
  }
  Bytes documented;
  for (int k = 0; k < 2 && std::getline(doc, line); ++k) {
    std::istringstream hex(line);
    std::string byte;
    while (hex >> byte) documented.push_back(static_cast<uint8_t>(std::stoul(byte, nullptr, 16)));
  }
  FrameHeader h;
  h.sequence = 0x0102030405060708ull;
  h.frame_index = 5;
  h.time_s = 0.25;
  h.num_people = 1;
  const auto encoded = encode_frame_header(h);
  EXPECT_EQ(documented, Bytes(encoded.begin(), encoded.end()));
}

TEST(ProtocolFrameLayout, QposAndQvelFollowAllJoints) {
  const Scene scene = synthetic_scene(2, 4, true);
  const auto tr = scene_trajectories(scene, "test");
  const EncodedFrame e = encode_frame(scene, &*tr, 3, 9, 0.1);
  ASSERT_EQ(e.payload.size(), 4u * 2 * (66 + 70 + 69));
  EXPECT_EQ(e.header[6], kFrameHasQpos);
  const auto float_at = [&](size_t index) {
    float x;
    std::memcpy(&x, e.payload.data() + 4 * index, 4);
    return x;
  };
  const NpyArray& qpos = scene.extra_arrays.at("qpos");
  const NpyArray& qvel = scene.extra_arrays.at("qvel");
  EXPECT_EQ(float_at(66), scene.people[1].p_W[3 * 66]);                   // person 1, joint 0 x
  EXPECT_EQ(float_at(132), static_cast<float>(qpos.data[3 * 70]));        // qpos[0][t]
  EXPECT_EQ(float_at(202), static_cast<float>(qpos.data[(4 + 3) * 70]));  // qpos[1][t]
  EXPECT_EQ(float_at(272), static_cast<float>(qvel.data[3 * 69]));        // qvel[0][t]
  EXPECT_EQ(float_at(341), static_cast<float>(qvel.data[(4 + 3) * 69]));  // qvel[1][t]
}

// Encoded bytes of a header after `edit` changed them.
template <typename Edit>
Bytes edited_header(Edit edit) {
  const auto good = encode_frame_header(sample_header());
  Bytes b(good.begin(), good.end());
  edit(b);
  return b;
}

void put_u32(Bytes& b, size_t offset, uint32_t v) { std::memcpy(b.data() + offset, &v, 4); }
void put_f64(Bytes& b, size_t offset, double v) { std::memcpy(b.data() + offset, &v, 8); }

TEST(ProtocolFrameHeader, RejectsEveryMalformedField) {
  const std::vector<std::pair<Bytes, std::string>> cases = {
      {Bytes(47, 0), "frame header: 47 bytes, expected 48"},
      {edited_header([](Bytes& b) { b.push_back(0); }), "49 bytes, expected 48"},
      {edited_header([](Bytes& b) { b[0] = 'X'; }), "bad magic"},
      {edited_header([](Bytes& b) { b[4] = 2; }), "protocol version 2, this build reads 1"},
      {edited_header([](Bytes& b) { b[6] = 4; }), "reserved flag bits set (flags 4)"},
      {edited_header([](Bytes& b) { b[7] = 0x80; }), "reserved flag bits set"},
      {edited_header([](Bytes& b) { put_u32(b, 36, 21); }), "21 joints, expected 22"},
      {edited_header([](Bytes& b) { put_u32(b, 32, 0); }), "0 people, expected 1..64"},
      {edited_header([](Bytes& b) { put_u32(b, 32, 65); }), "65 people, expected 1..64"},
      {edited_header([](Bytes& b) { put_u32(b, 32, 0xFFFFFFFF); }), "people, expected 1..64"},
      {edited_header([](Bytes& b) { b[6] = 0; }), "nq 70, nv 69 without the qpos flag"},
      {edited_header([](Bytes& b) { put_u32(b, 40, 0); }), "nq 0, nv 69 with the qpos flag"},
      {edited_header([](Bytes& b) { put_u32(b, 44, 5000); }), "nv 5000 with the qpos flag"},
      {edited_header([](Bytes& b) { put_u32(b, 40, 1025); }), "expected 1..1024"},
      {edited_header([](Bytes& b) { std::memset(b.data() + 16, 0xFF, 8); }),
       "frame index 18446744073709551615 beyond the 1000000-frame limit"},
      {edited_header([](Bytes& b) { put_f64(b, 24, std::nan("")); }), "time nan s"},
      {edited_header([](Bytes& b) { put_f64(b, 24, -1.0); }), "time -1.000000 s"},
      {edited_header([](Bytes& b) { put_f64(b, 24, INFINITY); }), "time inf s"},
  };
  for (const auto& [bytes, expected] : cases) {
    const std::string error = error_of([&] { decode_frame_header(bytes, "tcp://h:1"); });
    EXPECT_EQ(error.rfind("tcp://h:1: frame header: ", 0), 0u) << error;
    EXPECT_NE(error.find(expected), std::string::npos) << error << " / " << expected;
    EXPECT_EQ(error.find('\n'), std::string::npos) << error;
  }
}

TEST(ProtocolFrame, RejectsPayloadOfTheWrongSizeOrWithNonFiniteValues) {
  const Scene scene = synthetic_scene(2, 3, true);
  const auto tr = scene_trajectories(scene, "test");
  EncodedFrame e = encode_frame(scene, &*tr, 1, 1, 1 / 30.0);
  Bytes payload = e.payload;
  payload.pop_back();
  EXPECT_EQ(error_of([&] { decode_frame(e.header, payload, "sub"); }),
            "sub: frame 1: payload of 1639 bytes, the header announces 1640");
  payload.resize(e.payload.size() + 4);
  EXPECT_EQ(error_of([&] { decode_frame(e.header, payload, "sub"); }),
            "sub: frame 1: payload of 1644 bytes, the header announces 1640");
  EXPECT_EQ(error_of([&] { decode_frame(e.header, {}, "sub"); }),
            "sub: frame 1: payload of 0 bytes, the header announces 1640");
  for (size_t at : {size_t{0}, size_t{4 * 132}, e.payload.size() - 4}) {
    payload = e.payload;
    const float nan = std::numeric_limits<float>::quiet_NaN();
    std::memcpy(payload.data() + at, &nan, 4);
    EXPECT_EQ(error_of([&] { decode_frame(e.header, payload, "sub"); }),
              "sub: frame 1: non-finite value");
  }
}

TEST(ProtocolFrame, RoundTripsJointsOnly) {
  const Scene scene = synthetic_scene(3, 5, false);
  const std::vector<DecodedFrame> frames = stream_of(scene);
  for (int64_t t = 0; t < 5; ++t) {
    const DecodedFrame& f = frames[t];
    EXPECT_FALSE(f.header.has_qpos());
    EXPECT_EQ(f.header.frame_index, static_cast<uint64_t>(t));
    EXPECT_EQ(f.header.time_s, t / 30.0);
    EXPECT_TRUE(f.qpos.empty() && f.qvel.empty());
    for (int n = 0; n < 3; ++n)
      EXPECT_TRUE(std::equal(f.joints.begin() + n * 66, f.joints.begin() + (n + 1) * 66,
                             scene.people[n].p_W.begin() + t * 66));
  }
}

TEST(ProtocolFrame, RoundTripsARetargetedScene) {
  const Scene scene = synthetic_scene(2, 6, true);
  const std::vector<DecodedFrame> frames = stream_of(scene);
  const NpyArray& qpos = scene.extra_arrays.at("qpos");
  const NpyArray& qvel = scene.extra_arrays.at("qvel");
  for (int64_t t = 0; t < 6; ++t) {
    ASSERT_TRUE(frames[t].header.has_qpos());
    ASSERT_EQ(frames[t].qpos.size(), 2u * kNq);
    ASSERT_EQ(frames[t].qvel.size(), 2u * kNv);
    for (int n = 0; n < 2; ++n) {
      for (uint32_t i = 0; i < kNq; ++i)
        ASSERT_EQ(frames[t].qpos[n * kNq + i], qpos.data[(n * 6 + t) * kNq + i]);
      for (uint32_t i = 0; i < kNv; ++i)
        ASSERT_EQ(frames[t].qvel[n * kNv + i], qvel.data[(n * 6 + t) * kNv + i]);
    }
  }
}

// A scene with a further per-frame array (as `umf retarget` adds retarget_error_m) and one that
// cannot be streamed (float64).
Scene scene_with_arrays(int N, int64_t T) {
  Scene scene = synthetic_scene(N, T, true);
  NpyArray error;
  error.shape = {N, T, 22};
  for (int64_t i = 0; i < N * T * 22; ++i) error.data.push_back(0.25f * static_cast<float>(i));
  scene.extra_arrays["retarget_error_m"] = std::move(error);
  NpyArray f64;
  f64.shape = {N, T, 3};
  f64.dtype = DType::kFloat64;
  f64.data.assign(N * T * 3, 0.1);
  scene.extra_arrays["precise"] = std::move(f64);
  scene.extra_meta["humanoids"] = json::array({"<mujoco/>", "<mujoco/>"});
  return scene;
}

TEST(ProtocolFrame, FrameArraysFollowQposAndQvel) {
  const Scene scene = scene_with_arrays(2, 5);
  const auto tr = scene_trajectories(scene, "test");
  ASSERT_TRUE(tr.has_value());
  ASSERT_EQ(tr->arrays.size(), 1u);
  EXPECT_EQ(tr->arrays[0], (FrameArray{"retarget_error_m", {22}}));
  EXPECT_EQ(tr->not_streamed, std::vector<std::string>{"precise"});
  const EncodedFrame e = encode_frame(scene, &*tr, 3, 3, 0.1);
  EXPECT_EQ(e.payload.size(), 4u * 2 * (66 + kNq + kNv + 22));
  const DecodedFrame d = decode_frame(e.header, e.payload, "test");
  EXPECT_EQ(d.header.flags, kFrameHasQpos | kFrameHasArrays);
  ASSERT_EQ(d.arrays.size(), 44u);
  for (int n = 0; n < 2; ++n)
    for (int j = 0; j < 22; ++j)
      EXPECT_EQ(d.arrays[n * 22 + j], 0.25f * static_cast<float>((n * 5 + 3) * 22 + j));
  EXPECT_EQ(d.qvel.size(), 2u * kNv);  // the arrays are not read as qvel

  // the flag needs a whole number of extra floats per person, and extra bytes need the flag
  std::vector<uint8_t> odd = e.payload;
  odd.resize(odd.size() - 4);
  EXPECT_NE(error_of([&] { decode_frame(e.header, odd, "sub"); }).find("plus frame arrays"),
            std::string::npos);
  const Scene retargeted = synthetic_scene(2, 5, true);
  const auto qpos_only = scene_trajectories(retargeted, "t");
  EncodedFrame plain = encode_frame(retargeted, &*qpos_only, 3, 3, 0.1);
  plain.payload.resize(plain.payload.size() + 8);
  EXPECT_NE(error_of([&] { decode_frame(plain.header, plain.payload, "sub"); }).find("announces"),
            std::string::npos);
}

TEST(ProtocolRecorder, FrameArraysAndExtraMetaComeBack) {
  Scene source = scene_with_arrays(2, 7);
  const SceneHeader header = header_of(source, "pair");
  EXPECT_EQ(header.extra_meta["humanoids"].size(), 2u);
  EXPECT_EQ(header.not_streamed, std::vector<std::string>{"precise"});
  SceneRecorder recorder(header, "sub");
  for (const DecodedFrame& f : stream_of(source)) recorder.add(f);
  source.extra_arrays.erase("precise");  // not streamed: the one thing a recording lacks
  const auto dir = test::scratch_dir();
  scene_write(dir / "source.npz", source);
  scene_write(dir / "recorded.npz", recorder.scene());
  EXPECT_EQ(file_bytes(dir / "recorded.npz"), file_bytes(dir / "source.npz"));
}

TEST(ProtocolFrame, ReusedBuffersDoNotReallocate) {
  const Scene scene = synthetic_scene(2, 10, true);
  const auto tr = scene_trajectories(scene, "test");
  EncodedFrame e;
  DecodedFrame d;
  encode_frame(scene, &*tr, 0, 0, 0.0, e);
  decode_frame(e.header, e.payload, "test", d);
  const uint8_t* payload = e.payload.data();
  const float* joints = d.joints.data();
  for (int64_t t = 1; t < 10; ++t) {
    encode_frame(scene, &*tr, t, t, t / 30.0, e);
    decode_frame(e.header, e.payload, "test", d);
    EXPECT_EQ(e.payload.data(), payload);
    EXPECT_EQ(d.joints.data(), joints);
  }
}

TEST(ProtocolFrame, TrajectoriesMustFitTheScene) {
  Scene scene = synthetic_scene(2, 4, true);
  scene.extra_arrays.erase("qvel");
  EXPECT_EQ(error_of([&] { scene_trajectories(scene, "a.npz"); }), "a.npz: qpos without qvel");
  scene = synthetic_scene(2, 4, true);
  scene.extra_arrays["qvel"].shape = {2, 3, 92};
  EXPECT_EQ(error_of([&] { scene_trajectories(scene, "a.npz"); }),
            "a.npz: qvel: shape (2, 3, 92), expected (2, 4, k) with k in 1..1024");
  EXPECT_FALSE(scene_trajectories(synthetic_scene(1, 2, false), "a.npz").has_value());
}

// --- JSON messages --------------------------------------------------------------------------

TEST(ProtocolSceneHeader, RoundTripsARetargetedScene) {
  const Scene scene = synthetic_scene(2, 6, true);
  const auto tr = scene_trajectories(scene, "test");
  const std::string text = scene_header_text(scene_header(scene, "pair", &*tr, "test"));
  const json j = json::parse(text);
  EXPECT_EQ(j["protocol"], 1);
  EXPECT_EQ(j["joint_names"][21], "right_wrist");
  EXPECT_EQ(j["parents"][0], -1);
  EXPECT_EQ(j["nq"], 70);
  EXPECT_EQ(j["seed"].get<uint64_t>(), 12345678901234567ull);

  const SceneHeader h = parse_scene_header(text, "test");
  EXPECT_EQ(h.scene, "pair");
  EXPECT_EQ(h.num_people, 2);
  EXPECT_EQ(h.num_frames, 6);
  EXPECT_EQ(h.fps, 30.0);
  EXPECT_EQ(h.nq, kNq);
  EXPECT_EQ(h.nv, kNv);
  EXPECT_EQ(h.qpos_names, numbered_names("q", kNq));
  EXPECT_EQ(h.qvel_names, numbered_names("v", kNv));
  EXPECT_EQ(h.texts, scene.texts);
  EXPECT_EQ(h.seed, scene.seed);
  EXPECT_EQ(h.model, "umf-test");
  EXPECT_EQ(h.source, scene.source);
  EXPECT_EQ(h.humanoid_recipes, scene.extra_meta["humanoid_recipes"]);
}

TEST(ProtocolSceneHeader, ScenesNotRetargetedHaveNullNames) {
  Scene scene = synthetic_scene(1, 3, false);
  scene.seed.reset();
  scene.model.clear();
  const json j = json::parse(scene_header_text(scene_header(scene, "a", nullptr, "t")));
  EXPECT_EQ(j["nq"], 0);
  EXPECT_TRUE(j["qpos_names"].is_null());
  EXPECT_TRUE(j["qvel_names"].is_null());
  EXPECT_TRUE(j["seed"].is_null());
  EXPECT_TRUE(j["model"].is_null());
  EXPECT_TRUE(j["humanoid_recipes"].is_null());
  const SceneHeader h = parse_scene_header(j.dump(), "t");
  EXPECT_TRUE(h.qpos_names.empty());
  EXPECT_FALSE(h.seed.has_value());
  EXPECT_EQ(h.model, "");
}

TEST(ProtocolSceneHeader, NamesMustMatchTheSizes) {
  Scene scene = synthetic_scene(1, 3, true);
  scene.extra_meta["qpos_names"] = numbered_names("q", 69);
  const auto tr = scene_trajectories(scene, "test");
  EXPECT_EQ(error_of([&] { scene_header(scene, "a", &*tr, "a.npz"); }),
            "a.npz: qpos_names: 69 names for 70 values");
  EXPECT_EQ(error_of([&] { scene_header(scene, "a/b", &*tr, "a.npz"); }),
            "a.npz: scene id of 3 bytes is not 1..64 characters of A-Z a-z 0-9 _ -");
}

TEST(ProtocolSceneHeader, RejectsMalformedMessages) {
  const Scene scene = synthetic_scene(2, 6, true);
  const auto tr = scene_trajectories(scene, "test");
  const json good = scene_header_json(scene_header(scene, "pair", &*tr, "test"));
  const auto with = [&](const char* key, json value) {
    json j = good;
    j[key] = std::move(value);
    return j.dump();
  };
  const auto without = [&](const char* key) {
    json j = good;
    j.erase(key);
    return j.dump();
  };
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"{", "not valid JSON"},
      {"[1]", "expected a JSON object"},
      {"{\"protocol\": 1, \"x\": \"\xff\"}", "not valid UTF-8 (byte 22)"},
      {with("protocol", 2), "protocol version 2, this build reads 1"},
      {without("protocol"), "key 'protocol': missing"},
      {with("scene", "a b"), "scene id of 3 bytes"},
      {with("num_people", 0), "key 'num_people': expected a whole number in 1..64"},
      {with("num_frames", "6"),
       "key 'num_frames': expected a whole number in 1..1000000, got "
       "string"},
      {with("fps", 0), "key 'fps': expected a number in (0.0, 1000.0]"},
      {with("fps", -30.5), "key 'fps'"},
      {with("joint_names", json::array({"pelvis"})), "joint_names are not the 22 SMPL joints"},
      {with("parents", json::array({-1})), "parents are not the SMPL-22 tree"},
      {with("nv", 0), "nq 70 and nv 0: both or neither must be 0"},
      {with("nq", 71), "qpos_names: 70 names, nq is 71"},
      {with("qvel_names", json::array({1, 2})), "key 'qvel_names': expected an array of strings"},
      {with("texts", "hello"), "key 'texts': expected an array of strings"},
      {with("seed", -1), "key 'seed': expected a whole number in 0..2^64-1"},
      {with("source", 3), "key 'source': expected an object"},
      {with("humanoid_recipes", json::array()), "expected one recipe per person"},
  };
  for (const auto& [text, expected] : cases) {
    const std::string error = error_of([&] { parse_scene_header(text, "sub"); });
    EXPECT_EQ(error.rfind("sub: scene header: ", 0), 0u) << error;
    EXPECT_NE(error.find(expected), std::string::npos) << error << " / " << expected;
  }
  // Keys this version does not know are later additions: ignored.
  EXPECT_EQ(parse_scene_header(with("future_key", {{"a", 1}}), "sub").scene, "pair");
}

TEST(ProtocolEndMessage, RoundTrip) {
  EndMessage e;
  e.scene = "s1";
  e.frames_sent = 120;
  e.last_sequence = 619;
  e.reason = "stopped";
  const EndMessage back = parse_end_message(end_message_text(e), "sub");
  EXPECT_EQ(back.scene, "s1");
  EXPECT_EQ(back.frames_sent, 120u);
  EXPECT_EQ(back.last_sequence, 619u);
  EXPECT_EQ(back.reason, "stopped");
  e.frames_sent = 0;
  e.last_sequence.reset();
  EXPECT_TRUE(json::parse(end_message_text(e))["last_sequence"].is_null());
  EXPECT_FALSE(parse_end_message(end_message_text(e), "sub").last_sequence.has_value());
  EXPECT_EQ(error_of([] { parse_end_message("{\"protocol\": 1, \"scene\": \"s1\"}", "sub"); }),
            "sub: end message: key 'frames_sent': missing");
}

TEST(ProtocolStatusMessage, RoundTrip) {
  StatusMessage s;
  s.time_s = 1.7e9 + 0.125;
  s.uptime_s = 12.5;
  s.dropped_messages = 3;
  SceneStatus a;
  a.scene = "s1";
  a.state = "playing";
  a.frame = 17;
  a.num_frames = 120;
  a.rate = 2.5;
  a.loop = true;
  a.paced = false;
  a.next_sequence = 400;
  s.scenes = {a, a};
  s.scenes[1].scene = "s2";
  s.scenes[1].state = "paused";
  const StatusMessage back = parse_status_message(status_message_text(s), "sub");
  EXPECT_EQ(back.time_s, s.time_s);
  EXPECT_EQ(back.uptime_s, 12.5);
  EXPECT_EQ(back.dropped_messages, 3u);
  ASSERT_EQ(back.scenes.size(), 2u);
  EXPECT_EQ(back.scenes[0].scene, "s1");
  EXPECT_EQ(back.scenes[0].frame, 17);
  EXPECT_EQ(back.scenes[0].rate, 2.5);
  EXPECT_TRUE(back.scenes[0].loop);
  EXPECT_FALSE(back.scenes[0].paced);
  EXPECT_EQ(back.scenes[0].next_sequence, 400u);
  EXPECT_EQ(back.scenes[1].state, "paused");
  json bad = status_json(s);
  bad["scenes"][1]["rate"] = 0;
  EXPECT_EQ(error_of([&] { parse_status_message(bad.dump(), "sub"); }),
            "sub: status: key 'rate': expected a number in (0.0, 100.0]");
}

// --- recorder -------------------------------------------------------------------------------

void expect_same_scene(const Scene& got, const Scene& want) {
  ASSERT_EQ(got.num_people(), want.num_people());
  for (int n = 0; n < want.num_people(); ++n) {
    EXPECT_EQ(got.people[n].fps, want.people[n].fps);
    EXPECT_EQ(got.people[n].p_W, want.people[n].p_W);  // exact float equality
  }
  EXPECT_EQ(got.texts, want.texts);
  EXPECT_EQ(got.seed, want.seed);
  EXPECT_EQ(got.model, want.model);
  EXPECT_EQ(got.source, want.source);
  EXPECT_EQ(got.extra_meta, want.extra_meta);
  ASSERT_EQ(got.extra_arrays.size(), want.extra_arrays.size());
  for (const auto& [name, array] : want.extra_arrays) {
    EXPECT_EQ(got.extra_arrays.at(name).shape, array.shape) << name;
    EXPECT_EQ(got.extra_arrays.at(name).data, array.data) << name;
  }
}

TEST(ProtocolRecorder, FullPlaybackRecordsTheSourceFileBitForBit) {
  const Scene source = synthetic_scene(2, 12, true);
  SceneRecorder recorder(header_of(source, "pair"), "sub");
  for (const DecodedFrame& f : stream_of(source)) recorder.add(f);
  EXPECT_TRUE(recorder.complete());
  EXPECT_EQ(recorder.missed_messages(), 0u);
  const Scene recorded = recorder.scene();
  expect_same_scene(recorded, source);

  // The same bytes on disk as the source scene written directly.
  const auto dir = test::scratch_dir();
  scene_write(dir / "source.npz", source);
  scene_write(dir / "recorded.npz", recorded);
  EXPECT_EQ(file_bytes(dir / "recorded.npz"), file_bytes(dir / "source.npz"));
}

TEST(ProtocolRecorder, ShuffledFramesAndGaps) {
  const Scene source = synthetic_scene(3, 40, false);
  std::vector<DecodedFrame> frames = stream_of(source);
  std::mt19937 rng(3);
  std::shuffle(frames.begin(), frames.end(), rng);
  // Hold back three messages, none of them the lowest or highest sequence number.
  std::vector<DecodedFrame> late;
  for (auto it = frames.begin(); it != frames.end() && late.size() < 3;) {
    const uint64_t s = it->header.sequence;
    if (s != 0 && s != 39) {
      late.push_back(*it);
      it = frames.erase(it);
    } else {
      ++it;
    }
  }
  SceneRecorder recorder(header_of(source, "trio"), "sub");
  for (const DecodedFrame& f : frames) recorder.add(f);
  EXPECT_EQ(recorder.missed_messages(), 3u);
  EXPECT_EQ(recorder.frames_missing(), 3);
  EXPECT_FALSE(recorder.complete());
  const uint64_t first_missing = std::min(
      {late[0].header.frame_index, late[1].header.frame_index, late[2].header.frame_index});
  EXPECT_EQ(error_of([&] { recorder.scene(); }),
            "sub: 3 of 40 frames never received, the first frame " + std::to_string(first_missing));

  // Late arrivals fill their gaps; a duplicate changes nothing.
  for (const DecodedFrame& f : late) recorder.add(f);
  recorder.add(late[0]);
  EXPECT_EQ(recorder.frames_received(), 41u);
  EXPECT_EQ(recorder.missed_messages(), 0u);
  expect_same_scene(recorder.scene(), source);
}

TEST(ProtocolRecorder, LoopingPlaybackKeepsCountingSequences) {
  // Two passes of a looping playback (sequences 0..9 then 10..19 over frames 0..9), the first
  // pass's frame 4 and the second's frame 7 lost: two missed messages, the scene still complete.
  const Scene source = synthetic_scene(1, 10, true);
  const auto tr = scene_trajectories(source, "test");
  SceneRecorder recorder(header_of(source, "loop"), "sub");
  EncodedFrame e;
  for (uint64_t seq = 0; seq < 20; ++seq) {
    if (seq == 4 || seq == 17) continue;
    encode_frame(source, &*tr, seq % 10, seq, (seq % 10) / 30.0, e);
    recorder.add(decode_frame(e.header, e.payload, "sub"));
  }
  EXPECT_EQ(recorder.missed_messages(), 2u);
  EXPECT_TRUE(recorder.complete());
  expect_same_scene(recorder.scene(), source);
}

TEST(ProtocolRecorder, RejectsFramesOfAnotherShape) {
  const Scene source = synthetic_scene(2, 5, false);
  SceneRecorder recorder(header_of(source, "pair"), "sub");
  const Scene other = synthetic_scene(3, 9, true);
  EncodedFrame e = encode_frame(other, nullptr, 1, 1, 0.0);
  EXPECT_EQ(error_of([&] { recorder.add(decode_frame(e.header, e.payload, "sub")); }),
            "sub: frame 1 (sequence 1): 3 people, the scene header says 2");
  const Scene two = synthetic_scene(2, 9, true);
  const auto tr2 = scene_trajectories(two, "test");
  e = encode_frame(two, &*tr2, 2, 2, 0.0);
  EXPECT_EQ(error_of([&] { recorder.add(decode_frame(e.header, e.payload, "sub")); }),
            "sub: frame 2 (sequence 2): nq 70, nv 69, the scene header says 0, 0");
  e = encode_frame(two, nullptr, 7, 7, 0.0);
  EXPECT_EQ(error_of([&] { recorder.add(decode_frame(e.header, e.payload, "sub")); }),
            "sub: frame 7 (sequence 7): beyond the scene's 5 frames");
  EXPECT_EQ(recorder.frames_received(), 0u);
}

}  // namespace
}  // namespace umf::bridge
