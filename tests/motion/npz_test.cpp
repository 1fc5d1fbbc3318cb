// Tests for npz.cpp: the zip reader and writer, .npz files, and interop with numpy's np.savez
// (ZIP64 local headers) and np.savez_compressed (deflate).
//
// Malformed archives come from a small zip builder in this file that writes the records field by
// field (with its own CRC-32), so that each test can break exactly one thing.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>

#include "python.h"
#include "test_paths.h"
#include "umf/motion/error.h"
#include "umf/motion/io.h"
#include "umf/motion/npz.h"

namespace umf {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

// ---- a zip builder for tests ----

uint32_t test_crc32(const std::vector<uint8_t>& data) {
  uint32_t crc = 0xFFFFFFFF;
  for (uint8_t byte : data) {
    crc ^= byte;
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1)));
  }
  return ~crc;
}

std::vector<uint8_t> bytes_of(const std::string& s) { return {s.begin(), s.end()}; }

struct RawMember {
  std::string name;
  std::vector<uint8_t> stored;  // the bytes in the archive (deflated for method 8)
  uint64_t size = 0;            // uncompressed size declared
  uint32_t crc = 0;             // declared CRC-32 of the uncompressed bytes
  uint16_t method = 0;
  uint16_t flags = 0;
  bool zip64_central = false;  // central header sizes and offset 0xFFFFFFFF + ZIP64 extra
  bool zip64_local = false;    // local header sizes 0xFFFFFFFF + ZIP64 extra (older np.savez)
  bool descriptor = false;     // local CRC and sizes 0, a data descriptor after the data
};

// A stored member with correct size and CRC.
RawMember stored_member(const std::string& name, const std::vector<uint8_t>& data) {
  RawMember m;
  m.name = name;
  m.stored = data;
  m.size = data.size();
  m.crc = test_crc32(data);
  return m;
}

// A deflated member written as deflate "stored" blocks (BTYPE 00), which needs no compressor.
RawMember deflated_member(const std::string& name, const std::vector<uint8_t>& data) {
  std::vector<uint8_t> stream = {
      0x01, static_cast<uint8_t>(data.size()), static_cast<uint8_t>(data.size() >> 8),
      static_cast<uint8_t>(~data.size()), static_cast<uint8_t>(~data.size() >> 8)};
  stream.insert(stream.end(), data.begin(), data.end());
  RawMember m = stored_member(name, data);
  m.stored = stream;
  m.method = 8;
  return m;
}

struct RawZipOptions {
  bool zip64_end = false;  // ZIP64 end record and locator, EOCD fields saturated
  std::string comment;
};

void put(std::vector<uint8_t>& out, uint64_t v, int n) {
  for (int i = 0; i < n; ++i) out.push_back(static_cast<uint8_t>(v >> (8 * i)));
}

void put_text(std::vector<uint8_t>& out, const std::string& s) {
  out.insert(out.end(), s.begin(), s.end());
}

void put_local(std::vector<uint8_t>& out, const RawMember& m) {
  const uint64_t sizes_value = m.zip64_local ? 0xFFFFFFFF : 0;
  put(out, 0x04034b50, 4);
  put(out, 20, 2);
  put(out, m.flags | (m.descriptor ? 8 : 0), 2);
  put(out, m.method, 2);
  put(out, 0, 4);  // time, date
  put(out, m.descriptor ? 0 : m.crc, 4);
  put(out, m.descriptor || m.zip64_local ? sizes_value : m.stored.size(), 4);
  put(out, m.descriptor || m.zip64_local ? sizes_value : m.size, 4);
  put(out, m.name.size(), 2);
  put(out, m.zip64_local ? 20 : 0, 2);
  put_text(out, m.name);
  if (m.zip64_local) {
    put(out, 0x0001, 2);
    put(out, 16, 2);
    put(out, m.descriptor ? 0 : m.size, 8);
    put(out, m.descriptor ? 0 : m.stored.size(), 8);
  }
  out.insert(out.end(), m.stored.begin(), m.stored.end());
  if (m.descriptor) {
    put(out, 0x08074b50, 4);
    put(out, m.crc, 4);
    put(out, m.stored.size(), m.zip64_local ? 8 : 4);
    put(out, m.size, m.zip64_local ? 8 : 4);
  }
}

