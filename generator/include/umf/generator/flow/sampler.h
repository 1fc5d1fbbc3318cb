// UMF's "1 + N" sampling (../shared/docs/UMF-method.md, sections 3 and 4): one P-Flow pass for
// the first person's latent through the pyramid stages, then one S-Flow pass per further person
// conditioned on the Context Adapter's summary of everyone before it. Every velocity is
// classifier-free guided: v = v(null text) + w (v(text) - v(null text)), both in one batch of 2
// (w = 1 needs the conditional pass only), with P-Flow's and S-Flow's own scales w.
//
// Latents are (P, R) row-major, in the VAE's latent space; decoding them is the caller's.
#pragma once

#include <vector>

#include "umf/generator/flow/context_adapter.h"
#include "umf/generator/flow/flow_net.h"
#include "umf/generator/flow/pyramid.h"
#include "umf/generator/flow/solver.h"
#include "umf/generator/nn/rng.h"

namespace umf::flow {

struct SamplerBudget {
  int prior_steps = 50;     // P-Flow steps over all stages (most at low resolution)
  int response_steps = 10;  // S-Flow steps per further person
  Solver solver = Solver::kEuler;
  float cfg = 3.f;  // P-Flow's guidance scale w
  // S-Flow's guidance scale w: 1, the conditional velocity alone (guided as strongly as P-Flow,
  // the bundled model's embracing pair stays 0.4 m further apart: docs/BENCHMARKS.md, "S-Flow's
  // placement"); also half the S-Flow work (no null-text pass)
  float response_cfg = 1.f;
  // P-Flow steps of a stage over those of the next finer one (>= 1): 4 gives 40 + 10 of 50
  // (2, 33 + 17, made the same ten-prompt scores with 15 % more FLOPs: docs/BENCHMARKS.md)
  double stage_ratio = 4;
};

// The P-Flow steps of each stage: stage k weighs ratio^(K-1-k) (low resolution first and most;
// the paper: quality follows the total, not the split), at least one per stage. Sums to `total`
// (total >= stages, ratio >= 1).
std::vector<int> stage_steps(int total, int stages, double ratio);

// The networks, read-only (const model, mutable run state: acts live in the sampler).
struct FlowNets {
  const nn::ParamStore* prior_store = nullptr;     // P-Flow's tensors
  const nn::ParamStore* response_store = nullptr;  // S-Flow's and its adapter's
  const FlowNet* prior = nullptr;                  // P-Flow
  const FlowNet* response = nullptr;               // S-Flow
  const ContextAdapter* adapter = nullptr;         // S-Flow's
  PyramidSchedule schedule;
  float response_start_noise = 0.f;  // sigma: S-Flow's reaction path starts at C + sigma eps_a
};

// Pooled text vectors (E each) for both flows: the prompt's and the empty text's (the learned
// null condition), from P-Flow's and S-Flow's own text heads.
struct TextCondition {
  std::vector<float> prior, prior_null, response, response_null;
};

// Network evaluations made (each a batch of 1 or 2), for tests and benchmarks.
struct SamplerCounts {
  int prior_evaluations = 0, response_evaluations = 0, adapter_evaluations = 0;
};

// The first person's latent (P, R). dataset: 0 single-person data, 1 interaction data.
std::vector<float> sample_prior(const FlowNets& nets, const TextCondition& text, int dataset,
                                const SamplerBudget& budget, nn::Rng& rng,
                                SamplerCounts* counts = nullptr,
                                nn::FlopCounter* flops = nullptr);

// The next person's latent (P, R) given the latents of everyone before it (>= 1, each (P, R)).
std::vector<float> sample_response(const FlowNets& nets, const TextCondition& text,
                                   const std::vector<std::vector<float>>& previous,
                                   const SamplerBudget& budget, nn::Rng& rng,
                                   SamplerCounts* counts = nullptr,
                                   nn::FlopCounter* flops = nullptr);

// N >= 1 persons' latents: sample_prior, then N - 1 sample_response calls (interaction data's
// dataset token when N > 1).
std::vector<std::vector<float>> sample_people(const FlowNets& nets, const TextCondition& text,
                                              int people, const SamplerBudget& budget,
                                              nn::Rng& rng, SamplerCounts* counts = nullptr,
                                              nn::FlopCounter* flops = nullptr);

}  // namespace umf::flow
