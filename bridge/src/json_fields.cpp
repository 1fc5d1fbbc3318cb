// Typed access to received JSON (json_fields.h).
#include "json_fields.h"

#include <cmath>

#include "umf/motion/error.h"

namespace umf::bridge::detail {
namespace {

using nlohmann::json;

[[noreturn]] void fail_key(std::string_view where, const char* key, const std::string& what) {
  fail(std::string(where), std::string("key '") + key + "': " + what);
}

// Length of the UTF-8 sequence starting at s[i], or 0 when it is malformed (overlong forms,
// surrogates and code points above U+10FFFF included).
size_t utf8_sequence_length(std::string_view s, size_t i) {
  const auto byte = [&](size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned char c = byte(i);
  if (c < 0x80) return 1;
  // The lead byte gives the length and the top bits of the code point.
  size_t n = 0;
  if ((c & 0xE0) == 0xC0) {
    n = 2;
  } else if ((c & 0xF0) == 0xE0) {
    n = 3;
  } else if ((c & 0xF8) == 0xF0) {
    n = 4;
  } else {
    return 0;
  }
  uint32_t cp = c & (0x7F >> n);
  if (i + n > s.size()) return 0;
  for (size_t k = 1; k < n; ++k) {
    if ((byte(i + k) & 0xC0) != 0x80) return 0;
    cp = (cp << 6) | (byte(i + k) & 0x3F);
  }
  static constexpr uint32_t kMinimum[5] = {0, 0, 0x80, 0x800, 0x10000};
  if (cp < kMinimum[n] || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return 0;
  return n;
}

// Thrown by the parser callback to stop at the first level beyond the limit.
struct TooDeep {};

}  // namespace

json parse_json_text(std::string_view text, std::string_view where, int max_depth) {
  for (size_t i = 0; i < text.size();) {
    const size_t n = utf8_sequence_length(text, i);
    if (n == 0) fail(std::string(where), "not valid UTF-8 (byte " + std::to_string(i) + ")");
    i += n;
  }
  const json::parser_callback_t limit_depth = [max_depth](int depth, json::parse_event_t, json&) {
    if (depth > max_depth) throw TooDeep{};
    return true;
  };
  try {
    return json::parse(text, limit_depth);
  } catch (const TooDeep&) {
    fail(std::string(where), "JSON nested deeper than " + std::to_string(max_depth) + " levels");
  } catch (const json::out_of_range&) {
    fail(std::string(where), "not valid JSON (a number out of range)");
  } catch (const json::parse_error& e) {
    // e.what() quotes the bytes read; the byte offset is enough and keeps the message one line.
    fail(std::string(where),
         "not valid JSON (syntax error near byte " + std::to_string(e.byte) + ")");
  }
}

const json& required(const json& object, const char* key, std::string_view where) {
  if (!object.is_object()) fail(std::string(where), "expected a JSON object");
  const auto it = object.find(key);
  if (it == object.end()) fail_key(where, key, "missing");
  return *it;
}

const json* optional(const json& object, const char* key) {
  const auto it = object.find(key);
  if (it == object.end() || it->is_null()) return nullptr;
  return &*it;
}

int64_t as_int(const json& v, const char* key, int64_t lo, int64_t hi, std::string_view where) {
  const std::string range =
      "expected a whole number in " + std::to_string(lo) + ".." + std::to_string(hi);
  if (v.is_number_unsigned()) {
    const uint64_t u = v.get<uint64_t>();
    if (u > static_cast<uint64_t>(hi) || static_cast<int64_t>(u) < lo) fail_key(where, key, range);
    return static_cast<int64_t>(u);
  }
  if (v.is_number_integer()) {
    const int64_t i = v.get<int64_t>();
    if (i < lo || i > hi) fail_key(where, key, range);
    return i;
  }
  if (v.is_number_float()) {
    // Compare as doubles before converting: a huge float must not overflow the conversion.
    const double d = v.get<double>();
    if (!(d >= static_cast<double>(lo) && d <= static_cast<double>(hi)) || d != std::floor(d))
      fail_key(where, key, range);
    return static_cast<int64_t>(d);
  }
  fail_key(where, key, range + ", got " + std::string(v.type_name()));
}

uint64_t as_uint64(const json& v, const char* key, std::string_view where) {
  if (v.is_number_unsigned()) return v.get<uint64_t>();
  if (v.is_number_integer() && v.get<int64_t>() >= 0) return v.get<uint64_t>();
  fail_key(where, key, "expected a whole number in 0..2^64-1");
}

double as_double(const json& v, const char* key, double lo, double hi, bool lo_open,
                 std::string_view where) {
  const std::string range = std::string("expected a number in ") + (lo_open ? "(" : "[") +
                            nlohmann::json(lo).dump() + ", " + nlohmann::json(hi).dump() + "]";
  if (!v.is_number()) fail_key(where, key, range + ", got " + std::string(v.type_name()));
  const double d = v.get<double>();
  const bool above_lo = lo_open ? d > lo : d >= lo;
  if (!std::isfinite(d) || !above_lo || d > hi) fail_key(where, key, range);
  return d;
}

bool as_bool(const json& v, const char* key, std::string_view where) {
  if (!v.is_boolean())
    fail_key(where, key, "expected true or false, got " + std::string(v.type_name()));
  return v.get<bool>();
}

std::string as_string(const json& v, const char* key, size_t max_bytes, std::string_view where) {
  if (!v.is_string()) fail_key(where, key, "expected a string, got " + std::string(v.type_name()));
  const std::string& s = v.get_ref<const std::string&>();
  if (s.size() > max_bytes)
    fail_key(where, key, "longer than " + std::to_string(max_bytes) + " bytes");
  if (s.find('\0') != std::string::npos) fail_key(where, key, "contains a NUL character");
  return s;
}

std::vector<std::string> as_strings(const json& v, const char* key, std::string_view where) {
  if (!v.is_array()) fail_key(where, key, "expected an array of strings");
  std::vector<std::string> out;
  out.reserve(v.size());
  for (const json& s : v) {
    if (!s.is_string()) fail_key(where, key, "expected an array of strings");
    out.push_back(s.get<std::string>());
  }
  return out;
}

std::string dump_compact(const json& j) {
  return j.dump(-1, ' ', false, json::error_handler_t::replace);
}

}  // namespace umf::bridge::detail
