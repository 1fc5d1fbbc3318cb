// Tests for safetensors.cpp: round trips (bit-identical values, metadata, deterministic bytes),
// files written by hand and by a few lines of pure Python (struct + json, no safetensors
// package), the half-precision conversions, loading into a ParamStore with every kind of
// mismatch, and one test per malformed-file error.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "python.h"
#include "test_paths.h"
#include "umf/generator/nn/params.h"
#include "umf/generator/nn/safetensors.h"
#include "umf/motion/error.h"
#include "errors.h"
#include "umf/motion/io.h"

namespace umf::nn {
namespace {

namespace fs = std::filesystem;
using ::testing::AllOf;
using ::testing::HasSubstr;

using test::error_of;

// ---- building files by hand ----

std::vector<uint8_t> le_u64(uint64_t v) {
  std::vector<uint8_t> out;
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<uint8_t>(v >> (8 * i)));
  return out;
}

// A file with the header text exactly as given (no padding) and the data bytes after it.
std::vector<uint8_t> raw_file(const std::string& header, const std::vector<uint8_t>& data) {
  std::vector<uint8_t> out = le_u64(header.size());
  out.insert(out.end(), header.begin(), header.end());
  out.insert(out.end(), data.begin(), data.end());
  return out;
}

std::vector<uint8_t> f32_bytes(const std::vector<float>& values) {
  std::vector<uint8_t> out(values.size() * 4);
  if (!values.empty()) std::memcpy(out.data(), values.data(), out.size());
  return out;
}

std::vector<uint8_t> u16_bytes(const std::vector<uint16_t>& values) {
  std::vector<uint8_t> out;
  for (uint16_t v : values) {
    out.push_back(static_cast<uint8_t>(v));
    out.push_back(static_cast<uint8_t>(v >> 8));
  }
  return out;
}

const std::string kBad = "bad.safetensors";

std::string parse_error(const std::string& header, const std::vector<uint8_t>& data) {
  return error_of([&] { safetensors_parse(raw_file(header, data), kBad); });
}

// ---- Python ----

// The pure-Python interop tests need only python3's json and struct, not numpy.
bool have_python() {
  static const bool ok =
      std::system("/usr/bin/python3 -c 'import json, struct' >/dev/null 2>&1") == 0;
  return ok;
}

// ---- round trips ----

struct Tensors {
  std::vector<float> w = {0.5f, -1.25f, 3.f, 1e-3f, 7.f, -0.f,
                          std::numeric_limits<float>::denorm_min(), 1e38f};
  std::vector<float> b = {0.1f, 0.2f};
  std::vector<float> s = {42.f};
  std::vector<ConstTensorView> views() const {
    return {{"layer.weight", {2, 4}, w.data()},
            {"layer.bias", {2}, b.data()},
            {"scale", {}, s.data()},
            {"empty", {0, 3}, nullptr}};
  }
};

TEST(SafetensorsTest, RoundTripIsBitIdenticalWithMetadata) {
  const fs::path path = umf::test::scratch_dir() / "model.safetensors";
  const Tensors t;
  const nlohmann::json config = {{"latent_dim", 256}, {"layers", 4}, {"name", "umf-vae"}};
  safetensors_write(path, t.views(), {{"config", config.dump()}, {"format", "pt"}});

  const SafetensorsFile file = safetensors_read(path);
  EXPECT_EQ(file.source, path.string());
  EXPECT_EQ(file.metadata.size(), 2u);
  EXPECT_EQ(nlohmann::json::parse(file.metadata.at("config")), config);
  EXPECT_EQ(file.metadata.at("format"), "pt");
  ASSERT_EQ(file.tensors.size(), 4u);
  for (const ConstTensorView& v : t.views()) {
    const SafetensorsEntry* e = file.find(v.name);
    ASSERT_NE(e, nullptr) << v.name;
    EXPECT_EQ(e->dtype, SafetensorsDType::kF32);
    EXPECT_EQ(e->shape, v.shape);
    const std::vector<float> values = file.read(*e);
    ASSERT_EQ(static_cast<int64_t>(values.size()), v.numel());
    if (v.numel() > 0) {
      EXPECT_EQ(std::memcmp(values.data(), v.data, values.size() * 4), 0) << v.name;
    }
  }
  EXPECT_EQ(file.find("nope"), nullptr);
}

TEST(SafetensorsTest, BytesAreDeterministicAndLaidOutAsTheFormatSays) {
  const Tensors t;
  std::vector<ConstTensorView> views = t.views();
  const std::vector<uint8_t> bytes = safetensors_serialize(views, {{"k", "v"}});
  std::reverse(views.begin(), views.end());
  EXPECT_EQ(safetensors_serialize(views, {{"k", "v"}}), bytes);  // input order does not matter

  // the file as written is the serialised bytes
  const fs::path path = umf::test::scratch_dir() / "m.safetensors";
  safetensors_write(path, views, {{"k", "v"}});
  EXPECT_EQ(read_file_bytes(path), bytes);

  // 8-byte length, JSON padded with spaces to a multiple of 8, offsets by name from 0
  uint64_t n = 0;
  for (int i = 7; i >= 0; --i) n = (n << 8) | bytes[static_cast<size_t>(i)];
  EXPECT_EQ(n % 8, 0u);
  const std::string header(bytes.begin() + 8, bytes.begin() + 8 + static_cast<int64_t>(n));
  const std::string start =
      R"({"__metadata__":{"k":"v"},"empty":{"dtype":"F32","shape":[0,3],"data_offsets":[0,0]},)";
  EXPECT_EQ(header.substr(0, start.size()), start);
  const nlohmann::json j = nlohmann::json::parse(header);
  EXPECT_EQ(j.at("empty").at("data_offsets"), nlohmann::json({0, 0}));
  EXPECT_EQ(j.at("layer.bias").at("data_offsets"), nlohmann::json({0, 8}));
  EXPECT_EQ(j.at("layer.weight").at("data_offsets"), nlohmann::json({8, 40}));
  EXPECT_EQ(j.at("scale").at("data_offsets"), nlohmann::json({40, 44}));
  EXPECT_EQ(j.at("scale").at("shape"), nlohmann::json::array());
  EXPECT_EQ(j.at("layer.weight").at("dtype"), "F32");
  EXPECT_EQ(bytes.size(), 8 + n + 44);
}

TEST(SafetensorsTest, NoMetadataMeansNoMetadataKey) {
  const std::vector<float> x = {1.f};
  const std::vector<ConstTensorView> views = {{"x", {1}, x.data()}};
  const std::vector<uint8_t> bytes = safetensors_serialize(views);
  const std::string header(bytes.begin() + 8, bytes.end() - 4);
  EXPECT_EQ(header.find("__metadata__"), std::string::npos);
  EXPECT_TRUE(safetensors_parse(bytes, "x.safetensors").metadata.empty());
}

TEST(SafetensorsTest, WriterRejectsDuplicateAndReservedNames) {
  const std::vector<float> x = {1.f};
  const std::vector<ConstTensorView> dup = {{"a", {1}, x.data()}, {"a", {1}, x.data()}};
  EXPECT_THAT(error_of([&] { safetensors_serialize(dup); }), HasSubstr("duplicate tensor 'a'"));
  const std::vector<ConstTensorView> reserved = {{"__metadata__", {1}, x.data()}};
  EXPECT_THAT(error_of([&] { safetensors_serialize(reserved); }), HasSubstr("reserved"));
  const fs::path path = umf::test::scratch_dir() / "dup.safetensors";
  EXPECT_THAT(error_of([&] { safetensors_write(path, dup); }), HasSubstr(path.string()));
  EXPECT_FALSE(fs::exists(path));
}

TEST(SafetensorsTest, HalfTypesRoundTrip) {
  const std::vector<float> x = {1.f, -2.5f, 0.1f, 65504.f, 1e-7f, 70000.f};
  const std::vector<ConstTensorView> views = {{"x", {6}, x.data()}};
  const SafetensorsFile f16 =
      safetensors_parse(safetensors_serialize(views, {}, SafetensorsDType::kF16), "f16");
  EXPECT_EQ(f16.tensors[0].dtype, SafetensorsDType::kF16);
  EXPECT_EQ(f16.tensors[0].end, 12u);
  const std::vector<float> h = f16.read(f16.tensors[0]);
  EXPECT_EQ(h[0], 1.f);
  EXPECT_EQ(h[1], -2.5f);
  EXPECT_EQ(h[2], 0.0999755859375f);  // nearest half to 0.1
  EXPECT_EQ(h[3], 65504.f);
  EXPECT_EQ(h[4], 2.f * 0x1.0p-24f);  // 1e-7 = 1.68 * 2^-24: subnormal, rounds to 2 * 2^-24
  EXPECT_TRUE(std::isinf(h[5]));      // beyond the half range
  const SafetensorsFile bf16 =
      safetensors_parse(safetensors_serialize(views, {}, SafetensorsDType::kBF16), "bf16");
  const std::vector<float> b = bf16.read(bf16.tensors[0]);
  EXPECT_EQ(b[0], 1.f);
  EXPECT_EQ(b[1], -2.5f);
  EXPECT_EQ(b[2], 0.10009765625f);  // nearest bfloat16 to 0.1
  EXPECT_EQ(b[5], 70144.f);
}

// ---- half and bfloat16 conversions ----

TEST(SafetensorsTest, HalfConversionKnownValues) {
  EXPECT_EQ(half_to_float(0x3c00), 1.f);
  EXPECT_EQ(half_to_float(0xc000), -2.f);
  EXPECT_EQ(half_to_float(0x7bff), 65504.f);
  EXPECT_EQ(half_to_float(0x0001), 0x1.0p-24f);  // smallest subnormal
  EXPECT_EQ(half_to_float(0x03ff), 1023 * 0x1.0p-24f);
  EXPECT_EQ(half_to_float(0x0400), 0x1.0p-14f);  // smallest normal
  EXPECT_EQ(std::bit_cast<uint32_t>(half_to_float(0x8000)), 0x80000000u);  // -0
  EXPECT_EQ(half_to_float(0x7c00), std::numeric_limits<float>::infinity());
  EXPECT_EQ(half_to_float(0xfc00), -std::numeric_limits<float>::infinity());
  EXPECT_TRUE(std::isnan(half_to_float(0x7e00)));
  EXPECT_EQ(half_to_float(0x3555), 0.333251953125f);
}

TEST(SafetensorsTest, HalfConversionRoundTripsEveryHalfAndRoundsToNearestEven) {
  for (uint32_t h = 0; h < 0x10000; ++h) {
    const float f = half_to_float(static_cast<uint16_t>(h));
    if (std::isnan(f)) {
      EXPECT_TRUE(std::isnan(half_to_float(float_to_half(f)))) << h;
    } else {
      ASSERT_EQ(float_to_half(f), h) << "half " << h;
    }
  }
  EXPECT_EQ(float_to_half(1.f + 0x1.0p-11f), 0x3c00);      // tie: down to even
  EXPECT_EQ(float_to_half(1.f + 3 * 0x1.0p-11f), 0x3c02);  // tie: up to even
  EXPECT_EQ(float_to_half(1.f + 0x1.0p-11f + 0x1.0p-20f), 0x3c01);  // above the tie
  EXPECT_EQ(float_to_half(65519.f), 0x7bff);
  EXPECT_EQ(float_to_half(65520.f), 0x7c00);  // the tie at the top rounds to Inf
  EXPECT_EQ(float_to_half(0x1.0p-25f), 0x0000);          // tie between 0 and 2^-24: even
  EXPECT_EQ(float_to_half(3 * 0x1.0p-25f), 0x0002);      // tie between 1 and 2: even
  EXPECT_EQ(float_to_half(0x1.0p-25f * 1.01f), 0x0001);  // above the tie
  EXPECT_EQ(float_to_half(1023.5f * 0x1.0p-24f), 0x0400);  // subnormal carries into normal
  EXPECT_EQ(float_to_half(1e-30f), 0x0000);
  EXPECT_EQ(float_to_half(-1e-30f), 0x8000);
  EXPECT_EQ(float_to_half(std::numeric_limits<float>::infinity()), 0x7c00);
}

TEST(SafetensorsTest, Bf16ConversionRoundTripsEveryValueAndRoundsToNearestEven) {
  for (uint32_t b = 0; b < 0x10000; ++b) {
    const float f = bf16_to_float(static_cast<uint16_t>(b));
    if (std::isnan(f)) {
      EXPECT_TRUE(std::isnan(bf16_to_float(float_to_bf16(f)))) << b;
    } else {
      ASSERT_EQ(float_to_bf16(f), b) << "bf16 " << b;
    }
  }
  EXPECT_EQ(float_to_bf16(std::bit_cast<float>(0x3f808000u)), 0x3f80);  // tie: down to even
  EXPECT_EQ(float_to_bf16(std::bit_cast<float>(0x3f818000u)), 0x3f82);  // tie: up to even
  EXPECT_EQ(float_to_bf16(std::bit_cast<float>(0x3f808001u)), 0x3f81);
  EXPECT_TRUE(std::isnan(bf16_to_float(float_to_bf16(std::bit_cast<float>(0x7f800001u)))));
}

// ---- files from elsewhere ----

TEST(SafetensorsTest, ReadsAHandWrittenFile) {
  // unpadded header, keys and buffer in no particular order, an F16 and a BF16 tensor
  const std::string header =
      R"({"b": {"dtype": "F32", "shape": [2], "data_offsets": [4, 12]},)"
      R"( "__metadata__": {"format": "pt"},)"
      R"( "a": {"shape": [1, 2], "data_offsets": [0, 4], "dtype": "F16"},)"
      R"( "c": {"dtype": "BF16", "shape": [], "data_offsets": [12, 14]}})";
  std::vector<uint8_t> data = u16_bytes({0x3c00, 0xc100});  // 1, -2.5
  const auto b = f32_bytes({0.75f, -8.f});
  data.insert(data.end(), b.begin(), b.end());
  const auto c = u16_bytes({0x4049});  // 3.140625
  data.insert(data.end(), c.begin(), c.end());

  const SafetensorsFile file = safetensors_parse(raw_file(header, data), "hand.safetensors");
  EXPECT_EQ(file.metadata.at("format"), "pt");
  ASSERT_EQ(file.tensors.size(), 3u);
  EXPECT_EQ(file.tensors[0].name, "a");  // sorted by name
  EXPECT_EQ(file.read(*file.find("a")), (std::vector<float>{1.f, -2.5f}));
  EXPECT_EQ(file.read(*file.find("b")), (std::vector<float>{0.75f, -8.f}));
  EXPECT_EQ(file.read(*file.find("c")), (std::vector<float>{3.140625f}));
  EXPECT_EQ(file.find("c")->shape, std::vector<int64_t>{});
}

TEST(SafetensorsTest, ReadsAFileWrittenByPurePython) {
  if (!have_python()) GTEST_SKIP() << "/usr/bin/python3 not found";
  const fs::path dir = umf::test::scratch_dir();
  const fs::path path = dir / "python.safetensors";
  const std::string writer = R"PY(
import json, struct, sys
weight = [1.5, -2.25, 0.125, 0.0, 1024.5, -3.0]   # F32, shape (2, 3)
half = [1.0, -2.0, 65504.0, 2.0 ** -24]            # F16, shape (4,)
brain = [1.0, -3.5, 2.0 ** 100, 0.15625]           # BF16, shape (2, 2)
chunks = {
    "model.brain": b"".join(struct.pack("<f", x)[2:] for x in brain),
    "model.weight": struct.pack("<6f", *weight),
    "model.half": struct.pack("<4e", *half),
}
shapes = {"model.brain": [2, 2], "model.weight": [2, 3], "model.half": [4]}
dtypes = {"model.brain": "BF16", "model.weight": "F32", "model.half": "F16"}
header, offset, data = {}, 0, b""
for name in ["model.weight", "model.brain", "model.half"]:
    header[name] = {"dtype": dtypes[name], "shape": shapes[name],
                    "data_offsets": [offset, offset + len(chunks[name])]}
    offset += len(chunks[name])
    data += chunks[name]
header["__metadata__"] = {"format": "pt", "config": json.dumps({"dim": 8})}
text = json.dumps(header).encode("utf-8")
text += b" " * ((8 - len(text) % 8) % 8)
with open(sys.argv[1], "wb") as f:
    f.write(struct.pack("<Q", len(text)) + text + data)
)PY";
  ASSERT_EQ(umf::test::run_python(dir, writer, {path}), 0);
  const SafetensorsFile file = safetensors_read(path);
  EXPECT_EQ(nlohmann::json::parse(file.metadata.at("config")).at("dim"), 8);
  EXPECT_EQ(file.read(*file.find("model.weight")),
            (std::vector<float>{1.5f, -2.25f, 0.125f, 0.f, 1024.5f, -3.f}));
  EXPECT_EQ(file.read(*file.find("model.half")),
            (std::vector<float>{1.f, -2.f, 65504.f, 0x1.0p-24f}));
  EXPECT_EQ(file.read(*file.find("model.brain")),
            (std::vector<float>{1.f, -3.5f, 0x1.0p100f, 0.15625f}));
  EXPECT_EQ(file.find("model.brain")->shape, (std::vector<int64_t>{2, 2}));
}