void put_central(std::vector<uint8_t>& out, const RawMember& m, uint64_t offset) {
  const bool z = m.zip64_central;
  put(out, 0x02014b50, 4);
  put(out, 45, 2);
  put(out, 45, 2);
  put(out, m.flags, 2);
  put(out, m.method, 2);
  put(out, 0, 4);
  put(out, m.crc, 4);
  put(out, z ? 0xFFFFFFFF : m.stored.size(), 4);
  put(out, z ? 0xFFFFFFFF : m.size, 4);
  put(out, m.name.size(), 2);
  put(out, z ? 28 : 0, 2);  // extra: id, length, three 8-byte values
  put(out, 0, 2);
  put(out, 0, 2);
  put(out, 0, 2);
  put(out, 0, 4);
  put(out, z ? 0xFFFFFFFF : offset, 4);
  put_text(out, m.name);
  if (z) {
    put(out, 0x0001, 2);
    put(out, 24, 2);
    put(out, m.size, 8);
    put(out, m.stored.size(), 8);
    put(out, offset, 8);
  }
}

void put_zip64_end(std::vector<uint8_t>& out, uint64_t count, uint64_t cd_size,
                   uint64_t cd_offset) {
  const uint64_t end_offset = out.size();
  put(out, 0x06064b50, 4);
  put(out, 44, 8);
  put(out, 45, 2);
  put(out, 45, 2);
  put(out, 0, 4);
  put(out, 0, 4);
  put(out, count, 8);
  put(out, count, 8);
  put(out, cd_size, 8);
  put(out, cd_offset, 8);
  put(out, 0x07064b50, 4);  // locator
  put(out, 0, 4);
  put(out, end_offset, 8);
  put(out, 1, 4);
}

std::vector<uint8_t> build_zip(const std::vector<RawMember>& members, const RawZipOptions& o = {}) {
  std::vector<uint8_t> out;
  std::vector<uint64_t> offsets;
  for (const RawMember& m : members) {
    offsets.push_back(out.size());
    put_local(out, m);
  }
  const uint64_t cd_offset = out.size();
  for (size_t i = 0; i < members.size(); ++i) put_central(out, members[i], offsets[i]);
  const uint64_t cd_size = out.size() - cd_offset;
  if (o.zip64_end) put_zip64_end(out, members.size(), cd_size, cd_offset);
  put(out, 0x06054b50, 4);
  put(out, 0, 4);
  put(out, o.zip64_end ? 0xFFFF : members.size(), 2);
  put(out, o.zip64_end ? 0xFFFF : members.size(), 2);
  put(out, o.zip64_end ? 0xFFFFFFFF : cd_size, 4);
  put(out, o.zip64_end ? 0xFFFFFFFF : cd_offset, 4);
  put(out, o.comment.size(), 2);
  put_text(out, o.comment);
  return out;
}

// ---- helpers ----

void write_bytes(const fs::path& path, const std::vector<uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
}

