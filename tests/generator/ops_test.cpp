// Tests for nn/ops.h and nn/attention.h: finite-difference checks of every backward (GradCheckTest)
// and behaviour, reference agreement and determinism (OpsTest).
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "gradcheck.h"
#include "umf/generator/nn/attention.h"
#include "umf/generator/nn/ops.h"
#include "umf/generator/nn/rng.h"

namespace {

using umf::nn::AttentionCache;
using umf::nn::AttentionScratch;
using umf::nn::Rng;
using umf::test::grad_check;
using umf::test::GradCheckOptions;
using umf::test::GradCheckResult;
using umf::test::weighted_sum;
using Vec = std::vector<float>;
namespace nn = umf::nn;

constexpr double kGradTolerance = 1e-3;   // max relative error of a gradient
constexpr double kNaiveTolerance = 1e-5;  // optimised vs naive, relative to the largest value

Vec randn(Rng& rng, size_t n, float scale = 1.f, float offset = 0.f) {
  Vec v(n);
  for (float& x : v) x = offset + scale * rng.normal();
  return v;
}

// Gradient check of one buffer; prints the measured error so the run documents it.
void expect_grad(const std::string& what, float* x, const float* analytic, size_t n,
                 const std::function<double()>& loss, const GradCheckOptions& options = {}) {
  const GradCheckResult r = grad_check(x, analytic, n, loss, options);
  std::printf("[ gradcheck ] %-44s max rel error %.2e\n", what.c_str(), r.max_rel_error);
  EXPECT_LE(r.max_rel_error, kGradTolerance) << what << ": " << r;
}

// Steps: the checker's default (1e-2 relative) where an op has kinks (ReLU, SmoothL1) or fast
// oscillation; smooth ops take larger steps, since the float32 noise of the numeric gradient falls
// as 1/h while the error of the Richardson-extrapolated difference grows only as h^4.
GradCheckOptions step(double rel_step) {
  GradCheckOptions options;
  options.rel_step = rel_step;
  return options;
}
const GradCheckOptions kSmooth = step(5e-2);

// max |a - b| / max |b|
double rel_diff(const float* a, const float* b, size_t n) {
  double diff = 0.0, scale = 0.0;
  for (size_t i = 0; i < n; ++i) {
    diff = std::max(diff, std::fabs(double(a[i]) - double(b[i])));
    scale = std::max(scale, std::fabs(double(b[i])));
  }
  return scale > 0.0 ? diff / scale : diff;
}
double rel_diff(const Vec& a, const Vec& b) {
  EXPECT_EQ(a.size(), b.size());
  return rel_diff(a.data(), b.data(), std::min(a.size(), b.size()));
}

// =============================================================================================
// GradCheckTest: every backward against central differences

TEST(GradCheckTest, Linear) {
  for (const bool with_bias : {true, false}) {
    const int N = 5, C = 7, OC = 6;
    Rng rng(11);
    Vec x = randn(rng, N * C), w = randn(rng, OC * C, 0.5f), b = randn(rng, OC);
    Vec wout = randn(rng, N * OC), out(N * OC);
    const float* bias = with_bias ? b.data() : nullptr;
    auto loss = [&] {
      nn::linear_forward(out.data(), x.data(), w.data(), bias, N, C, OC);
      return weighted_sum(out.data(), wout.data(), out.size());
    };
    loss();
    Vec dx(x.size()), dw(w.size()), db(b.size());
    nn::linear_backward(dx.data(), dw.data(), with_bias ? db.data() : nullptr, wout.data(),
                        x.data(), w.data(), N, C, OC);
    const std::string tag = with_bias ? "linear " : "linear (no bias) ";
    expect_grad(tag + "dinp", x.data(), dx.data(), x.size(), loss, kSmooth);
    expect_grad(tag + "dw", w.data(), dw.data(), w.size(), loss, kSmooth);
    if (with_bias) expect_grad(tag + "db", b.data(), db.data(), b.size(), loss, kSmooth);
  }
}

TEST(GradCheckTest, LayerNorm) {
  const int N = 6, C = 10;
  Rng rng(12);
  Vec x = randn(rng, N * C, 1.5f, 0.3f), weight = randn(rng, C, 0.3f, 1.f), bias = randn(rng, C);
  Vec wout = randn(rng, N * C), out(N * C), mean(N), rstd(N);
  auto loss = [&] {
    nn::layernorm_forward(out.data(), mean.data(), rstd.data(), x.data(), weight.data(),
                          bias.data(), N, C);
    return weighted_sum(out.data(), wout.data(), out.size());
  };
  loss();
  Vec dx(x.size()), dweight(C), dbias(C);
  nn::layernorm_backward(dx.data(), dweight.data(), dbias.data(), wout.data(), x.data(),
                         weight.data(), mean.data(), rstd.data(), N, C);
  // dinp has small entries next to its largest (LayerNorm cancels shifts and scales): the
  // largest step keeps the noise well below them
  expect_grad("layernorm dinp", x.data(), dx.data(), x.size(), loss, step(1e-1));
  expect_grad("layernorm dweight", weight.data(), dweight.data(), C, loss, kSmooth);
  expect_grad("layernorm dbias", bias.data(), dbias.data(), C, loss, kSmooth);
}

TEST(GradCheckTest, Activations) {
  using Forward = void (*)(float*, const float*, int);
  using Backward = void (*)(float*, const float*, const float*, int);
  struct Case {
    const char* name;
    Forward forward;
    Backward backward;
  };
  const Case cases[] = {{"gelu", nn::gelu_forward, nn::gelu_backward},
                        {"silu", nn::silu_forward, nn::silu_backward},
                        {"relu", nn::relu_forward, nn::relu_backward}};
  for (const Case& c : cases) {
    const int n = 64;
    Rng rng(13);
    Vec x = randn(rng, n, 2.f);
    for (float& v : x) {
      if (std::fabs(v) < 0.05f) v += 0.1f;  // keep ReLU's kink out of the finite differences
    }
    Vec wout = randn(rng, n), out(n);
    auto loss = [&] {
      c.forward(out.data(), x.data(), n);
      return weighted_sum(out.data(), wout.data(), n);
    };
    loss();
    Vec dx(n);
    c.backward(dx.data(), wout.data(), x.data(), n);
    expect_grad(std::string(c.name) + " dinp", x.data(), dx.data(), n, loss);
  }
}

TEST(GradCheckTest, Dropout) {
  const int n = 80;
  Rng rng(14);
  Vec x = randn(rng, n), wout = randn(rng, n), out(n), mask(n);
  auto loss = [&] {
    Rng mask_rng(99);  // the same mask on every evaluation
    nn::dropout_forward(out.data(), mask.data(), x.data(), n, 0.3f, true, mask_rng);
    return weighted_sum(out.data(), wout.data(), n);
  };
  loss();
  Vec dx(n);
  nn::dropout_backward(dx.data(), wout.data(), mask.data(), n);
  expect_grad("dropout dinp", x.data(), dx.data(), n, loss);
}

TEST(GradCheckTest, Residual) {
  const int n = 30;
  Rng rng(15);
  Vec a = randn(rng, n), b = randn(rng, n), wout = randn(rng, n), out(n);
  auto loss = [&] {
    nn::residual_forward(out.data(), a.data(), b.data(), n);
    return weighted_sum(out.data(), wout.data(), n);
  };
  loss();
  Vec da(n), db(n);
  nn::residual_backward(da.data(), db.data(), wout.data(), n);
  expect_grad("residual da", a.data(), da.data(), n, loss);
  expect_grad("residual db", b.data(), db.data(), n, loss);
}

TEST(GradCheckTest, PosEmbedding) {
  const int B = 3, T = 4, T_max = 6, C = 5;
  Rng rng(16);
  Vec x = randn(rng, B * T * C), wpe = randn(rng, T_max * C), wout = randn(rng, B * T * C);
  Vec out(B * T * C);
  auto loss = [&] {
    nn::pos_embedding_forward(out.data(), x.data(), wpe.data(), B, T, C);
    return weighted_sum(out.data(), wout.data(), out.size());
  };
  loss();
  Vec dx(x.size()), dwpe(wpe.size());
  nn::pos_embedding_backward(dx.data(), dwpe.data(), wout.data(), B, T, C);
  expect_grad("pos_embedding dinp", x.data(), dx.data(), x.size(), loss);
  expect_grad("pos_embedding dwpe", wpe.data(), dwpe.data(), wpe.size(), loss);
  // rows beyond T are untouched
  for (int i = T * C; i < T_max * C; ++i) EXPECT_EQ(dwpe[i], 0.f);
}

TEST(GradCheckTest, TimestepEmbedding) {
  for (const bool flip : {true, false}) {
    for (const int C : {8, 9}) {
      const int B = 4;
      Rng rng(17);
      Vec t(B), wout = randn(rng, B * C), out(B * C);
      for (float& v : t) v = rng.uniform(0.f, 3.f);
      auto loss = [&] {
        nn::timestep_embedding_forward(out.data(), t.data(), B, C, flip);
        return weighted_sum(out.data(), wout.data(), out.size());
      };
      loss();
      Vec dt(B);
      nn::timestep_embedding_backward(dt.data(), wout.data(), t.data(), B, C, flip);
      expect_grad("timestep_embedding dt (flip " + std::to_string(flip) + ", C " +
                      std::to_string(C) + ")",
                  t.data(), dt.data(), B, loss);
    }
  }
}

TEST(GradCheckTest, ConcatSplitTokens) {
  const int B = 2, T1 = 3, T2 = 2, C = 4;
  Rng rng(18);
  Vec a = randn(rng, B * T1 * C), b = randn(rng, B * T2 * C), cat(B * (T1 + T2) * C);
  Vec wcat = randn(rng, cat.size());
  auto loss_concat = [&] {
    nn::concat_tokens_forward(cat.data(), a.data(), b.data(), B, T1, T2, C);
    return weighted_sum(cat.data(), wcat.data(), cat.size());
  };
  loss_concat();
  Vec da(a.size()), db(b.size());
  nn::concat_tokens_backward(da.data(), db.data(), wcat.data(), B, T1, T2, C);
  expect_grad("concat_tokens da", a.data(), da.data(), a.size(), loss_concat);
  expect_grad("concat_tokens db", b.data(), db.data(), b.size(), loss_concat);

  Vec x = randn(rng, cat.size()), sa(a.size()), sb(b.size());
  Vec wa = randn(rng, a.size()), wb = randn(rng, b.size());
  auto loss_split = [&] {
    nn::split_tokens_forward(sa.data(), sb.data(), x.data(), B, T1, T2, C);
    return weighted_sum(sa.data(), wa.data(), sa.size()) + weighted_sum(sb.data(), wb.data(), sb.size());
  };
  loss_split();
  Vec dx(x.size());
  nn::split_tokens_backward(dx.data(), wa.data(), wb.data(), B, T1, T2, C);
  expect_grad("split_tokens dinp", x.data(), dx.data(), x.size(), loss_split);
}

TEST(GradCheckTest, ConcatSplitChannels) {
  const int N = 5, C1 = 3, C2 = 4;
  Rng rng(19);
  Vec a = randn(rng, N * C1), b = randn(rng, N * C2), cat(N * (C1 + C2)), wcat = randn(rng, cat.size());
  auto loss_concat = [&] {
    nn::concat_channels_forward(cat.data(), a.data(), b.data(), N, C1, C2);
    return weighted_sum(cat.data(), wcat.data(), cat.size());
  };
  loss_concat();
  Vec da(a.size()), db(b.size());
  nn::concat_channels_backward(da.data(), db.data(), wcat.data(), N, C1, C2);
  expect_grad("concat_channels da", a.data(), da.data(), a.size(), loss_concat);
  expect_grad("concat_channels db", b.data(), db.data(), b.size(), loss_concat);

  Vec x = randn(rng, cat.size()), sa(a.size()), sb(b.size());
  Vec wa = randn(rng, a.size()), wb = randn(rng, b.size());
  auto loss_split = [&] {
    nn::split_channels_forward(sa.data(), sb.data(), x.data(), N, C1, C2);
    return weighted_sum(sa.data(), wa.data(), sa.size()) + weighted_sum(sb.data(), wb.data(), sb.size());
  };
  loss_split();
  Vec dx(x.size());
  nn::split_channels_backward(dx.data(), wa.data(), wb.data(), N, C1, C2);
  expect_grad("split_channels dinp", x.data(), dx.data(), x.size(), loss_split);
}

TEST(GradCheckTest, PoolUpsample) {
  for (const int S : {4, 6}) {
    const int B = 2, C = 3, s = S / 2;
    Rng rng(20);
    Vec fine = randn(rng, B * S * S * C), coarse(B * s * s * C), wcoarse = randn(rng, coarse.size());
    auto loss_pool = [&] {
      nn::avg_pool2x2_forward(coarse.data(), fine.data(), B, S, C);
      return weighted_sum(coarse.data(), wcoarse.data(), coarse.size());
    };
    loss_pool();
    Vec dfine(fine.size());
    nn::avg_pool2x2_backward(dfine.data(), wcoarse.data(), B, S, C);
    expect_grad("avg_pool2x2 dinp (S " + std::to_string(S) + ")", fine.data(), dfine.data(),
                fine.size(), loss_pool);

    Vec small = randn(rng, coarse.size()), up(fine.size()), wup = randn(rng, fine.size());
    auto loss_up = [&] {
      nn::upsample_nearest2x_forward(up.data(), small.data(), B, S, C);
      return weighted_sum(up.data(), wup.data(), up.size());
    };
    loss_up();
    Vec dsmall(small.size());
    nn::upsample_nearest2x_backward(dsmall.data(), wup.data(), B, S, C);
    expect_grad("upsample_nearest2x dinp (S " + std::to_string(S) + ")", small.data(),
                dsmall.data(), small.size(), loss_up);
  }
}

TEST(GradCheckTest, MseMasked) {
  const int N = 6, C = 5;
  Rng rng(21);
  Vec x = randn(rng, N * C), y = randn(rng, N * C);
  const Vec mask = {1, 1, 0, 1, 0, 1};
  const Vec weights = {0.5f, 2.f, 1.f, 0.f, 1.5f, 1.f};
  for (const Vec* row_weight : {static_cast<const Vec*>(nullptr), &mask, &weights}) {
    const float* w = row_weight != nullptr ? row_weight->data() : nullptr;
    const float dloss = 0.7f;
    auto loss = [&] { return dloss * double(nn::mse_forward(x.data(), y.data(), w, N, C)); };
    Vec dx(x.size()), dy(y.size());
    nn::mse_backward(dx.data(), dy.data(), x.data(), y.data(), w, N, C, dloss);
    const std::string tag = row_weight == nullptr ? "mse " : row_weight == &mask ? "mse (mask) " : "mse (weights) ";
    expect_grad(tag + "dinp", x.data(), dx.data(), x.size(), loss, kSmooth);
    expect_grad(tag + "dtarget", y.data(), dy.data(), y.size(), loss, kSmooth);
  }
}

TEST(GradCheckTest, SmoothL1Masked) {
  const int N = 6, C = 6;
  Rng rng(22);
  Vec y = randn(rng, N * C), x(N * C);
  for (int i = 0; i < N * C; ++i) {
    float d = rng.uniform(-3.f, 3.f);
    if (std::fabs(std::fabs(d) - 1.f) < 0.2f) d *= 1.5f;  // keep the kink at |d| = beta out of reach
    x[i] = y[i] + d;
  }
  const Vec mask = {1, 0, 1, 1, 0, 1};
  for (const Vec* row_weight : {static_cast<const Vec*>(nullptr), &mask}) {
    const float* w = row_weight != nullptr ? row_weight->data() : nullptr;
    auto loss = [&] { return double(nn::smooth_l1_forward(x.data(), y.data(), w, N, C)); };
    Vec dx(x.size()), dy(y.size());
    nn::smooth_l1_backward(dx.data(), dy.data(), x.data(), y.data(), w, N, C);
    const std::string tag = row_weight == nullptr ? "smooth_l1 " : "smooth_l1 (mask) ";
    expect_grad(tag + "dinp", x.data(), dx.data(), x.size(), loss);
    expect_grad(tag + "dtarget", y.data(), dy.data(), y.size(), loss);
  }
}

TEST(GradCheckTest, Kl) {
  const int B = 3, D = 8;
  Rng rng(23);
  Vec mu = randn(rng, B * D), logvar = randn(rng, B * D, 0.5f);
  auto loss = [&] { return double(nn::kl_forward(mu.data(), logvar.data(), B, D)); };
  Vec dmu(mu.size()), dlogvar(logvar.size());
  nn::kl_backward(dmu.data(), dlogvar.data(), mu.data(), logvar.data(), B, D);
  expect_grad("kl dmu", mu.data(), dmu.data(), mu.size(), loss, kSmooth);
  expect_grad("kl dlogvar", logvar.data(), dlogvar.data(), logvar.size(), loss, kSmooth);
}

TEST(GradCheckTest, VaeSample) {
  const int n = 24;
  Rng rng(24);
  Vec mu = randn(rng, n), logvar = randn(rng, n, 0.5f), eps = randn(rng, n), wz = randn(rng, n), z(n);
  auto loss = [&] {
    nn::vae_sample_forward(z.data(), mu.data(), logvar.data(), eps.data(), n);
    return weighted_sum(z.data(), wz.data(), n);
  };
  loss();
  Vec dmu(n), dlogvar(n);
  nn::vae_sample_backward(dmu.data(), dlogvar.data(), wz.data(), logvar.data(), eps.data(), n);
  expect_grad("vae_sample dmu", mu.data(), dmu.data(), n, loss);
  expect_grad("vae_sample dlogvar", logvar.data(), dlogvar.data(), n, loss);
}

// One attention configuration: random inputs and weights, gradients of every input and weight.
struct AttentionCase {
  const char* name;
  bool self;  // query_in and kv_in are one buffer
  int B, Tq, Tk, C, H;
  std::vector<int> lengths;  // empty: no mask
  bool biases;
  float dropout_p;
};

void gradcheck_attention(const AttentionCase& tc) {
  const int B = tc.B, Tq = tc.Tq, Tk = tc.self ? tc.Tq : tc.Tk, C = tc.C, H = tc.H;
  Rng rng(25);
  Vec xq = randn(rng, B * Tq * C), xkv = tc.self ? Vec() : randn(rng, B * Tk * C);
  Vec w_in = randn(rng, 3 * C * C, 0.4f), b_in = randn(rng, 3 * C, 0.2f);
  Vec w_out = randn(rng, C * C, 0.4f), b_out = randn(rng, C, 0.2f);
  Vec wout = randn(rng, B * Tq * C), out(B * Tq * C);
  float* kv = tc.self ? xq.data() : xkv.data();
  const int* lengths = tc.lengths.empty() ? nullptr : tc.lengths.data();
  const float* bin = tc.biases ? b_in.data() : nullptr;
  const float* bout = tc.biases ? b_out.data() : nullptr;
  AttentionCache cache;
  auto loss = [&] {
    Rng dropout_rng(7);  // the same dropout masks on every evaluation
    nn::attention_forward(out.data(), cache, xq.data(), kv, lengths, w_in.data(), bin,
                          w_out.data(), bout, B, Tq, Tk, C, H, tc.dropout_p,
                          tc.dropout_p > 0.f ? &dropout_rng : nullptr);
    return weighted_sum(out.data(), wout.data(), out.size());
  };
  loss();
  Vec dxq(xq.size()), dxkv(xkv.size()), dw_in(w_in.size()), db_in(b_in.size());
  Vec dw_out(w_out.size()), db_out(b_out.size());
  AttentionScratch scratch;
  float* dkv = tc.self ? dxq.data() : dxkv.data();
  nn::attention_backward(dxq.data(), dkv, dw_in.data(), tc.biases ? db_in.data() : nullptr,
                         dw_out.data(), tc.biases ? db_out.data() : nullptr, scratch, wout.data(),
                         cache, xq.data(), kv, lengths, w_in.data(), w_out.data(), B, Tq, Tk, C, H);
  const std::string tag = std::string("attention ") + tc.name + " ";
  expect_grad(tag + (tc.self ? "dx" : "dquery_in"), xq.data(), dxq.data(), xq.size(), loss, kSmooth);
  if (!tc.self) expect_grad(tag + "dkv_in", xkv.data(), dxkv.data(), xkv.size(), loss, kSmooth);
  expect_grad(tag + "din_proj_w", w_in.data(), dw_in.data(), w_in.size(), loss, kSmooth);
  expect_grad(tag + "dout_proj_w", w_out.data(), dw_out.data(), w_out.size(), loss, kSmooth);
  if (tc.biases) {
    expect_grad(tag + "din_proj_b", b_in.data(), db_in.data(), b_in.size(), loss, kSmooth);
    expect_grad(tag + "dout_proj_b", b_out.data(), db_out.data(), b_out.size(), loss, kSmooth);
  }
  // masked keys get no gradient through k and v
  if (!tc.self && lengths != nullptr) {
    for (int b = 0; b < B; ++b) {
      for (int j = lengths[b]; j < Tk; ++j) {
        for (int c = 0; c < C; ++c) EXPECT_EQ(dxkv[(b * Tk + j) * C + c], 0.f);
      }
    }
  }
}

TEST(GradCheckTest, AttentionSelfMasked) {
  gradcheck_attention({"self (masked)", true, 2, 5, 5, 8, 2, {5, 3}, true, 0.f});
}

TEST(GradCheckTest, AttentionCrossMasked) {
  gradcheck_attention({"cross (masked)", false, 2, 3, 5, 8, 2, {2, 5}, true, 0.f});
}

TEST(GradCheckTest, AttentionCrossNoMaskNoBias) {
  gradcheck_attention({"cross (no mask, no bias)", false, 2, 4, 3, 6, 3, {}, false, 0.f});
}

TEST(GradCheckTest, AttentionSelfDropout) {
  gradcheck_attention({"self (masked, dropout)", true, 2, 4, 4, 8, 2, {4, 2}, true, 0.25f});
}

// =============================================================================================
// OpsTest: behaviour, naive references, determinism

TEST(OpsTest, LinearMatchesNaive) {
  struct Size {
    int N, C, OC;
  };
  for (const Size sz : {Size{37, 45, 29}, Size{300, 128, 96}}) {
    for (const bool with_bias : {true, false}) {
      Rng rng(31);
      const int N = sz.N, C = sz.C, OC = sz.OC;
      Vec x = randn(rng, N * C), w = randn(rng, OC * C, 0.2f), b = randn(rng, OC), dout = randn(rng, N * OC);
      const float* bias = with_bias ? b.data() : nullptr;
      Vec out(N * OC), out_ref(N * OC);
      nn::linear_forward(out.data(), x.data(), w.data(), bias, N, C, OC);
      nn::linear_forward_naive(out_ref.data(), x.data(), w.data(), bias, N, C, OC);
      EXPECT_LE(rel_diff(out, out_ref), kNaiveTolerance);
      // start from non-zero gradients: both must add
      const Vec dx0 = randn(rng, N * C), dw0 = randn(rng, OC * C), db0 = randn(rng, OC);
      Vec dx = dx0, dw = dw0, db = db0, dx_ref = dx0, dw_ref = dw0, db_ref = db0;
      nn::linear_backward(dx.data(), dw.data(), db.data(), dout.data(), x.data(), w.data(), N, C, OC);
      nn::linear_backward_naive(dx_ref.data(), dw_ref.data(), db_ref.data(), dout.data(), x.data(),
                                w.data(), N, C, OC);
      EXPECT_LE(rel_diff(dx, dx_ref), kNaiveTolerance) << "dinp " << N << "x" << C << "x" << OC;
      EXPECT_LE(rel_diff(dw, dw_ref), kNaiveTolerance) << "dw";
      EXPECT_LE(rel_diff(db, db_ref), kNaiveTolerance) << "db";
    }
  }
}

// Sampling's few-row products run through linear_forward's own kernel (ops_linear.cpp): every
// row-block and column-block remainder, at and beyond the row limit where Eigen takes over, and
// widths that are not a multiple of the vector width (Eigen again).
TEST(OpsTest, LinearSmallRowsMatchesNaive) {
  for (const int N : {1, 2, 3, 7, 14, 38, 95, 96, 97}) {
    for (const int C : {16, 24, 48, 512}) {
      for (const int OC : {1, 5, 12, 13, 25, 100}) {
        Rng rng(static_cast<uint64_t>(N * 1000 + C * 10 + OC));
        const Vec x = randn(rng, N * C), w = randn(rng, OC * C, 0.2f), b = randn(rng, OC);
        Vec out(N * OC), out_ref(N * OC);
        nn::linear_forward(out.data(), x.data(), w.data(), b.data(), N, C, OC);
        nn::linear_forward_naive(out_ref.data(), x.data(), w.data(), b.data(), N, C, OC);
        EXPECT_LE(rel_diff(out, out_ref), kNaiveTolerance) << N << "x" << C << "x" << OC;
      }
    }
  }
}

// The guided pair [text, null] and the stages' batches must not change a row's velocity: up to
// the small-rows limit each output row comes out bit for bit the same alone or among others.
TEST(OpsTest, LinearRowDoesNotDependOnTheOtherRows) {
  const int N = 38, C = 512, OC = 100;
  Rng rng(33);
  const Vec x = randn(rng, N * C), w = randn(rng, OC * C, 0.2f), b = randn(rng, OC);
  Vec all(N * OC), one(OC);
  nn::linear_forward(all.data(), x.data(), w.data(), b.data(), N, C, OC);
  for (int n = 0; n < N; ++n) {
    nn::linear_forward(one.data(), x.data() + n * C, w.data(), b.data(), 1, C, OC);
    for (int o = 0; o < OC; ++o) ASSERT_EQ(one[o], all[n * OC + o]) << "row " << n << " out " << o;
  }
}

TEST(OpsTest, LinearNullGradientsAreSkipped) {
  const int N = 4, C = 3, OC = 2;
  Rng rng(32);
  Vec x = randn(rng, N * C), w = randn(rng, OC * C), dout = randn(rng, N * OC);
  Vec dw(OC * C), dw_ref(OC * C), dx_ref(N * C), db_ref(OC);
  nn::linear_backward(nullptr, dw.data(), nullptr, dout.data(), x.data(), w.data(), N, C, OC);
  nn::linear_backward(dx_ref.data(), dw_ref.data(), db_ref.data(), dout.data(), x.data(), w.data(),
                      N, C, OC);
  EXPECT_EQ(dw, dw_ref);
}

void expect_attention_matches_naive(const AttentionCase& tc) {
  const int B = tc.B, Tq = tc.Tq, Tk = tc.self ? tc.Tq : tc.Tk, C = tc.C, H = tc.H;
  Rng rng(33);
  Vec xq = randn(rng, B * Tq * C), xkv = tc.self ? Vec() : randn(rng, B * Tk * C);
  Vec w_in = randn(rng, 3 * C * C, 0.15f), b_in = randn(rng, 3 * C, 0.1f);
  Vec w_out = randn(rng, C * C, 0.15f), b_out = randn(rng, C, 0.1f), dout = randn(rng, B * Tq * C);
  const float* kv = tc.self ? xq.data() : xkv.data();
  const int* lengths = tc.lengths.empty() ? nullptr : tc.lengths.data();
  const float* bin = tc.biases ? b_in.data() : nullptr;
  const float* bout = tc.biases ? b_out.data() : nullptr;
  const bool dropout = tc.dropout_p > 0.f;

  AttentionCache cache, cache_ref;
  Vec out(B * Tq * C), out_ref(B * Tq * C);
  Rng rng_a(5), rng_b(5);
  nn::attention_forward(out.data(), cache, xq.data(), kv, lengths, w_in.data(), bin, w_out.data(),
                        bout, B, Tq, Tk, C, H, tc.dropout_p, dropout ? &rng_a : nullptr);
  nn::attention_forward_naive(out_ref.data(), cache_ref, xq.data(), kv, lengths, w_in.data(), bin,
                              w_out.data(), bout, B, Tq, Tk, C, H, tc.dropout_p,
                              dropout ? &rng_b : nullptr);
  EXPECT_LE(rel_diff(out, out_ref), kNaiveTolerance) << tc.name << " out";
  EXPECT_LE(rel_diff(cache.att, cache_ref.att), kNaiveTolerance) << tc.name << " att";
  EXPECT_LE(rel_diff(cache.ctx, cache_ref.ctx), kNaiveTolerance) << tc.name << " ctx";
  if (dropout) {
    EXPECT_EQ(cache.drop, cache_ref.drop) << tc.name << " dropout masks";
  }

  Vec dxq(xq.size()), dxkv(tc.self ? xq.size() : xkv.size()), dw_in(w_in.size()), db_in(b_in.size());
  Vec dw_out(w_out.size()), db_out(b_out.size());
  Vec dxq_ref = dxq, dxkv_ref = dxkv, dw_in_ref = dw_in, db_in_ref = db_in, dw_out_ref = dw_out,
      db_out_ref = db_out;
  AttentionScratch scratch, scratch_ref;
  nn::attention_backward(dxq.data(), tc.self ? dxq.data() : dxkv.data(), dw_in.data(),
                         db_in.data(), dw_out.data(), db_out.data(), scratch, dout.data(), cache,
                         xq.data(), kv, lengths, w_in.data(), w_out.data(), B, Tq, Tk, C, H);
  nn::attention_backward_naive(dxq_ref.data(), tc.self ? dxq_ref.data() : dxkv_ref.data(),
                               dw_in_ref.data(), db_in_ref.data(), dw_out_ref.data(),
                               db_out_ref.data(), scratch_ref, dout.data(), cache_ref, xq.data(),
                               kv, lengths, w_in.data(), w_out.data(), B, Tq, Tk, C, H);
  EXPECT_LE(rel_diff(dxq, dxq_ref), kNaiveTolerance) << tc.name << " dquery_in";
  if (!tc.self) {
    EXPECT_LE(rel_diff(dxkv, dxkv_ref), kNaiveTolerance) << tc.name << " dkv_in";
  }
  EXPECT_LE(rel_diff(dw_in, dw_in_ref), kNaiveTolerance) << tc.name << " din_proj_w";
  EXPECT_LE(rel_diff(db_in, db_in_ref), kNaiveTolerance) << tc.name << " din_proj_b";
  EXPECT_LE(rel_diff(dw_out, dw_out_ref), kNaiveTolerance) << tc.name << " dout_proj_w";
  EXPECT_LE(rel_diff(db_out, db_out_ref), kNaiveTolerance) << tc.name << " dout_proj_b";
}

TEST(OpsTest, AttentionMatchesNaive) {
  expect_attention_matches_naive({"self", true, 3, 17, 17, 32, 4, {17, 9, 1}, true, 0.f});
  expect_attention_matches_naive({"cross", false, 2, 11, 23, 24, 3, {23, 7}, true, 0.f});
  expect_attention_matches_naive({"cross no bias", false, 2, 6, 5, 16, 2, {}, false, 0.f});
  expect_attention_matches_naive({"self dropout", true, 2, 13, 13, 16, 4, {13, 6}, true, 0.1f});
  expect_attention_matches_naive({"large self", true, 2, 64, 64, 128, 4, {64, 40}, true, 0.f});
}

TEST(OpsTest, AttentionMaskedKeysGetZeroProbabilityAndDoNotMatter) {
  const int B = 2, Tq = 4, Tk = 6, C = 8, H = 2;
  const std::vector<int> lengths = {6, 3};
  Rng rng(34);
  Vec xq = randn(rng, B * Tq * C), xkv = randn(rng, B * Tk * C);
  Vec w_in = randn(rng, 3 * C * C, 0.4f), b_in = randn(rng, 3 * C), w_out = randn(rng, C * C, 0.4f),
      b_out = randn(rng, C);
  AttentionCache cache;
  Vec out(B * Tq * C);
  nn::attention_forward(out.data(), cache, xq.data(), xkv.data(), lengths.data(), w_in.data(),
                        b_in.data(), w_out.data(), b_out.data(), B, Tq, Tk, C, H);
  for (int b = 0; b < B; ++b) {
    for (int h = 0; h < H; ++h) {
      for (int i = 0; i < Tq; ++i) {
        const float* row = cache.att.data() + ((b * H + h) * Tq + i) * Tk;
        double sum = 0.0;
        for (int j = 0; j < Tk; ++j) {
          if (j >= lengths[b]) {
            EXPECT_EQ(row[j], 0.f) << "b " << b << " h " << h << " i " << i << " j " << j;
          }
          sum += row[j];
        }
        EXPECT_NEAR(sum, 1.0, 1e-6);
      }
    }
  }
  // changing the masked keys' inputs (their keys and values) leaves the output bit-identical
  Vec xkv2 = xkv;
  for (int j = lengths[1]; j < Tk; ++j) {
    for (int c = 0; c < C; ++c) xkv2[(1 * Tk + j) * C + c] += 10.f * rng.normal();
  }
  Vec out2(out.size());
  nn::attention_forward(out2.data(), cache, xq.data(), xkv2.data(), lengths.data(), w_in.data(),
                        b_in.data(), w_out.data(), b_out.data(), B, Tq, Tk, C, H);
  EXPECT_EQ(out, out2);
}

TEST(OpsTest, AttentionCacheIsReusedWithoutReallocation) {
  const int B = 2, T = 5, C = 8, H = 2;
  EXPECT_EQ(AttentionCache::floats(B, T, T, C, H, false), size_t(2 * B * T * C * 2 + B * H * T * T));
  EXPECT_EQ(AttentionScratch::floats(B, T, T, C, H), size_t(4 * B * T * C + B * H * T * T));
  AttentionCache cache;
  cache.reserve(B, T, T, C, H, false);
  const float* q = cache.q.data();
  const float* att = cache.att.data();
  Rng rng(35);
  Vec x = randn(rng, B * T * C), w_in = randn(rng, 3 * C * C), w_out = randn(rng, C * C), out(B * T * C);
  nn::attention_forward(out.data(), cache, x.data(), x.data(), nullptr, w_in.data(), nullptr,
                        w_out.data(), nullptr, B, T, T, C, H);
  nn::attention_forward(out.data(), cache, x.data(), x.data(), nullptr, w_in.data(), nullptr,
                        w_out.data(), nullptr, 1, T, 3, C, H);  // smaller: still no reallocation
  EXPECT_EQ(cache.q.data(), q);
  EXPECT_EQ(cache.att.data(), att);
}

TEST(OpsTest, LayerNormNormalises) {
  const int N = 3, C = 64;
  Rng rng(36);
  Vec x = randn(rng, N * C, 3.f, 5.f), ones(C, 1.f), zero(C, 0.f), out(N * C), mean(N), rstd(N);
  nn::layernorm_forward(out.data(), mean.data(), rstd.data(), x.data(), ones.data(), zero.data(), N, C);
  for (int n = 0; n < N; ++n) {
    double m = 0.0, v = 0.0;
    for (int c = 0; c < C; ++c) m += out[n * C + c];
    m /= C;
    for (int c = 0; c < C; ++c) v += (out[n * C + c] - m) * (out[n * C + c] - m);
    v /= C;
    EXPECT_NEAR(m, 0.0, 1e-5);
    EXPECT_NEAR(v, 1.0, 1e-3);  // eps 1e-5 over a variance of ~9
  }
}

TEST(OpsTest, ActivationValues) {
  const Vec x = {-2.f, -0.5f, 0.f, 0.5f, 2.f};
  Vec gelu(5), silu(5), relu(5);
  nn::gelu_forward(gelu.data(), x.data(), 5);
  nn::silu_forward(silu.data(), x.data(), 5);
  nn::relu_forward(relu.data(), x.data(), 5);
  // torch.nn.functional.gelu / silu at these points
  const double gelu_ref[] = {-0.04550026, -0.15426877, 0.0, 0.34573123, 1.95449974};
  const double silu_ref[] = {-0.23840584, -0.18877033, 0.0, 0.31122967, 1.76159416};
  for (int i = 0; i < 5; ++i) {
    EXPECT_NEAR(gelu[i], gelu_ref[i], 1e-6);
    EXPECT_NEAR(silu[i], silu_ref[i], 1e-6);
    EXPECT_EQ(relu[i], std::max(x[i], 0.f));
  }
}

TEST(OpsTest, DropoutIdentityWhenOffOrEval) {
  const int n = 100;
  Rng rng(37);
  const Vec x = randn(rng, n);
  Vec out(n), mask(n);
  Rng r(1);
  const Rng before = r;
  nn::dropout_forward(out.data(), mask.data(), x.data(), n, 0.f, true, r);
  EXPECT_EQ(out, x);
  EXPECT_EQ(mask, Vec(n, 1.f));
  nn::dropout_forward(out.data(), mask.data(), x.data(), n, 0.5f, false, r);
  EXPECT_EQ(out, x);
  Rng untouched = before;
  EXPECT_EQ(r.next_u64(), untouched.next_u64()) << "identity dropout must not consume the rng";
}

TEST(OpsTest, DropoutPreservesMeanAndDropsAboutP) {
  const int n = 200000;
  const float p = 0.3f;
  const Vec x(n, 2.f);
  Vec out(n), mask(n);
  Rng r(2);
  nn::dropout_forward(out.data(), mask.data(), x.data(), n, p, true, r);
  double sum = 0.0;
  int zeros = 0;
  for (int i = 0; i < n; ++i) {
    sum += out[i];
    zeros += out[i] == 0.f;
    EXPECT_TRUE(mask[i] == 0.f || mask[i] == 1.f / (1.f - p));
  }
  EXPECT_NEAR(sum / n, 2.0, 0.02);  // std of the mean: 2 sqrt(p/(1-p)/n) ~ 0.003
  EXPECT_NEAR(double(zeros) / n, p, 0.005);
}

TEST(OpsTest, DropoutMasksFollowTheSeed) {
  const int n = 1000;
  const Vec x(n, 1.f);
  Vec out(n), mask_a(n), mask_b(n), mask_c(n);
  Rng a(42), b(42), c(43);
  nn::dropout_forward(out.data(), mask_a.data(), x.data(), n, 0.1f, true, a);
  nn::dropout_forward(out.data(), mask_b.data(), x.data(), n, 0.1f, true, b);
  nn::dropout_forward(out.data(), mask_c.data(), x.data(), n, 0.1f, true, c);
  EXPECT_EQ(mask_a, mask_b);
  EXPECT_NE(mask_a, mask_c);
}

TEST(OpsTest, AttentionDropoutMasksFollowTheSeed) {
  const int B = 2, T = 6, C = 8, H = 2;
  Rng rng(38);
  Vec x = randn(rng, B * T * C), w_in = randn(rng, 3 * C * C, 0.3f), w_out = randn(rng, C * C, 0.3f);
  Vec out(B * T * C);
  AttentionCache cache;
  auto masks = [&](uint64_t seed) {
    Rng r(seed);
    nn::attention_forward(out.data(), cache, x.data(), x.data(), nullptr, w_in.data(), nullptr,
                          w_out.data(), nullptr, B, T, T, C, H, 0.2f, &r);
    return Vec(cache.drop.begin(), cache.drop.begin() + B * H * T * T);
  };
  EXPECT_EQ(masks(1), masks(1));
  EXPECT_NE(masks(1), masks(2));
}

TEST(OpsTest, PoolingGridOrder) {
  // (1, 16, 1): value = token index; block (R, Q) averages tokens (2R+a)*4 + 2Q+b
  Vec fine(16), coarse(4);
  for (int i = 0; i < 16; ++i) fine[i] = float(i);
  nn::avg_pool2x2_forward(coarse.data(), fine.data(), 1, 4, 1);
  EXPECT_FLOAT_EQ(coarse[0], (0 + 1 + 4 + 5) / 4.f);
  EXPECT_FLOAT_EQ(coarse[1], (2 + 3 + 6 + 7) / 4.f);
  EXPECT_FLOAT_EQ(coarse[2], (8 + 9 + 12 + 13) / 4.f);
  EXPECT_FLOAT_EQ(coarse[3], (10 + 11 + 14 + 15) / 4.f);
  Vec up(16);
  const Vec blocks = {10.f, 20.f, 30.f, 40.f};
  nn::upsample_nearest2x_forward(up.data(), blocks.data(), 1, 4, 1);
  const Vec expected = {10, 10, 20, 20, 10, 10, 20, 20, 30, 30, 40, 40, 30, 30, 40, 40};
  EXPECT_EQ(up, expected);
}

TEST(OpsTest, PoolThenUpsampleIsIdentityOnBlockConstantGrids) {
  for (const int S : {2, 4, 8}) {
    const int B = 3, C = 5, s = S / 2;
    Rng rng(39);
    const Vec coarse = randn(rng, B * s * s * C);
    Vec grid(B * S * S * C), pooled(coarse.size()), again(grid.size());
    nn::upsample_nearest2x_forward(grid.data(), coarse.data(), B, S, C);  // constant per block
    nn::avg_pool2x2_forward(pooled.data(), grid.data(), B, S, C);
    nn::upsample_nearest2x_forward(again.data(), pooled.data(), B, S, C);
    EXPECT_LE(rel_diff(again, grid), 1e-7) << "S " << S;
    EXPECT_LE(rel_diff(pooled, coarse), 1e-7) << "S " << S;
  }
}

TEST(OpsTest, TimestepEmbeddingValues) {
  const int C = 8, half = 4;
  const Vec t = {0.f, 2.5f};
  Vec flipped(2 * C), plain(2 * C);
  nn::timestep_embedding_forward(flipped.data(), t.data(), 2, C, true);
  nn::timestep_embedding_forward(plain.data(), t.data(), 2, C, false);
  for (int i = 0; i < half; ++i) {
    const double f = std::exp(-std::log(10000.0) * i / half);
    EXPECT_FLOAT_EQ(flipped[i], 1.f);  // cos(0)
    EXPECT_FLOAT_EQ(flipped[half + i], 0.f);
    EXPECT_NEAR(flipped[C + i], std::cos(2.5 * f), 1e-6);
    EXPECT_NEAR(flipped[C + half + i], std::sin(2.5 * f), 1e-6);
    EXPECT_NEAR(plain[C + i], std::sin(2.5 * f), 1e-6);
    EXPECT_NEAR(plain[C + half + i], std::cos(2.5 * f), 1e-6);
  }
  // diffusers' freq_shift = 1: freq_i = exp(-ln(10000) i / (half - 1))
  Vec shifted(C);
  const float t1 = 1.f;
  nn::timestep_embedding_forward(shifted.data(), &t1, 1, C, true, 1.f);
  EXPECT_NEAR(shifted[half - 1], std::cos(1e-4), 1e-6);  // last frequency = 1/max_period
}

TEST(OpsTest, ConcatSplitRoundTripAndNullGradients) {
  const int B = 2, T1 = 2, T2 = 3, C = 3;
  Rng rng(40);
  const Vec a = randn(rng, B * T1 * C), b = randn(rng, B * T2 * C);
  Vec cat(B * (T1 + T2) * C), a2(a.size()), b2(b.size());
  nn::concat_tokens_forward(cat.data(), a.data(), b.data(), B, T1, T2, C);
  EXPECT_EQ(cat[(1 * (T1 + T2) + T1) * C], b[T2 * C]);  // sample 1, first token of b
  nn::split_tokens_forward(a2.data(), b2.data(), cat.data(), B, T1, T2, C);
  EXPECT_EQ(a, a2);
  EXPECT_EQ(b, b2);
  // split backward with an unused part (nullptr = zeros) and concat backward with a skipped part
  Vec dcat(cat.size());
  nn::split_tokens_backward(dcat.data(), a.data(), nullptr, B, T1, T2, C);
  Vec da(a.size());
  nn::concat_tokens_backward(da.data(), nullptr, dcat.data(), B, T1, T2, C);
  EXPECT_EQ(da, a);

  const int N = 4, C1 = 2, C2 = 5;
  const Vec x = randn(rng, N * C1), y = randn(rng, N * C2);
  Vec xy(N * (C1 + C2)), x2(x.size()), y2(y.size());
  nn::concat_channels_forward(xy.data(), x.data(), y.data(), N, C1, C2);
  EXPECT_EQ(xy[1 * (C1 + C2) + C1], y[1 * C2]);
  nn::split_channels_forward(x2.data(), y2.data(), xy.data(), N, C1, C2);
  EXPECT_EQ(x, x2);
  EXPECT_EQ(y, y2);
}

TEST(OpsTest, PosEmbeddingWithoutInputIsTheTable) {
  const int B = 2, T = 3, C = 4;
  Rng rng(41);
  const Vec wpe = randn(rng, 5 * C);
  Vec out(B * T * C);
  nn::pos_embedding_forward(out.data(), nullptr, wpe.data(), B, T, C);
  for (int b = 0; b < B; ++b) {
    for (int i = 0; i < T * C; ++i) EXPECT_EQ(out[b * T * C + i], wpe[i]);
  }
}

TEST(OpsTest, LossValues) {
  // MSE over valid rows only: row 1 is padding and must not count
  const Vec x = {1.f, 2.f, 100.f, -100.f, 0.f, 1.f};
  const Vec y = {0.f, 0.f, 0.f, 0.f, 0.f, 0.f};
  const Vec mask = {1.f, 0.f, 1.f};
  EXPECT_NEAR(nn::mse_forward(x.data(), y.data(), mask.data(), 3, 2), (1.0 + 4.0 + 0.0 + 1.0) / 4.0, 1e-6);
  EXPECT_NEAR(nn::mse_forward(x.data(), y.data(), nullptr, 3, 2), (6.0 + 20000.0) / 6.0, 1e-2);
  Vec dx(6);
  nn::mse_backward(dx.data(), nullptr, x.data(), y.data(), mask.data(), 3, 2);
  EXPECT_EQ(dx[2], 0.f);
  EXPECT_EQ(dx[3], 0.f);
  EXPECT_NEAR(dx[1], 2.0 * 2.0 / 4.0, 1e-6);
  // SmoothL1, beta 1: 0.5 d^2 inside, |d| - 0.5 outside
  const Vec d = {0.5f, -2.f, 3.f, 0.f};
  const Vec zero4(4, 0.f);
  EXPECT_NEAR(nn::smooth_l1_forward(d.data(), zero4.data(), nullptr, 2, 2), (0.125 + 1.5 + 2.5 + 0.0) / 4.0, 1e-6);
  // KL: zero at the prior, and the closed form elsewhere (mean over batch of the sum over dims)
  const Vec mu0(6, 0.f), lv0(6, 0.f);
  EXPECT_EQ(nn::kl_forward(mu0.data(), lv0.data(), 2, 3), 0.f);
  const Vec mu = {1.f, 0.f, 0.f, 0.f, 2.f, 0.f};
  const Vec lv = {0.f, 0.f, std::log(2.f), 0.f, 0.f, 0.f};
  const double expected = (0.5 * 1.0 + (-0.5 * (1.0 + std::log(2.0) - 2.0)) + 0.5 * 4.0) / 2.0;
  EXPECT_NEAR(nn::kl_forward(mu.data(), lv.data(), 2, 3), expected, 1e-6);
}

TEST(OpsTest, BackwardAccumulates) {
  const int N = 4, C = 5, OC = 3;
  Rng rng(42);
  Vec x = randn(rng, N * C), w = randn(rng, OC * C), dout = randn(rng, N * OC);
  Vec dx1(N * C), dw1(OC * C), db1(OC), dx2(N * C), dw2(OC * C), db2(OC);
  nn::linear_backward(dx1.data(), dw1.data(), db1.data(), dout.data(), x.data(), w.data(), N, C, OC);
  nn::linear_backward(dx2.data(), dw2.data(), db2.data(), dout.data(), x.data(), w.data(), N, C, OC);
  nn::linear_backward(dx2.data(), dw2.data(), db2.data(), dout.data(), x.data(), w.data(), N, C, OC);
  for (size_t i = 0; i < dx1.size(); ++i) EXPECT_NEAR(dx2[i], 2.f * dx1[i], 1e-5f * (1.f + std::fabs(dx1[i])));
  for (size_t i = 0; i < dw1.size(); ++i) EXPECT_NEAR(dw2[i], 2.f * dw1[i], 1e-5f * (1.f + std::fabs(dw1[i])));
  for (size_t i = 0; i < db1.size(); ++i) EXPECT_NEAR(db2[i], 2.f * db1[i], 1e-5f * (1.f + std::fabs(db1[i])));
}

// A small training-shaped pass (linear, layernorm, GELU, self-attention, loss; all backwards) at
// sizes where every parallel path engages. Returns every output and gradient, concatenated.
Vec pipeline_pass() {
  const int B = 4, T = 64, C = 128, H = 4, N = B * T;
  Rng rng(43);
  const Vec x = randn(rng, N * C), w = randn(rng, C * C, 0.1f), b = randn(rng, C, 0.1f);
  const Vec ln_w = randn(rng, C, 0.1f, 1.f), ln_b = randn(rng, C, 0.1f);
  const Vec w_in = randn(rng, 3 * C * C, 0.1f), b_in = randn(rng, 3 * C, 0.1f);
  const Vec w_out = randn(rng, C * C, 0.1f), b_out = randn(rng, C, 0.1f), target = randn(rng, N * C);
  const std::vector<int> lengths = {64, 50, 20, 1};
  Vec h1(N * C), h2(N * C), mean(N), rstd(N), h3(N * C), h4(N * C);
  AttentionCache cache;
  AttentionScratch scratch;
  nn::linear_forward(h1.data(), x.data(), w.data(), b.data(), N, C, C);
  nn::layernorm_forward(h2.data(), mean.data(), rstd.data(), h1.data(), ln_w.data(), ln_b.data(), N, C);
  nn::gelu_forward(h3.data(), h2.data(), N * C);
  nn::attention_forward(h4.data(), cache, h3.data(), h3.data(), lengths.data(), w_in.data(),
                        b_in.data(), w_out.data(), b_out.data(), B, T, T, C, H);
  const float loss = nn::mse_forward(h4.data(), target.data(), nullptr, N, C);
  Vec dh4(N * C), dh3(N * C), dh2(N * C), dh1(N * C), dx(N * C), dw(C * C), db(C), dln_w(C), dln_b(C);
  Vec dw_in(3 * C * C), db_in(3 * C), dw_out(C * C), db_out(C);
  nn::mse_backward(dh4.data(), nullptr, h4.data(), target.data(), nullptr, N, C);
  nn::attention_backward(dh3.data(), dh3.data(), dw_in.data(), db_in.data(), dw_out.data(),
                         db_out.data(), scratch, dh4.data(), cache, h3.data(), h3.data(),
                         lengths.data(), w_in.data(), w_out.data(), B, T, T, C, H);
  nn::gelu_backward(dh2.data(), dh3.data(), h2.data(), N * C);
  nn::layernorm_backward(dh1.data(), dln_w.data(), dln_b.data(), dh2.data(), h1.data(), ln_w.data(),
                         mean.data(), rstd.data(), N, C);
  nn::linear_backward(dx.data(), dw.data(), db.data(), dh1.data(), x.data(), w.data(), N, C, C);
  Vec all = {loss};
  for (const Vec* v : {&h4, &dx, &dw, &db, &dln_w, &dln_b, &dw_in, &db_in, &dw_out, &db_out}) {
    all.insert(all.end(), v->begin(), v->end());
  }
  return all;
}

TEST(OpsTest, DeterministicForAGivenThreadCount) {
  const int saved = omp_get_max_threads();
  omp_set_num_threads(1);
  const Vec one_a = pipeline_pass();
  const Vec one_b = pipeline_pass();
  omp_set_num_threads(2);
  const Vec two_a = pipeline_pass();
  const Vec two_b = pipeline_pass();
  omp_set_num_threads(saved);
  EXPECT_EQ(one_a, one_b) << "1 thread: not bit-identical run to run";
  EXPECT_EQ(two_a, two_b) << "2 threads: not bit-identical run to run";
  // between thread counts only the GEMM blocking may differ
  EXPECT_LE(rel_diff(two_a, one_a), 1e-5);
}

}  // namespace
