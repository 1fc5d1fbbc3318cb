// Training the VAE (`umf train vae`): data, batches, the step, evaluation and the resumable loop.
//
// Data: every person of every clip of a split as one sequence of 262-dim features at the
// config's fps (later persons in the first person's canonical frame, as the flows will see
// them), and the same clips mirrored (left / right swapped) for augmentation.
//
// An epoch visits every training sequence once in a random order, in batches of
// config.train.batch; each sequence is used mirrored with probability 1/2 and cropped to a
// random window of at most crop_frames rows (and, with train.turn_probability, moved to a random
// place: placed_window_frame). A step: forward (dropout on, latent sampled), loss
// (vae_loss.h), backward, global gradient clipping, AdamW at the cosine-decayed learning rate.
//
// Determinism and resuming: epoch e's order, mirrors and crops come from an Rng seeded by
// (seed, e), step s's dropout and latent noise from one seeded by (seed, s); the run keeps its
// whole state (weights, AdamW moments, step, epoch) in out/checkpoint.safetensors after every
// epoch. A run resumed from it continues exactly as an uninterrupted run would (same weights to
// the bit for the same thread count), and the log keeps only the epochs the checkpoint holds.
//
// With train.ema > 0 the run also keeps an average of the weights (nn::Ema, its decay warmed
// up), which the per-epoch validation and vae.safetensors use; the checkpoint holds both.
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
  std::vector<size_t> leader;            // index of the same clip's person 0
  std::vector<std::string> ids;          // "<clip id>:<person>"
};

// Window frames. The features of a clip are in the canonical frame of its person 0 at frame 0;
// a window that starts later would carry that person's whole path so far as an offset of
// metres (the corpus spreads positions with a standard deviation of 2-3 m). Every window the
// VAE sees (training, evaluation, use) is therefore moved, rigidly, into the frame of person
// 0 at the window's first row: that pelvis at x = z = 0, facing +Z (features.h's rule: hips and
// shoulders). Positions and velocities turn and shift; local rotations, heights and contacts do
// not change. Later persons use their clip's person 0, so their placement relative to the first
// person survives, as the flows need it. A window that starts at row 0 of a clip is unchanged.
struct WindowFrame {
  float cos_yaw = 1, sin_yaw = 0;  // p' = R (p - o), R a yaw about +Y
  float origin_x = 0, origin_z = 0;
};
// The frame of `leader`'s pose at `row` (raw, unnormalised features).
WindowFrame window_frame(const FeatureMatrix& leader, int64_t row);
// The window frame `frame` followed by a move of the window (train.turn_probability): turned by
// `yaw` (radians, about +Y) about its pelvis at `first_row` (a raw feature row), that pelvis put
// at (x, z) (metres, in the window frame).
WindowFrame placed_window_frame(const WindowFrame& frame, const float* first_row, float yaw,
                                float x, float z);
// Raw feature rows (n, 262) into the window frame and back.
void to_window_frame(float* rows, int64_t n, const WindowFrame& frame);
void from_window_frame(float* rows, int64_t n, const WindowFrame& frame);

// Statistics over the windows the model is used on (vae_windows), each in its window frame.
FeatureStats window_feature_stats(const SequenceSet& set, const VaeConfig& config);

// Every person's features of a scene resampled to `fps`, all in person 0's canonical frame.
std::vector<FeatureMatrix> person_features(Scene scene, double fps);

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

// Window [start, start + length) of each sequence (length >= 1), moved into its window frame
// (frames: one per sequence, or nullptr to keep the rows as they are), normalised.
VaeBatch make_batch(const std::vector<const FeatureMatrix*>& sequences,
                    const std::vector<int64_t>& starts, const std::vector<int>& lengths,
                    const FeatureStats& stats, const std::vector<WindowFrame>* frames = nullptr);

// One optimiser step on a batch, returning its loss before the update.
class VaeTrainer {
 public:
  explicit VaeTrainer(VaeModel& model);
  // noise_scale: the latent noise's scale (train.noise_warmup_steps).
  VaeLossTerms step(const VaeBatch& batch, float lr, nn::Rng& rng, float noise_scale = 1.f);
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
// into the windows the model is used on (vae_windows), each in its window frame, in batches.
// max_sequences: the first that many sequences only (0: all).
PositionError evaluate_vae(const VaeModel& model, const SequenceSet& set, size_t max_sequences = 0,
                           int batch = 16);

struct VaeTrainOptions {
  std::filesystem::path data;
  std::filesystem::path out;
  VaeConfig config;          // for a new run; a resumed run takes the checkpoint's (must match)
  bool resume = false;
  // a new run starts from this trained VAE file's weights and feature statistics (fine-tuning;
  // its network must be the config's; the optimiser and the schedule start afresh); empty: from
  // the config's initialisation and the data's statistics. A resumed run ignores it.
  std::filesystem::path init;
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
  double grad_norm = 0;  // mean global gradient norm before clipping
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
