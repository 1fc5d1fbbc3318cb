// Training P-Flow and S-Flow (the VAE frozen; P-Flow frozen while S-Flow trains, except on a
// shared backbone, below), with the same habits as the VAE's trainer (vae_train.h): AdamW with
// warm-up and cosine decay, gradient clipping, a JSON-lines log, a checkpoint every epoch, and
// --resume giving the same result as an uninterrupted run.
//
// Data: the latent windows of flow_data.h (train split, mirrored too). P-Flow learns every
// window's leader (dataset token 1 for interaction clips); S-Flow every window with n >= 2
// persons: the leader first, the others in a random order, a responder m drawn from 1..n-1 that
// sees the m persons before it. Captions: one drawn per sample, replaced by "" with probability
// train.text_drop (classifier-free guidance).
//
// The shared-backbone ablation (config.shared_backbone): P-Flow trains as always; S-Flow's
// training then moves the backbone both run on, so each of its steps adds P-Flow's loss on the
// same windows' leaders to S-Flow's (P-Flow is not frozen: the two tasks share every update).
//
// With train.ema > 0 the trainer also keeps an exponential moving average of the trained stage's
// weights (updated after every step, the decay warmed up: nn::Ema); the validation loss and
// flows.safetensors use the average, the checkpoint holds both. It helps where a schedule ends
// with the learning rate still high; at the end of a cosine decay it is the last weights to
// within noise (docs/BENCHMARKS.md, "Generation").
//
// Files in `out`: checkpoint.safetensors (the trained stage's weights, AdamW moments and EMA),
// log.jsonl (one line per epoch), config.json, flows.safetensors (both flows: the trained stage's
// latest weights or their EMA, and P-Flow's from `prior_flows` for S-Flow).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>

#include "umf/generator/flow/flow_config.h"
#include "umf/generator/flow/flow_data.h"

namespace umf::flow {

enum class FlowStage { kPrior, kResponse };
const char* flow_stage_name(FlowStage stage);  // "pflow", "sflow"

struct FlowTrainOptions {
  FlowStage stage = FlowStage::kPrior;
  std::filesystem::path data;         // a dataset folder (data/dataset.h)
  std::filesystem::path out;
  std::filesystem::path vae;          // the frozen VAE's model file
  std::filesystem::path vocab;        // the frozen word vectors (.vocab)
  std::filesystem::path prior_flows;  // S-Flow: the flows file whose (trained) P-Flow is kept
  FlowConfig config;  // a new run's (S-Flow: must be prior_flows' own); resumed runs: must match
  bool resume = false;
  // a new run starts this stage from the weights of this flows file's stage (fine-tuning, e.g.
  // on the latents of a fine-tuned VAE; the same network as the config's); empty: the seed's
  // initialisation. A resumed run ignores it.
  std::filesystem::path init;
  double max_minutes = 0;  // stop after the epoch in which this much time passed (0: none)
  int val_samples = 256;   // validation samples for the per-epoch loss (0: none)
};

struct FlowEpochReport {
  FlowStage stage = FlowStage::kPrior;
  int epoch = 0, epochs = 0;  // epoch: 1-based, the one just finished
  int64_t step = 0;
  float lr = 0;
  double seconds = 0;
  double loss = 0;              // mean over the epoch's steps
  double reaction = 0, context = 0;  // S-Flow's two paths
  double grad_norm = 0;
  double val_loss = -1;
};

struct FlowTrainCallbacks {
  std::function<void(const LatentSet& train)> on_data;  // after the latents are encoded
  std::function<void(int epoch, int64_t batch, int64_t batches, double loss)> on_step;
  std::function<void(const FlowEpochReport&)> on_epoch;
};

struct FlowTrainResult {
  int epochs_done = 0;
  bool complete = false;
  double val_loss = -1;
};

FlowTrainResult train_flow(const FlowTrainOptions& options,
                           const FlowTrainCallbacks& callbacks = {});

}  // namespace umf::flow
