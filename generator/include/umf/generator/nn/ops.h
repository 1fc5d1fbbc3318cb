// The layers of the UMF engine, each a forward / backward pair with no hidden state (llm.c style).
//
// Dimensions: B = batch, T = tokens per sample, N = rows (usually B*T), C = channels,
// OC = output channels, n = element count, S = side of a square token grid (S*S tokens),
// T_max = positional-embedding capacity, D = dims per sample (KL), H = heads (attention.h).
//
// Conventions, the same for every op:
// - float32, row-major, raw pointers; (B, T, C) is the same memory as (N, C) with N = B*T.
// - Arguments in the order: outputs, caches, inputs, weights, dimensions, options.
// - Forward caches exactly what backward needs; the caller allocates every buffer.
// - Backward ADDS into gradients (+=); the caller zeroes gradients once per step. A gradient
//   pointer documented as nullable is skipped when nullptr.
// - Weights are in PyTorch layouts so checkpoints convert one to one (Linear (OC, C) + (OC),
//   LayerNorm (C) + (C), eps 1e-5).
// - Outputs never alias inputs unless the op says so.
// - Loops run in parallel with OpenMP, matrix products go through Eigen (OpenMP-parallel too).
//   Every reduction has a fixed order, so a given thread count gives the same bits run to run;
//   GEMM results may differ in the last bits between thread counts (Eigen's blocking).
// - Library code never exits; violated invariants (sizes, nullptrs) assert.
#pragma once

#include <cstddef>

#include "umf/generator/nn/attention.h"
#include "umf/generator/nn/rng.h"

