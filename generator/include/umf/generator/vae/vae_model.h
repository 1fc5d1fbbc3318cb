// A VAE ready to run: its config, the feature normalisation it was trained with and its weights,
// and the model file that holds all three.
//
// Model file (safetensors, F32): the weights under their names (vae.h), and metadata
//   "format": "umf.vae", "version": "1", "config": the config JSON, "stats": the feature
//   statistics JSON ({"mean": [262], "std": [262]}), plus whatever the writer adds (training
//   epoch, figures).
// Loading builds the model from the file's config and requires every weight with its shape
// (nothing missing, nothing extra); with an expected config, a file of another config is
// refused naming both.
#pragma once

#include <filesystem>
#include <map>
#include <string>

#include "umf/generator/nn/params.h"
#include "umf/generator/vae/vae.h"
#include "umf/generator/vae/vae_loss.h"

namespace umf::vae {

inline constexpr const char* kVaeFormat = "umf.vae";

struct VaeModel {
  VaeConfig config;
  FeatureStats stats;
  nn::ParamStore store;
  Vae vae;
};

// Registers and allocates the weights and initialises them from config.train.seed.
VaeModel make_vae_model(const VaeConfig& config, FeatureStats stats, bool with_grads);

// The metadata a model file (and a training checkpoint) carries.
std::map<std::string, std::string> vae_metadata(const VaeModel& model);

void save_vae_model(const std::filesystem::path& path, const VaeModel& model,
                    const std::map<std::string, std::string>& extra = {});

// Throws umf::Error naming the file: not a umf VAE, bad config or statistics, a missing or
// misshapen weight, a config other than `expected`.
VaeModel load_vae_model(const std::filesystem::path& path, const VaeConfig* expected = nullptr,
                        bool with_grads = false);

// The config and statistics stored in a file's metadata (shared by model files and checkpoints).
VaeConfig vae_config_of(const std::map<std::string, std::string>& metadata,
                        const std::string& where);
FeatureStats vae_stats_of(const std::map<std::string, std::string>& metadata,
                          const std::string& where);

// One line describing a config's sizes, for messages: "umf-small (width 128, 5 layers, 4 heads,
// ff 256, 16 x 32 latent, adapter)".
std::string vae_config_summary(const VaeConfig& config);

}  // namespace umf::vae