// The message of the umf::Error that zip_read_members throws for these bytes as bad.zip.
std::string read_error(const std::vector<uint8_t>& bytes) {
  const fs::path path = test::scratch_dir() / "bad.zip";
  write_bytes(path, bytes);
  try {
    zip_read_members(path);
  } catch (const Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "zip_read_members accepted the input";
  return "";
}

ZipMembers parse(const std::vector<uint8_t>& bytes) { return zip_parse_members(bytes, "test.zip"); }

NpyArray make_array(std::vector<int64_t> shape, DType dtype, std::vector<double> data) {
  NpyArray a;
  a.shape = std::move(shape);
  a.dtype = dtype;
  a.data = std::move(data);
  return a;
}


// ---- reading and writing zips ----

TEST(NpzTest, ZipRoundTrip) {
  const fs::path path = test::scratch_dir() / "a.zip";
  const ZipMembers members = {{"a.bin", {0, 1, 2, 255}},
                              {"empty", {}},
                              {"folder/b.txt", bytes_of("hello\n")},
                              {"caf\xc3\xa9.txt", bytes_of("utf-8 name")}};
  zip_write_members(path, members);
  EXPECT_EQ(zip_read_members(path), members);
  EXPECT_EQ(std::distance(fs::directory_iterator(path.parent_path()), fs::directory_iterator()), 1)
      << "temporary file left behind";
}

TEST(NpzTest, WriterIsDeterministic) {
  const ZipMembers members = {{"x", bytes_of("abc")}};
  const auto a = zip_serialize_members(members, "a.zip");
  EXPECT_EQ(a, zip_serialize_members(members, "b.zip"));
  EXPECT_EQ(a[8], 0);   // stored
  EXPECT_EQ(a[10], 0);  // time 00:00:00
  EXPECT_EQ(a[11], 0);
  EXPECT_EQ(a[12], 0x21);  // date 1980-01-01
  EXPECT_EQ(a[13], 0);
}

TEST(NpzTest, ReadsStoredAndDeflatedMembers) {
  const auto zip =
      build_zip({stored_member("s", bytes_of("stored")),
                 deflated_member("d", bytes_of("deflated data")), deflated_member("e", {})});
  const ZipMembers m = parse(zip);
  EXPECT_EQ(m.at("s"), bytes_of("stored"));
  EXPECT_EQ(m.at("d"), bytes_of("deflated data"));
  EXPECT_TRUE(m.at("e").empty());
}

TEST(NpzTest, ReadsArchiveWithComment) {
  RawZipOptions o;
  o.comment = "a comment that contains PK\x05\x06 but is not a record";
  const ZipMembers m = parse(build_zip({stored_member("a", bytes_of("x"))}, o));
  EXPECT_EQ(m.at("a"), bytes_of("x"));
}

TEST(NpzTest, ReadsZip64Records) {
  RawMember a = stored_member("a", bytes_of("zip64 sizes"));
  a.zip64_central = true;
  RawMember b = deflated_member("b", bytes_of("and offsets"));
  b.zip64_central = true;
  RawMember c = stored_member("c", bytes_of("zip64 local header"));
  c.zip64_local = true;
  RawMember d = deflated_member("d", bytes_of("streamed, with a data descriptor"));
  d.zip64_local = true;
  d.descriptor = true;
  RawMember e = stored_member("e", bytes_of("plain data descriptor"));
  e.descriptor = true;
  RawZipOptions o;
  o.zip64_end = true;
  const ZipMembers m = parse(build_zip({a, b, c, d, e}, o));
  EXPECT_EQ(m.at("a"), bytes_of("zip64 sizes"));
  EXPECT_EQ(m.at("b"), bytes_of("and offsets"));
  EXPECT_EQ(m.at("c"), bytes_of("zip64 local header"));
  EXPECT_EQ(m.at("d"), bytes_of("streamed, with a data descriptor"));
  EXPECT_EQ(parse(build_zip({e})).at("e"), bytes_of("plain data descriptor"));
}

TEST(NpzTest, ReadsEmptyArchive) { EXPECT_TRUE(parse(build_zip({})).empty()); }

// ---- malformed archives ----

TEST(NpzTest, ErrorNotAZip) {
  EXPECT_THAT(read_error(bytes_of("hello")), HasSubstr("bad.zip: not a zip file"));
  EXPECT_THAT(read_error(std::vector<uint8_t>(100, 'x')),
              HasSubstr("bad.zip: not a zip file or truncated (no end-of-central-directory"));
}

TEST(NpzTest, ErrorTruncated) {
  std::vector<uint8_t> zip = build_zip({stored_member("a", bytes_of("some data"))});
  std::vector<uint8_t> cut(zip.begin(), zip.end() - 10);  // the end record is gone
  EXPECT_THAT(read_error(cut), HasSubstr("bad.zip: not a zip file or truncated"));
  // the end record survives but points past the (shortened) file
  std::vector<uint8_t> front_cut(zip.begin() + 30, zip.end());
  EXPECT_THAT(read_error(front_cut), HasSubstr("bad.zip: truncated: central directory"));
}

TEST(NpzTest, ErrorBadCrc) {
  RawMember m = stored_member("a.bin", bytes_of("payload"));
  m.stored[3] ^= 1;
  EXPECT_THAT(read_error(build_zip({m})), HasSubstr("bad.zip: bad CRC-32 for member 'a.bin'"));
}

TEST(NpzTest, ErrorUnsupportedMethod) {
  RawMember m = stored_member("a.bin", bytes_of("payload"));
  m.method = 12;
  EXPECT_THAT(read_error(build_zip({m})),
              HasSubstr("bad.zip: member 'a.bin' uses unsupported compression method 12 (bzip2)"));
}

TEST(NpzTest, ErrorEncrypted) {
  RawMember m = stored_member("a.bin", bytes_of("payload"));
  m.flags = 1;
  EXPECT_THAT(read_error(build_zip({m})), HasSubstr("bad.zip: member 'a.bin' is encrypted"));
}

TEST(NpzTest, ErrorDuplicateName) {
  EXPECT_THAT(
      read_error(build_zip({stored_member("a", bytes_of("1")), stored_member("a", bytes_of("2"))})),
      HasSubstr("bad.zip: duplicate member name 'a'"));
}

TEST(NpzTest, ErrorMemberOver4GiB) {
  RawMember m = deflated_member("huge.npy", bytes_of("x"));
  m.size = uint64_t{5} << 30;
  m.zip64_central = true;
  EXPECT_THAT(read_error(build_zip({m})),
              HasSubstr("bad.zip: member 'huge.npy' is 5368709120 bytes uncompressed, more than "
                        "the 4 GiB limit"));
}

TEST(NpzTest, ErrorImpossibleDeflateRatio) {
  RawMember m = deflated_member("bomb", bytes_of("x"));
  m.size = 100'000'000;  // 100 MB from 6 compressed bytes
  EXPECT_THAT(read_error(build_zip({m})), HasSubstr("impossible for deflate"));
}

TEST(NpzTest, ErrorCorruptDeflate) {
  RawMember m = deflated_member("a", bytes_of("abc"));
  m.stored = {0x07, 0x00};  // block type 3 is reserved
  EXPECT_THAT(read_error(build_zip({m})), HasSubstr("bad.zip: member 'a': corrupt deflate data"));
  RawMember short_stream = deflated_member("b", bytes_of("abcdef"));
  short_stream.stored.resize(6);  // stream cut inside the block
  EXPECT_THAT(read_error(build_zip({short_stream})),
              HasSubstr("member 'b': compressed data ends early"));
  RawMember wrong_size = deflated_member("c", bytes_of("abc"));
  wrong_size.size = 5;
  EXPECT_THAT(read_error(build_zip({wrong_size})),
              HasSubstr("member 'c': decompresses to 3 bytes, 5 declared"));
}

TEST(NpzTest, ErrorWriteIntoMissingFolder) {
  const fs::path dir = test::scratch_dir();
  try {
    zip_write_members(dir / "missing" / "a.zip", {{"a", {1}}});
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("a.zip: cannot write: folder"));
  }
  EXPECT_TRUE(fs::is_empty(dir));
}