TEST(SafetensorsTest, PurePythonReadsOurFiles) {
  if (!have_python()) GTEST_SKIP() << "/usr/bin/python3 not found";
  const fs::path dir = umf::test::scratch_dir();
  const std::vector<float> w = {0.5f, -1.25f, 3.f, 0.1f};
  const std::vector<float> h = {1.f, -2.5f, 0.1f, 1e-7f};
  const std::vector<ConstTensorView> f32 = {{"w", {2, 2}, w.data()}};
  const std::vector<ConstTensorView> f16 = {{"h", {4}, h.data()}};
  safetensors_write(dir / "f32.safetensors", f32, {{"config", R"({"dim": 2})"}});
  safetensors_write(dir / "f16.safetensors", f16, {}, SafetensorsDType::kF16);
  const std::string reader = R"PY(
import json, os, struct, sys
def load(path):
    raw = open(path, "rb").read()
    (n,) = struct.unpack("<Q", raw[:8])
    assert n % 8 == 0, "header not padded"
    header = json.loads(raw[8:8 + n].decode("utf-8"))
    return header, raw[8 + n:]
def f32(x):
    return struct.unpack("<f", struct.pack("<f", x))[0]
def f16(x):
    return struct.unpack("<e", struct.pack("<e", f32(x)))[0]
folder = sys.argv[1]
header, data = load(os.path.join(folder, "f32.safetensors"))
assert json.loads(header["__metadata__"]["config"]) == {"dim": 2}
info = header["w"]
assert info["dtype"] == "F32" and info["shape"] == [2, 2], info
b, e = info["data_offsets"]
assert list(struct.unpack("<4f", data[b:e])) == [f32(x) for x in [0.5, -1.25, 3.0, 0.1]]
header, data = load(os.path.join(folder, "f16.safetensors"))
info = header["h"]
assert info["dtype"] == "F16" and info["shape"] == [4], info
b, e = info["data_offsets"]
assert list(struct.unpack("<4e", data[b:e])) == [f16(x) for x in [1.0, -2.5, 0.1, 1e-7]]
)PY";
  EXPECT_EQ(umf::test::run_python(dir, reader, {dir}), 0);
}

