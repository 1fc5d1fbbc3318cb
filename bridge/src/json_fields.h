// Typed access to the keys of received JSON objects; every failure names the input and the key.
// Private to the bridge library.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace umf::bridge::detail {

// Parses UTF-8 JSON text, rejecting invalid UTF-8, syntax errors and nesting deeper than
// max_depth. Throws Error("<where>: ...").
nlohmann::json parse_json_text(std::string_view text, std::string_view where, int max_depth);

// The object's value at key; throws when absent (required) or when the object is not one.
const nlohmann::json& required(const nlohmann::json& object, const char* key,
                               std::string_view where);
// nullptr when the key is absent or null.
const nlohmann::json* optional(const nlohmann::json& object, const char* key);

// Whole numbers (a float with an integral value counts: 3.0), in [lo, hi].
int64_t as_int(const nlohmann::json& value, const char* key, int64_t lo, int64_t hi,
               std::string_view where);
uint64_t as_uint64(const nlohmann::json& value, const char* key, std::string_view where);
// Finite numbers in (lo, hi] (lo_open) or [lo, hi].
double as_double(const nlohmann::json& value, const char* key, double lo, double hi, bool lo_open,
                 std::string_view where);
bool as_bool(const nlohmann::json& value, const char* key, std::string_view where);
// Strings of at most max_bytes bytes, without NUL characters.
std::string as_string(const nlohmann::json& value, const char* key, size_t max_bytes,
                      std::string_view where);
std::vector<std::string> as_strings(const nlohmann::json& value, const char* key,
                                    std::string_view where);

// Dumps JSON as compact UTF-8, replacing invalid UTF-8 in strings (never throws).
std::string dump_compact(const nlohmann::json& json);

}  // namespace umf::bridge::detail
