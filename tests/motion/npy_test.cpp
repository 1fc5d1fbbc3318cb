// Tests for npy.cpp (and the whole-file helpers of io.cpp): round trips, headers exactly as
// numpy writes them, the real HumanML3D fixtures, one test per malformed-input error, and
// interop with the system numpy when /usr/bin/python3 has it.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>

#include "python.h"
#include "test_paths.h"
#include "umf/motion/error.h"
#include "umf/motion/io.h"
#include "umf/motion/npy.h"

namespace umf {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

NpyArray make_array(std::vector<int64_t> shape, DType dtype, std::vector<double> data) {
  NpyArray a;
  a.shape = std::move(shape);
  a.dtype = dtype;
  a.data = std::move(data);
  return a;
}

// Values 0, 0.25, -0.5, ... (exact in float32).
std::vector<double> ramp(int64_t n) {
  std::vector<double> v(static_cast<size_t>(n));
  for (int64_t i = 0; i < n; ++i) v[i] = (i % 2 ? -0.25 : 0.25) * static_cast<double>(i);
  return v;
}

void expect_same(const NpyArray& a, const NpyArray& b) {
  EXPECT_EQ(a.shape, b.shape);
  EXPECT_EQ(a.dtype, b.dtype);
  ASSERT_EQ(a.data.size(), b.data.size());
  for (size_t i = 0; i < a.data.size(); ++i) EXPECT_EQ(a.data[i], b.data[i]) << "index " << i;
}

NpyArray round_trip(const NpyArray& a) { return npy_parse(npy_serialize(a), "round-trip.npy"); }

std::vector<uint8_t> le_bytes(uint64_t v, int n) {
  std::vector<uint8_t> out;
  for (int i = 0; i < n; ++i) out.push_back(static_cast<uint8_t>(v >> (8 * i)));
  return out;
}

// A .npy file with the header text exactly as given (no padding added) and raw data bytes.
std::vector<uint8_t> raw_npy(const std::string& header, int major = 1,
                             const std::vector<uint8_t>& data = {}) {
  std::vector<uint8_t> out = {0x93, 'N', 'U', 'M', 'P', 'Y', static_cast<uint8_t>(major), 0};
  const auto len = le_bytes(header.size(), major == 1 ? 2 : 4);
  out.insert(out.end(), len.begin(), len.end());
  out.insert(out.end(), header.begin(), header.end());
  out.insert(out.end(), data.begin(), data.end());
  return out;
}

std::vector<uint8_t> f4_data(const std::vector<float>& values) {
  std::vector<uint8_t> out;
  for (float v : values) {
    const auto b = le_bytes(std::bit_cast<uint32_t>(v), 4);
    out.insert(out.end(), b.begin(), b.end());
  }
  return out;
}

std::string header_of(const std::string& shape, const std::string& descr = "'<f4'",
                      const std::string& fortran = "False") {
  return "{'descr': " + descr + ", 'fortran_order': " + fortran + ", 'shape': " + shape + ", }\n";
}

void write_bytes(const fs::path& path, const std::vector<uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
}

// The message of the umf::Error that npy_read throws for these bytes stored as bad.npy.
std::string read_error(const std::vector<uint8_t>& bytes) {
  const fs::path path = test::scratch_dir() / "bad.npy";
  write_bytes(path, bytes);
  try {
    npy_read(path);
  } catch (const Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "npy_read accepted the input";
  return "";
}


// ---- round trips ----

TEST(NpyTest, RoundTripFloat32) {
  const NpyArray a = make_array({2, 3}, DType::kFloat32, {0.5, -1.25, 3.0, 1e-3, 7.0, -0.0});
  NpyArray b = round_trip(a);
  EXPECT_EQ(b.shape, a.shape);
  EXPECT_EQ(b.dtype, DType::kFloat32);
  for (size_t i = 0; i < a.data.size(); ++i)
    EXPECT_EQ(b.data[i], static_cast<double>(static_cast<float>(a.data[i])));
}

TEST(NpyTest, RoundTripFloat64IsExact) {
  expect_same(round_trip(make_array({4}, DType::kFloat64, {0.1, 1e300, -2.5e-310, -0.0})),
              make_array({4}, DType::kFloat64, {0.1, 1e300, -2.5e-310, -0.0}));
}

TEST(NpyTest, RoundTripScalar) {
  const NpyArray a = make_array({}, DType::kFloat32, {30.0});
  expect_same(round_trip(a), a);
  EXPECT_EQ(a.size(), 1);
}

TEST(NpyTest, RoundTrip1D) {
  const NpyArray a = make_array({3}, DType::kFloat64, {1, 2, 3});
  expect_same(round_trip(a), a);
}

TEST(NpyTest, RoundTrip4D) {
  const NpyArray a = make_array({2, 4, 22, 3}, DType::kFloat32, ramp(2 * 4 * 22 * 3));
  expect_same(round_trip(a), a);
}

TEST(NpyTest, RoundTripEmpty) {
  const NpyArray a = make_array({0, 3}, DType::kFloat32, {});
  expect_same(round_trip(a), a);
}

TEST(NpyTest, HeaderIsWrittenLikeNumpy) {
  const std::vector<uint8_t> bytes =
      npy_serialize(make_array({116, 22, 3}, DType::kFloat32, ramp(116 * 22 * 3)));
  const std::string text(bytes.begin(), bytes.begin() + 128);
  EXPECT_EQ(text.substr(0, 8), std::string("\x93NUMPY\x01\x00", 8));
  EXPECT_EQ(bytes[8] | (bytes[9] << 8), 118);  // data starts at byte 128
  EXPECT_EQ(text.substr(10, 65),
            "{'descr': '<f4', 'fortran_order': False, 'shape': (116, 22, 3), }");
  EXPECT_EQ(text.back(), '\n');
  EXPECT_EQ(text.find_first_not_of(' ', 75), 127u);
  EXPECT_EQ(bytes.size(), 128u + 116 * 22 * 3 * 4);
}

TEST(NpyTest, HeaderShapesOfScalarAnd1D) {
  const auto scalar = npy_serialize(make_array({}, DType::kFloat64, {1.0}));
  EXPECT_THAT(std::string(scalar.begin(), scalar.end()), HasSubstr("'shape': (), }"));
  const auto vec = npy_serialize(make_array({3}, DType::kFloat32, {1, 2, 3}));
  EXPECT_THAT(std::string(vec.begin(), vec.end()),
              HasSubstr("'descr': '<f4', 'fortran_order': False, 'shape': (3,), }"));
  EXPECT_EQ(scalar.size() % 8, 0u);
  EXPECT_EQ((scalar.size() - 8) % 64, 0u);  // header padded to 64, then one f8
}

TEST(NpyTest, ParsesVersion2And3Headers) {
  for (int major : {2, 3}) {
    const NpyArray a = npy_parse(raw_npy(header_of("(2,)"), major, f4_data({1.5f, -2.f})), "v.npy");
    EXPECT_EQ(a.shape, (std::vector<int64_t>{2})) << "version " << major;
    EXPECT_EQ(a.data, (std::vector<double>{1.5, -2.0}));
  }
}

TEST(NpyTest, WritesVersion2WhenTheHeaderNeedsIt) {
  // 22000 dimensions of 1: the shape alone takes 66000 header bytes, over version 1.0's 65535.
  const NpyArray a = make_array(std::vector<int64_t>(22000, 1), DType::kFloat64, {4.25});
  const auto bytes = npy_serialize(a);
  EXPECT_EQ(bytes[6], 2);
  const uint64_t header_len =
      bytes[8] | (bytes[9] << 8) | (bytes[10] << 16) | (uint64_t{bytes[11]} << 24);
  EXPECT_EQ((12 + header_len) % 64, 0u);
  expect_same(npy_parse(bytes, "big-header.npy"), a);
}

TEST(NpyTest, ParsesHeaderVariants) {
  const std::vector<std::pair<std::string, std::vector<int64_t>>> cases = {
      {"{'shape': (2, 1), 'fortran_order': False, 'descr': '<f4'}", {2, 1}},     // any key order
      {"{\"descr\": \"<f4\", \"fortran_order\": False, \"shape\": (2,)}", {2}},  // double quotes
      {"{ 'descr' : '<f4' ,\n 'fortran_order' : False , 'shape' : ( 2 , ) , }   \n", {2}},
      {"{'descr': '<f4', 'fortran_order': False, 'shape': (2L,), }", {2}},          // Python 2 long
      {"{'descr': '<f4', 'fortran_order': False, 'shape': (1, 1, 2)}", {1, 1, 2}},  // no newline
  };
  for (const auto& [header, shape] : cases) {
    const NpyArray a = npy_parse(raw_npy(header, 1, f4_data({1.f, 2.f})), "variant.npy");
    EXPECT_EQ(a.shape, shape) << header;
  }
}

// ---- the shared HumanML3D fixtures ----

TEST(NpyTest, ReadsHumanMl3dJointsFloat32) {
  UMF_REQUIRE_SHARED_DATA();
  const NpyArray a = npy_read(test::shared_data_dir() / "humanml3d" / "000000_new_joints.npy");
  EXPECT_EQ(a.dtype, DType::kFloat32);
  EXPECT_EQ(a.shape, (std::vector<int64_t>{116, 22, 3}));
  EXPECT_EQ(a.data[0], 0.0);
  EXPECT_FLOAT_EQ(static_cast<float>(a.data[1]), 0.9415119f);  // pelvis height, frame 0
  EXPECT_FLOAT_EQ(static_cast<float>(a.data.back()), 0.06852865f);
}

TEST(NpyTest, ReadsHumanMl3dJointVecsFloat64) {
  UMF_REQUIRE_SHARED_DATA();
  const NpyArray a = npy_read(test::shared_data_dir() / "humanml3d" / "000000_new_joint_vecs.npy");
  EXPECT_EQ(a.dtype, DType::kFloat64);
  EXPECT_EQ(a.shape, (std::vector<int64_t>{116, 263}));
  EXPECT_NEAR(a.data[0], 1.88498765e-01, 1e-9);
  EXPECT_NEAR(a.data[3], 9.41511929e-01, 1e-9);
  EXPECT_EQ(a.data.back(), 1.0);
}

TEST(NpyTest, RewritingTheFixtureGivesTheSameBytes) {
  UMF_REQUIRE_SHARED_DATA();
  const fs::path path = test::shared_data_dir() / "humanml3d" / "000000_new_joints.npy";
  EXPECT_EQ(npy_serialize(npy_read(path)), read_file_bytes(path));
}

// ---- malformed input: each error names the file and the problem ----

TEST(NpyTest, ErrorEmptyFile) {
  const std::string e = read_error({});
  EXPECT_THAT(e, HasSubstr("bad.npy: not a .npy file"));
}

TEST(NpyTest, ErrorBadMagic) {
  const std::string e = read_error({'P', 'K', 3, 4, 0, 0, 0, 0, 0, 0, 0, 0});
  EXPECT_THAT(e, HasSubstr("bad.npy: not a .npy file (bad magic"));
}

TEST(NpyTest, ErrorUnsupportedVersion) {
  EXPECT_THAT(read_error(raw_npy(header_of("(2,)"), 4, f4_data({1, 2}))),
              HasSubstr("bad.npy: unsupported .npy version 4.0"));
}

TEST(NpyTest, ErrorHeaderTruncated) {
  std::vector<uint8_t> bytes = raw_npy(header_of("(2,)"));
  bytes.resize(30);  // the header claims more bytes than are left
  EXPECT_THAT(read_error(bytes), HasSubstr("bad.npy: header truncated"));
  EXPECT_THAT(read_error({0x93, 'N', 'U', 'M', 'P', 'Y', 1, 0, 5}),
              HasSubstr("bad.npy: header truncated"));
}

TEST(NpyTest, ErrorMalformedHeader) {
  const std::vector<std::string> headers = {
      "{'descr': '<f4', 'fortran_order': False, 'shape': (2,) ",  // no closing brace
      "['descr', '<f4']",                                         // not a dict
      "{'descr': '<f4', 'fortran_order': False}",                 // missing shape
      "{'descr': '<f4', 'fortran_order': False, 'shape': (2,), 'extra': 1}",
      "{'descr': '<f4', 'fortran_order': False, 'shape': (2)}",  // (2) is not a tuple
      "{'descr': '<f4', 'fortran_order': False, 'shape': ('2',)}",
      "{'descr': '<f4', 'fortran_order': 0, 'shape': (2,)}",
      "{'descr': '<f4', 'fortran_order': False, 'shape': (2,)} x",  // text after the dict
      "{'descr': '<f4', 'descr': '<f4', 'fortran_order': False, 'shape': (2,)}",
      "{'descr: '<f4', 'fortran_order': False, 'shape': (2,)}",  // broken quoting
  };
  for (const std::string& h : headers)
    EXPECT_THAT(read_error(raw_npy(h, 1, f4_data({1, 2}))), HasSubstr("bad.npy: malformed header"))
        << h;
}

TEST(NpyTest, ErrorFortranOrder) {
  EXPECT_THAT(read_error(raw_npy(header_of("(2,)", "'<f4'", "True"), 1, f4_data({1, 2}))),
              HasSubstr("bad.npy: fortran_order True is not supported"));
}

TEST(NpyTest, ErrorBigEndian) {
  const std::string e = read_error(raw_npy(header_of("(2,)", "'>f4'"), 1, f4_data({1, 2})));
  EXPECT_THAT(e, HasSubstr("bad.npy: big-endian dtype '>f4' is not supported"));
}

TEST(NpyTest, ErrorUnsupportedDtype) {
  const std::string e = read_error(raw_npy(header_of("(1,)", "'<i8'"), 1, std::vector<uint8_t>(8)));
  EXPECT_THAT(e, HasSubstr("bad.npy: unsupported dtype '<i8'"));
  EXPECT_THAT(e, HasSubstr("expected '<f4' or '<f8'"));
  EXPECT_THAT(read_error(raw_npy(header_of("(1,)", "'|f4'"), 1, f4_data({1}))),
              HasSubstr("unsupported dtype '|f4'"));
  EXPECT_THAT(read_error(raw_npy(header_of("(1,)", "[('x', '<f4')]"), 1, f4_data({1}))),
              HasSubstr("structured"));
}

TEST(NpyTest, ErrorNegativeShape) {
  EXPECT_THAT(read_error(raw_npy(header_of("(2, -3)"))),
              HasSubstr("bad.npy: negative dimension -3 in shape (2, -3)"));
}

TEST(NpyTest, ErrorAbsurdShape) {
  EXPECT_THAT(read_error(raw_npy(header_of("(100000, 100000)"))),
              HasSubstr("bad.npy: shape (100000, 100000) has more than 2147483648 elements"));
  EXPECT_THAT(read_error(raw_npy(header_of("(99999999999999999999999999,)"))),
              HasSubstr("more than 2147483648 elements"));
}

TEST(NpyTest, ErrorDataTruncated) {
  EXPECT_THAT(read_error(raw_npy(header_of("(4,)"), 1, f4_data({1, 2, 3}))),
              HasSubstr("bad.npy: data truncated: shape (4,) '<f4' needs 16 bytes, got 12"));
}

TEST(NpyTest, ErrorExtraBytes) {
  EXPECT_THAT(read_error(raw_npy(header_of("(2,)"), 1, f4_data({1, 2, 3}))),
              HasSubstr("bad.npy: 4 extra bytes after data"));
}

TEST(NpyTest, ErrorNonFiniteUnlessAllowed) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  EXPECT_THAT(read_error(raw_npy(header_of("(3,)"), 1, f4_data({1, 2, nan}))),
              HasSubstr("bad.npy: non-finite value at flat index 2"));
  EXPECT_THAT(read_error(raw_npy(header_of("(3,)"), 1, f4_data({-inf, 2, 3}))),
              HasSubstr("bad.npy: non-finite value at flat index 0"));
  const NpyArray a = npy_parse(raw_npy(header_of("(3,)"), 1, f4_data({1, inf, nan})), "ok.npy",
                               /*allow_non_finite=*/true);
  EXPECT_TRUE(std::isinf(a.data[1]));
  EXPECT_TRUE(std::isnan(a.data[2]));
}

TEST(NpyTest, ErrorSerializeDataSizeMismatch) {
  try {
    npy_serialize(make_array({2, 2}, DType::kFloat32, {1, 2, 3}));
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("array has 3 values, but shape (2, 2) needs 4"));
  }
}