// ---- loading into a store ----

ParamStore make_store() {
  ParamStore s;
  s.add("vae.encoder.layers.0.linear1.weight", {4, 2}, Init::xavier_uniform());
  s.add("vae.encoder.layers.0.linear1.bias", {4}, Init::kZeros);
  s.allocate();
  return s;
}

TEST(SafetensorsTest, SaveFromLoadIntoRoundTrip) {
  const fs::path path = umf::test::scratch_dir() / "model.safetensors";
  ParamStore a = make_store();
  Rng rng(1);
  a.initialise(rng);
  a.value(1)[2] = 0.5f;
  save_from(a, path, {{"config", "{}"}});
  ParamStore b = make_store();
  load_into(b, safetensors_read(path));
  for (int i = 0; i < a.size(); ++i)
    EXPECT_EQ(std::memcmp(a.value(i), b.value(i), static_cast<size_t>(a.numel(i)) * 4), 0);
}

TEST(SafetensorsTest, LoadWithAPrefixIgnoresOtherParts) {
  const fs::path path = umf::test::scratch_dir() / "full.safetensors";
  ParamStore vae = make_store();
  Rng rng(2);
  vae.initialise(rng);
  const std::vector<float> flow = {1.f, 2.f};
  std::vector<ConstTensorView> views = std::as_const(vae).value_views("model.");
  views.push_back({"flow.weight", {2}, flow.data()});
  safetensors_write(path, views);

  ParamStore b = make_store();
  load_into(b, safetensors_read(path), {.prefix = "model."});
  EXPECT_EQ(std::memcmp(vae.values(), b.values(), static_cast<size_t>(vae.buffer_numel()) * 4), 0);
  EXPECT_THAT(error_of([&] { load_into(b, safetensors_read(path)); }),
              AllOf(HasSubstr(path.string()),
                    HasSubstr("tensor 'vae.encoder.layers.0.linear1.weight' not found (2 of 2 "
                              "tensors missing)")));
}

