// png_encode (render.h): the smallest valid PNG of an RGB24 image. Layout (PNG spec, ISO 15948):
// the 8-byte signature, then chunks of [length (4, big endian)][type (4)][data][crc32 of type
// and data]: IHDR (width, height, bit depth 8, colour type 2 = RGB, compression 0, filter 0,
// interlace 0), one IDAT (zlib stream of the rows, each prefixed by filter byte 0 = none) and an
// empty IEND.
#include <zlib.h>

#include <array>
#include <string>

#include "umf/motion/error.h"
#include "umf/sim/render.h"

namespace umf {
namespace {

void put_u32_be(std::vector<uint8_t>& out, uint32_t v) {
  for (int shift = 24; shift >= 0; shift -= 8) out.push_back(static_cast<uint8_t>(v >> shift));
}

void put_chunk(std::vector<uint8_t>& out, const char (&type)[5], std::span<const uint8_t> data) {
  put_u32_be(out, static_cast<uint32_t>(data.size()));
  const size_t type_at = out.size();
  out.insert(out.end(), type, type + 4);
  out.insert(out.end(), data.begin(), data.end());
  const uLong crc = ::crc32(0L, out.data() + type_at, static_cast<uInt>(4 + data.size()));
  put_u32_be(out, static_cast<uint32_t>(crc));
}

// The rows with a filter-type byte (0: none) in front of each, deflated.
std::vector<uint8_t> compressed_rows(int width, int height, std::span<const uint8_t> rgb) {
  const size_t row_bytes = 3 * static_cast<size_t>(width);
  std::vector<uint8_t> raw;
  raw.reserve((row_bytes + 1) * height);
  for (int y = 0; y < height; ++y) {
    raw.push_back(0);
    raw.insert(raw.end(), rgb.begin() + y * row_bytes, rgb.begin() + (y + 1) * row_bytes);
  }
  uLongf size = ::compressBound(static_cast<uLong>(raw.size()));
  std::vector<uint8_t> packed(size);
  if (::compress2(packed.data(), &size, raw.data(), static_cast<uLong>(raw.size()), 6) != Z_OK)
    throw Error("png: zlib compression failed");
  packed.resize(size);
  return packed;
}

}  // namespace

std::vector<uint8_t> png_encode(int width, int height, std::span<const uint8_t> rgb) {
  if (width < 1 || height < 1 || rgb.size() != 3 * static_cast<size_t>(width) * height)
    throw Error("png: " + std::to_string(rgb.size()) + " bytes for a " + std::to_string(width) +
                " x " + std::to_string(height) + " RGB image");
  std::vector<uint8_t> out = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  std::vector<uint8_t> header;
  put_u32_be(header, static_cast<uint32_t>(width));
  put_u32_be(header, static_cast<uint32_t>(height));
  header.insert(header.end(), {8, 2, 0, 0, 0});  // depth 8, RGB, deflate, no filter, no interlace
  put_chunk(out, "IHDR", header);
  put_chunk(out, "IDAT", compressed_rows(width, height, rgb));
  put_chunk(out, "IEND", {});
  return out;
}

}  // namespace umf