// ---- files: npy_read / npy_write and the atomic writer ----

TEST(NpyFileTest, WriteThenRead) {
  const fs::path path = test::scratch_dir() / "a.npy";
  const NpyArray a = make_array({3, 2}, DType::kFloat64, {1, 2, 3, 4, 5, 6});
  npy_write(path, a);
  expect_same(npy_read(path), a);
  EXPECT_EQ(std::distance(fs::directory_iterator(path.parent_path()), fs::directory_iterator()), 1)
      << "temporary file left behind";
}

TEST(NpyFileTest, MissingFileNamesThePath) {
  try {
    npy_read(test::scratch_dir() / "missing.npy");
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("missing.npy: cannot open"));
  }
}

TEST(NpyFileTest, WriteIntoMissingFolderFails) {
  const fs::path dir = test::scratch_dir();
  try {
    npy_write(dir / "no-such-folder" / "a.npy", make_array({}, DType::kFloat32, {1}));
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("a.npy: cannot write: folder"));
    EXPECT_THAT(e.what(), HasSubstr("does not exist"));
  }
  EXPECT_TRUE(fs::is_empty(dir));
}

TEST(NpyFileTest, FailedRenameLeavesNoTemporary) {
  const fs::path dir = test::scratch_dir();
  fs::create_directories(dir / "target" / "child");  // a non-empty folder cannot be replaced
  EXPECT_THROW(write_file_atomic(dir / "target", std::string("x")), Error);
  int entries = 0;
  for (const auto& e : fs::directory_iterator(dir)) entries += (e.path().filename() != "target");
  EXPECT_EQ(entries, 0);
}