// A file with the given tensors (zeros), for the mismatch tests.
SafetensorsFile file_with(const std::vector<std::pair<std::string, std::vector<int64_t>>>& specs,
                          SafetensorsDType dtype = SafetensorsDType::kF32) {
  std::vector<std::vector<float>> data;
  std::vector<ConstTensorView> views;
  for (const auto& [name, shape] : specs) data.emplace_back(static_cast<size_t>(shape_numel(shape)));
  for (size_t i = 0; i < specs.size(); ++i)
    views.push_back({specs[i].first, specs[i].second, data[i].data()});
  return safetensors_parse(safetensors_serialize(views, {}, dtype), "model.safetensors");
}

const std::string kW = "vae.encoder.layers.0.linear1.weight";
const std::string kB = "vae.encoder.layers.0.linear1.bias";

TEST(SafetensorsTest, LoadRejectsAWrongShapeAndLeavesTheStoreAlone) {
  ParamStore s = make_store();
  s.value(0)[0] = 7.f;
  const SafetensorsFile file = file_with({{kW, {2, 4}}, {kB, {4}}});
  EXPECT_EQ(error_of([&] { load_into(s, file); }),
            "model.safetensors: tensor 'vae.encoder.layers.0.linear1.weight': expected shape "
            "[4, 2], got [2, 4]");
  EXPECT_EQ(s.value(0)[0], 7.f);
}

