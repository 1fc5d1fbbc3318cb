// The flows' denoiser: one network shape for P-Flow (the first person's latent at one pyramid
// stage) and for S-Flow (a responder's concat(x_r, x_a)), with separate weights
// (../shared/docs/UMF-method.md, sections 3 and 4).
//
// Dimensions: B = batch, C = width, K = channels per latent token (P-Flow: R; S-Flow: 2R),
// Ki = input channels (K; an S-Flow with the context as an input: 3R, concat(x_r, x_a, C)),
// P = latent tokens at full resolution (side^2), Pk = tokens at the stage's resolution
// (side_k^2; S-Flow always runs at full resolution), E = the text encoder's width,
// Q = condition tokens (P-Flow 3: time, text, dataset; S-Flow 2: time, text), S = Q + Pk.
//
//   time    = Linear_t2(SiLU(Linear_t1(sinusoid(1000 t))))    (B, C)  t in [0, 1] is flow time,
//                                                               scaled as diffusion step indices
//   text    = Linear_text(pooled text)                        (B, C)  E -> C
//   dataset = dataset_embedding[d_b]                          (B, C)  P-Flow only: 0 single-person
//                                                               data, 1 interaction data
//   lat     = Linear_in(x) + Down^m(grid_pos)                 (B, Pk, C)  x: (B, Pk, Ki); the
//                                                               learned (P, C) grid embedding
//                                                               pooled to side_k
//   seq     = [time; text; (dataset;) lat] + cond_pos         (B, S, C)  cond_pos: (Q, C) on the
//                                                               condition tokens
//   h       = SkipEncoder(seq)                                (B, S, C)  final LN inside
//   v       = Linear_out(h[:, Q:])                            (B, Pk, K)
//
// Parameter names under the prefix ("pflow." / "sflow."): time_in, time_out, text_proj,
// dataset_embedding (2, C; P-Flow), latent_in, grid_pos (P, C), cond_pos (Q, C), backbone.*,
// latent_out.
#pragma once

#include <string>
#include <vector>

#include "umf/generator/nn/params.h"
#include "umf/generator/nn/transformer.h"

namespace umf::flow {

struct FlowNetDims {
  nn::TransformerDims transformer{128, 4, 256, 0.1f};  // C, heads, ff, dropout
  int layers = 5;                                      // odd (SkipTransformer)
  int latent_tokens = 16;                              // P, a square
  int latent_dim = 32;                                 // R
  int text_width = 256;                                // E
  bool context_input = false;  // S-Flow only: the context C is a third input half (Ki = 3R)
};

enum class FlowKind { kPrior, kResponse };  // P-Flow, S-Flow

struct FlowNet {
  FlowNetDims dims;
  FlowKind kind = FlowKind::kPrior;
  int channels = 0;        // K, the velocity's channels
  int input_channels = 0;  // Ki
  nn::LinearParams time_in, time_out, text_proj, latent_in, latent_out;
  int dataset_embedding = -1;  // (2, C); -1 for S-Flow
  int grid_pos = -1;           // (P, C)
  int cond_pos = -1;           // (Q, C)
  nn::SkipEncoder backbone;
};

// Registers the denoiser's tensors under `prefix` (before store.allocate()). With
// shared_backbone (another net's, registered in the same store with the same transformer dims
// and layers) the net registers no backbone of its own and runs on that one: its backward adds
// into the shared tensors' gradients. Throws umf::Error when P is not a square or the shared
// backbone has other sizes.
FlowNet add_flow_net(nn::ParamStore& store, const std::string& prefix, const FlowNetDims& dims,
                     FlowKind kind, const nn::SkipEncoder* shared_backbone = nullptr);
int condition_tokens(const FlowNet& net);  // Q
int latent_grid_side(int tokens);            // sqrt(tokens), or -1 when not a square

struct FlowActs {
  int B = 0, side = 0, Pk = 0, Q = 0;
  std::vector<float> t_sin;               // (B, C)
  std::vector<float> t_hidden, t_act;     // (B, C) Linear_t1, SiLU
  std::vector<float> cond;                // (B, Q, C) time, text (, dataset) tokens
  std::vector<float> text_in;             // (B, E) the pooled text, kept for the backward
  std::vector<float> x_in;                // (B, Pk, K) the input, kept for the backward
  std::vector<float> lat;                 // (B, Pk, C)
  std::vector<float> grid_pos_k;          // (Pk, C)
  std::vector<int> dataset;               // (B)
  std::vector<int> lengths;               // (B) S
  std::vector<float> seq;                 // (B, S, C)
  nn::SkipEncoderActs backbone;
  std::vector<float> lat_out;             // (B, Pk, C)
  std::vector<float> v;                   // (B, Pk, K)
};

struct FlowScratch {
  nn::TransformerScratch transformer;
  std::vector<float> dlat_out, dh, dseq, dcond, dlat, dgrid, dt_act, dt_hidden, dtime;
};

// x: (B, side^2, Ki) the flow's state (with an S-Flow's context appended when it takes it) at a
// grid of side `side` (P-Flow: a power-of-two divisor of the full side; S-Flow: the full side), t:
// (B) flow times, text: (B, E) pooled text vectors, dataset: (B) 0 or 1 for P-Flow, nullptr for
// S-Flow. Velocity in acts.v.
void flow_net_forward(FlowActs& acts, const float* x, const float* t, const float* text,
                   const int* dataset, int B, int side, const nn::ParamStore& store,
                      const FlowNet& net, nn::RunMode mode, nn::FlopCounter* flops = nullptr);

// dv: (B, Pk, K). Parameter gradients are added into the store; dtext (B, E) and dx (B, Pk, Ki),
// when not null, receive (add) the gradients w.r.t. the pooled text (for the text head's
// backward) and the input state (for S-Flow's Context Adapter, whose output is part of it).
void flow_net_backward(float* dtext, float* dx, nn::ParamStore& store, FlowScratch& scratch,
                       const float* dv, const FlowActs& acts, const FlowNet& net);

}  // namespace umf::flow