TEST(NpyFileTest, AtomicWriteReplacesAndReadsBack) {
  const fs::path path = test::scratch_dir() / "note.txt";
  write_file_atomic(path, std::string("first"));
  write_file_atomic(path, std::string("second\n"));
  EXPECT_EQ(read_file_text(path), "second\n");
  const std::vector<uint8_t> bytes = {0, 255, 10, 13};
  write_file_atomic(path, bytes);
  EXPECT_EQ(read_file_bytes(path), bytes);
  EXPECT_EQ(std::distance(fs::directory_iterator(path.parent_path()), fs::directory_iterator()), 1);
}

// ---- interop with numpy ----

TEST(NpyNumpyTest, NumpyLoadsOurFilesByteIdentically) {
  UMF_REQUIRE_NUMPY();
  const fs::path dir = test::scratch_dir();
  npy_write(dir / "a.npy", make_array({2, 4, 22, 3}, DType::kFloat32, ramp(2 * 4 * 22 * 3)));
  npy_write(dir / "b.npy", make_array({}, DType::kFloat64, {0.1}));
  npy_write(dir / "c.npy", make_array({3}, DType::kFloat64, {1, -2, 3}));
  npy_write(dir / "d.npy", make_array({0, 5}, DType::kFloat32, {}));
  const std::string code = R"(
import io, sys, numpy as np
d = sys.argv[1]
i = np.arange(2 * 4 * 22 * 3)
expected = {
    'a': (np.where(i % 2, -0.25, 0.25) * i).astype(np.float32).reshape(2, 4, 22, 3),
    'b': np.array(0.1),
    'c': np.array([1.0, -2.0, 3.0]),
    'd': np.zeros((0, 5), np.float32),
}
new_numpy = tuple(int(x) for x in np.__version__.split('.')[:2]) >= (1, 24)
for name, want in expected.items():
    path = f'{d}/{name}.npy'
    got = np.load(path)
    assert got.dtype == want.dtype and got.shape == want.shape, (name, got.dtype, got.shape)
    assert np.array_equal(got, want), name
    if new_numpy:  # numpy >= 1.24 pads headers as we do
        buf = io.BytesIO(); np.save(buf, want)
        assert buf.getvalue() == open(path, 'rb').read(), name + ' bytes differ from np.save'
)";
  EXPECT_EQ(test::run_python(dir, code, {dir}), 0);
}