TEST(SafetensorsTest, LoadRejectsMissingAndUnexpectedTensors) {
  ParamStore s = make_store();
  EXPECT_EQ(error_of([&] { load_into(s, file_with({{kW, {4, 2}}})); }),
            "model.safetensors: tensor 'vae.encoder.layers.0.linear1.bias' not found");
  const SafetensorsFile extra =
      file_with({{kW, {4, 2}}, {kB, {4}}, {"optim.m.x", {3}}, {"vae.decoder.bias", {2}}});
  EXPECT_EQ(error_of([&] { load_into(s, extra); }),
            "model.safetensors: unexpected tensor 'optim.m.x' (2 tensors in the file are not in "
            "the model)");
  EXPECT_EQ(error_of([&] { load_into(s, extra, {.allow_unexpected = true}); }), "no error");
}

TEST(SafetensorsTest, LoadChecksDtypeAndFiniteness) {
  ParamStore s = make_store();
  const SafetensorsFile f16 = file_with({{kW, {4, 2}}, {kB, {4}}}, SafetensorsDType::kF16);
  EXPECT_THAT(error_of([&] { load_into(s, f16); }),
              HasSubstr("model.safetensors: tensor 'vae.encoder.layers.0.linear1.weight': expected "
                        "dtype F32, got F16"));
  EXPECT_EQ(error_of([&] { load_into(s, f16, {.allow_half = true}); }), "no error");

  std::vector<float> w(8, 0.f), b(4, 0.f);
  b[3] = std::numeric_limits<float>::quiet_NaN();
  const std::vector<ConstTensorView> views = {{kW, {4, 2}, w.data()}, {kB, {4}, b.data()}};
  const SafetensorsFile nan = safetensors_parse(safetensors_serialize(views), "nan.safetensors");
  EXPECT_EQ(error_of([&] { load_into(s, nan); }),
            "nan.safetensors: tensor 'vae.encoder.layers.0.linear1.bias': non-finite value at "
            "index 3");
  load_into(s, nan, {.allow_non_finite = true});
  EXPECT_TRUE(std::isnan(s.value(1)[3]));
}

