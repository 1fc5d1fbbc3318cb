// A trained UMF model folder (vae.safetensors + flows.safetensors) with its word vectors, as
// `umf generate` and `umf serve` load it.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "umf/generator/flow/flow_model.h"
#include "umf/generator/generate.h"
#include "umf/generator/text/vocab.h"
#include "umf/generator/vae/vae_model.h"

namespace umf::cli {

inline constexpr const char* kVaeFile = "vae.safetensors";
inline constexpr const char* kFlowsFile = "flows.safetensors";

struct LoadedModel {
  LoadedModel() = default;
  LoadedModel(const LoadedModel&) = delete;  // the generator refers to the members
  LoadedModel& operator=(const LoadedModel&) = delete;

  std::filesystem::path dir;
  vae::VaeModel vae;
  flow::FlowModel flows;
  text::Vocab vocab;
  std::optional<gen::Generator> generator;  // over vae, flows and vocab, paired when loaded
};

// The bundled model folder (models/umf-small); throws Error when it is not there.
std::filesystem::path bundled_model_dir();

// dir "" = the bundled one; vocab "" = the bundled word vectors. Throws Error naming the file,
// or when the flows do not belong to the VAE.
std::unique_ptr<const LoadedModel> load_model(const std::filesystem::path& dir,
                                              const std::string& vocab);

// Generates and stamps the scene's provenance (model, source, meta.json "generate").
Scene generate_with(const LoadedModel& model, const gen::GenerateOptions& options,
                    gen::GenerateStats* stats = nullptr);

}  // namespace umf::cli