TEST(NpyNumpyTest, WeReadWhatNumpyWrites) {
  UMF_REQUIRE_NUMPY();
  const fs::path dir = test::scratch_dir();
  const std::string code = R"(
import sys, numpy as np
from numpy.lib import format as fmt
d = sys.argv[1]
a = np.arange(24, dtype=np.float32).reshape(2, 3, 4) / 8
np.save(f'{d}/v1.npy', a)
for v in [(2, 0), (3, 0)]:
    with open(f'{d}/v{v[0]}.npy', 'wb') as f:
        fmt.write_array(f, a, version=v)
np.save(f'{d}/fortran.npy', np.asfortranarray(a))
np.save(f'{d}/big.npy', a.astype('>f4'))
np.save(f'{d}/int.npy', np.arange(3))
np.save(f'{d}/scalar.npy', np.float64(20.0))
)";
  ASSERT_EQ(test::run_python(dir, code, {dir}), 0);
  for (const char* name : {"v1.npy", "v2.npy", "v3.npy"}) {
    const NpyArray a = npy_read(dir / name);
    EXPECT_EQ(a.shape, (std::vector<int64_t>{2, 3, 4})) << name;
    for (size_t i = 0; i < a.data.size(); ++i) EXPECT_EQ(a.data[i], i / 8.0) << name;
  }
  EXPECT_EQ(npy_read(dir / "scalar.npy").data, std::vector<double>{20.0});
  auto error = [&](const char* name) {
    try {
      npy_read(dir / name);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_THAT(error("fortran.npy"), HasSubstr("fortran.npy: fortran_order True"));
  EXPECT_THAT(error("big.npy"), HasSubstr("big.npy: big-endian dtype '>f4'"));
  EXPECT_THAT(error("int.npy"), HasSubstr("int.npy: unsupported dtype '<i8'"));
}

}  // namespace
}  // namespace umf
