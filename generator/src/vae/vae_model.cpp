// VAE model files (vae_model.h).
#include "umf/generator/vae/vae_model.h"

#include <cmath>

#include "umf/generator/json_reader.h"
#include "umf/generator/nn/safetensors.h"
#include "umf/motion/error.h"

namespace umf::vae {
namespace {

using nlohmann::json;

const std::string& meta_value(const std::map<std::string, std::string>& metadata,
                              const std::string& key, const std::string& where) {
  return metadata_entry(metadata, key, where, "umf VAE");
}

json meta_json(const std::map<std::string, std::string>& metadata, const std::string& key,
               const std::string& where) {
  return metadata_json_entry(metadata, key, where, "umf VAE");
}

}  // namespace

std::string vae_config_summary(const VaeConfig& c) {
  return c.name + " (width " + std::to_string(c.width) + ", " + std::to_string(c.layers) +
         " layers, " + std::to_string(c.heads) + " heads, ff " + std::to_string(c.ff) + ", " +
         std::to_string(c.latent_tokens) + " x " + std::to_string(c.latent_dim) + " latent" +
         (c.latent_adapter ? ", adapter)" : ", no adapter)");
}

// The Transformer's sinusoids, pe[t, 2i] = sin(t w_i), pe[t, 2i+1] = cos(t w_i), w_i =
// 10000^(-2i / C): the learned positional embeddings start from them, so that neighbouring
// frames start out similar (from N(0, 0.02^2) every frame's query is unrelated to the next).
// On the corpus the first epochs came out a few percent better; they are learned from there.
static void fill_sinusoids(float* table, int rows, int C) {
  for (int t = 0; t < rows; ++t)
    for (int i = 0; 2 * i < C; ++i) {
      const double w = std::pow(10000.0, -2.0 * i / C);
      table[t * C + 2 * i] = static_cast<float>(std::sin(t * w));
      if (2 * i + 1 < C) table[t * C + 2 * i + 1] = static_cast<float>(std::cos(t * w));
    }
}

VaeModel make_vae_model(const VaeConfig& config, FeatureStats stats, bool with_grads) {
  VaeModel m;
  m.config = config;
  m.stats = std::move(stats);
  m.vae = add_vae(m.store, config);
  m.store.allocate(with_grads);
  nn::Rng rng(config.train.seed);
  m.store.initialise(rng);
  const int C = config.width;
  fill_sinusoids(m.store.value(m.vae.pos_encoder), 2 * config.latent_tokens + config.max_frames,
                 C);
  fill_sinusoids(m.store.value(m.vae.pos_decoder), config.max_frames, C);
  return m;
}

std::map<std::string, std::string> vae_metadata(const VaeModel& model) {
  return {{"format", kVaeFormat},
          {"version", "1"},
          {"config", vae_config_json(model.config).dump()},
          {"stats", feature_stats_json(model.stats).dump()}};
}

void save_vae_model(const std::filesystem::path& path, const VaeModel& model,
                    const std::map<std::string, std::string>& extra) {
  std::map<std::string, std::string> metadata = vae_metadata(model);
  for (const auto& [key, value] : extra) metadata.emplace(key, value);
  nn::save_from(model.store, path, metadata);
}

VaeConfig vae_config_of(const std::map<std::string, std::string>& metadata,
                        const std::string& where) {
  if (meta_value(metadata, "format", where) != kVaeFormat)
    fail(where, "metadata format is '" + metadata.at("format") + "', expected umf.vae");
  return vae_config_from_json(meta_json(metadata, "config", where), where + ": config");
}

FeatureStats vae_stats_of(const std::map<std::string, std::string>& metadata,
                          const std::string& where) {
  return feature_stats_from_json(meta_json(metadata, "stats", where), where);
}

VaeModel load_vae_model(const std::filesystem::path& path, const VaeConfig* expected,
                        bool with_grads) {
  const std::string where = path.string();
  const nn::SafetensorsFile file = nn::safetensors_read(path);
  const VaeConfig config = vae_config_of(file.metadata, where);
  if (expected && !(config == *expected))
    fail(where, "holds the VAE " + vae_config_summary(config) + ", expected " +
                    vae_config_summary(*expected) +
                    (config.name == expected->name ? " (same name, other settings)" : ""));
  VaeModel m;
  m.config = config;
  m.stats = vae_stats_of(file.metadata, where);
  m.vae = add_vae(m.store, config);
  m.store.allocate(with_grads);
  nn::load_into(m.store, file);
  return m;
}

}  // namespace umf::vae
