// NumPy .npy arrays: reader and writer (format description in umf/motion/npy.h).
//
// Layout, as numpy.lib.format defines it:
//   bytes 0..5   magic "\x93NUMPY"
//   byte  6, 7   major, minor version: 1.0, 2.0 or 3.0 (3.0 = 2.0 with a UTF-8 header)
//   then         header length HLEN: uint16 LE (1.0) or uint32 LE (2.0, 3.0)
//   then         HLEN bytes: a Python dict literal with exactly the keys 'descr', 'fortran_order'
//                and 'shape', padded with spaces and ended by '\n' so that the data starts at a
//                multiple of 64 bytes
//   then         prod(shape) items of the dtype, C order, nothing after them.
// The header is parsed as the small subset of Python literal syntax that numpy writes (strings,
// True/False/None, integers, tuples, lists), in any key order, with any spacing and an optional
// trailing comma; that is all numpy.load itself accepts in practice.
#include "umf/motion/npy.h"

#include <bit>
#include <cctype>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <optional>
#include <string_view>

#include "umf/motion/error.h"
#include "umf/motion/io.h"

namespace umf {

std::string npy_shape_text(const std::vector<int64_t>& shape) {
  std::string s = "(";
  for (size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  return s + (shape.size() == 1 ? ",)" : ")");  // Python's repr: (3,) is a tuple, (3) is not
}

namespace {

constexpr std::string_view kMagic = "\x93NUMPY";
constexpr size_t kAlign = 64;                       // data offset alignment numpy uses
constexpr int64_t kMaxElements = int64_t{1} << 31;  // larger arrays are rejected as absurd
constexpr size_t kMaxV1HeaderLen = 65535;           // uint16 header length of version 1.0
// numpy >= 1.24 leaves room after the dict so that the first axis can grow in place; we do the
// same so that our files are byte-identical to np.save's.
constexpr int kGrowthAxisMaxDigits = 21;
constexpr int kMaxNesting = 16;  // tuples inside lists inside ...: deeper is not a numpy header
constexpr std::string_view kAccepted = "expected '<f4' or '<f8'";

// ---- little-endian byte access ----

uint64_t load_le(const uint8_t* p, int n) {
  uint64_t v = 0;
  for (int i = n - 1; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}

void append_le(std::vector<uint8_t>& out, uint64_t v, int n) {
  for (int i = 0; i < n; ++i) out.push_back(static_cast<uint8_t>(v >> (8 * i)));
}

// ---- shape helpers ----

// prod(shape), or nothing when it exceeds kMaxElements (or any dimension is negative).
std::optional<int64_t> checked_size(const std::vector<int64_t>& shape) {
  int64_t size = 1;
  for (int64_t d : shape) {
    if (d < 0) return std::nullopt;
    if (d == 0) size = 0;
  }
  if (size == 0) return 0;
  for (int64_t d : shape) {
    if (d > kMaxElements / size) return std::nullopt;
    size *= d;
  }
  return size;
}

int item_size(DType dtype) { return dtype == DType::kFloat32 ? 4 : 8; }
std::string dtype_text(DType dtype) { return dtype == DType::kFloat32 ? "'<f4'" : "'<f8'"; }

// ---- the header's Python literal ----

struct PyValue {
  enum class Kind { kString, kName, kInt, kTuple, kList } kind = Kind::kName;
  std::string text;            // kString: contents; kName: identifier (True, False, None)
  int64_t number = 0;          // kInt; saturates at int64 max, which the size check rejects
  std::vector<PyValue> items;  // kTuple, kList
};

// Recursive-descent parser over the header text; errors are "NAME: malformed header: ...".
class HeaderParser {
 public:
  HeaderParser(std::string_view text, const std::string& name) : s_(text), name_(name) {}

  std::map<std::string, PyValue> parse_dict() {
    skip_space();
    expect('{');
    std::map<std::string, PyValue> dict;
    skip_space();
    while (peek() != '}') {
      PyValue key = parse_value(0);
      if (key.kind != PyValue::Kind::kString) bad("dictionary key is not a string");
      skip_space();
      expect(':');
      PyValue value = parse_value(0);
      if (!dict.emplace(key.text, std::move(value)).second) bad("duplicate key '" + key.text + "'");
      skip_space();
      if (peek() != ',') break;
      ++pos_;
      skip_space();
    }
    expect('}');
    skip_space();
    if (pos_ != s_.size()) bad("unexpected text after the dictionary");
    return dict;
  }

 private:
  [[noreturn]] void bad(const std::string& what) const {
    fail(name_, "malformed header: " + what + " (at header offset " + std::to_string(pos_) + ")");
  }
  char peek() const { return pos_ < s_.size() ? s_[pos_] : '\0'; }
  void skip_space() {
    while (pos_ < s_.size() &&
           (s_[pos_] == ' ' || s_[pos_] == '\t' || s_[pos_] == '\n' || s_[pos_] == '\r'))
      ++pos_;
  }
  void expect(char c) {
    if (peek() != c) {
      bad(std::string("expected '") + c + "'" +
          (pos_ < s_.size() ? std::string(", got '") + s_[pos_] + "'" : ", got end of header"));
    }
    ++pos_;
  }

  PyValue parse_value(int depth) {
    if (depth > kMaxNesting) bad("nesting too deep");
    skip_space();
    const char c = peek();
    if (c == '\'' || c == '"') return parse_string();
    if (c == '(' || c == '[') return parse_sequence(depth);
    if (c == '-' || (c >= '0' && c <= '9')) return parse_int();
    if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') return parse_name();
    bad(pos_ < s_.size() ? std::string("unexpected character '") + c + "'"
                         : "unexpected end of header");
  }

  PyValue parse_string() {
    const char quote = s_[pos_++];
    PyValue v{PyValue::Kind::kString, {}, 0, {}};
    while (pos_ < s_.size() && s_[pos_] != quote) {
      if (s_[pos_] == '\\' && pos_ + 1 < s_.size()) ++pos_;  // escaped char taken literally
      v.text += s_[pos_++];
    }
    if (pos_ >= s_.size()) bad("unterminated string");
    ++pos_;
    return v;
  }

  PyValue parse_int() {
    PyValue v{PyValue::Kind::kInt, {}, 0, {}};
    const bool negative = peek() == '-';
    if (negative) ++pos_;
    if (!(peek() >= '0' && peek() <= '9')) bad("expected a digit");
    constexpr int64_t kMax = std::numeric_limits<int64_t>::max();
    while (peek() >= '0' && peek() <= '9') {
      const int digit = s_[pos_++] - '0';
      v.number = v.number > (kMax - digit) / 10 ? kMax : v.number * 10 + digit;
    }
    if (peek() == 'L' || peek() == 'l') ++pos_;  // Python 2 longs, as old numpy wrote "(3L,)"
    if (negative) v.number = -v.number;
    return v;
  }

  PyValue parse_name() {
    PyValue v{PyValue::Kind::kName, {}, 0, {}};
    while (std::isalnum(static_cast<unsigned char>(peek())) || peek() == '_') v.text += s_[pos_++];
    return v;
  }

  // "(a, b)", "(a,)", "()", "[a, b]". As in Python, "(a)" is just a, not a tuple.
  PyValue parse_sequence(int depth) {
    const char open = s_[pos_++];
    const char close = open == '(' ? ')' : ']';
    PyValue v{open == '(' ? PyValue::Kind::kTuple : PyValue::Kind::kList, {}, 0, {}};
    bool saw_comma = false;
    skip_space();
    while (peek() != close) {
      v.items.push_back(parse_value(depth + 1));
      skip_space();
      if (peek() != ',') break;
      ++pos_;
      saw_comma = true;
      skip_space();
    }
    expect(close);
    if (open == '(' && v.items.size() == 1 && !saw_comma) return std::move(v.items.front());
    return v;
  }

  std::string_view s_;
  const std::string& name_;
  size_t pos_ = 0;
};

// ---- header fields ----

struct Header {
  DType dtype = DType::kFloat32;
  std::vector<int64_t> shape;
  int64_t size = 0;  // prod(shape)
};

DType parse_descr(const PyValue& v, const std::string& name) {
  if (v.kind == PyValue::Kind::kList)
    fail(name, "unsupported dtype: structured (record) arrays are not supported (" +
                   std::string(kAccepted) + ")");
  if (v.kind != PyValue::Kind::kString) fail(name, "malformed header: 'descr' is not a string");
  if (v.text == "<f4") return DType::kFloat32;
  if (v.text == "<f8") return DType::kFloat64;
  if (v.text == ">f4" || v.text == ">f8")
    fail(name, "big-endian dtype '" + v.text + "' is not supported (" + std::string(kAccepted) +
                   "; convert with a.astype('<" + v.text.substr(1) + "'))");
  fail(name, "unsupported dtype '" + v.text + "' (" + std::string(kAccepted) + ")");
}

void check_c_order(const PyValue& v, const std::string& name) {
  if (v.kind != PyValue::Kind::kName || (v.text != "True" && v.text != "False"))
    fail(name, "malformed header: 'fortran_order' is not True or False");
  if (v.text == "True")
    fail(name, "fortran_order True is not supported (C order only; save np.ascontiguousarray(a))");
}

std::vector<int64_t> parse_shape(const PyValue& v, const std::string& name) {
  if (v.kind != PyValue::Kind::kTuple)
    fail(name, "malformed header: 'shape' is not a tuple of integers");
  std::vector<int64_t> shape;
  for (const PyValue& item : v.items) {
    if (item.kind != PyValue::Kind::kInt)
      fail(name, "malformed header: 'shape' is not a tuple of integers");
    shape.push_back(item.number);
  }
  for (int64_t d : shape)
    if (d < 0)
      fail(name, "negative dimension " + std::to_string(d) + " in shape " + npy_shape_text(shape));
  return shape;
}

Header parse_header(std::string_view text, const std::string& name) {
  const std::map<std::string, PyValue> dict = HeaderParser(text, name).parse_dict();
  for (const auto& [key, value] : dict)
    if (key != "descr" && key != "fortran_order" && key != "shape")
      fail(name, "malformed header: unexpected key '" + key + "'");
  for (const char* key : {"descr", "fortran_order", "shape"})
    if (!dict.count(key)) fail(name, std::string("malformed header: missing key '") + key + "'");

  Header h;
  h.dtype = parse_descr(dict.at("descr"), name);
  check_c_order(dict.at("fortran_order"), name);
  h.shape = parse_shape(dict.at("shape"), name);
  const std::optional<int64_t> size = checked_size(h.shape);
  if (!size)
    fail(name, "shape " + npy_shape_text(h.shape) + " has more than " +
                   std::to_string(kMaxElements) + " elements");
  h.size = *size;
  return h;
}

// Splits the file into header text and data; checks magic, version and lengths.
std::string_view split_header(std::span<const uint8_t> bytes, const std::string& name,
                              std::span<const uint8_t>& data) {
  if (bytes.empty()) fail(name, "not a .npy file (empty)");
  if (bytes.size() < kMagic.size() || std::memcmp(bytes.data(), kMagic.data(), kMagic.size()) != 0)
    fail(name, "not a .npy file (bad magic, expected \\x93NUMPY)");
  if (bytes.size() < 8) fail(name, "header truncated (no version bytes)");
  const int major = bytes[6], minor = bytes[7];
  if (!((major == 1 || major == 2 || major == 3) && minor == 0))
    fail(name, "unsupported .npy version " + std::to_string(major) + "." + std::to_string(minor) +
                   " (expected 1.0, 2.0 or 3.0)");
  const size_t len_bytes = major == 1 ? 2 : 4;
  const size_t prefix = 8 + len_bytes;
  if (bytes.size() < prefix) fail(name, "header truncated (no header length)");
  const uint64_t header_len = load_le(bytes.data() + 8, static_cast<int>(len_bytes));
  if (header_len > bytes.size() - prefix)
    fail(name, "header truncated: header length is " + std::to_string(header_len) +
                   " bytes, but only " + std::to_string(bytes.size() - prefix) + " follow");
  data = bytes.subspan(prefix + header_len);
  return {reinterpret_cast<const char*>(bytes.data() + prefix), static_cast<size_t>(header_len)};
}

void decode_data(std::span<const uint8_t> data, const Header& h, const std::string& name,
                 bool allow_non_finite, NpyArray& array) {
  const uint64_t expected = static_cast<uint64_t>(h.size) * item_size(h.dtype);
  if (data.size() < expected)
    fail(name, "data truncated: shape " + npy_shape_text(h.shape) + " " + dtype_text(h.dtype) +
                   " needs " + std::to_string(expected) + " bytes, got " +
                   std::to_string(data.size()));
  if (data.size() > expected)
    fail(name, std::to_string(data.size() - expected) + " extra bytes after data");
  array.data.resize(static_cast<size_t>(h.size));
  for (int64_t i = 0; i < h.size; ++i) {
    const uint8_t* p = data.data() + i * item_size(h.dtype);
    const double v = h.dtype == DType::kFloat32
                         ? std::bit_cast<float>(static_cast<uint32_t>(load_le(p, 4)))
                         : std::bit_cast<double>(load_le(p, 8));
    if (!allow_non_finite && !std::isfinite(v))
      fail(name, "non-finite value at flat index " + std::to_string(i));
    array.data[static_cast<size_t>(i)] = v;
  }
}

// The header dict exactly as np.save writes it (keys sorted, repr values, trailing ", ").
std::string header_dict(const NpyArray& array) {
  std::string dict = "{'descr': " + dtype_text(array.dtype) +
                     ", 'fortran_order': False, 'shape': " + npy_shape_text(array.shape) + ", }";
  if (!array.shape.empty()) {
    const int digits = static_cast<int>(std::to_string(array.shape.front()).size());
    if (digits < kGrowthAxisMaxDigits) dict.append(kGrowthAxisMaxDigits - digits, ' ');
  }
  return dict;
}

// Magic, version and length, then the dict padded with spaces and '\n' to a multiple of 64.
// Like numpy, the padding is 1..64 spaces (never 0), and version 2.0 only when 1.0 cannot hold it.
std::vector<uint8_t> header_bytes(const std::string& dict) {
  size_t prefix = 10;
  size_t padded = dict.size() + 1;
  padded += kAlign - (prefix + padded) % kAlign;
  int major = 1;
  if (padded > kMaxV1HeaderLen) {
    major = 2;
    prefix = 12;
    padded = dict.size() + 1;
    padded += kAlign - (prefix + padded) % kAlign;
  }
  std::vector<uint8_t> out(kMagic.begin(), kMagic.end());
  out.push_back(static_cast<uint8_t>(major));
  out.push_back(0);
  append_le(out, padded, major == 1 ? 2 : 4);
  out.insert(out.end(), dict.begin(), dict.end());
  out.insert(out.end(), padded - dict.size() - 1, ' ');
  out.push_back('\n');
  return out;
}

std::vector<uint8_t> serialize(const NpyArray& array, const std::string& where) {
  const std::optional<int64_t> size = checked_size(array.shape);
  if (!size)
    fail(where, "cannot write shape " + npy_shape_text(array.shape) +
                    ": negative dimension or more than " + std::to_string(kMaxElements) +
                    " elements");
  if (static_cast<int64_t>(array.data.size()) != *size)
    fail(where, "array has " + std::to_string(array.data.size()) + " values, but shape " +
                    npy_shape_text(array.shape) + " needs " + std::to_string(*size));
  std::vector<uint8_t> out = header_bytes(header_dict(array));
  out.reserve(out.size() + array.data.size() * item_size(array.dtype));
  for (double v : array.data) {
    if (array.dtype == DType::kFloat32)
      append_le(out, std::bit_cast<uint32_t>(static_cast<float>(v)), 4);
    else
      append_le(out, std::bit_cast<uint64_t>(v), 8);
  }
  return out;
}

}  // namespace

int64_t NpyArray::size() const {
  int64_t n = 1;
  for (int64_t d : shape) n *= d;
  return n;
}

NpyArray npy_parse(std::span<const uint8_t> bytes, const std::string& name, bool allow_non_finite) {
  std::span<const uint8_t> data;
  const std::string_view header_text = split_header(bytes, name, data);
  const Header h = parse_header(header_text, name);
  NpyArray array;
  array.shape = h.shape;
  array.dtype = h.dtype;
  decode_data(data, h, name, allow_non_finite, array);
  return array;
}

std::vector<uint8_t> npy_serialize(const NpyArray& array) {
  return serialize(array, "npy_serialize");
}

NpyArray npy_read(const std::filesystem::path& path, bool allow_non_finite) {
  return npy_parse(read_file_bytes(path), path.string(), allow_non_finite);
}

void npy_write(const std::filesystem::path& path, const NpyArray& array) {
  write_file_atomic(path, serialize(array, path.string()));
}

}  // namespace umf
