// safetensors reader and writer (format described in umf/generator/nn/safetensors.h).
//
// The reader checks, in order: the 8-byte length prefix, the header length (against a 100 MB
// limit, the one the reference implementation uses, and against the file), the JSON (valid UTF-8,
// an object, no duplicate keys at any level), each entry (an object with a string dtype we
// support, a shape of non-negative integers, data_offsets of two non-negative integers with
// begin <= end <= buffer size and end - begin = numel * dtype size), the metadata (strings only),
// and finally that the ranges, sorted by offset, tile the buffer exactly.
#include "umf/generator/nn/safetensors.h"

#include <algorithm>
#include <bit>
#include <cassert>
#include <cmath>
#include <cstring>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <unordered_set>

#include "umf/motion/error.h"
#include "umf/motion/io.h"

namespace umf::nn {

static_assert(std::endian::native == std::endian::little,
              "safetensors data is little-endian; a big-endian host needs byte swaps");

namespace {

using json = nlohmann::json;

constexpr uint64_t kMaxHeaderBytes = 100'000'000;  // larger headers are absurd
constexpr const char* kMetadataKey = "__metadata__";
constexpr const char* kSupported = "supported: F32, F16, BF16";

// appended piece by piece: "'" + std::string trips a false -Wrestrict in GCC 12 (bug 105329)
std::string quote_name(std::string_view name) {
  std::string s = "'";
  s += name;
  s += '\'';
  return s;
}

uint64_t load_u64_le(const uint8_t* p) {
  uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}

bool parse_dtype(const std::string& text, SafetensorsDType& dtype) {
  if (text == "F32") dtype = SafetensorsDType::kF32;
  else if (text == "F16") dtype = SafetensorsDType::kF16;
  else if (text == "BF16") dtype = SafetensorsDType::kBF16;
  else return false;
  return true;
}

// The header JSON, with duplicate keys detected (nlohmann keeps the last one silently).
json parse_header(const uint8_t* begin, const uint8_t* end, const std::string& source) {
  std::vector<std::set<std::string>> open_objects;  // keys seen in each object being parsed
  std::string duplicate;
  const json::parser_callback_t on_event = [&](int, json::parse_event_t event, json& parsed) {
    if (event == json::parse_event_t::object_start) {
      open_objects.emplace_back();
    } else if (event == json::parse_event_t::object_end) {
      if (!open_objects.empty()) open_objects.pop_back();
    } else if (event == json::parse_event_t::key && !open_objects.empty()) {
      const std::string& key = parsed.get_ref<const std::string&>();
      if (!open_objects.back().insert(key).second && duplicate.empty())
        duplicate = open_objects.size() == 1 ? "duplicate tensor " + quote_name(key)
                                             : "duplicate key " + quote_name(key);
    }
    return true;
  };
  json header;
  try {
    header = json::parse(begin, end, on_event);
  } catch (const json::exception& e) {
    fail(source, std::string("header is not valid JSON: ") + e.what());
  }
  if (!duplicate.empty()) fail(source, "header: " + duplicate);
  if (!header.is_object()) fail(source, "header is not a JSON object");
  return header;
}

// A non-negative JSON integer, or false.
bool get_unsigned(const json& j, uint64_t& out) {
  if (!j.is_number_unsigned()) return false;
  out = j.get<uint64_t>();
  return true;
}

// One header entry, checked against the buffer size.
SafetensorsEntry parse_entry(const std::string& name, const json& j, uint64_t buffer_size,
                             const std::string& source) {
  const std::string where = "tensor " + quote_name(name) + ": ";
  auto bad = [&](const std::string& what) { fail(source, where + what); };
  if (!j.is_object()) bad("entry is not a JSON object");
  for (const char* key : {"dtype", "shape", "data_offsets"})
    if (!j.contains(key)) bad(std::string("entry has no '") + key + "'");

  SafetensorsEntry e;
  e.name = name;
  const json& dtype = j["dtype"];
  if (!dtype.is_string()) bad("'dtype' is not a string");
  if (!parse_dtype(dtype.get<std::string>(), e.dtype))
    bad("unsupported dtype " + dtype.get<std::string>() + " (" + kSupported + ")");

  const json& shape = j["shape"];
  if (!shape.is_array()) bad("'shape' is not an array");
  bool has_zero = false;
  for (const json& d : shape) {
    uint64_t n = 0;
    if (!get_unsigned(d, n) || n > static_cast<uint64_t>(std::numeric_limits<int64_t>::max()))
      bad("'shape' holds " + d.dump() + ", not a non-negative integer");
    e.shape.push_back(static_cast<int64_t>(n));
    has_zero = has_zero || n == 0;
  }
  // bytes = numel * dtype size, computed without overflow (a zero dimension makes it 0)
  uint64_t bytes = has_zero ? 0 : static_cast<uint64_t>(dtype_size(e.dtype));
  if (!has_zero)
    for (int64_t d : e.shape)
      if (__builtin_mul_overflow(bytes, static_cast<uint64_t>(d), &bytes))
        bad("shape " + shape_text(e.shape) + " is too large");

  const json& offsets = j["data_offsets"];
  if (!offsets.is_array() || offsets.size() != 2 || !get_unsigned(offsets[0], e.begin) ||
      !get_unsigned(offsets[1], e.end))
    bad("'data_offsets' is " + offsets.dump() + ", not two non-negative integers");
  const std::string range = "data_offsets [" + std::to_string(e.begin) + ", " +
                            std::to_string(e.end) + "]";
  if (e.end < e.begin) bad(range + " end before begin");
  if (e.end > buffer_size)
    bad(range + " past the end of the data buffer (" + std::to_string(buffer_size) +
        " bytes; file truncated?)");
  if (e.end - e.begin != bytes)
    bad(range + " hold " + std::to_string(e.end - e.begin) + " bytes, but shape " +
        shape_text(e.shape) + " of " + dtype_name(e.dtype) + " needs " + std::to_string(bytes));
  return e;
}

// The ranges, in offset order, must tile [0, buffer_size) exactly.
void check_tiling(const std::vector<SafetensorsEntry>& tensors, uint64_t buffer_size,
                  const std::string& source) {
  std::vector<const SafetensorsEntry*> by_offset;
  for (const auto& e : tensors) by_offset.push_back(&e);
  std::sort(by_offset.begin(), by_offset.end(), [](const auto* a, const auto* b) {
    return a->begin != b->begin ? a->begin < b->begin : a->end < b->end;
  });
  uint64_t covered = 0;  // [0, covered) belongs to the tensors seen so far
  const SafetensorsEntry* previous = nullptr;
  for (const SafetensorsEntry* e : by_offset) {
    if (e->begin < covered)
      fail(source, "tensor " + quote_name(e->name) + ": data_offsets [" + std::to_string(e->begin) +
                       ", " + std::to_string(e->end) + "] overlap tensor " +
                       quote_name(previous->name));
    if (e->begin > covered)
      fail(source, "bytes [" + std::to_string(covered) + ", " + std::to_string(e->begin) +
                       ") of the data buffer belong to no tensor (before tensor " +
                       quote_name(e->name) + ")");
    covered = e->end;
    previous = e;
  }
  if (covered != buffer_size)
    fail(source, "the tensors cover " + std::to_string(covered) + " of the " +
                     std::to_string(buffer_size) + " bytes of the data buffer");
}

bool is_finite_bits(const uint8_t* p, SafetensorsDType dtype) {
  uint32_t bits = 0;
  switch (dtype) {
    case SafetensorsDType::kF32:
      std::memcpy(&bits, p, 4);
      return (bits & 0x7f800000u) != 0x7f800000u;
    case SafetensorsDType::kF16:
      bits = static_cast<uint32_t>(p[0] | (p[1] << 8));
      return (bits & 0x7c00u) != 0x7c00u;
    case SafetensorsDType::kBF16:
      bits = static_cast<uint32_t>(p[0] | (p[1] << 8));
      return (bits & 0x7f80u) != 0x7f80u;
  }
  return false;
}

std::vector<uint8_t> serialize(std::span<const ConstTensorView> tensors,
                               const std::map<std::string, std::string>& metadata,
                               SafetensorsDType dtype, const std::string& where) {
  // sorted by name: the same tensors give the same bytes whatever order they come in
  std::vector<const ConstTensorView*> sorted;
  for (const auto& t : tensors) sorted.push_back(&t);
  std::sort(sorted.begin(), sorted.end(),
            [](const auto* a, const auto* b) { return a->name < b->name; });
  for (size_t i = 0; i < sorted.size(); ++i) {
    if (sorted[i]->name == kMetadataKey)
      fail(where, "tensor name '__metadata__' is reserved");
    if (i > 0 && sorted[i]->name == sorted[i - 1]->name)
      fail(where, "duplicate tensor " + quote_name(sorted[i]->name));
  }

  // header: metadata first, then the tensors in name order, back to back in the buffer
  nlohmann::ordered_json header = nlohmann::ordered_json::object();
  if (!metadata.empty()) header[kMetadataKey] = metadata;
  const uint64_t item = static_cast<uint64_t>(dtype_size(dtype));
  uint64_t offset = 0;
  for (const ConstTensorView* t : sorted) {
    for (int64_t d : t->shape)
      if (d < 0) fail(where, "tensor " + quote_name(t->name) + ": negative dimension");
    const uint64_t bytes = static_cast<uint64_t>(t->numel()) * item;
    header[t->name] = {{"dtype", dtype_name(dtype)},
                       {"shape", t->shape},
                       {"data_offsets", {offset, offset + bytes}}};
    offset += bytes;
  }
  std::string text;
  try {
    text = header.dump();
  } catch (const nlohmann::ordered_json::exception& e) {
    fail(where, std::string("tensor name or metadata is not valid UTF-8: ") + e.what());
  }
  text.append((8 - text.size() % 8) % 8, ' ');

  std::vector<uint8_t> out(8 + text.size() + offset);
  for (int i = 0; i < 8; ++i) out[i] = static_cast<uint8_t>(uint64_t{text.size()} >> (8 * i));
  std::memcpy(out.data() + 8, text.data(), text.size());
  uint8_t* p = out.data() + 8 + text.size();
  for (const ConstTensorView* t : sorted) {
    const int64_t n = t->numel();
    assert(n == 0 || t->data != nullptr);
    if (dtype == SafetensorsDType::kF32) {
      if (n > 0) std::memcpy(p, t->data, static_cast<size_t>(n) * 4);
      p += n * 4;
      continue;
    }
    for (int64_t i = 0; i < n; ++i) {
      const uint16_t h = dtype == SafetensorsDType::kF16 ? float_to_half(t->data[i])
                                                         : float_to_bf16(t->data[i]);
      *p++ = static_cast<uint8_t>(h);
      *p++ = static_cast<uint8_t>(h >> 8);
    }
  }
  assert(p == out.data() + out.size());
  return out;
}

}  // namespace

// ---- dtypes ----

const char* dtype_name(SafetensorsDType dtype) {
  switch (dtype) {
    case SafetensorsDType::kF32: return "F32";
    case SafetensorsDType::kF16: return "F16";
    case SafetensorsDType::kBF16: return "BF16";
  }
  return "?";
}

int dtype_size(SafetensorsDType dtype) { return dtype == SafetensorsDType::kF32 ? 4 : 2; }


// ---- reading ----

const SafetensorsEntry* SafetensorsFile::find(std::string_view name) const {
  const auto it = std::lower_bound(tensors.begin(), tensors.end(), name,
                                   [](const SafetensorsEntry& e, std::string_view n) {
                                     return std::string_view(e.name) < n;
                                   });
  return it != tensors.end() && it->name == name ? &*it : nullptr;
}

void SafetensorsFile::read_into(const SafetensorsEntry& entry, float* out) const {
  const uint8_t* p = bytes.data() + data_start + entry.begin;
  const int64_t n = entry.numel();
  assert(data_start + entry.end <= bytes.size());
  switch (entry.dtype) {
    case SafetensorsDType::kF32:
      if (n > 0) std::memcpy(out, p, static_cast<size_t>(n) * 4);  // the buffer may be unaligned
      break;
    case SafetensorsDType::kF16:
      for (int64_t i = 0; i < n; ++i)
        out[i] = half_to_float(static_cast<uint16_t>(p[2 * i] | (p[2 * i + 1] << 8)));
      break;
    case SafetensorsDType::kBF16:
      for (int64_t i = 0; i < n; ++i)
        out[i] = bf16_to_float(static_cast<uint16_t>(p[2 * i] | (p[2 * i + 1] << 8)));
      break;
  }
}

std::vector<float> SafetensorsFile::read(const SafetensorsEntry& entry) const {
  std::vector<float> out(static_cast<size_t>(entry.numel()));
  read_into(entry, out.data());
  return out;
}

SafetensorsFile safetensors_parse(std::vector<uint8_t> bytes, std::string source) {
  const uint64_t size = bytes.size();
  if (size < 8)
    fail(source, "file is " + std::to_string(size) +
                     " bytes, too short for the 8-byte safetensors header length");
  const uint64_t header_len = load_u64_le(bytes.data());
  if (header_len > kMaxHeaderBytes)
    fail(source, "header length " + std::to_string(header_len) + " is absurd (limit " +
                     std::to_string(kMaxHeaderBytes) + " bytes); not a safetensors file?");
  if (header_len > size - 8)
    fail(source, "header length " + std::to_string(header_len) + " is past the end of the " +
                     std::to_string(size) + "-byte file (truncated?)");

  const json header = parse_header(bytes.data() + 8, bytes.data() + 8 + header_len, source);
  SafetensorsFile file;
  file.data_start = 8 + header_len;
  const uint64_t buffer_size = size - file.data_start;
  for (const auto& [key, value] : header.items()) {  // std::map: sorted by name
    if (key == kMetadataKey) {
      if (value.is_null()) continue;
      if (!value.is_object()) fail(source, "__metadata__ is not a JSON object");
      for (const auto& [mkey, mvalue] : value.items()) {
        if (!mvalue.is_string())
          fail(source, "__metadata__ value for " + quote_name(mkey) + " is not a string");
        file.metadata.emplace(mkey, mvalue.get<std::string>());
      }
      continue;
    }
    file.tensors.push_back(parse_entry(key, value, buffer_size, source));
  }
  check_tiling(file.tensors, buffer_size, source);
  file.source = std::move(source);
  file.bytes = std::move(bytes);
  return file;
}

SafetensorsFile safetensors_read(const std::filesystem::path& path) {
  return safetensors_parse(read_file_bytes(path), path.string());
}

// ---- writing ----

std::vector<uint8_t> safetensors_serialize(std::span<const ConstTensorView> tensors,
                                           const std::map<std::string, std::string>& metadata,
                                           SafetensorsDType dtype) {
  return serialize(tensors, metadata, dtype, "safetensors");
}

void safetensors_write(const std::filesystem::path& path, std::span<const ConstTensorView> tensors,
                       const std::map<std::string, std::string>& metadata,
                       SafetensorsDType dtype) {
  const std::vector<uint8_t> bytes = serialize(tensors, metadata, dtype, path.string());
  write_file_atomic(path, bytes);
}

// ---- loading into and saving from a store ----

void load_tensors(std::span<const TensorView> targets, const SafetensorsFile& file,
                  const SafetensorsLoadOptions& options) {
  const std::string& source = file.source;

  // every target present, with its shape and an accepted dtype
  std::vector<const SafetensorsEntry*> found(targets.size(), nullptr);
  std::unordered_set<std::string> wanted;
  size_t missing = 0;
  std::string first_missing;
  for (size_t i = 0; i < targets.size(); ++i) {
    const std::string name = options.prefix + targets[i].name;
    if (!wanted.insert(name).second) fail(source, "tensor " + quote_name(name) + " requested twice");
    found[i] = file.find(name);
    if (!found[i] && missing++ == 0) first_missing = name;
  }
  if (missing > 0)
    fail(source, "tensor " + quote_name(first_missing) + " not found" +
                     (missing > 1 ? " (" + std::to_string(missing) + " of " +
                                        std::to_string(targets.size()) + " tensors missing)"
                                  : std::string()));
  for (size_t i = 0; i < targets.size(); ++i) {
    const SafetensorsEntry& e = *found[i];
    if (e.shape != targets[i].shape)
      fail(source, "tensor " + quote_name(e.name) + ": expected shape " +
                       shape_text(targets[i].shape) + ", got " + shape_text(e.shape));
    if (e.dtype != SafetensorsDType::kF32 && !options.allow_half)
      fail(source, "tensor " + quote_name(e.name) + ": expected dtype F32, got " +
                       dtype_name(e.dtype));
  }

  // nothing under the prefix that no target asked for
  if (!options.allow_unexpected) {
    size_t unexpected = 0;
    std::string first_unexpected;
    for (const SafetensorsEntry& e : file.tensors)
      if (e.name.starts_with(options.prefix) && !wanted.count(e.name) && unexpected++ == 0)
        first_unexpected = e.name;
    if (unexpected > 0)
      fail(source, "unexpected tensor " + quote_name(first_unexpected) +
                       (unexpected > 1 ? " (" + std::to_string(unexpected) +
                                             " tensors in the file are not in the model)"
                                       : std::string(" (not in the model)")));
  }

  // finite values, checked on the encoded bits before anything is written
  if (!options.allow_non_finite) {
    for (const SafetensorsEntry* e : found) {
      const uint8_t* p = file.bytes.data() + file.data_start + e->begin;
      const int item = dtype_size(e->dtype);
      for (int64_t j = 0; j < e->numel(); ++j)
        if (!is_finite_bits(p + j * item, e->dtype))
          fail(source, "tensor " + quote_name(e->name) + ": non-finite value at index " +
                           std::to_string(j));
    }
  }

  for (size_t i = 0; i < targets.size(); ++i) file.read_into(*found[i], targets[i].data);
}

void load_into(ParamStore& store, const SafetensorsFile& file,
               const SafetensorsLoadOptions& options) {
  assert(store.allocated());
  const std::vector<TensorView> views = store.value_views();
  load_tensors(views, file, options);
}

void save_from(const ParamStore& store, const std::filesystem::path& path,
               const std::map<std::string, std::string>& metadata, std::string_view prefix) {
  assert(store.allocated());
  const std::vector<ConstTensorView> views = store.value_views(prefix);
  safetensors_write(path, views, metadata);
}

}  // namespace umf::nn
