// Optimisation: AdamW, global gradient-norm clipping, the learning-rate schedule, an EMA of the
// weights, and saving / restoring all of it so that training resumes bit for bit.
//
// The optimiser's moments and the EMA weights are buffers with exactly the ParamStore's layout
// (same offsets, same padding), so each update is one loop over the tensor list. Training state
// travels as named tensors ("optim.m.<name>", "optim.v.<name>", "ema.<name>") beside the weights
// in one safetensors file, with the scalar state (step counts, hyper-parameters) as JSON strings
// in its metadata ("optim", "ema").
//
// A training step reads:
//   store.zero_grad(); forward(...); backward(...);
//   const double norm = clip_grad_norm(store, 1.0);
//   adamw.step(store, cosine_lr(schedule, adamw.step_count()));
//   ema.update(store);
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "umf/generator/nn/params.h"
#include "umf/generator/nn/safetensors.h"

namespace umf::nn {

// ---- AdamW ----

struct AdamWConfig {
  float lr = 1e-4f;            // used by step(store) without an explicit lr
  float beta1 = 0.9f;
  float beta2 = 0.999f;
  float eps = 1e-8f;
  float weight_decay = 0.f;    // decoupled; only tensors with store.decay(i)
};

// AdamW with PyTorch's semantics (torch.optim.AdamW), for step t = 1, 2, ...:
//   p -= lr * wd * p                         (decoupled decay, tensors with decay(i) only)
//   m  = b1 m + (1 - b1) g
//   v  = b2 v + (1 - b2) g^2
//   p -= lr * (m / (1 - b1^t)) / (sqrt(v / (1 - b2^t)) + eps)
class AdamW {
 public:
  explicit AdamW(const ParamStore& store, AdamWConfig config = {});  // zero moments, step 0

  // One update of every tensor from the store's gradients.
  void step(ParamStore& store, float lr);
  void step(ParamStore& store) { step(store, config_.lr); }

  int64_t step_count() const { return step_; }  // updates done so far
  const AdamWConfig& config() const { return config_; }
  void set_config(const AdamWConfig& config) { config_ = config; }

  // First and second moments of tensor i (numel(i) floats, the store's layout).
  float* m(const ParamStore& store, int i) { return m_.data() + store.offset(i); }
  float* v(const ParamStore& store, int i) { return v_.data() + store.offset(i); }
  const float* m(const ParamStore& store, int i) const { return m_.data() + store.offset(i); }
  const float* v(const ParamStore& store, int i) const { return v_.data() + store.offset(i); }

  // The moments as tensors "optim.m.<name>" and "optim.v.<name>", in registration order.
  std::vector<TensorView> state_tensors(const ParamStore& store);
  std::vector<ConstTensorView> state_tensors(const ParamStore& store) const;

  // {"step": t, "lr": .., "beta1": .., "beta2": .., "eps": .., "weight_decay": ..}.
  nlohmann::json state_json() const;
  // Restores step and hyper-parameters; throws umf::Error naming `source` on a malformed state.
  void restore_state_json(const nlohmann::json& state, const std::string& source);

 private:
  AdamWConfig config_;
  int64_t step_ = 0;
  FloatBuffer m_;  // (buffer_numel) first moments
  FloatBuffer v_;  // (buffer_numel) second moments
};

// ---- clipping ----

// The global L2 norm of all gradients (accumulated in double, in a fixed order, so the result
// does not depend on the thread count); when it exceeds max_norm, every gradient is scaled by
// max_norm / norm so that the new norm is max_norm. Returns the norm before clipping. A
// non-finite norm is returned without scaling anything (the caller decides to skip the step).
double clip_grad_norm(ParamStore& store, double max_norm);

// The global L2 norm alone.
double grad_norm(const ParamStore& store);

// ---- learning-rate schedule ----

struct CosineSchedule {
  float base_lr = 1e-4f;
  float min_lr = 0.f;
  int64_t warmup_steps = 0;
  int64_t total_steps = 1;  // warmup included
};

// lr at `step` (updates done so far, from 0): base * step / warmup while step < warmup, then
// min + 0.5 (base - min)(1 + cos(pi * progress)) with progress = (step - warmup) /
// (total - warmup) clamped to [0, 1], so min_lr from total_steps on. A pure function.
float cosine_lr(const CosineSchedule& schedule, int64_t step);

// ---- EMA of the weights ----

// ema = d * ema + (1 - d) * p after each update; starts as a copy of the weights. d = decay, or
// with warmup d = min(decay, (1 + n) / (10 + n)) at the n-th update (n from 0): the average
// forgets the initial weights quickly, so a run of fewer steps than 1 / (1 - decay) still ends
// with an average of its late weights (the trainers use it; it is not part of the saved state,
// the owner's constructor decides).
class Ema {
 public:
  Ema(const ParamStore& store, float decay, bool warmup = false);

  void update(const ParamStore& store);

  // Exchanges the store's values and the EMA weights (call again to swap back): evaluate with
  // the EMA weights without a copy.
  void swap(ParamStore& store);
  // Overwrites the store's values with the EMA weights (for exporting the final model).
  void copy_to(ParamStore& store) const;

  float decay() const { return decay_; }
  float decay_at(int64_t updates) const;  // d of the update after `updates` updates
  int64_t update_count() const { return updates_; }
  float* value(const ParamStore& store, int i) { return ema_.data() + store.offset(i); }
  const float* value(const ParamStore& store, int i) const {
    return ema_.data() + store.offset(i);
  }

  // The EMA weights as tensors "ema.<name>".
  std::vector<TensorView> state_tensors(const ParamStore& store);
  std::vector<ConstTensorView> state_tensors(const ParamStore& store) const;

  nlohmann::json state_json() const;  // {"decay": .., "updates": n}
  void restore_state_json(const nlohmann::json& state, const std::string& source);

 private:
  float decay_;
  bool warmup_ = false;
  int64_t updates_ = 0;
  FloatBuffer ema_;  // (buffer_numel)
};

// ---- training state files ----

// Writes weights, optimiser moments and (when given) EMA weights to one safetensors file, with
// the JSON states in its metadata under "optim" and "ema" beside `metadata` (which must not use
// those keys).
void save_training_state(const std::filesystem::path& path, const ParamStore& store,
                         const AdamW& optim, const Ema* ema,
                         const std::map<std::string, std::string>& metadata = {});

// Restores what save_training_state wrote into objects built for the same model: every weight
// and moment tensor must be there with its shape, the EMA tensors too when ema is given (they are
// ignored when it is not), and nothing else. Everything is checked before anything is changed.
// Returns the file's metadata.
std::map<std::string, std::string> load_training_state(const std::filesystem::path& path,
                                                       ParamStore& store, AdamW& optim, Ema* ema);
// The same from a file already read (a caller that looked at its metadata first).
std::map<std::string, std::string> load_training_state(const SafetensorsFile& file,
                                                       ParamStore& store, AdamW& optim, Ema* ema);

}  // namespace umf::nn
