// Strict reading of JSON configs: every key of an object must be known, required keys present and
// every value in range, else umf::Error("<where>: ...") naming the key at fault. Shared by the
// VAE's and the flows' configs.
#pragma once

#include <cstdint>
#include <map>
#include <set>
#include <string>

#include <nlohmann/json.hpp>

namespace umf {

class JsonReader {
 public:
  // Fails when `object` is not a JSON object or holds a key outside `keys`.
  JsonReader(const nlohmann::json& object, std::string where, const std::set<std::string>& keys);

  bool has(const std::string& key) const { return object_.contains(key); }
  const nlohmann::json& at(const std::string& key) const;  // fails when missing
  int integer(const std::string& key, int lo, int hi) const;
  uint64_t unsigned64(const std::string& key) const;
  float number(const std::string& key, double lo, double hi) const;
  double real(const std::string& key, double lo, double hi) const;  // kept as a double
  bool boolean(const std::string& key) const;
  std::string text(const std::string& key) const;  // a non-empty string
  const std::string& where() const { return where_; }

 private:
  const nlohmann::json& object_;
  std::string where_;
};

// A model file's metadata entry `key`; fails naming `where` and, as the likely cause, that the
// file is not a `kind` file ("umf VAE") when the key is missing.
const std::string& metadata_entry(const std::map<std::string, std::string>& metadata,
                                  const std::string& key, const std::string& where,
                                  const std::string& kind);
// The same entry parsed as JSON.
nlohmann::json metadata_json_entry(const std::map<std::string, std::string>& metadata,
                                   const std::string& key, const std::string& where,
                                   const std::string& kind);

}  // namespace umf
