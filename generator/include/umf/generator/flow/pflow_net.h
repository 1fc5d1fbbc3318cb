// P-Flow's denoiser: the velocity of the first person's latent at one pyramid stage
// (../shared/docs/UMF-method.md, section 3).
//
// Dimensions: B = batch, C = width, R = latent dims, P = latent tokens at full resolution
// (side^2), Pk = tokens at the stage's resolution (side_k^2), E = the text encoder's width,
// S = 3 + Pk tokens.
//
//   time    = Linear_t2(SiLU(Linear_t1(sinusoid(1000 t))))    (B, C)  t in [0, 1] is flow time;
//                                                               scaled as diffusion step indices
//   text    = Linear_text(pooled text)                        (B, C)  E -> C
//   dataset = dataset_embedding[d_b]                          (B, C)  0 single-person, 1 interaction
//   lat     = Linear_in(x) + Down^m(grid_pos)                 (B, Pk, C)  x: (B, Pk, R); the learned
//                                                               (P, C) grid embedding pooled to side_k
//   seq     = [time; text; dataset; lat] + cond_pos           (B, S, C)  cond_pos: (3, C) on the
//                                                               first three tokens
//   h       = SkipEncoder(seq)                                (B, S, C)  final LN inside
//   v       = Linear_out(h[:, 3:])                            (B, Pk, R)
//
// Parameter names under the prefix (e.g. "pflow."): time_in, time_out, text_proj,
// dataset_embedding (2, C), latent_in, grid_pos (P, C), cond_pos (3, C), backbone.*, latent_out.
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
};

struct PFlowNet {
  FlowNetDims dims;
  nn::LinearParams time_in, time_out, text_proj, latent_in, latent_out;
  int dataset_embedding = -1;  // (2, C)
  int grid_pos = -1;           // (P, C)
  int cond_pos = -1;           // (3, C)
  nn::SkipEncoder backbone;
};

// Registers the denoiser's tensors under `prefix` (before store.allocate()). Throws umf::Error
// when P is not a square.
PFlowNet add_pflow_net(nn::ParamStore& store, const std::string& prefix, const FlowNetDims& dims);

struct PFlowActs {
  int B = 0, side = 0, Pk = 0;
  std::vector<float> t_scaled;            // (B) 1000 t
  std::vector<float> t_sin;               // (B, C)
  std::vector<float> t_hidden, t_act;     // (B, C) Linear_t1, SiLU
  std::vector<float> cond;                // (B, 3, C) time, text, dataset tokens
  std::vector<float> text_in;             // (B, E) the pooled text, kept for the backward
  std::vector<float> x_in;                // (B, Pk, R) the latent, kept for the backward
  std::vector<float> lat;                 // (B, Pk, C)
  std::vector<float> grid_pos_k;          // (Pk, C)
  std::vector<int> dataset;               // (B)
  std::vector<int> lengths;               // (B) S
  std::vector<float> seq;                 // (B, S, C)
  nn::SkipEncoderActs backbone;
  std::vector<float> lat_out;             // (B, Pk, C)
  std::vector<float> v;                   // (B, Pk, R)
};

struct PFlowScratch {
  nn::TransformerScratch transformer;
  std::vector<float> dlat_out, dh, dseq, dcond, dlat, dgrid, dt_act, dt_hidden, dtime;
};

// x: (B, side^2, R) the noisy latent at a stage of grid side `side` (a power-of-two divisor of
// the full side), t: (B) flow times, text: (B, E) pooled text vectors, dataset: (B) 0 or 1.
// Velocity in acts.v.
void pflow_forward(PFlowActs& acts, const float* x, const float* t, const float* text,
                   const int* dataset, int B, int side, const nn::ParamStore& store,
                   const PFlowNet& net, nn::RunMode mode, nn::FlopCounter* flops = nullptr);

// dv: (B, Pk, R). Parameter gradients are added into the store; dtext (B, E), when not null,
// receives (adds) the gradient w.r.t. the pooled text for the text head's backward.
void pflow_backward(float* dtext, nn::ParamStore& store, PFlowScratch& scratch, const float* dv,
                    const PFlowActs& acts, const PFlowNet& net);

}  // namespace umf::flow
