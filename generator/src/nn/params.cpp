// The parameter store (layout described in umf/generator/nn/params.h).
#include "umf/generator/nn/params.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <new>

#include "umf/motion/error.h"

namespace umf::nn {
namespace {

constexpr size_t kByteAlign = 64;  // buffer base alignment (one cache line, 16 floats)
constexpr const char* kWhere = "ParamStore";

int64_t round_up(int64_t n, int64_t multiple) { return (n + multiple - 1) / multiple * multiple; }

}  // namespace

// ---- shapes ----

int64_t shape_numel(const std::vector<int64_t>& shape) {
  int64_t n = 1;
  for (int64_t d : shape) n *= d;
  return n;
}

std::string shape_text(const std::vector<int64_t>& shape) {
  std::string s = "[";
  for (size_t i = 0; i < shape.size(); ++i) {
    if (i) s += ", ";
    s += std::to_string(shape[i]);
  }
  return s + "]";
}

Fans compute_fans(const std::vector<int64_t>& shape) {
  assert(shape.size() >= 2);
  int64_t receptive_field = 1;  // prod(shape[2:]): kernel size of a convolution
  for (size_t i = 2; i < shape.size(); ++i) receptive_field *= shape[i];
  return {shape[1] * receptive_field, shape[0] * receptive_field};
}

float xavier_uniform_bound(const std::vector<int64_t>& shape, float gain) {
  const Fans fans = compute_fans(shape);
  const int64_t sum = fans.fan_in + fans.fan_out;
  if (sum <= 0) return 0.f;  // empty tensor: nothing is drawn
  return static_cast<float>(gain * std::sqrt(6.0 / static_cast<double>(sum)));
}

// ---- FloatBuffer ----

FloatBuffer::FloatBuffer(int64_t n) : size_(n) {
  assert(n >= 0);
  if (n == 0) return;
  const size_t bytes = static_cast<size_t>(round_up(n * 4, kByteAlign));
  float* p = static_cast<float*>(std::aligned_alloc(kByteAlign, bytes));
  if (!p) throw std::bad_alloc();
  std::memset(p, 0, bytes);
  data_.reset(p);
}

void FloatBuffer::Free::operator()(float* p) const { std::free(p); }

void FloatBuffer::fill_zero() {
  if (size_ > 0) std::memset(data_.get(), 0, static_cast<size_t>(size_) * sizeof(float));
}

// ---- ParamStore: registration and layout ----

int ParamStore::add(std::string name, std::vector<int64_t> shape, Init init) {
  const bool decay = shape.size() >= 2;  // weights decay; biases, norms and scalars do not
  return add(std::move(name), std::move(shape), init, decay);
}

int ParamStore::add(std::string name, std::vector<int64_t> shape, Init init, bool decay) {
  if (allocated_) fail(kWhere, "tensor '" + name + "' added after allocate()");
  if (name.empty()) fail(kWhere, "tensor with an empty name");
  for (int64_t d : shape)
    if (d < 0) fail(kWhere, "tensor '" + name + "': negative dimension in " + shape_text(shape));
  if (init.kind == Init::kXavierUniform && shape.size() < 2)
    fail(kWhere, "tensor '" + name + "': Xavier initialisation needs at least 2 dimensions, got " +
                     shape_text(shape));
  if (index_.count(name)) fail(kWhere, "duplicate tensor name '" + name + "'");

  const int i = size();
  index_.emplace(name, i);
  Entry e;
  e.name = std::move(name);
  e.shape = std::move(shape);
  e.init = init;
  e.decay = decay;
  e.numel = shape_numel(e.shape);
  total_numel_ += e.numel;
  entries_.push_back(std::move(e));
  return i;
}

void ParamStore::allocate(bool with_grads) {
  if (allocated_) fail(kWhere, "allocate() called twice");
  int64_t offset = 0;
  for (Entry& e : entries_) {
    e.offset = offset;
    offset = round_up(offset + e.numel, kAlign);
  }
  buffer_numel_ = offset;
  values_ = FloatBuffer(buffer_numel_);
  if (with_grads) grads_ = FloatBuffer(buffer_numel_);
  with_grads_ = with_grads;
  allocated_ = true;
}

void ParamStore::initialise(Rng& rng) { initialise(rng, ""); }

void ParamStore::copy_values_from(const ParamStore& from, std::string_view prefix,
                                  const std::string& where) {
  assert(allocated_ && from.allocated_);
  if (from.size() != size())
    fail(where,
         "holds " + std::to_string(from.size()) + " tensors, expected " + std::to_string(size()));
  for (int i = 0; i < size(); ++i) {
    if (from.name(i) != name(i) || from.shape(i) != shape(i))
      fail(where, "tensor " + std::to_string(i) + " is '" + from.name(i) + "', expected '" +
                      name(i) + "' of the same shape");
    if (!name(i).starts_with(prefix)) continue;
    std::copy(from.value(i), from.value(i) + numel(i), value(i));
  }
}

void ParamStore::initialise(Rng& rng, std::string_view prefix) {
  assert(allocated_);
  for (int i = 0; i < size(); ++i) {
    const Entry& e = entries_[i];
    if (!e.name.starts_with(prefix)) continue;
    float* x = value(i);
    switch (e.init.kind) {
      case Init::kZeros:
        std::fill(x, x + e.numel, 0.f);
        break;
      case Init::kOnes:
        std::fill(x, x + e.numel, 1.f);
        break;
      case Init::kNormal:
        for (int64_t j = 0; j < e.numel; ++j) x[j] = e.init.arg * rng.normal();
        break;
      case Init::kUniform:
        for (int64_t j = 0; j < e.numel; ++j) x[j] = rng.uniform(-e.init.arg, e.init.arg);
        break;
      case Init::kXavierUniform: {
        const float bound = xavier_uniform_bound(e.shape, e.init.arg);
        for (int64_t j = 0; j < e.numel; ++j) x[j] = rng.uniform(-bound, bound);
        break;
      }
    }
  }
}

void ParamStore::zero_grad() {
  assert(has_grads());
  grads_.fill_zero();
}

// ---- ParamStore: access ----

int ParamStore::check(int i) const {
  assert(i >= 0 && i < size());
  return i;
}

int ParamStore::find(std::string_view name) const {
  const auto it = index_.find(std::string(name));
  return it == index_.end() ? -1 : it->second;
}

float* ParamStore::value(int i) {
  assert(allocated_);
  return values_.data() + entries_[check(i)].offset;
}
const float* ParamStore::value(int i) const {
  assert(allocated_);
  return values_.data() + entries_[check(i)].offset;
}
float* ParamStore::grad(int i) {
  assert(has_grads());
  return grads_.data() + entries_[check(i)].offset;
}
const float* ParamStore::grad(int i) const {
  assert(has_grads());
  return grads_.data() + entries_[check(i)].offset;
}

std::vector<TensorView> ParamStore::value_views(std::string_view prefix) {
  std::vector<TensorView> views;
  views.reserve(entries_.size());
  for (int i = 0; i < size(); ++i)
    views.push_back({std::string(prefix) + entries_[i].name, entries_[i].shape, value(i)});
  return views;
}

std::vector<ConstTensorView> ParamStore::value_views(std::string_view prefix) const {
  std::vector<ConstTensorView> views;
  views.reserve(entries_.size());
  for (int i = 0; i < size(); ++i)
    views.push_back({std::string(prefix) + entries_[i].name, entries_[i].shape, value(i)});
  return views;
}

}  // namespace umf::nn
