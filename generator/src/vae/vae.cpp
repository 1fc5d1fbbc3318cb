// The UMF motion VAE's forward and backward passes (vae.h).
#include "umf/generator/vae/vae.h"

#include <algorithm>
#include <cassert>

#include "umf/generator/nn/ops.h"
#include "umf/motion/features.h"

namespace umf::vae {
namespace {

constexpr int F = kFeatureDim;

size_t rows(int B, int T) { return static_cast<size_t>(B) * T; }

// Sets acts' batch shape and key lengths for sequences of `lengths` rows.
void set_lengths(VaeActs& acts, const int* lengths, int B, int T, int P) {
  acts.B = B;
  acts.T = T;
  acts.lengths.assign(lengths, lengths + B);
  acts.enc_lengths.resize(B);
  acts.mem_lengths.assign(B, P);
  for (int b = 0; b < B; ++b) {
    assert(lengths[b] >= 1 && lengths[b] <= T);
    acts.enc_lengths[b] = 2 * P + lengths[b];
  }
}

}  // namespace

Vae add_vae(nn::ParamStore& store, const VaeConfig& config) {
  check_vae_config(config, "vae config");
  Vae v;
  v.config = config;
  const int C = config.width, P = config.latent_tokens, R = config.latent_dim;
  const nn::TransformerDims dims{C, config.heads, config.ff, config.dropout};
  v.skel_embedding = nn::add_linear(store, "vae.skel_embedding", F, C);
  // MLD draws its distribution tokens from N(0, 1); positional embeddings as GPT's, N(0, 0.02^2)
  v.dist_tokens = store.add("vae.global_motion_token", {2 * P, C}, nn::Init::normal(1.f), false);
  v.pos_encoder = store.add("vae.query_pos_encoder", {2 * P + config.max_frames, C},
                            nn::Init::normal(0.02f), false);
  v.pos_decoder =
      store.add("vae.query_pos_decoder", {config.max_frames, C}, nn::Init::normal(0.02f), false);
  v.encoder = nn::add_skip_encoder(store, "vae.encoder", dims, config.layers);
  v.decoder = nn::add_skip_decoder(store, "vae.decoder", dims, config.layers);
  if (config.latent_adapter) {
    v.latent_pre = nn::add_linear(store, "vae.latent_pre", C, R);
    v.latent_post = nn::add_linear(store, "vae.latent_post", R, C);
  }
  v.final_layer = nn::add_linear(store, "vae.final_layer", C, F);
  return v;
}

void vae_encode(VaeActs& acts, const float* x, const int* lengths, const nn::ParamStore& store,
                const Vae& vae, int B, int T, bool sample, nn::RunMode mode, nn::Rng* rng,
                nn::FlopCounter* flops, float noise_scale) {
  const VaeConfig& c = vae.config;
  const int C = c.width, P = c.latent_tokens, R = c.latent_dim, S = 2 * P + T;
  assert(T <= c.max_frames && (!sample || rng != nullptr));
  set_lengths(acts, lengths, B, T, P);

  // h = Linear_in(x); tokens = [dist; h] + pos
  acts.embedded.resize(rows(B, T) * C);
  nn::linear_apply(acts.embedded.data(), x, store, vae.skel_embedding, B * T, flops);
  acts.enc_in.resize(rows(B, S) * C);
  const float* dist = store.value(vae.dist_tokens);
  for (int b = 0; b < B; ++b) {
    float* row = &acts.enc_in[rows(b, S) * C];
    std::copy(dist, dist + 2 * P * C, row);
    std::copy(&acts.embedded[rows(b, T) * C], &acts.embedded[rows(b + 1, T) * C], row + 2 * P * C);
  }
  nn::pos_embedding_forward(acts.enc_in.data(), acts.enc_in.data(), store.value(vae.pos_encoder),
                            B, S, C);
  nn::skip_encoder_forward(acts.enc, acts.enc_in.data(), acts.enc_lengths.data(), store,
                           vae.encoder, B, S, mode, flops);

  // the distribution tokens' outputs -> latent_pre -> mu, logvar
  acts.dist.resize(rows(B, 2 * P) * C);
  for (int b = 0; b < B; ++b)
    std::copy(&acts.enc.out[rows(b, S) * C], &acts.enc.out[(rows(b, S) + 2 * P) * C],
              &acts.dist[rows(b, 2 * P) * C]);
  if (c.latent_adapter) {
    acts.dist_r.resize(rows(B, 2 * P) * R);
    nn::linear_apply(acts.dist_r.data(), acts.dist.data(), store, vae.latent_pre, B * 2 * P, flops);
  } else {
    acts.dist_r = acts.dist;  // R == C
  }
  const size_t n = rows(B, P) * R;
  acts.mu.resize(n);
  acts.logvar.resize(n);
  nn::split_tokens_forward(acts.mu.data(), acts.logvar.data(), acts.dist_r.data(), B, P, P, R);

  // z = mu + exp(logvar / 2) eps, or mu
  acts.eps.assign(n, 0.f);
  if (sample)
    for (float& e : acts.eps) e = noise_scale * rng->normal();
  acts.z.resize(n);
  nn::vae_sample_forward(acts.z.data(), acts.mu.data(), acts.logvar.data(), acts.eps.data(),
                         static_cast<int>(n));
}

void vae_decode(VaeActs& acts, const float* z, const int* lengths, const nn::ParamStore& store,
                const Vae& vae, int B, int T, nn::RunMode mode, nn::FlopCounter* flops) {
  const VaeConfig& c = vae.config;
  const int C = c.width, P = c.latent_tokens, R = c.latent_dim;
  assert(T <= c.max_frames);
  if (z != acts.z.data()) set_lengths(acts, lengths, B, T, P);
  acts.memory.resize(rows(B, P) * C);
  if (c.latent_adapter)
    nn::linear_apply(acts.memory.data(), z, store, vae.latent_post, B * P, flops);
  else
    std::copy(z, z + rows(B, P) * R, acts.memory.begin());
  acts.queries.resize(rows(B, T) * C);
  nn::pos_embedding_forward(acts.queries.data(), nullptr, store.value(vae.pos_decoder), B, T, C);
  nn::skip_decoder_forward(acts.dec, acts.queries.data(), lengths, acts.memory.data(),
                           acts.mem_lengths.data(), store, vae.decoder, B, T, P, mode, flops);
  acts.out.resize(rows(B, T) * F);
  nn::linear_apply(acts.out.data(), acts.dec.out.data(), store, vae.final_layer, B * T, flops);
  for (int b = 0; b < B; ++b)  // padded rows are zero, as the data's are
    std::fill(&acts.out[(rows(b, T) + lengths[b]) * F], &acts.out[rows(b + 1, T) * F], 0.f);
}

void vae_backward(nn::ParamStore& store, VaeScratch& s, const float* dout, const float* dmu,
                  const float* dlogvar, const VaeActs& acts, const float* x, const Vae& vae) {
  const VaeConfig& c = vae.config;
  const int B = acts.B, T = acts.T, C = c.width, P = c.latent_tokens, R = c.latent_dim;
  const int S = 2 * P + T;

  // out = mask * Linear_out(y): padded rows pass no gradient
  std::vector<float>& dfinal = s.denc_out;  // borrowed: (B, T, F), used again only below
  dfinal.assign(dout, dout + rows(B, T) * F);
  for (int b = 0; b < B; ++b)
    std::fill(&dfinal[(rows(b, T) + acts.lengths[b]) * F], &dfinal[rows(b + 1, T) * F], 0.f);
  s.dy.assign(rows(B, T) * C, 0.f);
  nn::linear_apply_backward(s.dy.data(), store, vae.final_layer, dfinal.data(),
                            acts.dec.out.data(), B * T);

  // y = SkipDecoder(queries, memory); queries = pos_dec
  std::vector<float>& dqueries = s.dembedded;  // borrowed: (B, T, C), set again below
  dqueries.assign(rows(B, T) * C, 0.f);
  s.dmemory.assign(rows(B, P) * C, 0.f);
  nn::skip_decoder_backward(dqueries.data(), s.dmemory.data(), store, s.transformer, s.dy.data(),
                            acts.dec, acts.queries.data(), acts.lengths.data(),
                            acts.memory.data(), acts.mem_lengths.data(), vae.decoder, B, T, P);
  nn::pos_embedding_backward(nullptr, store.grad(vae.pos_decoder), dqueries.data(), B, T, C);

  // memory = latent_post(z); z = mu + exp(logvar / 2) eps
  const size_t n = rows(B, P) * R;
  if (c.latent_adapter) {
    s.dz.assign(n, 0.f);
    nn::linear_apply_backward(s.dz.data(), store, vae.latent_post, s.dmemory.data(),
                              acts.z.data(), B * P);
  } else {
    s.dz = s.dmemory;
  }
  s.dmu.assign(n, 0.f);
  s.dlogvar.assign(n, 0.f);
  if (dmu) std::copy(dmu, dmu + n, s.dmu.begin());
  if (dlogvar) std::copy(dlogvar, dlogvar + n, s.dlogvar.begin());
  nn::vae_sample_backward(s.dmu.data(), s.dlogvar.data(), s.dz.data(), acts.logvar.data(),
                          acts.eps.data(), static_cast<int>(n));

  // mu, logvar = split(latent_pre(dist))
  s.ddist_r.assign(rows(B, 2 * P) * R, 0.f);
  nn::split_tokens_backward(s.ddist_r.data(), s.dmu.data(), s.dlogvar.data(), B, P, P, R);
  if (c.latent_adapter) {
    s.ddist.assign(rows(B, 2 * P) * C, 0.f);
    nn::linear_apply_backward(s.ddist.data(), store, vae.latent_pre, s.ddist_r.data(),
                              acts.dist.data(), B * 2 * P);
  } else {
    s.ddist = s.ddist_r;
  }

  // e = SkipEncoder(tokens); only the first 2P outputs are used
  s.denc_out.assign(rows(B, S) * C, 0.f);
  for (int b = 0; b < B; ++b)
    std::copy(&s.ddist[rows(b, 2 * P) * C], &s.ddist[rows(b + 1, 2 * P) * C],
              &s.denc_out[rows(b, S) * C]);
  s.denc_in.assign(rows(B, S) * C, 0.f);
  nn::skip_encoder_backward(s.denc_in.data(), store, s.transformer, s.denc_out.data(), acts.enc,
                            acts.enc_in.data(), acts.enc_lengths.data(), vae.encoder, B, S);

  // tokens = [dist; h] + pos_enc; h = Linear_in(x)
  nn::pos_embedding_backward(nullptr, store.grad(vae.pos_encoder), s.denc_in.data(), B, S, C);
  float* ddist_tokens = store.grad(vae.dist_tokens);
  s.dembedded.resize(rows(B, T) * C);
  for (int b = 0; b < B; ++b) {
    const float* row = &s.denc_in[rows(b, S) * C];
    for (int i = 0; i < 2 * P * C; ++i) ddist_tokens[i] += row[i];
    std::copy(row + 2 * P * C, row + static_cast<size_t>(S) * C, &s.dembedded[rows(b, T) * C]);
  }
  nn::linear_apply_backward(nullptr, store, vae.skel_embedding, s.dembedded.data(), x, B * T);
}

}  // namespace umf::vae