// ---- malformed files: each check, named file, telling phrase ----

TEST(SafetensorsTest, RejectsTooShortAndBadHeaderLengths) {
  EXPECT_THAT(error_of([&] { safetensors_parse({1, 2, 3}, kBad); }),
              AllOf(HasSubstr(kBad), HasSubstr("too short")));
  EXPECT_THAT(error_of([&] { safetensors_parse(le_u64(uint64_t{1} << 40), kBad); }),
              AllOf(HasSubstr(kBad), HasSubstr("is absurd")));
  std::vector<uint8_t> bytes = le_u64(1000);
  bytes.push_back('{');
  EXPECT_THAT(error_of([&] { safetensors_parse(bytes, kBad); }),
              AllOf(HasSubstr(kBad), HasSubstr("header length 1000 is past the end")));
}

TEST(SafetensorsTest, RejectsBadJson) {
  EXPECT_THAT(parse_error("{not json", {}), AllOf(HasSubstr(kBad), HasSubstr("not valid JSON")));
  EXPECT_THAT(parse_error("[1, 2]", {}), AllOf(HasSubstr(kBad), HasSubstr("not a JSON object")));
  EXPECT_THAT(parse_error("{\"a\xff\": 1}", {}), HasSubstr("not valid JSON"));  // bad UTF-8
  EXPECT_THAT(parse_error(R"({"a": {"dtype": "F32", "shape": [1], "data_offsets": [0, 4]},)"
                          R"( "a": {"dtype": "F32", "shape": [1], "data_offsets": [4, 8]}})",
                          f32_bytes({1.f, 2.f})),
              AllOf(HasSubstr(kBad), HasSubstr("duplicate tensor 'a'")));
  EXPECT_THAT(parse_error(R"({"a": {"dtype": "F32", "dtype": "F16", "shape": [1],)"
                          R"( "data_offsets": [0, 4]}})",
                          f32_bytes({1.f})),
              HasSubstr("duplicate key 'dtype'"));
}

