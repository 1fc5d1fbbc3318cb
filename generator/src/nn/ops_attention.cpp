// Multi-head attention forward / backward (Eigen GEMMs per head, heads in parallel), and the
// naive reference. See attention.h for the maths and the cache.
//
// Dimensions: B = batch, Tq = query tokens, Tk = key tokens, C = channels, H = heads,
// hd = C / H, L = valid keys of the current sample.
#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <vector>

#include "nn/ops_internal.h"
#include "umf/generator/nn/attention.h"
#include "umf/generator/nn/ops.h"

namespace umf::nn {

using internal::at;
using internal::MapConstRM;
using internal::MapConstStridedRM;
using internal::MapRM;
using internal::MapStridedRM;

// ---------------------------------------------------------------------------------------------
// cache and scratch

namespace {

void grow(std::vector<float>& buffer, size_t n) {
  if (buffer.size() < n) buffer.resize(n);
}

size_t rows_x_c(int B, int T, int C) { return static_cast<size_t>(B) * T * C; }
size_t scores(int B, int H, int Tq, int Tk) { return static_cast<size_t>(B) * H * Tq * Tk; }

}  // namespace

size_t AttentionCache::floats(int B, int Tq, int Tk, int C, int H, bool dropout) {
  return 2 * rows_x_c(B, Tq, C) + 2 * rows_x_c(B, Tk, C) + (dropout ? 2 : 1) * scores(B, H, Tq, Tk);
}

void AttentionCache::reserve(int B, int Tq, int Tk, int C, int H, bool dropout) {
  grow(q, rows_x_c(B, Tq, C));
  grow(k, rows_x_c(B, Tk, C));
  grow(v, rows_x_c(B, Tk, C));
  grow(att, scores(B, H, Tq, Tk));
  if (dropout) grow(drop, scores(B, H, Tq, Tk));
  grow(ctx, rows_x_c(B, Tq, C));
}

size_t AttentionScratch::floats(int B, int Tq, int Tk, int C, int H) {
  return 2 * rows_x_c(B, Tq, C) + 2 * rows_x_c(B, Tk, C) + scores(B, H, Tq, Tk);
}

void AttentionScratch::reserve(int B, int Tq, int Tk, int C, int H) {
  grow(dq, rows_x_c(B, Tq, C));
  grow(dk, rows_x_c(B, Tk, C));
  grow(dv, rows_x_c(B, Tk, C));
  grow(dctx, rows_x_c(B, Tq, C));
  grow(datt, scores(B, H, Tq, Tk));
}

// ---------------------------------------------------------------------------------------------
// pieces shared by the optimised and the naive path

namespace {

// valid keys of sample b
int key_length(const int* kv_lengths, int b, int Tk) {
  const int L = kv_lengths != nullptr ? kv_lengths[b] : Tk;
  assert(L >= 1 && L <= Tk);
  return L;
}

void check_arguments(const float* query_in, const float* kv_in, const float* in_proj_w,
                     const float* out_proj_w, int B, int Tq, int Tk, int C, int H) {
  assert(query_in != nullptr && kv_in != nullptr && in_proj_w != nullptr && out_proj_w != nullptr);
  assert(B >= 1 && Tq >= 1 && Tk >= 1 && C >= 1 && H >= 1 && C % H == 0);
  (void)query_in, (void)kv_in, (void)in_proj_w, (void)out_proj_w;
  (void)B, (void)Tq, (void)Tk, (void)C, (void)H;
}

// The dropout stream of head (b, h): its own generator, seeded from one draw of the caller's rng,
// so the masks do not depend on which thread runs which head.
Rng head_rng(uint64_t seed, int bh) {
  return Rng(seed ^ (static_cast<uint64_t>(bh + 1) * 0xD1B54A32D192ED03ull));
}

// drop: (Tq, Tk) scales, one uniform per entry in row-major order (masked keys included)
void fill_dropout(float* drop, Rng& rng, float p, int Tq, int Tk) {
  const float scale = 1.f / (1.f - p);
  const size_t n = static_cast<size_t>(Tq) * Tk;
  for (size_t i = 0; i < n; ++i) drop[i] = rng.uniform() >= p ? scale : 0.f;
}

// softmax over the first L entries of each row of att (Tq, Tk), zeros after
void softmax_rows(float* att, int Tq, int Tk, int L) {
  for (int i = 0; i < Tq; ++i) {
    float* row = att + at(i, Tk);
    float max_score = row[0];
    for (int j = 1; j < L; ++j) max_score = std::max(max_score, row[j]);
    double sum = 0.0;
    for (int j = 0; j < L; ++j) {
      row[j] = std::exp(row[j] - max_score);
      sum += row[j];
    }
    const float inv_sum = static_cast<float>(1.0 / sum);
    for (int j = 0; j < L; ++j) row[j] *= inv_sum;
    for (int j = L; j < Tk; ++j) row[j] = 0.f;
  }
}

// att = softmax(s) over j < L  =>  ds = att * (datt - sum_j att datt); in place on d (Tq, Tk)
void softmax_rows_backward(float* d, const float* att, int Tq, int Tk, int L) {
  for (int i = 0; i < Tq; ++i) {
    float* drow = d + at(i, Tk);
    const float* prow = att + at(i, Tk);
    double dot = 0.0;
    for (int j = 0; j < L; ++j) dot += static_cast<double>(prow[j]) * drow[j];
    const float dotf = static_cast<float>(dot);
    for (int j = 0; j < L; ++j) drow[j] = prow[j] * (drow[j] - dotf);
    for (int j = L; j < Tk; ++j) drow[j] = 0.f;
  }
}

// Per-head views: head h of sample b in a (B, T, C) buffer is a (T, hd) block, rows C apart.
struct HeadView {
  int b, h, hd, C;
  size_t offset(int T) const { return at(static_cast<long>(b) * T, C) + static_cast<size_t>(h) * hd; }
};

}  // namespace

// ---------------------------------------------------------------------------------------------
// optimised path

void attention_forward(float* out, AttentionCache& cache, const float* query_in,
                       const float* kv_in, const int* kv_lengths, const float* in_proj_w,
                       const float* in_proj_b, const float* out_proj_w, const float* out_proj_b,
                       int B, int Tq, int Tk, int C, int H, float dropout_p, Rng* rng) {
  check_arguments(query_in, kv_in, in_proj_w, out_proj_w, B, Tq, Tk, C, H);
  assert(out != nullptr && dropout_p >= 0.f && dropout_p < 1.f);
  const bool dropout = rng != nullptr && dropout_p > 0.f;
  cache.reserve(B, Tq, Tk, C, H, dropout);
  cache.has_dropout = dropout;
  const int hd = C / H;
  const float scale = 1.f / std::sqrt(static_cast<float>(hd));
  const size_t CC = at(C, C);

  // q = query_in @ Wq^T + bq, k = kv_in @ Wk^T + bk, v = kv_in @ Wv^T + bv
  linear_forward(cache.q.data(), query_in, in_proj_w, in_proj_b, B * Tq, C, C);
  linear_forward(cache.k.data(), kv_in, in_proj_w + CC, in_proj_b ? in_proj_b + C : nullptr,
                 B * Tk, C, C);
  linear_forward(cache.v.data(), kv_in, in_proj_w + 2 * CC, in_proj_b ? in_proj_b + 2 * C : nullptr,
                 B * Tk, C, C);

  const uint64_t seed = dropout ? rng->next_u64() : 0;
  // heads in parallel; Eigen runs single-threaded inside the parallel region
#pragma omp parallel for schedule(static)
  for (int bh = 0; bh < B * H; ++bh) {
    const HeadView view{bh / H, bh % H, hd, C};
    const int L = key_length(kv_lengths, view.b, Tk);
    const MapConstStridedRM q_h(cache.q.data() + view.offset(Tq), Tq, hd, Eigen::OuterStride<>(C));
    const MapConstStridedRM k_h(cache.k.data() + view.offset(Tk), L, hd, Eigen::OuterStride<>(C));
    const MapConstStridedRM v_h(cache.v.data() + view.offset(Tk), L, hd, Eigen::OuterStride<>(C));
    float* att_h = cache.att.data() + at(bh, at(Tq, Tk));
    MapRM att_m(att_h, Tq, Tk);
    MapStridedRM ctx_h(cache.ctx.data() + view.offset(Tq), Tq, hd, Eigen::OuterStride<>(C));

    // att = softmax(q_h k_h^T / sqrt(hd)) over the valid keys
    att_m.leftCols(L).noalias() = scale * (q_h * k_h.transpose());
    softmax_rows(att_h, Tq, Tk, L);
    // ctx_h = dropout(att) @ v_h
    if (dropout) {
      float* drop_h = cache.drop.data() + at(bh, at(Tq, Tk));
      Rng head = head_rng(seed, bh);
      fill_dropout(drop_h, head, dropout_p, Tq, Tk);
      const MapConstRM drop_m(drop_h, Tq, Tk);
      ctx_h.noalias() = att_m.leftCols(L).cwiseProduct(drop_m.leftCols(L)) * v_h;
    } else {
      ctx_h.noalias() = att_m.leftCols(L) * v_h;
    }
  }

  // out = ctx @ out_proj_w^T + out_proj_b
  linear_forward(out, cache.ctx.data(), out_proj_w, out_proj_b, B * Tq, C, C);
}

void attention_backward(float* dquery_in, float* dkv_in, float* din_proj_w, float* din_proj_b,
                        float* dout_proj_w, float* dout_proj_b, AttentionScratch& scratch,
                        const float* dout, const AttentionCache& cache, const float* query_in,
                        const float* kv_in, const int* kv_lengths, const float* in_proj_w,
                        const float* out_proj_w, int B, int Tq, int Tk, int C, int H) {
  check_arguments(query_in, kv_in, in_proj_w, out_proj_w, B, Tq, Tk, C, H);
  assert(dout != nullptr);
  assert(cache.q.size() >= rows_x_c(B, Tq, C) && cache.att.size() >= scores(B, H, Tq, Tk));
  scratch.reserve(B, Tq, Tk, C, H);
  const int hd = C / H;
  const float scale = 1.f / std::sqrt(static_cast<float>(hd));
  const size_t CC = at(C, C);

  // out = ctx @ out_proj_w^T + out_proj_b  =>  dctx = dout @ out_proj_w, dW, db
  std::fill_n(scratch.dctx.begin(), rows_x_c(B, Tq, C), 0.f);
  linear_backward(scratch.dctx.data(), dout_proj_w, dout_proj_b, dout, cache.ctx.data(), out_proj_w,
                  B * Tq, C, C);

#pragma omp parallel for schedule(static)
  for (int bh = 0; bh < B * H; ++bh) {
    const HeadView view{bh / H, bh % H, hd, C};
    const int L = key_length(kv_lengths, view.b, Tk);
    const Eigen::OuterStride<> stride(C);
    const MapConstStridedRM q_h(cache.q.data() + view.offset(Tq), Tq, hd, stride);
    const MapConstStridedRM k_h(cache.k.data() + view.offset(Tk), L, hd, stride);
    const MapConstStridedRM v_h(cache.v.data() + view.offset(Tk), L, hd, stride);
    const float* att_h = cache.att.data() + at(bh, at(Tq, Tk));
    const MapConstRM att_m(att_h, Tq, Tk);
    const MapConstStridedRM dctx_h(scratch.dctx.data() + view.offset(Tq), Tq, hd, stride);
    float* dscore_h = scratch.datt.data() + at(bh, at(Tq, Tk));
    MapRM dscore_m(dscore_h, Tq, Tk);
    MapStridedRM dq_h(scratch.dq.data() + view.offset(Tq), Tq, hd, stride);
    MapStridedRM dk_h(scratch.dk.data() + view.offset(Tk), Tk, hd, stride);
    MapStridedRM dv_h(scratch.dv.data() + view.offset(Tk), Tk, hd, stride);

    // ctx_h = (att * drop) @ v_h  =>  d(att * drop) = dctx_h @ v_h^T, dv_h = (att * drop)^T @ dctx_h
    dscore_m.leftCols(L).noalias() = dctx_h * v_h.transpose();
    if (cache.has_dropout) {
      const MapConstRM drop_m(cache.drop.data() + at(bh, at(Tq, Tk)), Tq, Tk);
      dscore_m.leftCols(L).array() *= drop_m.leftCols(L).array();
      dv_h.topRows(L).noalias() =
          att_m.leftCols(L).cwiseProduct(drop_m.leftCols(L)).transpose() * dctx_h;
    } else {
      dv_h.topRows(L).noalias() = att_m.leftCols(L).transpose() * dctx_h;
    }
    dv_h.bottomRows(Tk - L).setZero();
    // att = softmax(scores) over the valid keys  =>  dscores = att * (datt - rowsum(att * datt))
    softmax_rows_backward(dscore_h, att_h, Tq, Tk, L);
    // scores = q_h k_h^T * scale  =>  dq_h = scale dscores @ k_h, dk_h = scale dscores^T @ q_h
    dq_h.noalias() = scale * (dscore_m.leftCols(L) * k_h);
    dk_h.topRows(L).noalias() = scale * (dscore_m.leftCols(L).transpose() * q_h);
    dk_h.bottomRows(Tk - L).setZero();
  }

  // q = query_in @ Wq^T + bq (and k, v from kv_in)  =>  dinputs, dWq|dWk|dWv, dbq|dbk|dbv
  linear_backward(dquery_in, din_proj_w, din_proj_b, scratch.dq.data(), query_in, in_proj_w,
                  B * Tq, C, C);
  linear_backward(dkv_in, din_proj_w ? din_proj_w + CC : nullptr,
                  din_proj_b ? din_proj_b + C : nullptr, scratch.dk.data(), kv_in,
                  in_proj_w + CC, B * Tk, C, C);
  linear_backward(dkv_in, din_proj_w ? din_proj_w + 2 * CC : nullptr,
                  din_proj_b ? din_proj_b + 2 * C : nullptr, scratch.dv.data(), kv_in,
                  in_proj_w + 2 * CC, B * Tk, C, C);
}

// ---------------------------------------------------------------------------------------------
// naive reference

void attention_forward_naive(float* out, AttentionCache& cache, const float* query_in,
                             const float* kv_in, const int* kv_lengths, const float* in_proj_w,
                             const float* in_proj_b, const float* out_proj_w,
                             const float* out_proj_b, int B, int Tq, int Tk, int C, int H,
                             float dropout_p, Rng* rng) {
  check_arguments(query_in, kv_in, in_proj_w, out_proj_w, B, Tq, Tk, C, H);
  assert(out != nullptr && dropout_p >= 0.f && dropout_p < 1.f);
  const bool dropout = rng != nullptr && dropout_p > 0.f;
  cache.reserve(B, Tq, Tk, C, H, dropout);
  cache.has_dropout = dropout;
  const int hd = C / H;
  const double scale = 1.0 / std::sqrt(static_cast<double>(hd));
  const size_t CC = at(C, C);

  linear_forward_naive(cache.q.data(), query_in, in_proj_w, in_proj_b, B * Tq, C, C);
  linear_forward_naive(cache.k.data(), kv_in, in_proj_w + CC, in_proj_b ? in_proj_b + C : nullptr,
                       B * Tk, C, C);
  linear_forward_naive(cache.v.data(), kv_in, in_proj_w + 2 * CC,
                       in_proj_b ? in_proj_b + 2 * C : nullptr, B * Tk, C, C);

  const uint64_t seed = dropout ? rng->next_u64() : 0;
  std::vector<double> row(Tk);
  for (int b = 0; b < B; ++b) {
    const int L = key_length(kv_lengths, b, Tk);
    for (int h = 0; h < H; ++h) {
      const int bh = b * H + h;
      float* att_h = cache.att.data() + at(bh, at(Tq, Tk));
      float* drop_h = dropout ? cache.drop.data() + at(bh, at(Tq, Tk)) : nullptr;
      if (dropout) {
        Rng head = head_rng(seed, bh);
        fill_dropout(drop_h, head, dropout_p, Tq, Tk);
      }
      for (int i = 0; i < Tq; ++i) {
        const float* qi = cache.q.data() + at(static_cast<long>(b) * Tq + i, C) + h * hd;
        // scores and softmax over the valid keys
        double max_score = -INFINITY;
        for (int j = 0; j < L; ++j) {
          const float* kj = cache.k.data() + at(static_cast<long>(b) * Tk + j, C) + h * hd;
          double dot = 0.0;
          for (int d = 0; d < hd; ++d) dot += static_cast<double>(qi[d]) * kj[d];
          row[j] = dot * scale;
          max_score = std::max(max_score, row[j]);
        }
        double sum = 0.0;
        for (int j = 0; j < L; ++j) {
          row[j] = std::exp(row[j] - max_score);
          sum += row[j];
        }
        float* att_row = att_h + at(i, Tk);
        for (int j = 0; j < Tk; ++j) att_row[j] = j < L ? static_cast<float>(row[j] / sum) : 0.f;
        // ctx = dropout(att) @ v
        float* ctx_i = cache.ctx.data() + at(static_cast<long>(b) * Tq + i, C) + h * hd;
        for (int d = 0; d < hd; ++d) {
          double acc = 0.0;
          for (int j = 0; j < L; ++j) {
            const double p = dropout ? static_cast<double>(att_row[j]) * drop_h[at(i, Tk) + j]
                                     : att_row[j];
            acc += p * cache.v[at(static_cast<long>(b) * Tk + j, C) + h * hd + d];
          }
          ctx_i[d] = static_cast<float>(acc);
        }
      }
    }
  }
  linear_forward_naive(out, cache.ctx.data(), out_proj_w, out_proj_b, B * Tq, C, C);
}

void attention_backward_naive(float* dquery_in, float* dkv_in, float* din_proj_w,
                              float* din_proj_b, float* dout_proj_w, float* dout_proj_b,
                              AttentionScratch& scratch, const float* dout,
                              const AttentionCache& cache, const float* query_in,
                              const float* kv_in, const int* kv_lengths, const float* in_proj_w,
                              const float* out_proj_w, int B, int Tq, int Tk, int C, int H) {
  check_arguments(query_in, kv_in, in_proj_w, out_proj_w, B, Tq, Tk, C, H);
  assert(dout != nullptr);
  scratch.reserve(B, Tq, Tk, C, H);
  const int hd = C / H;
  const double scale = 1.0 / std::sqrt(static_cast<double>(hd));
  const size_t CC = at(C, C);
  auto q_at = [&](int b, int i, int h) { return at(static_cast<long>(b) * Tq + i, C) + h * hd; };
  auto k_at = [&](int b, int j, int h) { return at(static_cast<long>(b) * Tk + j, C) + h * hd; };

  std::fill_n(scratch.dctx.begin(), rows_x_c(B, Tq, C), 0.f);
  linear_backward_naive(scratch.dctx.data(), dout_proj_w, dout_proj_b, dout, cache.ctx.data(),
                        out_proj_w, B * Tq, C, C);
  std::fill_n(scratch.dk.begin(), rows_x_c(B, Tk, C), 0.f);
  std::fill_n(scratch.dv.begin(), rows_x_c(B, Tk, C), 0.f);

  std::vector<double> dp(Tk), ds(Tk);
  for (int b = 0; b < B; ++b) {
    const int L = key_length(kv_lengths, b, Tk);
    for (int h = 0; h < H; ++h) {
      const int bh = b * H + h;
      const float* att_h = cache.att.data() + at(bh, at(Tq, Tk));
      const float* drop_h = cache.has_dropout ? cache.drop.data() + at(bh, at(Tq, Tk)) : nullptr;
      for (int i = 0; i < Tq; ++i) {
        const float* att_row = att_h + at(i, Tk);
        const float* dctx_i = scratch.dctx.data() + q_at(b, i, h);
        // dp = dctx_i . v_j (times the dropout scale), dv_j += p'_ij dctx_i
        for (int j = 0; j < L; ++j) {
          const double keep = drop_h != nullptr ? drop_h[at(i, Tk) + j] : 1.0;
          double dot = 0.0;
          for (int d = 0; d < hd; ++d) dot += static_cast<double>(dctx_i[d]) * cache.v[k_at(b, j, h) + d];
          dp[j] = dot * keep;
          for (int d = 0; d < hd; ++d) {
            scratch.dv[k_at(b, j, h) + d] += static_cast<float>(att_row[j] * keep * dctx_i[d]);
          }
        }
        // softmax backward
        double dot = 0.0;
        for (int j = 0; j < L; ++j) dot += att_row[j] * dp[j];
        float* dscore_row = scratch.datt.data() + at(bh, at(Tq, Tk)) + at(i, Tk);
        for (int j = 0; j < Tk; ++j) {
          ds[j] = j < L ? att_row[j] * (dp[j] - dot) : 0.0;
          dscore_row[j] = static_cast<float>(ds[j]);
        }
        // dq_i = scale sum_j ds_j k_j, dk_j += scale ds_j q_i
        const float* qi = cache.q.data() + q_at(b, i, h);
        for (int d = 0; d < hd; ++d) {
          double acc = 0.0;
          for (int j = 0; j < L; ++j) acc += ds[j] * cache.k[k_at(b, j, h) + d];
          scratch.dq[q_at(b, i, h) + d] = static_cast<float>(scale * acc);
        }
        for (int j = 0; j < L; ++j) {
          for (int d = 0; d < hd; ++d) {
            scratch.dk[k_at(b, j, h) + d] += static_cast<float>(scale * ds[j] * qi[d]);
          }
        }
      }
    }
  }

  linear_backward_naive(dquery_in, din_proj_w, din_proj_b, scratch.dq.data(), query_in, in_proj_w,
                        B * Tq, C, C);
  linear_backward_naive(dkv_in, din_proj_w ? din_proj_w + CC : nullptr,
                        din_proj_b ? din_proj_b + C : nullptr, scratch.dk.data(), kv_in,
                        in_proj_w + CC, B * Tk, C, C);
  linear_backward_naive(dkv_in, din_proj_w ? din_proj_w + 2 * CC : nullptr,
                        din_proj_b ? din_proj_b + 2 * C : nullptr, scratch.dv.data(), kv_in,
                        in_proj_w + 2 * CC, B * Tk, C, C);
}

}  // namespace umf::nn