// ---- .npz ----

TEST(NpzTest, NpzRoundTrip) {
  const fs::path path = test::scratch_dir() / "x.npz";
  NpzFile npz;
  npz.arrays["joints"] = make_array({1, 2, 22, 3}, DType::kFloat32, std::vector<double>(132, 0.5));
  npz.arrays["fps"] = make_array({}, DType::kFloat32, {30.0});
  npz.arrays["qpos"] = make_array({2, 3}, DType::kFloat64, {0.1, 0.2, 0.3, 0.4, 0.5, 0.6});
  npz.others["meta.json"] = "{\"a\": 1}\n";
  npz_write(path, npz);
  const NpzFile back = npz_read(path);
  ASSERT_EQ(back.arrays.size(), 3u);
  EXPECT_EQ(back.arrays.at("joints").shape, (std::vector<int64_t>{1, 2, 22, 3}));
  EXPECT_EQ(back.arrays.at("fps").data, std::vector<double>{30.0});
  EXPECT_EQ(back.arrays.at("qpos").dtype, DType::kFloat64);
  EXPECT_EQ(back.arrays.at("qpos").data, npz.arrays["qpos"].data);
  EXPECT_EQ(back.others, npz.others);
  EXPECT_EQ(zip_read_members(path).count("joints.npy"), 1u);
}

TEST(NpzTest, NpzErrorsNameTheMember) {
  const fs::path path = test::scratch_dir() / "x.npz";
  zip_write_members(path, {{"joints.npy", bytes_of("not an npy file")}});
  try {
    npz_read(path);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("x.npz:joints.npy: not a .npy file"));
  }
}

TEST(NpzTest, NpzWriteRejectsNpyNamedOtherMember) {
  const fs::path path = test::scratch_dir() / "x.npz";
  NpzFile npz;
  npz.others["a.npy"] = "raw";
  EXPECT_THROW(npz_write(path, npz), Error);
  EXPECT_FALSE(fs::exists(path));
}