TEST(SafetensorsTest, RejectsMalformedEntries) {
  const auto data = f32_bytes({1.f, 2.f});
  const std::vector<std::pair<std::string, std::string>> cases = {
      {R"({"a": 3})", "tensor 'a': entry is not a JSON object"},
      {R"({"a": {"shape": [2], "data_offsets": [0, 8]}})", "tensor 'a': entry has no 'dtype'"},
      {R"({"a": {"dtype": "F32", "data_offsets": [0, 8]}})", "tensor 'a': entry has no 'shape'"},
      {R"({"a": {"dtype": "F32", "shape": [2]}})", "tensor 'a': entry has no 'data_offsets'"},
      {R"({"a": {"dtype": 5, "shape": [2], "data_offsets": [0, 8]}})", "'dtype' is not a string"},
      {R"({"a": {"dtype": "F32", "shape": "2", "data_offsets": [0, 8]}})",
       "'shape' is not an array"},
      {R"({"a": {"dtype": "F32", "shape": [-2], "data_offsets": [0, 8]}})",
       "'shape' holds -2, not a non-negative integer"},
      {R"({"a": {"dtype": "F32", "shape": [2.0], "data_offsets": [0, 8]}})",
       "not a non-negative integer"},
      {R"({"a": {"dtype": "F32", "shape": [2], "data_offsets": [0]}})",
       "not two non-negative integers"},
      {R"({"a": {"dtype": "F32", "shape": [2], "data_offsets": {"b": 0}}})",
       "not two non-negative integers"},
      {R"({"a": {"dtype": "I64", "shape": [1], "data_offsets": [0, 8]}})",
       "tensor 'a': unsupported dtype I64 (supported: F32, F16, BF16)"},
      {R"({"a": {"dtype": "Q7", "shape": [2], "data_offsets": [0, 8]}})", "unsupported dtype Q7"},
      {R"({"a": {"dtype": "F32", "shape": [4611686018427387904, 4], "data_offsets": [0, 8]}})",
       "is too large"},
      {R"({"__metadata__": {"epoch": 3}, "a": {"dtype": "F32", "shape": [2],)"
       R"( "data_offsets": [0, 8]}})",
       "__metadata__ value for 'epoch' is not a string"},
      {R"({"__metadata__": [1], "a": {"dtype": "F32", "shape": [2], "data_offsets": [0, 8]}})",
       "__metadata__ is not a JSON object"},
  };
  for (const auto& [header, phrase] : cases)
    EXPECT_THAT(parse_error(header, data), AllOf(HasSubstr(kBad), HasSubstr(phrase))) << header;
}