namespace umf::nn {

// ---------------------------------------------------------------------------------------------
// linear: out = inp @ w^T + b (torch.nn.Linear)

// out: (N, OC), inp: (N, C), w: (OC, C), b: (OC) or nullptr (no bias).
void linear_forward(float* out, const float* inp, const float* w, const float* b, int N, int C,
                    int OC);
// dinp: (N, C) or nullptr, dw: (OC, C) or nullptr, db: (OC) or nullptr,
// dout: (N, OC), inp: (N, C), w: (OC, C).
void linear_backward(float* dinp, float* dw, float* db, const float* dout, const float* inp,
                     const float* w, int N, int C, int OC);
// Naive references (triple loops, double accumulation, single thread), same contracts.
void linear_forward_naive(float* out, const float* inp, const float* w, const float* b, int N,
                          int C, int OC);
void linear_backward_naive(float* dinp, float* dw, float* db, const float* dout, const float* inp,
                           const float* w, int N, int C, int OC);

// ---------------------------------------------------------------------------------------------
// layernorm over the last axis (torch.nn.LayerNorm(C), eps 1e-5, biased variance)

inline constexpr float kLayerNormEps = 1e-5f;

// out: (N, C), mean: (N) cache, rstd: (N) cache = 1/sqrt(var + eps),
// inp: (N, C), weight: (C), bias: (C).
void layernorm_forward(float* out, float* mean, float* rstd, const float* inp, const float* weight,
                       const float* bias, int N, int C);
// dinp: (N, C) or nullptr, dweight: (C) or nullptr, dbias: (C) or nullptr,
// dout: (N, C), inp: (N, C), weight: (C), mean: (N), rstd: (N).
void layernorm_backward(float* dinp, float* dweight, float* dbias, const float* dout,
                        const float* inp, const float* weight, const float* mean, const float* rstd,
                        int N, int C);

// ---------------------------------------------------------------------------------------------
// activations, elementwise; out may alias inp in forward, backward needs the forward input

// GELU, exact erf form (torch.nn.GELU() default): out = 0.5 x (1 + erf(x / sqrt 2)).
void gelu_forward(float* out, const float* inp, int n);                       // (n), (n)
void gelu_backward(float* dinp, const float* dout, const float* inp, int n);  // (n), (n), (n)
// SiLU: out = x sigmoid(x).
void silu_forward(float* out, const float* inp, int n);
void silu_backward(float* dinp, const float* dout, const float* inp, int n);
// ReLU: out = max(x, 0); the gradient at exactly 0 is 0 (as in PyTorch).
void relu_forward(float* out, const float* inp, int n);
void relu_backward(float* dinp, const float* dout, const float* inp, int n);

// ---------------------------------------------------------------------------------------------
// dropout, inverted: out = inp * mask, mask = 0 with probability p, else 1 / (1 - p)

// out: (n), mask: (n) cache of scales (0 or 1/(1-p)), inp: (n); 0 <= p < 1.
// When train is false or p == 0 the op is the identity, mask is filled with 1 and rng is not
// touched; otherwise exactly n draws of rng.uniform() are consumed, in element order (so the
// same rng state gives the same mask). out may alias inp.
void dropout_forward(float* out, float* mask, const float* inp, int n, float p, bool train,
                     Rng& rng);
// dinp: (n), dout: (n), mask: (n).
void dropout_backward(float* dinp, const float* dout, const float* mask, int n);

// ---------------------------------------------------------------------------------------------
// residual add: out = a + b (out may alias a or b); backward adds dout to both (da may be db)

void residual_forward(float* out, const float* a, const float* b, int n);    // (n), (n), (n)
void residual_backward(float* da, float* db, const float* dout, int n);      // (n), (n), (n)

// ---------------------------------------------------------------------------------------------
// learned positional embedding: out[b,t,:] = inp[b,t,:] + wpe[t,:]

// out: (B, T, C), inp: (B, T, C) or nullptr (read as zeros: decoder queries), wpe: (T_max, C)
// with T <= T_max (only rows 0..T-1 are read). out may alias inp.
void pos_embedding_forward(float* out, const float* inp, const float* wpe, int B, int T, int C);
// dinp: (B, T, C) or nullptr, dwpe: (T_max, C) or nullptr (rows 0..T-1 touched), dout: (B, T, C).
void pos_embedding_backward(float* dinp, float* dwpe, const float* dout, int B, int T, int C);

// ---------------------------------------------------------------------------------------------
// sinusoidal timestep embedding (diffusers / MLD get_timestep_embedding)
//
// half = C / 2, freq_i = exp(-ln(max_period) * i / (half - freq_shift)), arg_i = t * freq_i,
// flip_sin_to_cos = true (MLD's and UMF's setting): out = [cos(arg_0..), sin(arg_0..)],
// flip_sin_to_cos = false (diffusers' default): out = [sin(..), cos(..)]; odd C: last column 0.
// UMF uses flip_sin_to_cos = true, freq_shift = 0, max_period = 10000. t is used as given: a
// caller that wants diffusion-style step indices scales flow time t in [0, 1] itself.

// out: (B, C), t: (B).
void timestep_embedding_forward(float* out, const float* t, int B, int C,
                                bool flip_sin_to_cos = true, float freq_shift = 0.f,
                                float max_period = 10000.f);
// dt: (B), dout: (B, C), t: (B); options as in forward.
void timestep_embedding_backward(float* dt, const float* dout, const float* t, int B, int C,
                                 bool flip_sin_to_cos = true, float freq_shift = 0.f,
                                 float max_period = 10000.f);

// ---------------------------------------------------------------------------------------------
// concat / split along the token axis: (B, T1, C), (B, T2, C) <-> (B, T1+T2, C)
// Gradient pointers are nullable: a nullptr da/db in concat backward is skipped, a nullptr da/db
// in split backward is read as zeros (an unused part of the output).

void concat_tokens_forward(float* out, const float* a, const float* b, int B, int T1, int T2,
                           int C);  // out: (B, T1+T2, C), a: (B, T1, C), b: (B, T2, C)
void concat_tokens_backward(float* da, float* db, const float* dout, int B, int T1, int T2,
                            int C);  // da: (B, T1, C), db: (B, T2, C), dout: (B, T1+T2, C)
void split_tokens_forward(float* a, float* b, const float* inp, int B, int T1, int T2,
                          int C);  // a: (B, T1, C), b: (B, T2, C), inp: (B, T1+T2, C)
void split_tokens_backward(float* dinp, const float* da, const float* db, int B, int T1, int T2,
                           int C);  // dinp: (B, T1+T2, C), da: (B, T1, C), db: (B, T2, C)

// concat / split along the channel axis: (N, C1), (N, C2) <-> (N, C1+C2); nullables as above.

void concat_channels_forward(float* out, const float* a, const float* b, int N, int C1,
                             int C2);  // out: (N, C1+C2), a: (N, C1), b: (N, C2)
void concat_channels_backward(float* da, float* db, const float* dout, int N, int C1,
                              int C2);  // da: (N, C1), db: (N, C2), dout: (N, C1+C2)
void split_channels_forward(float* a, float* b, const float* inp, int N, int C1,
                            int C2);  // a: (N, C1), b: (N, C2), inp: (N, C1+C2)
void split_channels_backward(float* dinp, const float* da, const float* db, int N, int C1,
                             int C2);  // dinp: (N, C1+C2), da: (N, C1), db: (N, C2)

// ---------------------------------------------------------------------------------------------
// token-grid pyramid (P-Flow): S*S tokens in row-major grid order, token = row * S + col;
// the coarse grid has side S/2, coarse token = (row/2) * (S/2) + col/2. S even, S >= 2.
// For UMF's 16 latent tokens: S = 4, 2x2 coarse tokens.

// out: (B, (S/2)^2, C) block means, inp: (B, S*S, C).
void avg_pool2x2_forward(float* out, const float* inp, int B, int S, int C);
// dinp: (B, S*S, C), dout: (B, (S/2)^2, C).
void avg_pool2x2_backward(float* dinp, const float* dout, int B, int S, int C);
// out: (B, S*S, C) each coarse token copied to its 2x2 block, inp: (B, (S/2)^2, C).
void upsample_nearest2x_forward(float* out, const float* inp, int B, int S, int C);
// dinp: (B, (S/2)^2, C) block sums of dout, dout: (B, S*S, C).
void upsample_nearest2x_backward(float* dinp, const float* dout, int B, int S, int C);

// ---------------------------------------------------------------------------------------------
// losses: forward returns the loss (accumulated in double), backward adds dloss * dL/dinp.
//
// Masked mean, for MSE and SmoothL1: with per-row weights w_n (row_weight nullptr = all 1),
//   L = sum_n w_n sum_c l(inp[n,c] - target[n,c]) / (C * sum_n w_n),
// so a 0/1 mask over frames averages over the valid elements only (sum w must be > 0).
// row_weight = nullptr is PyTorch's reduction='mean' over every element (UMF's released VAE loss
// applies SmoothL1Loss that way to whole padded batches, padded frames zero on both sides).
// dtarget (nullable) receives the gradient w.r.t. the target (a target that is itself computed,
// e.g. S-Flow's context); it is -dinp's contribution.

// inp: (N, C), target: (N, C), row_weight: (N) or nullptr. l(d) = d^2.
float mse_forward(const float* inp, const float* target, const float* row_weight, int N, int C);
// dinp: (N, C) or nullptr, dtarget: (N, C) or nullptr; dloss = dL_total / dL (1 for a plain loss).
void mse_backward(float* dinp, float* dtarget, const float* inp, const float* target,
                  const float* row_weight, int N, int C, float dloss = 1.f);

// torch.nn.SmoothL1Loss(beta): l(d) = 0.5 d^2 / beta if |d| < beta else |d| - 0.5 beta.
float smooth_l1_forward(const float* inp, const float* target, const float* row_weight, int N,
                        int C, float beta = 1.f);
void smooth_l1_backward(float* dinp, float* dtarget, const float* inp, const float* target,
                        const float* row_weight, int N, int C, float dloss = 1.f,
                        float beta = 1.f);

// KL(N(mu, exp(logvar)) || N(0, I)), reduced as the mean over the batch of the sum over the D
// dims of a sample: L = (1/B) sum_b sum_d -0.5 (1 + logvar - mu^2 - exp(logvar)).
// (MLD's and UMF's released KLLoss compute kl_divergence(q, p).mean(), the mean over all B*D
// elements: that value is this one divided by D, so their LAMBDA_KL corresponds to LAMBDA_KL / D
// here.)
// mu: (B, D), logvar: (B, D).
float kl_forward(const float* mu, const float* logvar, int B, int D);
// dmu: (B, D) or nullptr, dlogvar: (B, D) or nullptr.
void kl_backward(float* dmu, float* dlogvar, const float* mu, const float* logvar, int B, int D,
                 float dloss = 1.f);

// VAE reparameterisation: z = mu + exp(0.5 logvar) * eps, eps ~ N(0, I) drawn by the caller.
// z: (n), mu: (n), logvar: (n), eps: (n).
void vae_sample_forward(float* z, const float* mu, const float* logvar, const float* eps, int n);
// dmu: (n) or nullptr, dlogvar: (n) or nullptr, dz: (n), logvar: (n), eps: (n).
void vae_sample_backward(float* dmu, float* dlogvar, const float* dz, const float* logvar,
                         const float* eps, int n);

}  // namespace umf::nn
