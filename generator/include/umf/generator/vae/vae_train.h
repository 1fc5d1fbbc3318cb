// Training the VAE (`umf train vae`): data, batches, the step, evaluation and the resumable loop.
//
// Data: every person of every clip of a split as one sequence of 262-dim features at the
// config's fps (later persons in the first person's canonical frame, as the flows will see
// them), and the same clips mirrored (left / right swapped) for augmentation.
//
// An epoch visits every training sequence once in a random order, in batches of
// config.train.batch; each sequence is used mirrored with probability 1/2 and cropped to a
// random window of at most crop_frames rows. A step: forward (dropout on, latent sampled), loss
// (vae_loss.h), backward, global gradient clipping, AdamW at the cosine-decayed learning rate.
//
// Determinism and resuming: epoch e's order, mirrors and crops come from an Rng seeded by
// (seed, e), step s's dropout and latent noise from one seeded by (seed, s); the run keeps its
// whole state (weights, AdamW moments, step, epoch) in out/checkpoint.safetensors after every
// epoch. A run resumed from it continues exactly as an uninterrupted run would (same weights to
// the bit for the same thread count), and the log keeps only the epochs the checkpoint holds.
//
// Files in `out`: vae.safetensors (the model after the last finished epoch, vae_model.h),
// checkpoint.safetensors, log.jsonl (one JSON object per epoch), config.json.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "umf/generator/nn/optim.h"
#include "umf/generator/vae/vae_model.h"
#include "umf/motion/features.h"

namespace umf::vae {

struct SequenceSet {
  std::vector<FeatureMatrix> sequences;  // one per person of every clip
  std::vector<FeatureMatrix> mirrored;   // the same, mirrored (same order)
  std::vector<std::string> ids;          // "<clip id>:<person>"
};

// Reads a split of a dataset (data/dataset.h layouts) at `fps`. Clips of fewer than 3 frames
// are skipped. Throws Error naming the folder or clip.
SequenceSet load_sequences(const std::filesystem::path& root, const std::string& split,
                           double fps, bool with_mirrored);

// A padded batch of normalised feature windows: x (B, T, 262), rows beyond lengths[b] zero.
struct VaeBatch {
  int B = 0, T = 0;
  std::vector<float> x;
  std::vector<int> lengths;
};

// Window [start, start + length) of each sequence (length >= 2), normalised.
VaeBatch make_batch(const std::vector<const FeatureMatrix*>& sequences,
                    const std::vector<int64_t>& starts, const std::vector<int>& lengths,
                    const FeatureStats& stats);

// One optimiser step on a batch, returning its loss before the update.
class VaeTrainer {
 public:
  explicit VaeTrainer(VaeModel& model);
  VaeLossTerms step(const VaeBatch& batch, float lr, nn::Rng& rng);
  nn::AdamW& optimiser() { return adamw_; }
  double last_grad_norm() const { return grad_norm_; }

 private:
  VaeModel& model_;
  nn::AdamW adamw_;
  VaeActs acts_;
  VaeScratch scratch_;
  std::vector<float> dout_, dmu_, dlogvar_;
  double grad_norm_ = 0;
};

// Reconstruction error (deterministic encoding z = mu, no dropout) over whole sequences, cut
// into the windows the model is used on (vae_windows), in batches.
PositionError evaluate_vae(const VaeModel& model, const std::vector<FeatureMatrix>& sequences,
                           int batch = 16);

struct VaeTrainOptions {
  std::filesystem::path data;
  std::filesystem::path out;
  VaeConfig config;          // for a new run; a resumed run takes the checkpoint's (must match)
  bool resume = false;
  double max_minutes = 0;    // stop after the epoch in which this much time passed (0: none)
  int eval_sequences = 64;   // validation sequences for the per-epoch error (0: none)
};

struct VaeEpochReport {
  int epoch = 0;  // 1-based, the one just finished
  int epochs = 0;
  int64_t step = 0;
  float lr = 0;
  double seconds = 0;  // this epoch
  VaeLossTerms loss;   // means over its steps
  double val_mpjpe_mm = -1;
};

struct VaeTrainCallbacks {
  std::function<void(int epoch, int64_t batch, int64_t batches, double loss)> on_step;
  std::function<void(const VaeEpochReport&)> on_epoch;
};

struct VaeTrainResult {
  int epochs_done = 0;   // finished epochs in the checkpoint
  bool complete = false; // all config.train.epochs done
  double val_mpjpe_mm = -1;
};

VaeTrainResult train_vae(const VaeTrainOptions& options, const VaeTrainCallbacks& callbacks = {});

}  // namespace umf::vae
