// S-Flow's semi-noisy flow for one responder (../shared/docs/UMF-method.md, section 4): two paths
// share one time t and one network input, concat(x_r, x_a) on the channel axis, (P, 2R):
//   context path:   x_r = t C + (1 - t) eps,  target C - eps   (rebuild the context from noise)
//   reaction path:  x_a = t W + (1 - t) C,    target W - C     (the context is the flow's start)
// with W the responder's latent, C the context adapter's summary of the persons before it and
// eps ~ N(0, I), all (P, R). Sampling starts from concat(eps, C) at t = 0 and keeps the x_a half
// at t = 1.
//
// One option beyond the paper (FlowConfig::response_start_noise, sigma; 0 is the paper's
// noise-free reaction path): the reaction path starts from S = C + sigma eps_a, eps_a ~ N(0, I)
// drawn apart from eps, so x_a = t W + (1 - t) S with target W - S. Why: from the one point C
// the flow can only reach a spread of responders through eps, which training pairs with no
// particular W; in practice it learns the mean responder, and where the data put a responder
// either left or right of the leader (a line of people in a random order) the mean is on the
// leader (docs/BENCHMARKS.md, "S-Flow's placement").
#pragma once

#include <vector>

#include "umf/generator/nn/rng.h"

namespace umf::flow {

struct SFlowExample {
  std::vector<float> input;     // (P, 2R) concat(x_r, x_a)
  std::vector<float> target_r;  // (P, R) C - eps
  std::vector<float> target_a;  // (P, R) W - C
  double t = 0;
};
// The reaction path's start S = C + sigma eps_a: C itself for sigma 0 (no draw from rng, so a
// noise-free run draws exactly what it did before the option), else eps_a ~ N(0, I) from rng.
// Training and sampling both start here.
std::vector<float> reaction_start(const std::vector<float>& C, float sigma, nn::Rng& rng);

// The time of one training example, t = u^k with u ~ U(0, 1) (one draw from rng; k = 1: the
// paper's uniform t). Why k > 1 (FlowConfig::response_time_exponent): the sampler's first steps
// from the start C decide where a responder goes, and that is where the context matters; later on
// the path the responder is already in x_a. With uniform t few examples are near t = 0, and
// S-Flow learned the mean responder whatever the context (docs/BENCHMARKS.md, "S-Flow's
// context"); u^2 puts 22 % of them below t = 0.05 (uniform: 5 %).
double sflow_time(nn::Rng& rng, float exponent);

// start: the reaction path's start S (reaction_start).
SFlowExample sflow_example(const std::vector<float>& W, const std::vector<float>& C,
                           const std::vector<float>& start, const std::vector<float>& eps, int P,
                           int R, double t);

// concat(a, b) per token: (P, R) x 2 -> (P, 2R); and the two halves back.
std::vector<float> concat_channels(const std::vector<float>& a, const std::vector<float>& b, int P,
                                   int R);
struct ChannelHalves {
  std::vector<float> first, second;  // (P, R) each: x_r and x_a of an S-Flow state
};
ChannelHalves split_channels(const std::vector<float>& x, int P, int R);  // (P, 2R)

// An S-Flow that takes the context as an input (FlowConfig::context_input) sees
// concat(x_r, x_a, C), (P, 3R): the state (P, 2R) with C (P, R) appended per token; and the
// gradient of such an input split back into the state's (P, 2R) and the context's (P, R).
// Why: the reaction path's x_a = t W + (1 - t) C holds the responder only for a known C, and
// the paper's network sees C only through x_r = t C + (1 - t) eps; trained so, the Context
// Adapter's C came out the same whatever the persons before it (docs/BENCHMARKS.md, "S-Flow's
// context"), and every responder was the mean one.
std::vector<float> with_context(const std::vector<float>& x, const std::vector<float>& C, int P,
                                int R);
ChannelHalves split_context(const std::vector<float>& dx, int P, int R);  // (P, 3R)

}  // namespace umf::flow
