// Shared fixtures of the flow tests: seeded random buffers and a tiny P-Flow + S-Flow + Context
// Adapter model with random weights.
#pragma once

#include <vector>

#include "umf/generator/flow/context_adapter.h"
#include "umf/generator/flow/flow_net.h"
#include "umf/generator/flow/pyramid.h"
#include "umf/generator/nn/rng.h"

namespace umf::test {

using flow::ContextAdapter;
using flow::ContextAdapterDims;
using flow::FlowKind;
using flow::FlowNet;
using flow::FlowNetDims;
using flow::PyramidSchedule;

inline std::vector<float> randoms(size_t n, uint64_t seed) {
  nn::Rng rng(seed);
  return nn::normals(n, rng);
}

// Width 16, 2 heads, ff 32, 3 layers, no dropout; P = 16 tokens of R dims, text width E.
inline FlowNetDims tiny_flow_dims(int R = 4, int E = 8) {
  FlowNetDims d;
  d.transformer = {16, 2, 32, 0.f};
  d.layers = 3;
  d.latent_tokens = 16;
  d.latent_dim = R;
  d.text_width = E;
  return d;
}

struct TinyFlowModel {
  nn::ParamStore store;
  FlowNet prior, response;
  ContextAdapter adapter;
  PyramidSchedule schedule = flow::pyramid_schedule(4, 2);
  // adapter_layers 0: no Context Adapter (the ablation); shared_backbone: S-Flow runs on
  // P-Flow's backbone (the other ablation)
  // context_input: S-Flow takes the context as a third input half
  explicit TinyFlowModel(bool with_grads, int R = 4, int E = 8, int adapter_layers = 2,
                         bool shared_backbone = false, bool context_input = false) {
    const FlowNetDims d = tiny_flow_dims(R, E);
    prior = flow::add_flow_net(store, "pflow", d, FlowKind::kPrior);
    FlowNetDims r = d;
    r.context_input = context_input;
    response = flow::add_flow_net(store, "sflow", r, FlowKind::kResponse,
                                  shared_backbone ? &prior.backbone : nullptr);
    ContextAdapterDims a;
    a.transformer = d.transformer;
    a.latent_tokens = d.latent_tokens;
    a.latent_dim = R;
    a.layers = adapter_layers;
    adapter = flow::add_context_adapter(store, "sflow.context", a);
    store.allocate(with_grads);
    nn::Rng rng(3);
    store.initialise(rng);
  }
};

}  // namespace umf::test
