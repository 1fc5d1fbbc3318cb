// The flows' hyper-parameters (JSON under models/configs/flows/, also stored in every flow
// checkpoint's metadata): P-Flow's and S-Flow's text heads and denoisers, S-Flow's Context
// Adapter, the pyramid, the training recipe and the default sampling budget
// (../shared/docs/UMF-method.md, sections 2-4). The latent's shape (P x R) is the VAE's.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "umf/generator/flow/solver.h"

namespace umf::flow {

// A transformer: width, odd layer count for SkipTransformers, heads, feed-forward width, dropout.
struct TransformerConfig {
  int width = 128;
  int layers = 5;
  int heads = 4;
  int ff = 256;
  float dropout = 0.1f;
  bool operator==(const TransformerConfig&) const = default;
};

struct TextHeadConfig {
  TransformerConfig transformer{128, 2, 4, 256, 0.1f};  // the head over the frozen word vectors
  int max_words = 32;
  bool operator==(const TextHeadConfig&) const = default;
};

struct FlowTrainConfig {
  int batch = 64;           // latents per step
  float lr = 1e-4f;         // AdamW, cosine decay to 0 over the run
  float weight_decay = 0.f;
  int epochs = 100;          // P-Flow's
  int response_epochs = 100; // S-Flow's (JSON: optional, default `epochs`)
  float grad_clip = 1.f;
  int warmup_steps = 100;
  float text_drop = 0.1f;   // classifier-free guidance: the text is replaced by "" this often
  float ema = 0.f;          // the model file keeps an EMA of the weights with this decay per
                            // step (0: the last step's weights; JSON: optional, default 0)
  uint64_t seed = 1;
  bool hold_short_clips = false;  // a clip shorter than a window, but at least half of one,
                                  // joins the latent set held at its last frame to fill it
                                  // (JSON: optional, default false)
  bool operator==(const FlowTrainConfig&) const = default;
};

struct SamplingDefaults {
  int prior_steps = 50;     // P-Flow steps over all stages
  int response_steps = 10;  // S-Flow steps per further person
  Solver solver = Solver::kEuler;
  float cfg = 3.f;          // guidance scale w
  bool operator==(const SamplingDefaults&) const = default;
};

enum class ResponseOrder { kRandom, kSpatial };
const char* response_order_name(ResponseOrder order);

struct FlowConfig {
  std::string name = "umf-small";
  int stages = 2;                // K pyramid stages over the latent token grid (1: no pyramid)
  TextHeadConfig prior_text, response_text;
  TransformerConfig prior, response;  // the P-Flow and S-Flow denoisers (SkipTransformers)
  bool shared_backbone = false;  // the ablation: S-Flow runs on P-Flow's backbone (equal sizes;
                                 // JSON: optional, default false); see flow_model.h
  TransformerConfig adapter{128, 2, 4, 256, 0.1f};  // the Context Adapter (a plain stack)
  bool context_adapter = true;   // false ("adapter": null): the context is the latents' mean
  float lambda_recon = 1.f;      // S-Flow's context-path weight (0: no context path)
  // sigma of the noise on S-Flow's reaction-path start, C + sigma eps_a (sflow_paths.h; JSON:
  // optional, default 0, the paper's noise-free start)
  float response_start_noise = 0.f;
  // the order S-Flow's training gives a window's persons (JSON: optional, "random" by default):
  // random, the paper's (every person a leader, the others shuffled); spatial (response_order.h:
  // leaders with nobody to their left or behind, the others nearest first)
  ResponseOrder response_order = ResponseOrder::kRandom;
  // S-Flow's training times t = u^k (sflow_paths.h, sflow_time; JSON: optional, default 1, the
  // paper's uniform t)
  float response_time_exponent = 1.f;
  // S-Flow sees the context C as a third input half, concat(x_r, x_a, C) (JSON: optional, default
  // false, the paper's concat(x_r, x_a)); a network change (sflow_paths.h, with_context)
  bool context_input = false;
  int max_people = 16;           // persons per scene the sampler is sized for (>= 2)
  FlowTrainConfig train;
  SamplingDefaults sampling;
  bool operator==(const FlowConfig&) const = default;
};

// S-Flow's path settings (response_start_noise, response_order, response_time_exponent) of `from`
// into `into`: how S-Flow is trained, which neither its network nor P-Flow's training fixes.
void copy_response_paths(FlowConfig& into, const FlowConfig& from);

// Throws umf::Error("<where>: ...") naming the key at fault.
FlowConfig flow_config_from_json(const nlohmann::json& json, const std::string& where);
nlohmann::json flow_config_json(const FlowConfig& config);
FlowConfig read_flow_config(const std::filesystem::path& path);
std::string flow_config_summary(const FlowConfig& config);

// Whether two configs build the same networks (the same weights fit both): everything but the
// name, the training settings, the sampling defaults and S-Flow's start noise.
bool same_flow_network(const FlowConfig& a, const FlowConfig& b);

}  // namespace umf::flow
