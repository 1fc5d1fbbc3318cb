// AdamW, gradient clipping, the cosine schedule, the weight EMA and training-state files
// (described in umf/generator/nn/optim.h).
//
// Every loop is element-wise over the store's layout, so splitting it over OpenMP threads gives
// the same bits as running it on one; the one reduction (the gradient norm) sums fixed-size
// chunks and then the chunk sums in order, for the same reason.
#include "umf/generator/nn/optim.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstring>
#include <numbers>

#include "umf/generator/nn/safetensors.h"
#include "umf/motion/error.h"

namespace umf::nn {
namespace {

constexpr int64_t kParallelMin = int64_t{1} << 15;  // smaller loops are not worth the threads
constexpr int64_t kNormChunk = int64_t{1} << 14;    // floats per partial sum of the norm
constexpr const char* kOptimKey = "optim";
constexpr const char* kEmaKey = "ema";
constexpr const char* kMomentPrefix1 = "optim.m.";
constexpr const char* kMomentPrefix2 = "optim.v.";
constexpr const char* kEmaPrefix = "ema.";

// ---- JSON states, parsed and checked before anything is changed ----

struct AdamWState {
  AdamWConfig config;
  int64_t step = 0;
};

struct EmaState {
  float decay = 0.f;
  int64_t updates = 0;
};

const nlohmann::json& member(const nlohmann::json& state, const char* key, const char* what,
                             const std::string& source) {
  if (!state.is_object()) fail(source, std::string(what) + " state is not a JSON object");
  if (!state.contains(key)) fail(source, std::string(what) + " state has no '" + key + "'");
  return state[key];
}

float float_member(const nlohmann::json& state, const char* key, const char* what,
                   const std::string& source) {
  const nlohmann::json& j = member(state, key, what, source);
  if (!j.is_number()) fail(source, std::string(what) + " state: '" + key + "' is not a number");
  return j.get<float>();
}

int64_t count_member(const nlohmann::json& state, const char* key, const char* what,
                     const std::string& source) {
  const nlohmann::json& j = member(state, key, what, source);
  if (!j.is_number_integer() || j.get<int64_t>() < 0)  // unsigned when parsed, signed when built
    fail(source, std::string(what) + " state: '" + key + "' is not a non-negative integer");
  return j.get<int64_t>();
}

AdamWState parse_adamw_state(const nlohmann::json& state, const std::string& source) {
  AdamWState s;
  s.step = count_member(state, "step", "AdamW", source);
  s.config.lr = float_member(state, "lr", "AdamW", source);
  s.config.beta1 = float_member(state, "beta1", "AdamW", source);
  s.config.beta2 = float_member(state, "beta2", "AdamW", source);
  s.config.eps = float_member(state, "eps", "AdamW", source);
  s.config.weight_decay = float_member(state, "weight_decay", "AdamW", source);
  return s;
}

EmaState parse_ema_state(const nlohmann::json& state, const std::string& source) {
  EmaState s;
  s.decay = float_member(state, "decay", "EMA", source);
  s.updates = count_member(state, "updates", "EMA", source);
  return s;
}

nlohmann::json metadata_json(const std::map<std::string, std::string>& metadata, const char* key,
                             const std::string& source) {
  const auto it = metadata.find(key);
  if (it == metadata.end()) fail(source, std::string("metadata has no '") + key + "' state");
  try {
    return nlohmann::json::parse(it->second);
  } catch (const nlohmann::json::exception& e) {
    fail(source, std::string("metadata '") + key + "' is not valid JSON: " + e.what());
  }
}

// Views named prefix + name over a buffer with the store's layout.
template <typename T, typename Buffer>
void append_views(std::vector<BasicTensorView<T>>& views, const ParamStore& store,
                  const char* prefix, Buffer& buffer) {
  for (int i = 0; i < store.size(); ++i)
    views.push_back({prefix + store.name(i), store.shape(i), buffer.data() + store.offset(i)});
}

}  // namespace

// ---- AdamW ----

AdamW::AdamW(const ParamStore& store, AdamWConfig config)
    : config_(config), m_(store.buffer_numel()), v_(store.buffer_numel()) {
  assert(store.allocated());
}

void AdamW::step(ParamStore& store, float lr) {
  assert(store.has_grads() && store.buffer_numel() == m_.size());
  ++step_;
  const float b1 = config_.beta1;
  const float b2 = config_.beta2;
  const float eps = config_.eps;
  // bias corrections 1 - beta^t, in double so that they stay accurate for large t
  const double t = static_cast<double>(step_);
  const float inv_correction1 = static_cast<float>(1.0 / (1.0 - std::pow(double{b1}, t)));
  const float inv_correction2 = static_cast<float>(1.0 / (1.0 - std::pow(double{b2}, t)));
  const float kept = static_cast<float>(1.0 - double{lr} * double{config_.weight_decay});

  for (int i = 0; i < store.size(); ++i) {
    float* p = store.value(i);      // (numel)
    const float* g = store.grad(i);  // (numel)
    float* m = m_.data() + store.offset(i);
    float* v = v_.data() + store.offset(i);
    const float shrink = store.decay(i) ? kept : 1.f;  // p -= lr * wd * p
    const int64_t n = store.numel(i);
#pragma omp parallel for schedule(static) if (n >= kParallelMin)
    for (int64_t j = 0; j < n; ++j) {
      const float mj = b1 * m[j] + (1.f - b1) * g[j];
      const float vj = b2 * v[j] + (1.f - b2) * g[j] * g[j];
      m[j] = mj;
      v[j] = vj;
      const float m_hat = mj * inv_correction1;
      const float v_hat = vj * inv_correction2;
      p[j] = p[j] * shrink - lr * m_hat / (std::sqrt(v_hat) + eps);
    }
  }
}

std::vector<TensorView> AdamW::state_tensors(const ParamStore& store) {
  std::vector<TensorView> views;
  append_views(views, store, kMomentPrefix1, m_);
  append_views(views, store, kMomentPrefix2, v_);
  return views;
}

std::vector<ConstTensorView> AdamW::state_tensors(const ParamStore& store) const {
  std::vector<ConstTensorView> views;
  append_views(views, store, kMomentPrefix1, m_);
  append_views(views, store, kMomentPrefix2, v_);
  return views;
}

nlohmann::json AdamW::state_json() const {
  return {{"step", step_},          {"lr", config_.lr},   {"beta1", config_.beta1},
          {"beta2", config_.beta2}, {"eps", config_.eps}, {"weight_decay", config_.weight_decay}};
}

void AdamW::restore_state_json(const nlohmann::json& state, const std::string& source) {
  const AdamWState s = parse_adamw_state(state, source);
  config_ = s.config;
  step_ = s.step;
}

// ---- clipping ----

double grad_norm(const ParamStore& store) {
  assert(store.has_grads());
  const float* g = store.grads();
  const int64_t n = store.buffer_numel();
  const int64_t chunks = (n + kNormChunk - 1) / kNormChunk;
  std::vector<double> partial(static_cast<size_t>(chunks), 0.0);
#pragma omp parallel for schedule(static) if (n >= kParallelMin)
  for (int64_t c = 0; c < chunks; ++c) {
    const int64_t end = std::min(n, (c + 1) * kNormChunk);
    double sum = 0.0;
    for (int64_t j = c * kNormChunk; j < end; ++j) sum += double{g[j]} * double{g[j]};
    partial[static_cast<size_t>(c)] = sum;
  }
  double total = 0.0;
  for (double s : partial) total += s;
  return std::sqrt(total);
}

double clip_grad_norm(ParamStore& store, double max_norm) {
  const double norm = grad_norm(store);
  if (!std::isfinite(norm) || norm <= max_norm) return norm;
  const float scale = static_cast<float>(max_norm / norm);
  float* g = store.grads();
  const int64_t n = store.buffer_numel();
#pragma omp parallel for schedule(static) if (n >= kParallelMin)
  for (int64_t j = 0; j < n; ++j) g[j] *= scale;
  return norm;
}

// ---- schedule ----

float cosine_lr(const CosineSchedule& s, int64_t step) {
  const double base = s.base_lr;
  const double min = s.min_lr;
  if (step < s.warmup_steps)
    return static_cast<float>(base * static_cast<double>(step) /
                              static_cast<double>(s.warmup_steps));
  const int64_t decay_steps = std::max<int64_t>(1, s.total_steps - s.warmup_steps);
  const double progress =
      std::clamp(static_cast<double>(step - s.warmup_steps) / static_cast<double>(decay_steps),
                 0.0, 1.0);
  return static_cast<float>(min + 0.5 * (base - min) * (1.0 + std::cos(std::numbers::pi * progress)));
}

// ---- EMA ----

Ema::Ema(const ParamStore& store, float decay, bool warmup)
    : decay_(decay), warmup_(warmup), ema_(store.buffer_numel()) {
  assert(store.allocated());
  if (store.buffer_numel() > 0)
    std::memcpy(ema_.data(), store.values(), static_cast<size_t>(store.buffer_numel()) * 4);
}

void Ema::update(const ParamStore& store) {
  assert(store.buffer_numel() == ema_.size());
  const float* p = store.values();
  float* e = ema_.data();
  const float keep = decay_at(updates_);
  const float take = 1.f - keep;
  const int64_t n = ema_.size();
#pragma omp parallel for schedule(static) if (n >= kParallelMin)
  for (int64_t j = 0; j < n; ++j) e[j] = keep * e[j] + take * p[j];
  ++updates_;
}

float Ema::decay_at(int64_t updates) const {
  if (!warmup_) return decay_;
  const double n = static_cast<double>(updates);
  return std::min(decay_, static_cast<float>((1.0 + n) / (10.0 + n)));
}

void Ema::swap(ParamStore& store) {
  assert(store.buffer_numel() == ema_.size());
  std::swap_ranges(ema_.data(), ema_.data() + ema_.size(), store.values());
}

void Ema::copy_to(ParamStore& store) const {
  assert(store.buffer_numel() == ema_.size());
  if (ema_.size() > 0)
    std::memcpy(store.values(), ema_.data(), static_cast<size_t>(ema_.size()) * 4);
}

std::vector<TensorView> Ema::state_tensors(const ParamStore& store) {
  std::vector<TensorView> views;
  append_views(views, store, kEmaPrefix, ema_);
  return views;
}

std::vector<ConstTensorView> Ema::state_tensors(const ParamStore& store) const {
  std::vector<ConstTensorView> views;
  append_views(views, store, kEmaPrefix, ema_);
  return views;
}

nlohmann::json Ema::state_json() const { return {{"decay", decay_}, {"updates", updates_}}; }

void Ema::restore_state_json(const nlohmann::json& state, const std::string& source) {
  const EmaState s = parse_ema_state(state, source);
  decay_ = s.decay;
  updates_ = s.updates;
}

// ---- training state files ----

void save_training_state(const std::filesystem::path& path, const ParamStore& store,
                         const AdamW& optim, const Ema* ema,
                         const std::map<std::string, std::string>& metadata) {
  std::map<std::string, std::string> all = metadata;
  for (const char* key : {kOptimKey, kEmaKey})
    if (all.count(key))
      fail(path.string(), std::string("metadata key '") + key + "' is reserved for the training state");
  all[kOptimKey] = optim.state_json().dump();
  if (ema) all[kEmaKey] = ema->state_json().dump();

  std::vector<ConstTensorView> tensors = store.value_views();
  for (auto& t : optim.state_tensors(store)) tensors.push_back(std::move(t));
  if (ema)
    for (auto& t : ema->state_tensors(store)) tensors.push_back(std::move(t));
  safetensors_write(path, tensors, all);
}

std::map<std::string, std::string> load_training_state(const std::filesystem::path& path,
                                                       ParamStore& store, AdamW& optim, Ema* ema) {
  return load_training_state(safetensors_read(path), store, optim, ema);
}

std::map<std::string, std::string> load_training_state(const SafetensorsFile& file,
                                                       ParamStore& store, AdamW& optim, Ema* ema) {
  const std::string& source = file.source;

  // the scalar states first: nothing changes unless all of it is sound
  const nlohmann::json optim_state = metadata_json(file.metadata, kOptimKey, source);
  parse_adamw_state(optim_state, source);
  nlohmann::json ema_state;
  if (ema) {
    ema_state = metadata_json(file.metadata, kEmaKey, source);
    parse_ema_state(ema_state, source);
  }

  std::vector<TensorView> targets = store.value_views();
  for (auto& t : optim.state_tensors(store)) targets.push_back(std::move(t));
  if (ema)
    for (auto& t : ema->state_tensors(store)) targets.push_back(std::move(t));

  // nothing beyond the targets, except EMA weights nobody asked for
  std::vector<std::string> names;
  for (const auto& t : targets) names.push_back(t.name);
  std::sort(names.begin(), names.end());
  for (const SafetensorsEntry& e : file.tensors) {
    if (!ema && e.name.starts_with(kEmaPrefix)) continue;
    if (!std::binary_search(names.begin(), names.end(), e.name))
      fail(source, "unexpected tensor '" + e.name + "' (not in the model or its training state)");
  }
  load_tensors(targets, file, {.prefix = "", .allow_unexpected = true});

  optim.restore_state_json(optim_state, source);
  if (ema) ema->restore_state_json(ema_state, source);
  return file.metadata;
}

}  // namespace umf::nn
