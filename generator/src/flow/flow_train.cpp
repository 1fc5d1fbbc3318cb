// The flows' training losses and gradients (flow_train.h).
#include "umf/generator/flow/flow_train.h"

#include <algorithm>
#include <cassert>

#include "umf/generator/flow/sflow_paths.h"

namespace umf::flow {
namespace {

size_t rows(int B, int T) { return static_cast<size_t>(B) * T; }

}  // namespace

double prior_loss_and_grad(nn::ParamStore& store, const FlowNet& net,
                           const PyramidSchedule& schedule, const float* z, const float* text,
                           const int* dataset, int B, nn::Rng& rng, std::vector<float>& dtext,
                           nn::RunMode mode) {
  const int P = net.dims.latent_tokens, R = net.dims.latent_dim, E = net.dims.text_width;
  const int K = schedule.stages();
  // every sample's draws first, in sample order: the batch's randomness does not depend on how
  // the stages group
  std::vector<StageExample> examples(B);
  std::vector<int> stage(B);
  size_t elements = 0;
  for (int b = 0; b < B; ++b) {
    stage[b] = static_cast<int>(rng.below(static_cast<uint64_t>(K)));
    const double t_prime = rng.uniform();
    const int side = schedule.side(stage[b]);
    const std::vector<float> noise = nn::normals(rows(side * side, R), rng);
    const std::vector<float> clean(z + rows(b, P) * R, z + rows(b + 1, P) * R);
    examples[b] = pyramid_example(clean, noise, schedule, R, stage[b], t_prime);
    elements += examples[b].x.size();
  }

  dtext.assign(rows(B, E), 0.f);
  double loss = 0;
  FlowActs acts;
  FlowScratch scratch;
  for (int k = 0; k < K; ++k) {
    std::vector<int> members;
    for (int b = 0; b < B; ++b)
      if (stage[b] == k) members.push_back(b);
    if (members.empty()) continue;
    const int n = static_cast<int>(members.size()), side = schedule.side(k);
    std::vector<float> x, t, texts, target;
    std::vector<int> datasets;
    for (int b : members) {
      x.insert(x.end(), examples[b].x.begin(), examples[b].x.end());
      target.insert(target.end(), examples[b].target.begin(), examples[b].target.end());
      t.push_back(static_cast<float>(examples[b].t));
      texts.insert(texts.end(), text + rows(b, E), text + rows(b + 1, E));
      datasets.push_back(dataset[b]);
    }
    flow_net_forward(acts, x.data(), t.data(), texts.data(), datasets.data(), n, side, store, net,
                     mode);
    std::vector<float> dv(acts.v.size());
    for (size_t i = 0; i < dv.size(); ++i) {
      const double e = acts.v[i] - target[i];
      loss += e * e / static_cast<double>(elements);
      dv[i] = static_cast<float>(2 * e / static_cast<double>(elements));
    }
    std::vector<float> dtexts(rows(n, E), 0.f);
    flow_net_backward(dtexts.data(), nullptr, store, scratch, dv.data(), acts, net);
    for (int i = 0; i < n; ++i)
      std::copy_n(&dtexts[rows(i, E)], E, &dtext[rows(members[i], E)]);
  }
  return loss;
}

ResponseLoss response_loss_and_grad(nn::ParamStore& store, const FlowNet& net,
                                    const ContextAdapter& adapter, const float* W,
                                    const float* previous, const int* persons, int B, int M,
                                    const float* text, const ResponsePathOptions& paths,
                                    nn::Rng& rng, std::vector<float>& dtext, nn::RunMode mode) {
  const int P = net.dims.latent_tokens, R = net.dims.latent_dim, E = net.dims.text_width;
  const int side = latent_grid_side(P);
  const size_t per = rows(P, R), n = rows(B, P) * R;

  ContextAdapterActs context;
  context_adapter_forward(context, previous, persons, B, M, store, adapter, mode);

  const bool context_input = net.dims.context_input;
  std::vector<float> input, target_r, target_a, t(B);
  for (int b = 0; b < B; ++b) {
    t[b] = sflow_time(rng, paths.time_exponent);
    const std::vector<float> eps = nn::normals(per, rng);
    const std::vector<float> w(W + b * per, W + (b + 1) * per);
    const std::vector<float> c(&context.context[b * per], &context.context[(b + 1) * per]);
    const SFlowExample ex =
        sflow_example(w, c, reaction_start(c, paths.start_noise, rng), eps, P, R, t[b]);
    const std::vector<float> in = context_input ? with_context(ex.input, c, P, R) : ex.input;
    input.insert(input.end(), in.begin(), in.end());
    target_r.insert(target_r.end(), ex.target_r.begin(), ex.target_r.end());
    target_a.insert(target_a.end(), ex.target_a.begin(), ex.target_a.end());
  }

  FlowActs acts;
  flow_net_forward(acts, input.data(), t.data(), text, nullptr, B, side, store, net, mode);
  const int N = B * P;  // token rows
  const auto [v_r, v_a] = split_channels(acts.v, N, R);

  ResponseLoss loss;
  std::vector<float> dv_r(n), dv_a(n);
  for (size_t i = 0; i < n; ++i) {
    const double ea = v_a[i] - target_a[i], er = v_r[i] - target_r[i];
    loss.reaction += ea * ea / static_cast<double>(n);
    loss.context += er * er / static_cast<double>(n);
    dv_a[i] = static_cast<float>(2 * ea / static_cast<double>(n));
    dv_r[i] = static_cast<float>(paths.lambda_recon * 2 * er / static_cast<double>(n));
  }
  loss.total = loss.reaction + paths.lambda_recon * loss.context;

  const std::vector<float> dv = concat_channels(dv_r, dv_a, N, R);
  dtext.assign(rows(B, E), 0.f);
  std::vector<float> dinput(input.size(), 0.f);
  FlowScratch scratch;
  flow_net_backward(dtext.data(), dinput.data(), store, scratch, dv.data(), acts, net);

  // C enters x_r = t C + (1 - t) eps, x_a = t W + (1 - t) S, target_a = W - S, target_r = C - eps
  // through S = C + sigma eps_a (dS/dC = I), and with context_input the input's third half
  std::vector<float> dcontext(n, 0.f);
  if (context_input) {
    ChannelHalves parts = split_context(dinput, N, R);
    dinput = std::move(parts.first);
    dcontext = std::move(parts.second);
  }
  const auto [dx_r, dx_a] = split_channels(dinput, N, R);
  for (int b = 0; b < B; ++b)
    for (size_t i = b * per; i < (b + 1) * per; ++i)
      dcontext[i] += t[b] * dx_r[i] + (1 - t[b]) * dx_a[i] + dv_a[i] - dv_r[i];
  ContextAdapterScratch adapter_scratch;
  context_adapter_backward(store, adapter_scratch, dcontext.data(), context, adapter);
  return loss;
}

}  // namespace umf::flow