TEST(SafetensorsTest, RejectsBadOffsets) {
  const auto data = f32_bytes({1.f, 2.f, 3.f});  // 12 bytes
  const std::vector<std::pair<std::string, std::string>> cases = {
      {R"({"a": {"dtype": "F32", "shape": [0], "data_offsets": [8, 4]}})", "end before begin"},
      {R"({"a": {"dtype": "F32", "shape": [4], "data_offsets": [0, 16]}})",
       "tensor 'a': data_offsets [0, 16] past the end of the data buffer (12 bytes"},
      {R"({"a": {"dtype": "F32", "shape": [2], "data_offsets": [0, 12]}})",
       "data_offsets [0, 12] hold 12 bytes, but shape [2] of F32 needs 8"},
      {R"({"a": {"dtype": "F16", "shape": [3], "data_offsets": [0, 12]}})",
       "shape [3] of F16 needs 6"},
      {R"({"a": {"dtype": "F32", "shape": [2], "data_offsets": [0, 8]},)"
       R"( "b": {"dtype": "F32", "shape": [2], "data_offsets": [4, 12]}})",
       "tensor 'b': data_offsets [4, 12] overlap tensor 'a'"},
      {R"({"a": {"dtype": "F32", "shape": [2], "data_offsets": [4, 12]}})",
       "bytes [0, 4) of the data buffer belong to no tensor (before tensor 'a')"},
      {R"({"a": {"dtype": "F32", "shape": [1], "data_offsets": [0, 4]},)"
       R"( "b": {"dtype": "F32", "shape": [1], "data_offsets": [8, 12]}})",
       "bytes [4, 8) of the data buffer belong to no tensor (before tensor 'b')"},
      {R"({"a": {"dtype": "F32", "shape": [2], "data_offsets": [0, 8]}})",
       "the tensors cover 8 of the 12 bytes of the data buffer"},
      {R"({})", "the tensors cover 0 of the 12 bytes"},
  };
  for (const auto& [header, phrase] : cases)
    EXPECT_THAT(parse_error(header, data), AllOf(HasSubstr(kBad), HasSubstr(phrase))) << header;
}

TEST(SafetensorsTest, RejectsATruncatedFileOnDisk) {
  const fs::path dir = umf::test::scratch_dir();
  const Tensors t;
  std::vector<uint8_t> bytes = safetensors_serialize(t.views());
  bytes.resize(bytes.size() - 3);
  const fs::path path = dir / "truncated.safetensors";
  write_file_atomic(path, bytes);
  EXPECT_THAT(error_of([&] { safetensors_read(path); }),
              AllOf(HasSubstr(path.string()), HasSubstr("tensor 'scale'"),
                    HasSubstr("past the end of the data buffer"), HasSubstr("truncated")));
  EXPECT_THAT(error_of([&] { safetensors_read(dir / "absent.safetensors"); }),
              HasSubstr("absent.safetensors"));
}

TEST(SafetensorsTest, AcceptsAnEmptyFileAndZeroSizedTensors) {
  const SafetensorsFile empty = safetensors_parse(raw_file("{}", {}), "empty.safetensors");
  EXPECT_TRUE(empty.tensors.empty());
  const SafetensorsFile zeros = safetensors_parse(
      raw_file(R"({"z": {"dtype": "F32", "shape": [0, 5], "data_offsets": [8, 8]},)"
               R"( "a": {"dtype": "F32", "shape": [2], "data_offsets": [0, 8]}})",
               f32_bytes({1.f, 2.f})),
      "zeros.safetensors");
  EXPECT_TRUE(zeros.read(*zeros.find("z")).empty());
}

}  // namespace
}  // namespace umf::nn
