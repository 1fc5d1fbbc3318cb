// NumPy .npy arrays: reader and writer.
//
// Format (numpy.lib.format): magic "\x93NUMPY", major, minor version byte, header length
// (uint16 LE for version 1.0, uint32 LE for 2.0 and 3.0), an ASCII Python dict literal
// {'descr': '<f4', 'fortran_order': False, 'shape': (T, 22, 3), } padded with spaces and a
// newline so that the data starts at a multiple of 64 bytes, then the data in C order.
// We read and write little-endian float32 ('<f4') and float64 ('<f8'), C order only; fortran
// order, big-endian, other dtypes, truncated data and non-finite values are errors.
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

namespace umf {

enum class DType { kFloat32, kFloat64 };

struct NpyArray {
  std::vector<int64_t> shape;        // C order; empty = scalar
  DType dtype = DType::kFloat32;     // dtype on disk (read) or to write
  std::vector<double> data;          // prod(shape) values, C order

  int64_t size() const;              // prod(shape), 1 for a scalar
};

// A shape as Python writes it: "(2, 3)", "(3,)", "()".
std::string npy_shape_text(const std::vector<int64_t>& shape);

// Parses .npy bytes; `name` labels errors ("scene.npz:joints.npy: ...").
// Rejects NaN and Inf unless allow_non_finite.
NpyArray npy_parse(std::span<const uint8_t> bytes, const std::string& name,
                   bool allow_non_finite = false);

// Serialises to .npy bytes (format 1.0, or 2.0 when the header needs more than 65535 bytes).
std::vector<uint8_t> npy_serialize(const NpyArray& array);

// Reads a file (error messages name the path).
NpyArray npy_read(const std::filesystem::path& path, bool allow_non_finite = false);

// Writes a file atomically (temp file in the same folder, then rename).
void npy_write(const std::filesystem::path& path, const NpyArray& array);

}  // namespace umf
