// The UMF motion VAE: a multi-token transformer VAE with a latent adapter
// (../shared/docs/UMF-method.md, section 1; MLD's MldVae with UMF's adapter).
//
// Dimensions: B = batch of person sequences, T = feature rows per sequence (padded), F = 262
// feature dims, C = width d, P = latent tokens p, R = latent dims r, Tmax = max_frames.
//
// Encode (x: (B, T, F) normalised features, len_b valid rows):
//   h        = Linear_in(x)                                        (B, T, C)   "skel_embedding"
//   tokens   = [dist (2P learned tokens); h] + pos_enc[0 .. 2P+T)  (B, 2P+T, C)
//   e        = SkipEncoder(tokens, key lengths 2P + len_b)         (B, 2P+T, C) final LN inside
//   d        = latent_pre(e[:, 0:2P])                              (B, 2P, R)  Linear(C -> R)
//   mu, logvar = d[:, 0:P], d[:, P:2P]                             (B, P, R) each
//   z        = mu + exp(logvar / 2) * eps  (training), mu (deterministic encoding)
// Decode:
//   memory   = latent_post(z)                                      (B, P, C)   Linear(R -> C)
//   queries  = 0 + pos_dec[0 .. T)                                 (B, T, C)
//   y        = SkipDecoder(queries, key lengths len_b; memory, P)  (B, T, C)
//   out      = Linear_out(y), padded rows zeroed                   (B, T, F)   "final_layer"
// Without the adapter (ablation), R = C and latent_pre / latent_post are identities.
//
// Parameter names (PyTorch-style, under "vae."): skel_embedding, global_motion_token (2P, C),
// query_pos_encoder (2P + Tmax, C), query_pos_decoder (Tmax, C), encoder.*, decoder.*,
// latent_pre, latent_post, final_layer.
#pragma once

#include <vector>

#include "umf/generator/nn/params.h"
#include "umf/generator/nn/rng.h"
#include "umf/generator/nn/transformer.h"
#include "umf/generator/vae/vae_config.h"

namespace umf::vae {

struct Vae {
  VaeConfig config;
  nn::LinearParams skel_embedding;  // F -> C
  int dist_tokens = -1;             // (2P, C)
  int pos_encoder = -1;             // (2P + Tmax, C)
  int pos_decoder = -1;             // (Tmax, C)
  nn::SkipEncoder encoder;
  nn::SkipDecoder decoder;
  nn::LinearParams latent_pre, latent_post;  // C -> R, R -> C; w < 0 without the adapter
  nn::LinearParams final_layer;              // C -> F
};

// Registers the VAE's tensors in the store (before store.allocate()).
Vae add_vae(nn::ParamStore& store, const VaeConfig& config);

// Everything the backward pass needs, sized by the forwards (reused between batches).
struct VaeActs {
  int B = 0, T = 0;
  std::vector<int> lengths;       // (B) valid rows
  std::vector<int> enc_lengths;   // (B) 2P + len_b
  std::vector<int> mem_lengths;   // (B) P
  std::vector<float> embedded;    // (B, T, C) Linear_in(x)
  std::vector<float> enc_in;      // (B, 2P+T, C)
  nn::SkipEncoderActs enc;
  std::vector<float> dist;        // (B, 2P, C) the distribution tokens' outputs
  std::vector<float> dist_r;      // (B, 2P, R) after latent_pre
  std::vector<float> mu, logvar;  // (B, P, R)
  std::vector<float> eps;         // (B, P, R) the reparameterisation noise (training)
  std::vector<float> z;           // (B, P, R)
  std::vector<float> memory;      // (B, P, C)
  std::vector<float> queries;     // (B, T, C)
  nn::SkipDecoderActs dec;
  std::vector<float> out;         // (B, T, F)
};

struct VaeScratch {
  nn::TransformerScratch transformer;
  std::vector<float> dy, dmemory, dz, dmu, dlogvar, ddist_r, ddist, denc_out, denc_in, dembedded;
};

// x: (B, T, F) normalised features, zero beyond each length; lengths: (B) in [1, T], T <=
// max_frames. With `sample` the latent is drawn (eps = noise_scale * N(0, I) from rng; a scale
// below 1 anneals the noise in at the start of training), otherwise z = mu. Fills acts up to
// acts.z.
void vae_encode(VaeActs& acts, const float* x, const int* lengths, const nn::ParamStore& store,
                const Vae& vae, int B, int T, bool sample, nn::RunMode mode, nn::Rng* rng,
                nn::FlopCounter* flops = nullptr, float noise_scale = 1.f);

// Decodes z: (B, P, R) into acts.out (B, T, F) for sequences of `lengths` rows. z may be
// acts.z itself.
void vae_decode(VaeActs& acts, const float* z, const int* lengths, const nn::ParamStore& store,
                const Vae& vae, int B, int T, nn::RunMode mode, nn::FlopCounter* flops = nullptr);

// Gradients of a training forward (encode with sample, then decode acts.z): dout (B, T, F) the
// loss gradient of acts.out, dmu / dlogvar (B, P, R) that of the KL term (nullable). Adds into
// the store's gradients.
void vae_backward(nn::ParamStore& store, VaeScratch& scratch, const float* dout, const float* dmu,
                  const float* dlogvar, const VaeActs& acts, const float* x, const Vae& vae);

}  // namespace umf::vae