// ---- interop with numpy ----

TEST(NpzNumpyTest, NumpyLoadsOurNpz) {
  UMF_REQUIRE_NUMPY();
  const fs::path dir = test::scratch_dir();
  NpzFile npz;
  npz.arrays["a"] = make_array({2, 3}, DType::kFloat32, {1, 2, 3, 4, 5, 6.5});
  npz.arrays["b"] = make_array({}, DType::kFloat64, {0.1});
  npz.others["meta.json"] = "{\"k\": [1, 2]}";
  npz_write(dir / "ours.npz", npz);
  const std::string code = R"(
import sys, json, zipfile, numpy as np
path = sys.argv[1]
with zipfile.ZipFile(path) as z:
    assert z.testzip() is None, 'zipfile reports a bad member'
    assert json.loads(z.read('meta.json')) == {'k': [1, 2]}
d = np.load(path)
assert sorted(d.files) == ['a', 'b', 'meta.json'] or sorted(d.files) == ['a', 'b'], d.files
assert d['a'].dtype == np.float32 and d['a'].shape == (2, 3)
assert np.array_equal(d['a'], np.array([[1, 2, 3], [4, 5, 6.5]], np.float32))
assert d['b'].dtype == np.float64 and d['b'].shape == () and d['b'] == 0.1
)";
  EXPECT_EQ(test::run_python(dir, code, {dir / "ours.npz"}), 0);
}

TEST(NpzNumpyTest, ReadsNumpySavezWithZip64Headers) {
  UMF_REQUIRE_NUMPY();
  const fs::path dir = test::scratch_dir();
  const std::string code = R"(
import sys, numpy as np
a = (np.arange(2 * 5 * 22 * 3) / 4).astype(np.float32).reshape(2, 5, 22, 3)
np.savez(sys.argv[1], joints=a, fps=np.float32(20), qpos=np.linspace(0, 1, 7))
)";
  ASSERT_EQ(test::run_python(dir, code, {dir / "np.npz"}), 0);
  const std::vector<uint8_t> raw = read_file_bytes(dir / "np.npz");
  ASSERT_GE(raw.size(), 30u);
  // force_zip64: the first local header carries a ZIP64 extra field (id 1); depending on the
  // Python version its 32-bit sizes are 0xFFFFFFFF or the real ones
  const size_t extra = 30 + (raw[26] | (raw[27] << 8));
  ASSERT_GE(raw[28] | (raw[29] << 8), 4);
  EXPECT_EQ(raw[extra] | (raw[extra + 1] << 8), 1) << "expected a ZIP64 extra field";
  const NpzFile npz = npz_read(dir / "np.npz");
  const NpyArray& j = npz.arrays.at("joints");
  EXPECT_EQ(j.shape, (std::vector<int64_t>{2, 5, 22, 3}));
  for (size_t i = 0; i < j.data.size(); ++i) ASSERT_EQ(j.data[i], i / 4.0);
  EXPECT_EQ(npz.arrays.at("fps").data, std::vector<double>{20.0});
  EXPECT_EQ(npz.arrays.at("qpos").data.back(), 1.0);
  EXPECT_EQ(npz.arrays.at("qpos").dtype, DType::kFloat64);
}

TEST(NpzNumpyTest, ReadsNumpySavezCompressed) {
  UMF_REQUIRE_NUMPY();
  const fs::path dir = test::scratch_dir();
  const std::string code = R"(
import sys, numpy as np
np.savez_compressed(sys.argv[1], zeros=np.zeros((1000, 3)), ramp=np.arange(10, dtype=np.float32))
)";
  ASSERT_EQ(test::run_python(dir, code, {dir / "c.npz"}), 0);
  const NpzFile npz = npz_read(dir / "c.npz");
  EXPECT_EQ(npz.arrays.at("zeros").shape, (std::vector<int64_t>{1000, 3}));
  EXPECT_EQ(npz.arrays.at("zeros").data, std::vector<double>(3000, 0.0));
  EXPECT_EQ(npz.arrays.at("ramp").data, (std::vector<double>{0, 1, 2, 3, 4, 5, 6, 7, 8, 9}));
  EXPECT_LT(fs::file_size(dir / "c.npz"), 3000u) << "expected deflated members";
}

}  // namespace
}  // namespace umf
