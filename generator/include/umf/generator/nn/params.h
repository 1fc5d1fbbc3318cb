// The parameter store: every trainable tensor of a model, laid out in one contiguous buffer.
//
// Layers register their tensors before anything is allocated, each with a PyTorch-style dotted
// name ("vae.encoder.layers.0.self_attn.in_proj_weight"), a shape and an initialiser, and keep
// the returned index. allocate() then lays the tensors out, in registration order, in one float
// buffer for values and one of the same layout for gradients (each tensor starting at a multiple
// of kAlign floats, the buffer itself 64-byte aligned); the gaps are zero and stay zero. Loading,
// saving, zeroing and the optimiser are then each one loop over that one list (llm.c style).
//
// Shapes are C order (row-major), outermost first, as in PyTorch: a linear layer's weight is
// (fan_out, fan_in).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "umf/generator/nn/rng.h"

namespace umf::nn {

// How a tensor is initialised by ParamStore::initialise.
struct Init {
  enum Kind {
    kXavierUniform,  // U(-b, b), b = gain * sqrt(6 / (fan_in + fan_out)), PyTorch's fans
    kZeros,
    kOnes,
    kNormal,         // N(0, arg^2): arg is the standard deviation (0.02 for embeddings)
    kUniform,        // U(-arg, arg): arg is the bound
  };
  Kind kind = kZeros;
  float arg = 1.f;  // kXavierUniform: gain; kNormal: std; kUniform: bound; otherwise unused

  Init(Kind k = kZeros, float a = 1.f) : kind(k), arg(a) {}  // implicit: add(.., Init::kZeros)

  static Init xavier_uniform(float gain = 1.f) { return {kXavierUniform, gain}; }
  static Init zeros() { return {kZeros}; }
  static Init ones() { return {kOnes}; }
  static Init normal(float std) { return {kNormal, std}; }
  static Init uniform(float bound) { return {kUniform, bound}; }
};

// PyTorch's fans for a weight of `shape` (torch.nn.init._calculate_fan_in_and_fan_out): for
// (out, in, k1, k2, ...) fan_in = in * k1 * k2 ..., fan_out = out * k1 * k2 ...; needs >= 2 dims.
struct Fans {
  int64_t fan_in = 0;
  int64_t fan_out = 0;
};
Fans compute_fans(const std::vector<int64_t>& shape);

// The Xavier (Glorot) uniform bound gain * sqrt(6 / (fan_in + fan_out)) for `shape`.
float xavier_uniform_bound(const std::vector<int64_t>& shape, float gain = 1.f);

// A name, a shape and float data in C order that live elsewhere: how tensors travel to and from
// files (safetensors.h) without copies. numel() = prod(shape) floats at data.
template <typename T>
struct BasicTensorView {
  std::string name;
  std::vector<int64_t> shape;
  T* data = nullptr;

  int64_t numel() const {
    int64_t n = 1;
    for (int64_t d : shape) n *= d;
    return n;
  }
};
using TensorView = BasicTensorView<float>;             // for loading into
using ConstTensorView = BasicTensorView<const float>;  // for saving from

// prod(shape); 1 for a scalar (shape []).
int64_t shape_numel(const std::vector<int64_t>& shape);

// "[1024, 512]", as load and shape errors print shapes.
std::string shape_text(const std::vector<int64_t>& shape);

// A zero-filled, 64-byte-aligned float array (values, gradients, optimiser moments, EMA).
class FloatBuffer {
 public:
  FloatBuffer() = default;
  explicit FloatBuffer(int64_t n);  // n zero floats

  float* data() { return data_.get(); }
  const float* data() const { return data_.get(); }
  int64_t size() const { return size_; }
  void fill_zero();

 private:
  struct Free {
    void operator()(float* p) const;
  };
  std::unique_ptr<float, Free> data_;
  int64_t size_ = 0;
};

class ParamStore {
 public:
  static constexpr int64_t kAlign = 16;  // every tensor starts at a multiple of 16 floats

  ParamStore() = default;
  ParamStore(ParamStore&&) = default;
  ParamStore& operator=(ParamStore&&) = default;
  ParamStore(const ParamStore&) = delete;
  ParamStore& operator=(const ParamStore&) = delete;

  // Registers a tensor and returns its index (0, 1, 2, ... in registration order). Weight decay
  // applies by default to tensors of two or more dimensions (weights) and not to 1-D or scalar
  // ones (biases, LayerNorm); pass `decay` to decide explicitly (embeddings: false).
  // Throws umf::Error on a duplicate or empty name, a negative dimension, Xavier on fewer than
  // two dimensions, or a call after allocate().
  int add(std::string name, std::vector<int64_t> shape, Init init);
  int add(std::string name, std::vector<int64_t> shape, Init init, bool decay);

  // Lays out the buffers (zero-filled); with_grads = false for inference-only stores.
  // Throws umf::Error when called twice.
  void allocate(bool with_grads = true);
  bool allocated() const { return allocated_; }
  bool has_grads() const { return allocated_ && with_grads_; }

  // Fills every tensor from its Init, in registration order: the same seed gives the same weights.
  void initialise(Rng& rng);
  // The same for the tensors whose names start with `prefix` only (the others keep their values).
  void initialise(Rng& rng, std::string_view prefix);

  // Copies the values of the tensors whose names start with `prefix` from a store with the same
  // tensors (names and shapes; a model built from the same config). Throws umf::Error naming
  // `where` on the first tensor that differs.
  void copy_values_from(const ParamStore& from, std::string_view prefix, const std::string& where);

  // Sets every gradient to zero (one memset over the gradient buffer).
  void zero_grad();

  int size() const { return static_cast<int>(entries_.size()); }  // number of tensors
  int64_t total_numel() const { return total_numel_; }             // sum of numel, no padding
  int64_t buffer_numel() const { return buffer_numel_; }           // floats in each buffer

  const std::string& name(int i) const { return entries_[check(i)].name; }
  const std::vector<int64_t>& shape(int i) const { return entries_[check(i)].shape; }
  int64_t numel(int i) const { return entries_[check(i)].numel; }
  int64_t offset(int i) const { return entries_[check(i)].offset; }  // floats from buffer start
  const Init& init(int i) const { return entries_[check(i)].init; }
  bool decay(int i) const { return entries_[check(i)].decay; }

  // The index of the tensor called `name`, or -1.
  int find(std::string_view name) const;

  // Tensor i's values / gradients (numel(i) floats, C order); valid after allocate().
  float* value(int i);
  const float* value(int i) const;
  float* grad(int i);
  const float* grad(int i) const;

  // The whole buffers (buffer_numel() floats each).
  float* values() { return values_.data(); }
  const float* values() const { return values_.data(); }
  float* grads() { return grads_.data(); }
  const float* grads() const { return grads_.data(); }

  // Every tensor's values as views named prefix + name, in registration order.
  std::vector<TensorView> value_views(std::string_view prefix = "");
  std::vector<ConstTensorView> value_views(std::string_view prefix = "") const;

 private:
  struct Entry {
    std::string name;
    std::vector<int64_t> shape;
    Init init;
    bool decay = true;
    int64_t numel = 0;
    int64_t offset = 0;  // floats from the buffer start; set by allocate()
  };
  int check(int i) const;

  std::vector<Entry> entries_;
  std::unordered_map<std::string, int> index_;
  int64_t total_numel_ = 0;
  int64_t buffer_numel_ = 0;
  bool allocated_ = false;
  bool with_grads_ = false;
  FloatBuffer values_;  // (buffer_numel)
  FloatBuffer grads_;   // (buffer_numel), empty without grads
};

}  // namespace umf::nn
