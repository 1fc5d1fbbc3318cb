// Encoding and decoding whole scenes with a trained VAE (`umf vae roundtrip`).
//
// Every person is resampled to the model's fps, turned into features in person 0's canonical
// frame (features.h), cut into windows of the length the model was trained on
// (config.train.crop_frames rows: its positional embeddings beyond that never saw data, and it
// never saw a window much shorter), overlapping by half (vae_blend_windows), each window encoded
// deterministically (z = mu) and decoded, overlapping rows averaged with weights that fall to
// the windows' edges (so no seam jumps); the decoded positions are turned back
// into the world frame and resampled to the input's fps and length. The error is the mean joint
// position error against the input, per person and over the scene, in millimetres.
//
// Motion unlike the training data (real motion capture against a procedural corpus) can have
// features many standard deviations from the training mean in dimensions the corpus barely
// varies; the encoder never saw such values and maps them far outside its latent distribution.
// So every normalised input feature is clamped to +-input_limit_std before encoding: the
// encoder sees the nearest motion within the training range instead.
#pragma once

#include <vector>

#include "umf/generator/vae/vae_model.h"
#include "umf/motion/motion.h"

namespace umf::vae {

struct RoundtripResult {
  Scene scene;                         // the input's texts and source, joints reconstructed
  std::vector<double> person_error_mm; // per person
  double error_mm = 0;                 // over all persons and frames
};

struct RoundtripOptions {
  float input_limit_std = 0;  // clamp of the normalised input features; 0: none
};

// Throws Error for a scene whose persons have fewer than 3 frames at the model's fps, or a
// negative or non-finite input limit.
RoundtripResult vae_roundtrip(const VaeModel& model, const Scene& scene,
                              const RoundtripOptions& options = {});

// The windows (first row, rows) a sequence of `rows` feature rows is cut into, one after the
// other, the last one shorter (feature statistics and the training's validation).
std::vector<std::pair<int64_t, int>> vae_windows(const VaeConfig& config, int64_t rows);

// The windows a sequence is reconstructed from: every one crop_frames rows long (or the whole
// sequence, if shorter), starting every crop_frames / 2 rows, the last one ending at the
// sequence's end; every row is covered by one to three windows.
std::vector<std::pair<int64_t, int>> vae_blend_windows(const VaeConfig& config, int64_t rows);

}  // namespace umf::vae
