// The flows' denoiser, forward and backward (flow_net.h).
#include "umf/generator/flow/flow_net.h"

#include <algorithm>
#include <cassert>
#include <cmath>

#include "umf/generator/flow/pyramid.h"
#include "umf/generator/nn/ops.h"
#include "umf/motion/error.h"

namespace umf::flow {
namespace {

constexpr float kTimeScale = 1000;  // flow time [0, 1] -> diffusion-style step indices

size_t rows(int B, int T) { return static_cast<size_t>(B) * T; }

}  // namespace

int latent_grid_side(int tokens) {
  const int side = static_cast<int>(std::lround(std::sqrt(static_cast<double>(tokens))));
  return side * side == tokens ? side : -1;
}

int condition_tokens(const FlowNet& net) { return net.kind == FlowKind::kPrior ? 3 : 2; }

FlowNet add_flow_net(nn::ParamStore& store, const std::string& prefix, const FlowNetDims& dims,
                     FlowKind kind, const nn::SkipEncoder* shared_backbone) {
  const int C = dims.transformer.C, P = dims.latent_tokens;
  if (latent_grid_side(P) < 0)
    fail(prefix, std::to_string(P) + " latent tokens do not form a square grid");
  if (shared_backbone) {
    const nn::TransformerDims& t = shared_backbone->dims;
    const int layers = 2 * static_cast<int>(shared_backbone->input_blocks.size()) + 1;
    if (t.C != dims.transformer.C || t.H != dims.transformer.H || t.FF != dims.transformer.FF ||
        layers != dims.layers)
      fail(prefix, "the shared backbone has other sizes than this net");
  }
  FlowNet n;
  n.dims = dims;
  n.kind = kind;
  if (dims.context_input && kind == FlowKind::kPrior)
    fail(prefix, "only S-Flow takes the context as an input");
  n.channels = kind == FlowKind::kPrior ? dims.latent_dim : 2 * dims.latent_dim;
  n.input_channels = n.channels + (dims.context_input ? dims.latent_dim : 0);
  const int K = n.channels, Ki = n.input_channels, Q = condition_tokens(n);
  n.time_in = nn::add_linear(store, prefix + ".time_in", C, C);
  n.time_out = nn::add_linear(store, prefix + ".time_out", C, C);
  n.text_proj = nn::add_linear(store, prefix + ".text_proj", dims.text_width, C);
  if (kind == FlowKind::kPrior)
    n.dataset_embedding =
        store.add(prefix + ".dataset_embedding", {2, C}, nn::Init::normal(1.f), false);
  n.latent_in = nn::add_linear(store, prefix + ".latent_in", Ki, C);
  n.grid_pos = store.add(prefix + ".grid_pos", {P, C}, nn::Init::normal(0.02f), false);
  n.cond_pos = store.add(prefix + ".cond_pos", {Q, C}, nn::Init::normal(0.02f), false);
  n.backbone = shared_backbone
                   ? *shared_backbone
                   : nn::add_skip_encoder(store, prefix + ".backbone", dims.transformer, dims.layers);
  n.latent_out = nn::add_linear(store, prefix + ".latent_out", C, K);
  return n;
}

void flow_net_forward(FlowActs& a, const float* x, const float* t, const float* text,
                      const int* dataset, int B, int side, const nn::ParamStore& store,
                      const FlowNet& net, nn::RunMode mode, nn::FlopCounter* flops) {
  const FlowNetDims& d = net.dims;
  const int C = d.transformer.C, K = net.channels, Ki = net.input_channels, E = d.text_width;
  const int Q = condition_tokens(net);
  const int full_side = latent_grid_side(d.latent_tokens);
  assert(side >= 1 && full_side % side == 0);
  assert((net.kind == FlowKind::kPrior) == (dataset != nullptr));
  const int Pk = side * side, S = Q + Pk;
  a.B = B;
  a.side = side;
  a.Pk = Pk;
  a.Q = Q;

  // time token: Linear_t2(SiLU(Linear_t1(sinusoid(1000 t))))
  std::vector<float> t_scaled(B);
  for (int b = 0; b < B; ++b) t_scaled[b] = kTimeScale * t[b];
  a.t_sin.resize(rows(B, C));
  nn::timestep_embedding_forward(a.t_sin.data(), t_scaled.data(), B, C);
  a.t_hidden.resize(rows(B, C));
  nn::linear_apply(a.t_hidden.data(), a.t_sin.data(), store, net.time_in, B, flops);
  a.t_act.resize(rows(B, C));
  nn::silu_forward(a.t_act.data(), a.t_hidden.data(), B * C);
  std::vector<float> time_token(rows(B, C)), text_token(rows(B, C));
  nn::linear_apply(time_token.data(), a.t_act.data(), store, net.time_out, B, flops);

  // text and dataset tokens
  a.text_in.assign(text, text + rows(B, E));
  nn::linear_apply(text_token.data(), text, store, net.text_proj, B, flops);
  a.dataset.clear();
  if (dataset) a.dataset.assign(dataset, dataset + B);
  a.cond.resize(rows(B, Q) * C);
  for (int b = 0; b < B; ++b) {
    float* row = &a.cond[rows(b, Q) * C];
    std::copy_n(&time_token[rows(b, 1) * C], C, row);
    std::copy_n(&text_token[rows(b, 1) * C], C, row + C);
    if (!dataset) continue;
    assert(dataset[b] == 0 || dataset[b] == 1);
    std::copy_n(store.value(net.dataset_embedding) + static_cast<size_t>(dataset[b]) * C, C,
                row + 2 * C);
  }
  nn::pos_embedding_forward(a.cond.data(), a.cond.data(), store.value(net.cond_pos), B, Q, C);

  // latent tokens: Linear_in(x) + the grid embedding pooled to this stage's side
  a.x_in.assign(x, x + rows(B, Pk) * Ki);
  a.lat.resize(rows(B, Pk) * C);
  nn::linear_apply(a.lat.data(), x, store, net.latent_in, B * Pk, flops);
  const float* grid_pos = store.value(net.grid_pos);
  a.grid_pos_k =
      grid_down_to({grid_pos, grid_pos + rows(full_side, full_side) * C}, full_side, side, C);
  nn::pos_embedding_forward(a.lat.data(), a.lat.data(), a.grid_pos_k.data(), B, Pk, C);

  // backbone over [cond; lat]
  a.seq.resize(rows(B, S) * C);
  nn::concat_tokens_forward(a.seq.data(), a.cond.data(), a.lat.data(), B, Q, Pk, C);
  a.lengths.assign(B, S);
  nn::skip_encoder_forward(a.backbone, a.seq.data(), a.lengths.data(), store, net.backbone, B, S,
                           mode, flops);
  a.lat_out.resize(rows(B, Pk) * C);
  std::vector<float> cond_out(rows(B, Q) * C);
  nn::split_tokens_forward(cond_out.data(), a.lat_out.data(), a.backbone.out.data(), B,
                           Q, Pk, C);
  a.v.resize(rows(B, Pk) * K);
  nn::linear_apply(a.v.data(), a.lat_out.data(), store, net.latent_out, B * Pk, flops);
}

void flow_net_backward(float* dtext, float* dx, nn::ParamStore& store, FlowScratch& s,
                       const float* dv, const FlowActs& a, const FlowNet& net) {
  const FlowNetDims& d = net.dims;
  const int B = a.B, Pk = a.Pk, C = d.transformer.C, Q = a.Q, S = Q + Pk;
  const int full_side = latent_grid_side(d.latent_tokens);

  // v = Linear_out(h[:, Q:])
  s.dlat_out.assign(rows(B, Pk) * C, 0.f);
  nn::linear_apply_backward(s.dlat_out.data(), store, net.latent_out, dv, a.lat_out.data(),
                            B * Pk);
  s.dh.assign(rows(B, S) * C, 0.f);
  nn::split_tokens_backward(s.dh.data(), nullptr, s.dlat_out.data(), B, Q, Pk, C);
  s.dseq.assign(rows(B, S) * C, 0.f);
  nn::skip_encoder_backward(s.dseq.data(), store, s.transformer, s.dh.data(), a.backbone,
                            a.seq.data(), a.lengths.data(), net.backbone, B, S);
  s.dcond.assign(rows(B, Q) * C, 0.f);
  s.dlat.assign(rows(B, Pk) * C, 0.f);
  nn::concat_tokens_backward(s.dcond.data(), s.dlat.data(), s.dseq.data(), B, Q, Pk, C);

  // lat = Linear_in(x) + Down^m(grid_pos): the pooled embedding's gradient back to full side
  s.dgrid.assign(rows(a.side, a.side) * C, 0.f);
  nn::pos_embedding_backward(nullptr, s.dgrid.data(), s.dlat.data(), B, Pk, C);
  for (int side = a.side; side < full_side; side *= 2) {
    std::vector<float> finer(rows(2 * side, 2 * side) * C, 0.f);
    nn::avg_pool2x2_backward(finer.data(), s.dgrid.data(), 1, 2 * side, C);
    s.dgrid = std::move(finer);
  }
  float* dgrid_pos = store.grad(net.grid_pos);
  for (size_t i = 0; i < s.dgrid.size(); ++i) dgrid_pos[i] += s.dgrid[i];
  nn::linear_apply_backward(dx, store, net.latent_in, s.dlat.data(), a.x_in.data(), B * Pk);

  // cond = [time; text (; dataset)] + cond_pos
  nn::pos_embedding_backward(nullptr, store.grad(net.cond_pos), s.dcond.data(), B, Q, C);
  s.dtime.resize(rows(B, C));
  std::vector<float> dtext_token(rows(B, C));
  for (int b = 0; b < B; ++b) {
    const float* row = &s.dcond[rows(b, Q) * C];
    std::copy_n(row, C, &s.dtime[rows(b, 1) * C]);
    std::copy_n(row + C, C, &dtext_token[rows(b, 1) * C]);
    if (a.dataset.empty()) continue;
    float* dtable = store.grad(net.dataset_embedding) + static_cast<size_t>(a.dataset[b]) * C;
    for (int c = 0; c < C; ++c) dtable[c] += row[2 * C + c];
  }
  nn::linear_apply_backward(dtext, store, net.text_proj, dtext_token.data(), a.text_in.data(), B);

  // time = Linear_t2(SiLU(Linear_t1(sin))): flow time itself needs no gradient
  s.dt_act.assign(rows(B, C), 0.f);
  nn::linear_apply_backward(s.dt_act.data(), store, net.time_out, s.dtime.data(), a.t_act.data(),
                            B);
  s.dt_hidden.assign(rows(B, C), 0.f);
  nn::silu_backward(s.dt_hidden.data(), s.dt_act.data(), a.t_hidden.data(), B * C);
  nn::linear_apply_backward(nullptr, store, net.time_in, s.dt_hidden.data(), a.t_sin.data(), B);
}

}  // namespace umf::flow
