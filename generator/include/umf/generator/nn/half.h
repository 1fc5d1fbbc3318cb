// IEEE binary16 ("half", F16) and bfloat16 (BF16) <-> float32, written out bit by bit: round to
// nearest, ties to even; subnormals both ways; overflow to infinity; NaN stays NaN (quiet).
// Used by safetensors (F16 / BF16 tensors) and the word-vector vocabulary (f16 storage).
#pragma once

#include <cstdint>

namespace umf::nn {

float half_to_float(uint16_t h);
uint16_t float_to_half(float f);
float bf16_to_float(uint16_t b);
uint16_t float_to_bf16(float f);

}  // namespace umf::nn
