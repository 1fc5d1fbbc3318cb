// The trained flows of a UMF model: P-Flow (its text head and denoiser) and S-Flow (its text
// head, denoiser and Context Adapter), each in a store of its own so that one trains while the
// other stays frozen (but for the shared-backbone ablation: one store, response_store), and one
// file for both (whisper.cpp habit: hyper-parameters in the metadata, every tensor checked on
// load).
//
// File (safetensors): tensors "pflow.*" and "sflow.*" (flow_net.h, context_adapter.h,
// text_encoder.h names); metadata format = "umf.flows", version, config (flow_config.h), latent
// {tokens, dim}, word_dim (the frozen word vectors' size), trained (which flows have been
// trained: "none", "pflow", "pflow+sflow") and vae: the fingerprint of the VAE
// whose latent space the flows learned (vae_fingerprint), so a model cannot be paired with
// another VAE by mistake.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "umf/generator/flow/context_adapter.h"
#include "umf/generator/flow/flow_config.h"
#include "umf/generator/flow/flow_net.h"
#include "umf/generator/flow/pyramid.h"
#include "umf/generator/flow/sampler.h"
#include "umf/generator/nn/params.h"
#include "umf/generator/text/text_encoder.h"
#include "umf/generator/text/vocab.h"

namespace umf::flow {

inline constexpr const char* kFlowFormat = "umf.flows";

struct PriorStage {  // P-Flow
  nn::ParamStore store;
  text::TextEncoder text;
  FlowNet net;
};

struct ResponseStage {  // S-Flow
  nn::ParamStore store;
  text::TextEncoder text;
  FlowNet net;
  ContextAdapter adapter;
};

struct FlowModel {
  FlowConfig config;
  int latent_tokens = 16;  // P (the VAE's)
  int latent_dim = 32;     // R (the VAE's)
  int word_dim = 100;      // D of the frozen word vectors
  std::string vae_fingerprint;
  std::string trained = "none";  // which flows are trained: "none", "pflow", "pflow+sflow"
  PyramidSchedule schedule;
  PriorStage prior;
  ResponseStage response;
};

// New flows with seeded random weights (config.train.seed).
FlowModel make_flow_model(const FlowConfig& config, int latent_tokens, int latent_dim, int word_dim,
                          const std::string& vae_fingerprint, bool with_grads);

std::map<std::string, std::string> flow_metadata(const FlowModel& model);
void save_flow_model(const std::filesystem::path& path, const FlowModel& model);

// Throws umf::Error naming the file: not a flows file, a bad config, a missing or misshapen
// tensor, or (when given) a config other than `expected`.
FlowModel load_flow_model(const std::filesystem::path& path, const FlowConfig* expected = nullptr,
                          bool with_grads = false);
// The model described by a file's metadata, weights not loaded (for checkpoints).
FlowModel flow_model_of(const std::map<std::string, std::string>& metadata,
                        const std::string& where, bool with_grads);

// A short hex digest of a store's weights (FNV-1a over their bytes).
std::string weights_fingerprint(const nn::ParamStore& store);

// The store that holds S-Flow's tensors: its own, or with config.shared_backbone (the
// ablation) P-Flow's, where S-Flow's text head, input and output layers and Context Adapter sit
// beside P-Flow's and its net runs on P-Flow's backbone (no "sflow.backbone.*" tensors).
nn::ParamStore& response_store(FlowModel& model);
const nn::ParamStore& response_store(const FlowModel& model);

// The sampler's view of the model.
FlowNets flow_nets(const FlowModel& model);

// Both text heads on [prompt, ""]: the prompt's pooled vectors and the null condition.
TextCondition encode_condition(const FlowModel& model, const text::Vocab& vocab,
                               const std::string& prompt);

// The text encoder config of one head (its width is the denoiser's text input E).
text::TextEncoderConfig text_encoder_config(const TextHeadConfig& head, int word_dim);

}  // namespace umf::flow
