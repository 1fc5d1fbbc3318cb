// Hugging Face safetensors files: reader, writer, and loading into / saving from a ParamStore.
//
// Format (github.com/huggingface/safetensors), all little-endian:
//   bytes 0..7   N, the header length (uint64)
//   N bytes      UTF-8 JSON object:
//                  { "<tensor name>": {"dtype": "F32", "shape": [2, 3], "data_offsets": [b, e]},
//                    ...,
//                    "__metadata__": {"<key>": "<string value>", ...} }   (optional)
//                padded at the end with spaces (writers make N + 8 a multiple of 8)
//   the rest     the data buffer: tensor bytes in C order; data_offsets are byte offsets
//                relative to the start of this buffer, [begin, end), and the tensors' ranges
//                cover the buffer exactly, without gaps or overlaps, in any order.
// Metadata values are strings, so a JSON config is stored as one string (key "config").
// We read F32, F16 and BF16 (converted to float) and write F32, F16 or BF16 (rounded to nearest
// even). The reader trusts nothing: every check below names the file and, where there is one,
// the tensor, in the style "model.safetensors: tensor 'x': expected shape [4, 2], got [2, 4]".
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "umf/generator/nn/half.h"
#include "umf/generator/nn/params.h"

namespace umf::nn {

enum class SafetensorsDType { kF32, kF16, kBF16 };

const char* dtype_name(SafetensorsDType dtype);  // "F32", "F16", "BF16"
int dtype_size(SafetensorsDType dtype);          // bytes per element


// One tensor of a parsed file.
struct SafetensorsEntry {
  std::string name;
  SafetensorsDType dtype = SafetensorsDType::kF32;
  std::vector<int64_t> shape;  // C order; [] = scalar
  uint64_t begin = 0;          // byte range [begin, end) in the data buffer
  uint64_t end = 0;

  int64_t numel() const { return shape_numel(shape); }
};

// A parsed and fully validated file, its bytes held in memory.
struct SafetensorsFile {
  std::string source;                           // file name, used in every error message
  std::map<std::string, std::string> metadata;  // "__metadata__"
  std::vector<SafetensorsEntry> tensors;        // sorted by name
  std::vector<uint8_t> bytes;                   // the whole file
  uint64_t data_start = 0;                      // 8 + N: where the data buffer begins in bytes

  // The tensor called `name`, or nullptr.
  const SafetensorsEntry* find(std::string_view name) const;

  // The tensor's values converted to float (numel() of them, C order).
  std::vector<float> read(const SafetensorsEntry& entry) const;
  void read_into(const SafetensorsEntry& entry, float* out) const;  // out: (numel) floats
};

// Parses and validates file bytes; `source` labels errors. Throws umf::Error when the file is
// shorter than 8 bytes; the header length is past the end of the file or above 100 MB; the header
// is not valid UTF-8 JSON, not an object, or has a duplicate key; an entry is not an object, lacks
// dtype / shape / data_offsets or has them of the wrong type; a dtype is not F32, F16 or BF16;
// data_offsets have end < begin or end past the buffer, their size is not numel * dtype size, or
// the ranges overlap, leave a gap or do not reach the end of the buffer; a metadata value is not
// a string.
SafetensorsFile safetensors_parse(std::vector<uint8_t> bytes, std::string source);

// Reads and parses a file (errors name the path).
SafetensorsFile safetensors_read(const std::filesystem::path& path);

// The bytes of a file holding `tensors` (any order given; written sorted by name, so equal input
// gives equal bytes), stored as `dtype`, with `metadata` (omitted when empty).
// Throws umf::Error on duplicate or reserved ("__metadata__") names.
std::vector<uint8_t> safetensors_serialize(std::span<const ConstTensorView> tensors,
                                           const std::map<std::string, std::string>& metadata = {},
                                           SafetensorsDType dtype = SafetensorsDType::kF32);

// Writes a file atomically (temporary file in the same folder, then rename).
void safetensors_write(const std::filesystem::path& path, std::span<const ConstTensorView> tensors,
                       const std::map<std::string, std::string>& metadata = {},
                       SafetensorsDType dtype = SafetensorsDType::kF32);

struct SafetensorsLoadOptions {
  std::string prefix{};           // a target called "x" is the file's tensor prefix + "x"
  bool allow_unexpected = false;  // accept file tensors under the prefix that no target asks for
                                  // (file tensors outside the prefix are always ignored)
  bool allow_half = false;        // accept F16 / BF16 and convert; otherwise F32 is required
  bool allow_non_finite = false;  // accept NaN and Inf values
};

// Fills every target from the file: each must be present with exactly its shape and dtype F32
// (or a half type with allow_half), and, unless allow_unexpected, every file tensor under the
// prefix must be a target. All is checked before anything is written, so on error the targets
// are untouched.
void load_tensors(std::span<const TensorView> targets, const SafetensorsFile& file,
                  const SafetensorsLoadOptions& options = {});

// load_tensors over every tensor of the store.
void load_into(ParamStore& store, const SafetensorsFile& file,
               const SafetensorsLoadOptions& options = {});

// Writes the store's values (named prefix + name) as F32.
void save_from(const ParamStore& store, const std::filesystem::path& path,
               const std::map<std::string, std::string>& metadata = {},
               std::string_view prefix = "");

}  // namespace umf::nn
