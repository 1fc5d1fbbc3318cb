// Tests for text/vocab: f16 conversion, the .vocab format and its checks, lookups and encoding,
// the word list, building from a (tiny) wink JSON, and the bundled vocabulary.
#include "umf/generator/text/vocab.h"
#include "umf/generator/nn/half.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <zlib.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>

#include "python.h"
#include "test_paths.h"
#include "umf/generator/text/tokenizer.h"
#include "umf/motion/error.h"

namespace umf::text {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using Tokens = std::vector<std::string>;

// Runs `body` and returns the umf::Error message it throws ("" if none).
template <typename F>
std::string error_of(F&& body) {
  try {
    body();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

float bits_to_float(uint32_t u) {
  float f;
  std::memcpy(&f, &u, 4);
  return f;
}

// ---- f16 ----

TEST(VocabF16Test, KnownValues) {
  EXPECT_EQ(nn::float_to_half(0.0f), 0x0000);
  EXPECT_EQ(nn::float_to_half(-0.0f), 0x8000);
  EXPECT_EQ(nn::float_to_half(1.0f), 0x3C00);
  EXPECT_EQ(nn::float_to_half(-2.0f), 0xC000);
  EXPECT_EQ(nn::float_to_half(0.5f), 0x3800);
  EXPECT_EQ(nn::float_to_half(1.0f / 3.0f), 0x3555);
  EXPECT_EQ(nn::float_to_half(0.1f), 0x2E66);
  EXPECT_EQ(nn::float_to_half(65504.0f), 0x7BFF);  // largest half
  EXPECT_EQ(nn::float_to_half(65519.0f), 0x7BFF);  // below the halfway point to 65536
  EXPECT_EQ(nn::float_to_half(65520.0f), 0x7C00);  // halfway: ties to even = infinity
  EXPECT_EQ(nn::float_to_half(1e10f), 0x7C00);
  EXPECT_EQ(nn::float_to_half(-1e10f), 0xFC00);
  EXPECT_EQ(nn::float_to_half(std::numeric_limits<float>::infinity()), 0x7C00);
  EXPECT_EQ(nn::float_to_half(-std::numeric_limits<float>::infinity()), 0xFC00);
  const uint16_t nan = nn::float_to_half(std::numeric_limits<float>::quiet_NaN());
  EXPECT_EQ(nan & 0x7C00, 0x7C00);
  EXPECT_NE(nan & 0x03FF, 0);
  EXPECT_NE(nn::float_to_half(bits_to_float(0x7F800001u)) & 0x03FF, 0);  // a signalling NaN stays NaN
  // ties to even in the normal range: 1 + 2^-11 is halfway between 1 and 1 + 2^-10
  EXPECT_EQ(nn::float_to_half(1.0f + std::ldexp(1.0f, -11)), 0x3C00);
  EXPECT_EQ(nn::float_to_half(1.0f + 3 * std::ldexp(1.0f, -11)), 0x3C02);
  EXPECT_EQ(nn::float_to_half(std::nextafter(1.0f + std::ldexp(1.0f, -11), 2.0f)), 0x3C01);
  EXPECT_EQ(nn::float_to_half(2049.0f), 0x6800);  // -> 2048
  EXPECT_EQ(nn::float_to_half(2051.0f), 0x6802);  // -> 2052
  // subnormals: 2^-14 is the smallest normal, 2^-24 the smallest subnormal
  EXPECT_EQ(nn::float_to_half(std::ldexp(1.0f, -14)), 0x0400);
  EXPECT_EQ(nn::float_to_half(std::ldexp(1.0f, -24)), 0x0001);
  EXPECT_EQ(nn::float_to_half(std::ldexp(1023.0f, -24)), 0x03FF);
  EXPECT_EQ(nn::float_to_half(std::ldexp(1.0f, -25)), 0x0000);     // tie -> even 0
  EXPECT_EQ(nn::float_to_half(std::ldexp(1.0001f, -25)), 0x0001);  // just above the tie
  EXPECT_EQ(nn::float_to_half(std::ldexp(3.0f, -25)), 0x0002);     // 1.5 ulp: tie -> 2
  EXPECT_EQ(nn::float_to_half(std::ldexp(1.0f, -26)), 0x0000);
  EXPECT_EQ(nn::float_to_half(-std::ldexp(1.0f, -24)), 0x8001);
  EXPECT_EQ(nn::float_to_half(std::ldexp(2047.0f, -25)), 0x0400);  // rounds up to normal
  EXPECT_EQ(nn::float_to_half(1e-40f), 0x0000);                    // a float subnormal
  EXPECT_EQ(nn::float_to_half(-1e-40f), 0x8000);

  EXPECT_EQ(nn::half_to_float(0x3C00), 1.0f);
  EXPECT_EQ(nn::half_to_float(0xC000), -2.0f);
  EXPECT_EQ(nn::half_to_float(0x7BFF), 65504.0f);
  EXPECT_EQ(nn::half_to_float(0x0400), std::ldexp(1.0f, -14));
  EXPECT_EQ(nn::half_to_float(0x0001), std::ldexp(1.0f, -24));
  EXPECT_EQ(nn::half_to_float(0x03FF), std::ldexp(1023.0f, -24));
  EXPECT_EQ(nn::half_to_float(0x8001), -std::ldexp(1.0f, -24));
  EXPECT_EQ(nn::half_to_float(0x3555), 0.333251953125f);
  EXPECT_TRUE(std::signbit(nn::half_to_float(0x8000)));
  EXPECT_EQ(nn::half_to_float(0x8000), 0.0f);
  EXPECT_EQ(nn::half_to_float(0x7C00), std::numeric_limits<float>::infinity());
  EXPECT_EQ(nn::half_to_float(0xFC00), -std::numeric_limits<float>::infinity());
  EXPECT_TRUE(std::isnan(nn::half_to_float(0x7E00)));
  EXPECT_TRUE(std::isnan(nn::half_to_float(0x7C01)));
}

TEST(VocabF16Test, EveryHalfRoundTripsAndMidpointsTieToEven) {
  for (uint32_t h = 0; h < 0x10000; ++h) {
    const uint16_t half = static_cast<uint16_t>(h);
    if ((half & 0x7C00) == 0x7C00 && (half & 0x03FF) != 0) continue;  // NaN
    ASSERT_EQ(nn::float_to_half(nn::half_to_float(half)), half) << std::hex << h;
  }
  // between each pair of neighbouring positive finite halves
  for (uint32_t h = 0; h < 0x7BFF; ++h) {
    const float lo = nn::half_to_float(static_cast<uint16_t>(h));
    const float hi = nn::half_to_float(static_cast<uint16_t>(h + 1));
    const float mid = 0.5f * (lo + hi);  // exact: halves have 11 significant bits
    const uint16_t even = static_cast<uint16_t>((h & 1) ? h + 1 : h);
    ASSERT_EQ(nn::float_to_half(mid), even) << std::hex << h;
    ASSERT_EQ(nn::float_to_half(std::nextafter(mid, 0.0f)), static_cast<uint16_t>(h)) << std::hex << h;
    ASSERT_EQ(nn::float_to_half(std::nextafter(mid, 1e9f)), static_cast<uint16_t>(h + 1))
        << std::hex << h;
    ASSERT_EQ(nn::float_to_half(-mid), static_cast<uint16_t>(0x8000 | even)) << std::hex << h;
  }
}

TEST(VocabF16Test, MatchesNumpy) {
  UMF_REQUIRE_NUMPY();
  const fs::path dir = test::scratch_dir();
  std::mt19937 rng(7);
  std::vector<float> values = {0.0f, -0.0f, 65504.0f, 65520.0f, 1e-8f, 6e-8f, 3e-8f, 1e-40f};
  std::uniform_real_distribution<float> exponent(-28.0f, 17.0f);
  for (int i = 0; i < 20000; ++i) {
    const float v = std::exp2(exponent(rng)) * ((i & 1) ? -1.0f : 1.0f);
    values.push_back(v);
  }
  std::vector<uint16_t> ours;
  for (float v : values) ours.push_back(nn::float_to_half(v));
  {
    std::ofstream out(dir / "in.f32", std::ios::binary);
    out.write(reinterpret_cast<const char*>(values.data()),
              static_cast<std::streamsize>(values.size() * 4));
    std::ofstream ours_out(dir / "ours.f16", std::ios::binary);
    ours_out.write(reinterpret_cast<const char*>(ours.data()),
                   static_cast<std::streamsize>(ours.size() * 2));
  }
  const std::string code = R"(
import sys, warnings, numpy as np
warnings.simplefilter('ignore')  # the overflow to inf is intended
x = np.fromfile(sys.argv[1], dtype='<f4')
ours = np.fromfile(sys.argv[2], dtype='<u2')
ref = x.astype('<f2').view('<u2')
bad = np.nonzero(ours != ref)[0]
if len(bad): print('mismatch at', bad[:5], x[bad[:5]], ours[bad[:5]], ref[bad[:5]]); sys.exit(1)
sys.exit(0)
)";
  EXPECT_EQ(test::run_python(dir, code, {dir / "in.f32", dir / "ours.f16"}), 0);
}

// ---- the file format ----

VocabData small_data(int dim = 3) {
  VocabData data;
  data.words = {"the", "walks", "café", "left-handed", "'s"};
  data.dim = dim;
  std::mt19937 rng(3);
  std::normal_distribution<float> normal(0.0f, 0.5f);
  data.unknown.resize(static_cast<size_t>(dim));
  for (float& v : data.unknown) v = normal(rng);
  data.vectors.resize(data.words.size() * static_cast<size_t>(dim));
  for (float& v : data.vectors) v = normal(rng);
  data.vectors[1] = std::ldexp(1.0f, -20);  // an f16 subnormal
  return data;
}

uint32_t crc_of(const std::vector<uint8_t>& bytes, size_t n) {
  return static_cast<uint32_t>(crc32(crc32(0L, Z_NULL, 0), bytes.data(), static_cast<uInt>(n)));
}

// Rewrites the last 4 bytes with the checksum of the others (after patching a file).
void reseal(std::vector<uint8_t>& bytes) {
  const uint32_t crc = crc_of(bytes, bytes.size() - 4);
  for (int k = 0; k < 4; ++k) bytes[bytes.size() - 4 + k] = static_cast<uint8_t>(crc >> (8 * k));
}

void put_u32_at(std::vector<uint8_t>& bytes, size_t at, uint32_t v) {
  for (int k = 0; k < 4; ++k) bytes[at + k] = static_cast<uint8_t>(v >> (8 * k));
}

std::string parse_error(const std::vector<uint8_t>& bytes) {
  return error_of([&] { vocab_parse(bytes, "bad.vocab"); });
}

TEST(VocabFormatTest, F32RoundTripIsExact) {
  const VocabData data = small_data();
  const std::vector<uint8_t> bytes = vocab_serialize(data, VocabDType::kF32);
  EXPECT_EQ(std::string(bytes.begin(), bytes.begin() + 8), "UMFVOCAB");
  size_t word_bytes = 0;
  for (const auto& w : data.words) word_bytes += 2 + w.size();
  EXPECT_EQ(bytes.size(), 24 + word_bytes + (data.words.size() + 1) * 3 * 4 + 4);
  VocabDType dtype = VocabDType::kF16;
  const VocabData back = vocab_parse(bytes, "x.vocab", &dtype);
  EXPECT_EQ(dtype, VocabDType::kF32);
  EXPECT_EQ(back.words, data.words);
  EXPECT_EQ(back.dim, data.dim);
  EXPECT_EQ(back.unknown, data.unknown);
  EXPECT_EQ(back.vectors, data.vectors);
}

TEST(VocabFormatTest, F16RoundTripIsWithinHalfPrecision) {
  const VocabData data = small_data();
  const std::vector<uint8_t> bytes = vocab_serialize(data, VocabDType::kF16);
  EXPECT_EQ(bytes.size(),
            vocab_serialize(data, VocabDType::kF32).size() - (data.words.size() + 1) * 3 * 2);
  VocabDType dtype = VocabDType::kF32;
  const VocabData back = vocab_parse(bytes, "x.vocab", &dtype);
  EXPECT_EQ(dtype, VocabDType::kF16);
  EXPECT_EQ(back.words, data.words);
  ASSERT_EQ(back.vectors.size(), data.vectors.size());
  // relative error at most 2^-11 for normals, absolute 2^-25 for subnormals
  auto close = [](float a, float b) {
    return std::abs(a - b) <= std::abs(a) * 0x1p-11f + 0x1p-25f;
  };
  for (size_t i = 0; i < data.vectors.size(); ++i)
    EXPECT_TRUE(close(data.vectors[i], back.vectors[i]))
        << i << ": " << data.vectors[i] << " vs " << back.vectors[i];
  for (size_t i = 0; i < data.unknown.size(); ++i)
    EXPECT_TRUE(close(data.unknown[i], back.unknown[i]));
  EXPECT_EQ(back.vectors[1], std::ldexp(1.0f, -20));  // the subnormal is exact
  // rounding is what f16_from_f32 does
  for (size_t i = 0; i < data.vectors.size(); ++i)
    EXPECT_EQ(back.vectors[i], nn::half_to_float(nn::float_to_half(data.vectors[i])));
}

TEST(VocabFormatTest, AnyDimensionAndOneWord) {
  VocabData data;
  data.words = {"x"};
  data.dim = 7;
  data.unknown.assign(7, 0.25f);
  data.vectors = {1, 2, 3, 4, 5, 6, 7};
  const VocabData back = vocab_parse(vocab_serialize(data, VocabDType::kF16), "x.vocab");
  EXPECT_EQ(back.dim, 7);
  EXPECT_EQ(back.vectors, data.vectors);
}

TEST(VocabFormatTest, WriteAndLoadAFile) {
  const fs::path dir = test::scratch_dir();
  const VocabData data = small_data();
  const size_t bytes = vocab_write(dir / "small.vocab", data, VocabDType::kF32);
  EXPECT_EQ(bytes, fs::file_size(dir / "small.vocab"));
  const Vocab vocab = Vocab::load(dir / "small.vocab");
  EXPECT_EQ(vocab.size(), 5);
  EXPECT_EQ(vocab.dim(), 3);
  EXPECT_EQ(vocab.dtype(), VocabDType::kF32);
  EXPECT_EQ(vocab.word(2), "café");
  EXPECT_EQ(vocab.index("walks"), 1);
  EXPECT_EQ(vocab.index("runs"), std::nullopt);
  for (int d = 0; d < 3; ++d) EXPECT_EQ(vocab.vector(1)[d], data.vectors[3 + d]);
  EXPECT_EQ(std::vector<float>(vocab.unknown_vector(), vocab.unknown_vector() + 3), data.unknown);
  EXPECT_EQ(vocab.table().size(), 6u * 3u);
  EXPECT_EQ(vocab.vector(vocab.unknown_index()), vocab.table().data() + 5 * 3);
  EXPECT_THAT(error_of([&] { Vocab::load(dir / "missing.vocab"); }), HasSubstr("missing.vocab"));
}

TEST(VocabFormatTest, RefusesCorruptFiles) {
  const VocabData data = small_data();
  const std::vector<uint8_t> good = vocab_serialize(data, VocabDType::kF32);
  ASSERT_EQ(parse_error(good), "");

  EXPECT_THAT(parse_error({}), HasSubstr("bad magic"));
  std::vector<uint8_t> b = good;
  b[0] = 'X';
  EXPECT_THAT(parse_error(b), HasSubstr("bad magic"));
  EXPECT_THAT(parse_error(std::vector<uint8_t>(good.begin(), good.begin() + 12)),
              HasSubstr("truncated"));

  b = good;
  put_u32_at(b, 8, 2);
  reseal(b);
  EXPECT_THAT(parse_error(b), HasSubstr("unsupported version 2"));
  b = good;
  put_u32_at(b, 20, 5);
  reseal(b);
  EXPECT_THAT(parse_error(b), HasSubstr("unsupported dtype 5"));
  b = good;
  put_u32_at(b, 12, 0);
  reseal(b);
  EXPECT_THAT(parse_error(b), HasSubstr("no words (V = 0)"));
  b = good;
  put_u32_at(b, 16, 0);
  reseal(b);
  EXPECT_THAT(parse_error(b), HasSubstr("dimensions are 0"));
  b = good;
  put_u32_at(b, 12, 4000000000u);  // more words than the file could hold
  reseal(b);
  EXPECT_THAT(parse_error(b), HasSubstr("truncated"));
  b = good;
  put_u32_at(b, 16, 4000000000u);
  reseal(b);
  EXPECT_THAT(parse_error(b), HasSubstr("dimensions 4000000000 too large"));
  b = good;
  put_u32_at(b, 16, 1000);  // more dimensions than the file holds
  reseal(b);
  EXPECT_THAT(parse_error(b), HasSubstr("truncated: the vectors and checksum need 24004 bytes"));

  // truncated inside the words, inside the vectors, and just before the checksum
  for (size_t keep : {size_t{26}, size_t{30}, good.size() - 20, good.size() - 1})
    EXPECT_THAT(parse_error(std::vector<uint8_t>(good.begin(), good.begin() + keep)),
                HasSubstr("truncated"))
        << keep;
  b = good;
  b.push_back(0);
  EXPECT_THAT(parse_error(b), HasSubstr("1 unexpected bytes after the checksum"));

  // any flipped bit is caught by the checksum
  for (size_t at : {size_t{27}, size_t{40}, good.size() - 10, good.size() - 2}) {
    b = good;
    b[at] ^= 0x10;
    EXPECT_THAT(parse_error(b), HasSubstr("checksum mismatch")) << at;
  }

  // word 1 "thx" patched to "the": well formed, but not unique
  VocabData dup = data;
  dup.words[1] = "thx";
  b = vocab_serialize(dup, VocabDType::kF32);
  const size_t second = 24 + 2 + 3 + 2;  // header, "the", length of word 1
  b[second + 2] = 'e';
  reseal(b);
  EXPECT_THAT(parse_error(b), HasSubstr("duplicate word 'the' (rows 0 and 1)"));

  // an empty word: length 0 and its byte removed
  VocabData one;
  one.words = {"x"};
  one.dim = 1;
  one.unknown = {0.0f};
  one.vectors = {1.0f};
  b = vocab_serialize(one, VocabDType::kF32);
  b[24] = 0;
  b.erase(b.begin() + 26);
  reseal(b);
  EXPECT_THAT(parse_error(b), HasSubstr("word 0 is empty"));

  // a NaN in the vectors
  b = vocab_serialize(one, VocabDType::kF32);
  put_u32_at(b, 24 + 3 + 4, 0x7FC00000u);
  reseal(b);
  EXPECT_THAT(parse_error(b), HasSubstr("word 'x': value 0 is not finite"));
  b = vocab_serialize(one, VocabDType::kF16);
  b[24 + 3 + 2] = 0x00;
  b[24 + 3 + 3] = 0x7C;  // +inf in f16
  reseal(b);
  EXPECT_THAT(parse_error(b), HasSubstr("not finite"));
}

TEST(VocabFormatTest, WriterRefusesWhatTheLoaderWould) {
  VocabData data = small_data();
  auto serialize_error = [](const VocabData& d, VocabDType dtype = VocabDType::kF32) {
    return error_of([&] { vocab_serialize(d, dtype); });
  };
  VocabData empty = data;
  empty.words.clear();
  empty.vectors.clear();
  EXPECT_THAT(serialize_error(empty), HasSubstr("no words"));
  VocabData dup = data;
  dup.words[3] = "the";
  EXPECT_THAT(serialize_error(dup), HasSubstr("duplicate word 'the'"));
  VocabData blank = data;
  blank.words[1] = "";
  EXPECT_THAT(serialize_error(blank), HasSubstr("word 1 is empty"));
  VocabData shape = data;
  shape.vectors.pop_back();
  EXPECT_THAT(serialize_error(shape), HasSubstr("vectors: expected 5 x 3 values, got 14"));
  VocabData unk = data;
  unk.unknown.push_back(0.0f);
  EXPECT_THAT(serialize_error(unk), HasSubstr("unknown vector: expected 3 values"));
  VocabData nan = data;
  nan.vectors[4] = std::nanf("");
  EXPECT_THAT(serialize_error(nan), HasSubstr("word 'walks': value 1 is not finite"));
  VocabData big = data;
  big.vectors[0] = 1e6f;
  EXPECT_EQ(serialize_error(big), "");
  EXPECT_THAT(serialize_error(big, VocabDType::kF16), HasSubstr("overflows f16"));
  VocabData zero_dim = data;
  zero_dim.dim = 0;
  EXPECT_THAT(serialize_error(zero_dim), HasSubstr("dimensions must be positive"));
  EXPECT_THAT(error_of([&] { Vocab::from_data(dup); }), HasSubstr("duplicate word"));
}

TEST(VocabFormatTest, DtypeNames) {
  EXPECT_EQ(dtype_from_name("f16", "--dtype"), VocabDType::kF16);
  EXPECT_EQ(dtype_from_name("f32", "--dtype"), VocabDType::kF32);
  EXPECT_STREQ(dtype_name(VocabDType::kF16), "f16");
  EXPECT_EQ(dtype_size(VocabDType::kF16), 2);
  EXPECT_EQ(dtype_size(VocabDType::kF32), 4);
  EXPECT_THAT(error_of([] { dtype_from_name("bf16", "--dtype"); }),
              HasSubstr("--dtype: unknown dtype 'bf16'"));
}

// ---- lookups and encoding ----

Vocab word_vocab(std::vector<std::string> words) {
  VocabData data;
  data.dim = 2;
  data.words = std::move(words);
  data.unknown = {0.0f, 0.0f};
  for (size_t i = 0; i < data.words.size(); ++i) {
    data.vectors.push_back(static_cast<float>(i + 1));
    data.vectors.push_back(-static_cast<float>(i + 1));
  }
  return Vocab::from_data(std::move(data));
}

TEST(VocabEncodeTest, LooksUpTokensAndCollectsUnknownOnes) {
  const Vocab vocab = word_vocab({"a", "person", "walks", ".", "three", "people", "'s", "arm"});
  EXPECT_EQ(vocab.lookup("walks"), 2);
  EXPECT_EQ(vocab.lookup("zzz"), vocab.unknown_index());
  EXPECT_EQ(vocab.unknown_index(), 8);
  EXPECT_TRUE(vocab.contains("."));
  EXPECT_EQ(vocab.vector(2)[0], 3.0f);
  EXPECT_EQ(vocab.unknown_vector()[1], 0.0f);

  TextEncoding e = vocab.encode("A person walks.");
  EXPECT_EQ(e.tokens, (Tokens{"a", "person", "walks", "."}));
  EXPECT_EQ(e.ids, (std::vector<int32_t>{0, 1, 2, 3}));
  EXPECT_TRUE(e.unknown.empty());
  EXPECT_EQ(vocab.encode("3 people").ids, vocab.encode("three people").ids);

  e = vocab.encode("a person zigs, zags and zigs");
  EXPECT_EQ(e.unknown, (Tokens{"zigs", ",", "zags", "and"}));
  EXPECT_EQ(e.ids[2], vocab.unknown_index());
  EXPECT_EQ(e.tokens.size(), e.ids.size());
  EXPECT_EQ(vocab.encode("the person's arm").tokens, (Tokens{"the", "person", "'s", "arm"}));
  EXPECT_TRUE(vocab.encode("").tokens.empty());
  EXPECT_TRUE(vocab.encode("  \n ").ids.empty());
}

TEST(VocabEncodeTest, HyphenatedWordsFallBackToTheirParts) {
  const Vocab vocab = word_vocab({"left", "-", "handed", "t-pose", "twenty", "one"});
  TextEncoding e = vocab.encode("left-handed t-pose");
  EXPECT_EQ(e.tokens, (Tokens{"left", "-", "handed", "t-pose"}));
  EXPECT_EQ(e.ids, (std::vector<int32_t>{0, 1, 2, 3}));
  e = vocab.encode("21");  // "twenty-one", which this vocabulary lacks
  EXPECT_EQ(e.tokens, (Tokens{"twenty", "-", "one"}));
  EXPECT_TRUE(e.unknown.empty());
  e = vocab.encode("left-footed");
  EXPECT_EQ(e.tokens, (Tokens{"left", "-", "footed"}));
  EXPECT_EQ(e.unknown, (Tokens{"footed"}));
  const Vocab whole = word_vocab({"left-handed", "left"});
  EXPECT_EQ(whole.encode("left-handed").ids, (std::vector<int32_t>{0}));
}

// ---- the word list ----

TEST(VocabWordListTest, ParsesWordsAliasesAndComments) {
  const VocabWordList list = parse_word_list(
      "# motion words\n\ncartwheel\n  backflip \r\ncartwheel\na = an\n't-pose=t-shaped\n# end",
      "list.txt");
  EXPECT_EQ(list.words, (Tokens{"cartwheel", "backflip"}));
  ASSERT_EQ(list.aliases.size(), 2u);
  EXPECT_EQ(list.aliases[0], std::make_pair(std::string("a"), std::string("an")));
  EXPECT_EQ(list.aliases[1], std::make_pair(std::string("'t-pose"), std::string("t-shaped")));
  EXPECT_TRUE(parse_word_list("", "x").words.empty());
}

TEST(VocabWordListTest, RefusesBadLines) {
  auto list_error = [](const char* text) {
    return error_of([&] { parse_word_list(text, "list.txt"); });
  };
  EXPECT_THAT(list_error("walk\nWalks\n"),
              HasSubstr("list.txt: line 2: 'Walks' is not lower case"));
  EXPECT_THAT(list_error("jumping jacks\n"), HasSubstr("line 1: 'jumping jacks' has a space"));
  EXPECT_THAT(list_error("= an\n"), HasSubstr("line 1: expected 'word = source'"));
  EXPECT_THAT(list_error("a =\n"), HasSubstr("expected 'word = source'"));
  EXPECT_THAT(list_error("a = an\na = the\n"), HasSubstr("line 2: alias 'a' given twice"));
  EXPECT_EQ(list_error("a = an\na = an\n"), "");
  EXPECT_THAT(list_error("a\na = an\n"), HasSubstr("line 2: 'a' is both a word and an alias"));
  EXPECT_THAT(list_error("a = an\na\n"), HasSubstr("line 2: 'a' is both a word and an alias"));
}

// ---- building from wink JSON ----

// A five-word file in the wink layout (vectors: 3 dims, then the l2 norm, then the word index).
struct TinyWink {
  std::string header = R"("precision":8,"l2NormIndex":3,"wordIndex":4,"size":5,"dimensions":3)";
  std::string words = R"(["the",",","walks","person","cartwheel"])";
  std::string vectors =
      R"({"the":[1,2,2,3,0],",":[0,3.0,4,5,1],"walks":[2,-3,6,7,2],"person":[1,4,-8,9,3],)"
      R"("cartwheel":[-2,6,9,11,4]})";
  std::string unknown = "[0.5,0,-0.25,0.5590169943749475,-1]";

  std::string text() const {
    return "{" + header + R"(,"words":)" + words + R"(,"vectors":)" + vectors + R"(,"unkVector":)" +
           unknown + "}";
  }
};

fs::path write_text(const fs::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

std::string build_error(const fs::path& dir, const std::string& json, int size = 5) {
  const fs::path path = write_text(dir / "bad.json", json);
  VocabBuildOptions options;
  options.size = size;
  return error_of([&] { vocab_build_from_wink(path, options, nullptr); });
}

TEST(VocabBuildTest, TakesTheMostFrequentWordsPlusTheList) {
  const fs::path dir = test::scratch_dir();
  const fs::path json = write_text(dir / "tiny.json", TinyWink{}.text());
  VocabBuildOptions options;
  options.size = 3;
  options.extra =
      parse_word_list("cartwheel\nbackflip\nwalks\na = person\nb = nothing\n", "list.txt");
  VocabBuildReport report;
  const VocabData data = vocab_build_from_wink(json, options, &report);
  EXPECT_EQ(data.words, (Tokens{"the", ",", "walks", "cartwheel", "a"}));
  EXPECT_EQ(data.dim, 3);
  EXPECT_EQ(data.vectors, (std::vector<float>{1, 2, 2, 0, 3, 4, 2, -3, 6, -2, 6, 9, 1, 4, -8}));
  EXPECT_EQ(data.unknown, (std::vector<float>{0.5f, 0.0f, -0.25f}));
  EXPECT_EQ(report.source_words, 5);
  EXPECT_EQ(report.source_dim, 3);
  EXPECT_EQ(report.top_words, 3);
  EXPECT_EQ(report.added, (Tokens{"cartwheel"}));
  EXPECT_EQ(report.aliased, (Tokens{"a = person"}));
  EXPECT_EQ(report.already_included, 1);
  EXPECT_EQ(report.not_found, (Tokens{"backflip", "b = nothing"}));

  // all of it, no list; written and loaded back
  options = VocabBuildOptions{};
  const VocabData all = vocab_build_from_wink(json, options, &report);
  EXPECT_EQ(all.words.size(), 5u);
  EXPECT_TRUE(report.added.empty());
  vocab_write(dir / "tiny.vocab", all, VocabDType::kF16);
  const Vocab vocab = Vocab::load(dir / "tiny.vocab");
  EXPECT_EQ(vocab.lookup("person"), 3);
  EXPECT_EQ(vocab.vector(3)[2], -8.0f);
  EXPECT_TRUE(vocab.encode("The person walks").unknown.empty());
}

TEST(VocabBuildTest, AliasOfAWordTheEmbeddingsHaveIsThatWord) {
  const fs::path dir = test::scratch_dir();
  const fs::path json = write_text(dir / "tiny.json", TinyWink{}.text());
  VocabBuildOptions options;
  options.size = 2;
  options.extra = parse_word_list("person = the\n", "list.txt");
  VocabBuildReport report;
  const VocabData data = vocab_build_from_wink(json, options, &report);
  EXPECT_EQ(data.words, (Tokens{"the", ",", "person"}));
  EXPECT_EQ(data.vectors[6 + 2], -8.0f);  // person's own vector
  EXPECT_TRUE(report.aliased.empty());
}

TEST(VocabBuildTest, RefusesInconsistentJson) {
  const fs::path dir = test::scratch_dir();
  ASSERT_EQ(build_error(dir, TinyWink{}.text()), "");
  TinyWink w;
  w.header = R"("precision":8,"l2NormIndex":3,"wordIndex":4,"size":6,"dimensions":3)";
  EXPECT_THAT(build_error(dir, w.text()), HasSubstr("\"size\" is 6 but \"words\" has 5"));
  w = TinyWink{};
  w.words = R"(["the",",","walks","the","cartwheel"])";
  EXPECT_THAT(build_error(dir, w.text()),
              HasSubstr("duplicate word 'the' in \"words\" (ranks 0 and 3)"));
  w = TinyWink{};
  w.vectors = R"({"the":[1,2,2,3,0],",":[0,3,4,5,1],"walks":[2,-3,6,7,2],"person":[1,4,-8,9,3]})";
  EXPECT_THAT(build_error(dir, w.text()), HasSubstr("\"vectors\" has 4 entries, \"words\" 5"));
  w = TinyWink{};
  w.vectors = R"({"the":[1,2,2,3,0],",":[0,3,4,5,1],"walks":[2,-3,6,7,2],"person":[1,4,-8,9,3],)"
              R"("x":[1,1,1,1.7320508,4]})";
  EXPECT_THAT(build_error(dir, w.text()), HasSubstr("\"vectors\" has 'x', which \"words\" lacks"));
  w = TinyWink{};
  w.vectors = R"({"the":[1,2,2,3,0],"the":[1,2,2,3,0]})";
  EXPECT_THAT(build_error(dir, w.text()), HasSubstr("\"vectors\" has 'the' twice"));
  w = TinyWink{};
  w.vectors = R"({"the":[1,2,2,3,1]})";
  EXPECT_THAT(build_error(dir, w.text()), HasSubstr("vector of 'the': word index 1"));
  w = TinyWink{};
  w.vectors = R"({"the":[1,2,2,4,0]})";
  EXPECT_THAT(build_error(dir, w.text()), HasSubstr("vector of 'the': stored l2 norm 4"));
  w = TinyWink{};
  w.vectors = R"({"the":[1,2,2,3]})";
  EXPECT_THAT(build_error(dir, w.text()), HasSubstr("vector of 'the': expected 5 values, got 4"));
  w = TinyWink{};
  w.vectors = R"({"the":[1,2,"2",3,0]})";
  EXPECT_THAT(build_error(dir, w.text()), HasSubstr("unexpected string in \"vectors\""));
  w = TinyWink{};
  w.unknown = "[0,0]";
  EXPECT_THAT(build_error(dir, w.text()),
              HasSubstr("\"unkVector\": expected at least 3 values, got 2"));
  EXPECT_THAT(build_error(dir, R"({"dimensions":3,"vectors":{},"words":[]})"),
              HasSubstr("expected \"words\" before \"vectors\""));
  w = TinyWink{};
  w.unknown += R"(,"dimensions":100)";
  EXPECT_THAT(build_error(dir, w.text()), HasSubstr("\"dimensions\" after \"words\""));
  EXPECT_THAT(build_error(dir, R"({"dimensions":3,"dimensions":3,"words":["a"]})"),
              HasSubstr("\"dimensions\" given twice"));
  EXPECT_THAT(build_error(dir, R"({"dimensions":0})"),
              HasSubstr("\"dimensions\" must be 1..65536"));
  EXPECT_THAT(build_error(dir, R"({"dimensions":1e8})"), HasSubstr("got 100000000"));
  EXPECT_THAT(build_error(dir, R"({"words":["a"]})"),
              HasSubstr("expected \"dimensions\" before \"words\""));
  EXPECT_THAT(build_error(dir, R"({"dimensions":3,"words":["a"]})"),
              HasSubstr("no \"vectors\" object"));
  const std::string text = TinyWink{}.text();
  EXPECT_THAT(build_error(dir, text.substr(0, text.size() / 2)), HasSubstr("JSON error at byte"));
  EXPECT_THAT(build_error(dir, "[1,2]"), HasSubstr("unexpected"));
  EXPECT_THAT(build_error(dir, TinyWink{}.text(), 0), HasSubstr("--size must be at least 1"));
  VocabBuildOptions options;
  EXPECT_THAT(error_of([&] { vocab_build_from_wink(dir / "missing.json", options, nullptr); }),
              HasSubstr("missing.json: cannot open"));
  // keys this reader does not know are skipped, whatever they hold
  w = TinyWink{};
  w.header += R"(,"comment":{"a":[1,{"b":null}],"c":true})";
  EXPECT_EQ(build_error(dir, w.text()), "");
}

// ---- the bundled vocabulary ----

std::vector<std::string> caption_lines(const fs::path& path) {
  std::vector<std::string> lines;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    // HumanML3D lines are caption#tagged tokens#start#end; InterGen lines are captions
    const std::string caption = line.substr(0, line.find('#'));
    if (!caption.empty()) lines.push_back(caption);
  }
  return lines;
}

TEST(VocabBundledTest, LoadsAndHasMotionWords) {
  const Vocab vocab = Vocab::load(test::bundled_vocab_path());
  EXPECT_GE(vocab.size(), 30000);
  EXPECT_EQ(vocab.dim(), 100);
  EXPECT_EQ(vocab.dtype(), VocabDType::kF16);
  EXPECT_EQ(vocab.word(0), "the");
  for (const char* w : {"walks", "person", "left", "kicks", "a", "counterclockwise", "cartwheel",
                        "somersault", "sidestep", "tiptoe", "crouches", "pirouette", "twenty-one"})
    EXPECT_TRUE(vocab.contains(w)) << w;
  for (const char* text : {"A person walks forward, turns 180 degrees and walks back.",
                           "the person's left arm waves twice", "someone doesn't jump",
                           "a man does 3 jumping jacks", "he steps into a t-pose"})
    EXPECT_TRUE(vocab.encode(text).unknown.empty()) << text;
  // similar words are close: cosine(walks, walking) > cosine(walks, kicks) > cosine(walks, the)
  auto cosine = [&](const char* a, const char* b) {
    const float* u = vocab.vector(vocab.lookup(a));
    const float* v = vocab.vector(vocab.lookup(b));
    double uv = 0, uu = 0, vv = 0;
    for (int d = 0; d < vocab.dim(); ++d) {
      uv += u[d] * v[d];
      uu += u[d] * u[d];
      vv += v[d] * v[d];
    }
    return uv / std::sqrt(uu * vv);
  };
  EXPECT_GT(cosine("walks", "walking"), 0.6);
  EXPECT_GT(cosine("left", "right"), cosine("left", "cartwheel"));
}

TEST(VocabBundledTest, EverySharedCaptionEncodesWithoutUnknownWords) {
  UMF_REQUIRE_SHARED_DATA();
  const Vocab vocab = Vocab::load(test::bundled_vocab_path());
  int captions = 0;
  for (const fs::path& file : {test::shared_data_dir() / "humanml3d" / "000000_texts.txt",
                               test::shared_data_dir() / "intergen" / "prompts.txt"}) {
    ASSERT_TRUE(fs::exists(file)) << file;
    for (const std::string& caption : caption_lines(file)) {
      ++captions;
      const TextEncoding e = vocab.encode(caption);
      EXPECT_FALSE(e.tokens.empty()) << caption;
      EXPECT_TRUE(e.unknown.empty()) << caption;
    }
  }
  EXPECT_GE(captions, 10);
}

}  // namespace
}  // namespace umf::text
