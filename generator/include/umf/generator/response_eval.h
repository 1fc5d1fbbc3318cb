// S-Flow checked against known data: every responder of every multi-person window of a corpus
// split (in the order S-Flow is trained on: the window's, or with FlowConfig::response_order
// spatial only its leaders' windows, the others in that order) sampled from the true persons
// before it (its own clip's caption, the sampler's S-Flow pass), decoded, and its placement
// compared with the data's. This isolates S-Flow from P-Flow:
// a generated scene's second person depends on a generated first one, here on a real one.
//
// Placement is judged by the pelvis: a responder's closest approach is the least horizontal
// distance, over the window's frames, from its pelvis to the pelvis of any person before it
// (metres). People in one spot are what a scene cannot have; a hug's 0.45 m or a side-by-side
// walk's 1 m is what the prompt asks for.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "umf/generator/flow/flow_data.h"
#include "umf/generator/flow/flow_model.h"
#include "umf/generator/flow/sampler.h"
#include "umf/generator/generate.h"
#include "umf/generator/text/vocab.h"
#include "umf/generator/vae/vae_model.h"

namespace umf::gen {

struct ResponseEvalOptions {
  std::vector<uint64_t> seeds = {1};  // one sample of every responder per seed
  flow::SamplerBudget budget;         // S-Flow's steps, solver and guidance (response_cfg)
  int max_responders = 3;             // responders 1..this of each window (the larger groups')
  // only the windows of clips with a caption containing this (e.g. "side by side"), sampled
  // with that caption; empty: every multi-person window, with its clip's first caption
  std::string caption_contains;
};

struct ResponseEvalFigures {
  int windows = 0;     // multi-person windows used
  int responders = 0;  // samples: responders x seeds
  // means over the samples: the closest approach in the data and in the sampled responder,
  // |sampled - data|, and the fractions closer than kOverlapPelvis_m
  double closest_data_m = 0, closest_model_m = 0, closest_error_m = 0;
  double overlap_data = 0, overlap_model = 0;
  double latent_rmse = 0;  // RMS over samples and elements of (sampled - true latent)
  // the true responders' own spread: the RMS over elements of each element's standard
  // deviation over the samples (a responder drawn at random from them is sqrt(2) this far off)
  double latent_spread = 0;
};

// Throws umf::Error when the set has no window of two or more persons (with the caption asked
// for), or when the flows have no trained S-Flow.
ResponseEvalFigures evaluate_responses(const vae::VaeModel& vae, const flow::FlowModel& flows,
                                       const text::Vocab& vocab, const flow::LatentSet& set,
                                       const ResponseEvalOptions& options);

}  // namespace umf::gen
