// IEEE binary16 and bfloat16 conversions (see half.h).
#include "umf/generator/nn/half.h"

#include <bit>
#include <cmath>

namespace umf::nn {

// half: sign (1) | exponent (5, bias 15) | mantissa (10)
float half_to_float(uint16_t h) {
  const uint32_t sign = static_cast<uint32_t>(h & 0x8000u) << 16;
  const uint32_t exponent = (h >> 10) & 0x1fu;
  const uint32_t mantissa = h & 0x3ffu;
  if (exponent == 0) {  // zero or subnormal: mantissa * 2^-24, exact in float
    const float magnitude = std::ldexp(static_cast<float>(mantissa), -24);
    return sign ? -magnitude : magnitude;
  }
  if (exponent == 0x1f)  // Inf or NaN (payload kept)
    return std::bit_cast<float>(sign | 0x7f800000u | (mantissa << 13));
  return std::bit_cast<float>(sign | ((exponent + 112) << 23) | (mantissa << 13));
}

uint16_t float_to_half(float f) {
  const uint32_t bits = std::bit_cast<uint32_t>(f);
  const uint16_t sign = static_cast<uint16_t>((bits >> 16) & 0x8000u);
  const uint32_t magnitude = bits & 0x7fffffffu;
  if (magnitude > 0x7f800000u) return sign | 0x7e00u;   // NaN (quiet)
  if (magnitude >= 0x477ff000u) return sign | 0x7c00u;  // >= 65520 rounds to Inf
  if (magnitude < 0x38800000u) {                        // below 2^-14: half subnormal or zero
    // |f| * 2^24 is exact; rounding it to an integer (ties to even) gives the subnormal's
    // mantissa, and 1024 is the smallest normal's encoding, so the carry is right too.
    const float scaled = std::bit_cast<float>(magnitude) * 0x1.0p24f;
    return sign | static_cast<uint16_t>(std::nearbyint(scaled));
  }
  // normal: rebias the exponent (127 -> 15), keep 10 mantissa bits, round the 13 dropped ones to
  // nearest even; a carry out of the mantissa correctly bumps the exponent
  uint32_t h = (magnitude >> 13) - (112u << 10);
  const uint32_t dropped = magnitude & 0x1fffu;
  if (dropped > 0x1000u || (dropped == 0x1000u && (h & 1u))) ++h;
  return sign | static_cast<uint16_t>(h);
}

// bfloat16: the upper half of a float
float bf16_to_float(uint16_t b) { return std::bit_cast<float>(static_cast<uint32_t>(b) << 16); }

uint16_t float_to_bf16(float f) {
  const uint32_t bits = std::bit_cast<uint32_t>(f);
  if ((bits & 0x7fffffffu) > 0x7f800000u) return static_cast<uint16_t>((bits >> 16) | 0x40u);
  const uint32_t rounding = 0x7fffu + ((bits >> 16) & 1u);  // ties to even
  return static_cast<uint16_t>((bits + rounding) >> 16);
}

}  // namespace umf::nn
