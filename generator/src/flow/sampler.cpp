// "1 + N" sampling with guided P-Flow and S-Flow passes (sampler.h).
#include "umf/generator/flow/sampler.h"

#include <algorithm>
#include <cassert>
#include <cmath>

#include "umf/generator/flow/sflow_paths.h"

namespace umf::flow {
namespace {

// The guided velocity of one network at state x (Pk, K) and time t: a batch of [text, null]
// (just [text] when w = 1).
struct GuidedField {
  const nn::ParamStore& store;
  const FlowNet& net;
  const std::vector<float>& text;
  const std::vector<float>& null_text;
  const int* dataset;  // one entry, or nullptr (S-Flow)
  const std::vector<float>* context;  // S-Flow's C appended to its state, or nullptr
  int side;
  float w;
  int* evaluations;
  nn::FlopCounter* flops;
  FlowActs acts;

  void operator()(const std::vector<float>& x, double t, std::vector<float>& v) {
    const int B = w == 1.f ? 1 : 2;
    const std::vector<float> input =
        context ? with_context(x, *context, net.dims.latent_tokens, net.dims.latent_dim) : x;
    std::vector<float> xs(input), ts(B, static_cast<float>(t)), texts(text);
    std::vector<int> datasets;
    if (B == 2) {
      xs.insert(xs.end(), input.begin(), input.end());
      texts.insert(texts.end(), null_text.begin(), null_text.end());
    }
    if (dataset) datasets.assign(B, *dataset);
    flow_net_forward(acts, xs.data(), ts.data(), texts.data(), dataset ? datasets.data() : nullptr,
                     B, side, store, net, {}, flops);
    ++*evaluations;
    const size_t n = x.size();
    if (B == 1) {
      v.assign(acts.v.begin(), acts.v.begin() + n);
      return;
    }
    const std::vector<float> cond(acts.v.begin(), acts.v.begin() + n);
    const std::vector<float> uncond(acts.v.begin() + n, acts.v.begin() + 2 * n);
    guided_velocity(cond, uncond, w, v);
  }
};

}  // namespace

std::vector<int> stage_steps(int total, int stages, double ratio) {
  assert(stages >= 1 && total >= stages && ratio >= 1);
  double weight_sum = 0;  // sum of ratio^(K-1-k)
  for (int k = 0; k < stages; ++k) weight_sum += std::pow(ratio, stages - 1 - k);
  std::vector<int> steps(stages);
  int given = 0;
  for (int k = stages - 1; k >= 1; --k) {  // the finer stages first, the rest to stage 0
    const double share = std::pow(ratio, stages - 1 - k) / weight_sum;
    steps[k] = std::max(1, static_cast<int>(std::lround(total * share)));
    given += steps[k];
  }
  steps[0] = std::max(1, total - given);
  return steps;
}

std::vector<float> sample_prior(const FlowNets& nets, const TextCondition& text, int dataset,
                                const SamplerBudget& budget, nn::Rng& rng, SamplerCounts* counts,
                                nn::FlopCounter* flops) {
  const PyramidSchedule& s = nets.schedule;
  const int R = nets.prior->dims.latent_dim, K = s.stages();
  SamplerCounts local;
  SamplerCounts& c = counts ? *counts : local;
  const std::vector<int> steps = stage_steps(budget.prior_steps, K, budget.stage_ratio);
  std::vector<float> x = nn::normals(static_cast<size_t>(s.side(0)) * s.side(0) * R, rng);
  for (int k = 0; k < K; ++k) {
    if (k > 0) x = pyramid_jump(x, s, R, k, rng);
    GuidedField field{
        *nets.prior_store, *nets.prior, text.prior,           text.prior_null, &dataset, nullptr,
        s.side(k),         budget.cfg,  &c.prior_evaluations, flops,           {}};
    // the network's velocity is d/dt' of the stage's path; it sees the global time t
    const double t0 = s.start[k], span = s.end[k] - s.start[k];
    x = integrate(std::move(x), 0.0, 1.0, steps[k], budget.solver,
                  [&](const std::vector<float>& state, double t_prime, std::vector<float>& v) {
                    field(state, t0 + t_prime * span, v);
                  });
  }
  return x;
}

std::vector<float> sample_response(const FlowNets& nets, const TextCondition& text,
                                   const std::vector<std::vector<float>>& previous,
                                   const SamplerBudget& budget, nn::Rng& rng,
                                   SamplerCounts* counts, nn::FlopCounter* flops) {
  assert(!previous.empty());
  const int P = nets.response->dims.latent_tokens, R = nets.response->dims.latent_dim;
  const int M = static_cast<int>(previous.size());
  SamplerCounts local;
  SamplerCounts& c = counts ? *counts : local;
  std::vector<float> z;
  for (const std::vector<float>& person : previous) z.insert(z.end(), person.begin(), person.end());
  ContextAdapterActs adapter;
  context_adapter_forward(adapter, z.data(), &M, 1, M, *nets.response_store, *nets.adapter, {}, flops);
  ++c.adapter_evaluations;
  const std::vector<float> eps = nn::normals(static_cast<size_t>(P) * R, rng);
  const std::vector<float> start = reaction_start(adapter.context, nets.response_start_noise, rng);
  GuidedField field{*nets.response_store,
                    *nets.response,
                    text.response,
                    text.response_null,
                    nullptr,
                    nets.response->dims.context_input ? &adapter.context : nullptr,
                    nets.schedule.full_side,
                    budget.response_cfg,
                    &c.response_evaluations,
                    flops,
                    {}};
  const std::vector<float> end = integrate(
      concat_channels(eps, start, P, R), 0.0, 1.0, budget.response_steps, budget.solver,
      [&](const std::vector<float>& x, double t, std::vector<float>& v) { field(x, t, v); });
  return split_channels(end, P, R).second;  // x_a: the response
}

std::vector<std::vector<float>> sample_people(const FlowNets& nets, const TextCondition& text,
                                              int people, const SamplerBudget& budget,
                                              nn::Rng& rng, SamplerCounts* counts,
                                              nn::FlopCounter* flops) {
  assert(people >= 1);
  std::vector<std::vector<float>> latents;
  latents.push_back(sample_prior(nets, text, people > 1 ? 1 : 0, budget, rng, counts, flops));
  while (static_cast<int>(latents.size()) < people)
    latents.push_back(sample_response(nets, text, latents, budget, rng, counts, flops));
  return latents;
}

}  // namespace umf::flow
