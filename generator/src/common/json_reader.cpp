// Strict JSON config reading (json_reader.h).
#include "umf/generator/json_reader.h"

#include <cmath>
#include <cstdio>

#include "umf/motion/error.h"

namespace umf {

using nlohmann::json;

JsonReader::JsonReader(const json& object, std::string where, const std::set<std::string>& keys)
    : object_(object), where_(std::move(where)) {
  if (!object.is_object()) fail(where_, "expected a JSON object");
  for (const auto& [key, value] : object.items())
    if (!keys.count(key)) fail(where_, "unknown key '" + key + "'");
}

const json& JsonReader::at(const std::string& key) const {
  if (!object_.contains(key)) fail(where_, "missing key '" + key + "'");
  return object_.at(key);
}

int JsonReader::integer(const std::string& key, int lo, int hi) const {
  const json& v = at(key);
  if (!v.is_number_integer() || v.get<int64_t>() < lo || v.get<int64_t>() > hi)
    fail(where_, "key '" + key + "': expected an integer in [" + std::to_string(lo) + ", " +
                     std::to_string(hi) + "]");
  return v.get<int>();
}

uint64_t JsonReader::unsigned64(const std::string& key) const {
  const json& v = at(key);
  if (!v.is_number_unsigned() && !(v.is_number_integer() && v.get<int64_t>() >= 0))
    fail(where_, "key '" + key + "': expected an integer >= 0");
  return v.get<uint64_t>();
}

namespace {

[[noreturn]] void fail_range(const std::string& where, const std::string& key, double lo,
                             double hi) {
  char range[64];
  std::snprintf(range, sizeof range, "[%g, %g]", lo, hi);
  fail(where, "key '" + key + "': expected a number in " + range);
}

}  // namespace

float JsonReader::number(const std::string& key, double lo, double hi) const {
  const json& v = at(key);
  // the bounds hold for the float kept, so that a value written back from a float (1e-8 comes
  // back as 9.99999994e-09) reads again
  const auto out_of_range = [&] {
    const float f = v.get<float>();
    return f < static_cast<float>(lo) || f > static_cast<float>(hi);
  };
  if (!v.is_number() || !std::isfinite(v.get<double>()) || out_of_range())
    fail_range(where_, key, lo, hi);
  return v.get<float>();
}

double JsonReader::real(const std::string& key, double lo, double hi) const {
  const json& v = at(key);
  if (!v.is_number() || !std::isfinite(v.get<double>()) || v.get<double>() < lo ||
      v.get<double>() > hi)
    fail_range(where_, key, lo, hi);
  return v.get<double>();
}

bool JsonReader::boolean(const std::string& key) const {
  const json& v = at(key);
  if (!v.is_boolean()) fail(where_, "key '" + key + "': expected true or false");
  return v.get<bool>();
}

std::string JsonReader::text(const std::string& key) const {
  const json& v = at(key);
  if (!v.is_string() || v.get<std::string>().empty())
    fail(where_, "key '" + key + "': expected a non-empty string");
  return v.get<std::string>();
}

const std::string& metadata_entry(const std::map<std::string, std::string>& metadata,
                                  const std::string& key, const std::string& where,
                                  const std::string& kind) {
  const auto it = metadata.find(key);
  if (it == metadata.end()) fail(where, "metadata has no '" + key + "' (not a " + kind + " file?)");
  return it->second;
}

json metadata_json_entry(const std::map<std::string, std::string>& metadata,
                         const std::string& key, const std::string& where,
                         const std::string& kind) {
  const json j = json::parse(metadata_entry(metadata, key, where, kind), nullptr, false);
  if (j.is_discarded()) fail(where, "metadata '" + key + "' is not valid JSON");
  return j;
}

}  // namespace umf
