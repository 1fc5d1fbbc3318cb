// Transformer blocks: encoder / decoder layers, plain stacks, SkipTransformer (see transformer.h).
#include "umf/generator/nn/transformer.h"

#include <algorithm>
#include <cassert>
#include <cmath>

#include "umf/generator/nn/ops.h"

namespace umf::nn {
namespace {

void resize(std::vector<float>& v, int64_t n) { v.resize(static_cast<size_t>(n)); }

void zero(std::vector<float>& v, int64_t n) {
  resize(v, n);
  std::fill(v.begin(), v.end(), 0.f);
}

// dst += src (n values); dst may be nullptr (nothing to add into).
void add_into(float* dst, const float* src, int64_t n) {
  if (dst == nullptr) return;
  for (int64_t i = 0; i < n; ++i) dst[i] += src[i];
}

const float* optional_value(const ParamStore& store, int index) {
  return index < 0 ? nullptr : store.value(index);
}
float* optional_grad(ParamStore& store, int index) {
  return index < 0 ? nullptr : store.grad(index);
}

float dropout_p(const TransformerDims& dims, RunMode mode) {
  return mode.train ? dims.dropout : 0.f;
}

// Dropout needs an Rng& even when it is off; this one is never drawn from then.
Rng& rng_of(RunMode mode) {
  static thread_local Rng unused(0);
  assert(!mode.train || mode.rng != nullptr);
  return mode.rng ? *mode.rng : unused;
}

// ---- sublayer pieces ----

// r.out = LN(x + drop(r.inner)); r.inner is filled by the caller.
void residual_norm_forward(ResidualNormActs& r, const float* x, const ParamStore& store,
                           const LayerNormParams& ln, int N, const TransformerDims& dims,
                           RunMode mode) {
  const int64_t n = int64_t{N} * dims.C;
  resize(r.mask, n);
  resize(r.sum, n);
  resize(r.out, n);
  resize(r.mean, N);
  resize(r.rstd, N);
  const float p = dropout_p(dims, mode);
  dropout_forward(r.sum.data(), r.mask.data(), r.inner.data(), static_cast<int>(n), p, mode.train,
                  rng_of(mode));
  residual_forward(r.sum.data(), x, r.sum.data(), static_cast<int>(n));
  layernorm_forward(r.out.data(), r.mean.data(), r.rstd.data(), r.sum.data(), store.value(ln.w),
                    store.value(ln.b), N, dims.C);
}

// Backward of residual_norm_forward: dx += dsum, scratch.dinner = d(inner), LN grads added.
void residual_norm_backward(float* dx, ParamStore& store, TransformerScratch& s,
                            const float* dout, const ResidualNormActs& r, const LayerNormParams& ln,
                            int N, int C) {
  const int64_t n = int64_t{N} * C;
  zero(s.dsum, n);
  // out = LN(sum)
  layernorm_backward(s.dsum.data(), store.grad(ln.w), store.grad(ln.b), dout, r.sum.data(),
                     store.value(ln.w), r.mean.data(), r.rstd.data(), N, C);
  // sum = x + drop(inner)
  add_into(dx, s.dsum.data(), n);
  zero(s.dinner, n);
  dropout_backward(s.dinner.data(), s.dsum.data(), r.mask.data(), static_cast<int>(n));
}

// inner = W2 drop(GELU(W1 x + b1)) + b2.
void feed_forward_forward(std::vector<float>& inner, FeedForwardActs& f, const float* x,
                          const ParamStore& store, const LinearParams& l1, const LinearParams& l2,
                          int N, const TransformerDims& dims, RunMode mode, FlopCounter* flops) {
  const int64_t n_ff = int64_t{N} * dims.FF;
  resize(f.pre, n_ff);
  resize(f.act, n_ff);
  resize(f.mask, n_ff);
  resize(f.dropped, n_ff);
  resize(inner, int64_t{N} * dims.C);
  linear_apply(f.pre.data(), x, store, l1, N, flops);
  gelu_forward(f.act.data(), f.pre.data(), static_cast<int>(n_ff));
  dropout_forward(f.dropped.data(), f.mask.data(), f.act.data(), static_cast<int>(n_ff),
                  dropout_p(dims, mode), mode.train, rng_of(mode));
  linear_apply(inner.data(), f.dropped.data(), store, l2, N, flops);
}

// Backward of feed_forward_forward: dx += d(x), given dinner = d(inner).
void feed_forward_backward(float* dx, ParamStore& store, TransformerScratch& s,
                           const float* dinner, const FeedForwardActs& f, const float* x,
                           const LinearParams& l1, const LinearParams& l2, int N,
                           const TransformerDims& dims) {
  const int64_t n_ff = int64_t{N} * dims.FF;
  zero(s.dff_a, n_ff);
  // inner = W2 dropped + b2
  linear_apply_backward(s.dff_a.data(), store, l2, dinner, f.dropped.data(), N);
  // dropped = act * mask
  zero(s.dff_b, n_ff);
  dropout_backward(s.dff_b.data(), s.dff_a.data(), f.mask.data(), static_cast<int>(n_ff));
  // act = GELU(pre)
  zero(s.dff_a, n_ff);
  gelu_backward(s.dff_a.data(), s.dff_b.data(), f.pre.data(), static_cast<int>(n_ff));
  // pre = W1 x + b1
  linear_apply_backward(dx, store, l1, s.dff_a.data(), x, N);
}

void attention_apply(float* out, AttentionCache& cache, const float* q_in, const float* kv_in,
                     const int* kv_lengths, const ParamStore& store, const AttentionParams& a,
                     int B, int Tq, int Tk, const TransformerDims& dims, RunMode mode,
                     FlopCounter* flops) {
  const float p = dropout_p(dims, mode);
  attention_forward(out, cache, q_in, kv_in, kv_lengths, store.value(a.in_w),
                    optional_value(store, a.in_b), store.value(a.out_w),
                    optional_value(store, a.out_b), B, Tq, Tk, dims.C, dims.H, p,
                    p > 0.f ? &rng_of(mode) : nullptr);
  if (flops) flops->flops += attention_flops(B, Tq, Tk, dims.C, dims.H);
}

void attention_apply_backward(float* dq_in, float* dkv_in, ParamStore& store,
                              TransformerScratch& s, const float* dout,
                              const AttentionCache& cache, const float* q_in, const float* kv_in,
                              const int* kv_lengths, const AttentionParams& a, int B, int Tq,
                              int Tk, const TransformerDims& dims) {
  attention_backward(dq_in, dkv_in, store.grad(a.in_w), optional_grad(store, a.in_b),
                     store.grad(a.out_w), optional_grad(store, a.out_b), s.attn, dout, cache, q_in,
                     kv_in, kv_lengths, store.value(a.in_w), store.value(a.out_w), B, Tq, Tk,
                     dims.C, dims.H);
}

// ---- SkipTransformer, shared by the encoder and the decoder ----

template <typename Acts, typename LayerForward>
void skip_forward(SkipActs<Acts>& acts, const float* inp, int n_in, int n_out,
                  const std::vector<LinearParams>& linear_blocks, const LayerNormParams& norm,
                  const ParamStore& store, int N, int C, FlopCounter* flops,
                  LayerForward&& layer_forward) {
  acts.layers.resize(static_cast<size_t>(n_in + 1 + n_out));
  acts.cat.resize(static_cast<size_t>(n_out));
  acts.proj.resize(static_cast<size_t>(n_out));
  const float* x = inp;
  int k = 0;
  // input blocks, each output kept as a skip
  for (int i = 0; i < n_in; ++i, ++k) {
    layer_forward(k, acts.layers[k], x);
    x = acts.layers[k].output();
  }
  layer_forward(k, acts.layers[k], x);  // middle block
  x = acts.layers[k].output();
  ++k;
  // output blocks: x = Layer(Linear(concat(x, skips.pop())))
  for (int j = 0; j < n_out; ++j, ++k) {
    const float* skip = acts.layers[n_in - 1 - j].output();
    resize(acts.cat[j], int64_t{N} * 2 * C);
    resize(acts.proj[j], int64_t{N} * C);
    concat_channels_forward(acts.cat[j].data(), x, skip, N, C, C);
    linear_apply(acts.proj[j].data(), acts.cat[j].data(), store, linear_blocks[j], N, flops);
    layer_forward(k, acts.layers[k], acts.proj[j].data());
    x = acts.layers[k].output();
  }
  resize(acts.out, int64_t{N} * C);
  resize(acts.norm_mean, N);
  resize(acts.norm_rstd, N);
  layernorm_forward(acts.out.data(), acts.norm_mean.data(), acts.norm_rstd.data(), x,
                    store.value(norm.w), store.value(norm.b), N, C);
}

// layer_backward(k, dinp, dout, layer_input) adds the layer's input gradient into dinp.
template <typename Acts, typename LayerBackward>
void skip_backward(float* dinp, ParamStore& store, TransformerScratch& s, const float* dout,
                   const SkipActs<Acts>& acts, const float* inp, int n_in, int n_out,
                   const std::vector<LinearParams>& linear_blocks, const LayerNormParams& norm,
                   int N, int C, LayerBackward&& layer_backward) {
  const int64_t n = int64_t{N} * C;
  auto layer_input = [&](int k) -> const float* {
    if (k == 0) return inp;
    if (k <= n_in) return acts.layers[k - 1].output();
    return acts.proj[k - n_in - 1].data();
  };
  s.dskips.resize(static_cast<size_t>(n_in));
  for (int i = 0; i < n_in; ++i) zero(s.dskips[i], n);
  // out = LN(x_last)
  zero(s.dx, n);
  layernorm_backward(s.dx.data(), store.grad(norm.w), store.grad(norm.b), dout,
                     acts.layers.back().output(), store.value(norm.w), acts.norm_mean.data(),
                     acts.norm_rstd.data(), N, C);
  for (int j = n_out - 1; j >= 0; --j) {
    const int k = n_in + 1 + j;
    zero(s.dprev, n);
    layer_backward(k, s.dprev.data(), s.dx.data(), layer_input(k));
    // proj = Linear(cat), cat = concat(x, skip)
    zero(s.dcat, 2 * n);
    linear_apply_backward(s.dcat.data(), store, linear_blocks[j], s.dprev.data(),
                          acts.cat[j].data(), N);
    zero(s.dx, n);
    concat_channels_backward(s.dx.data(), s.dskips[n_in - 1 - j].data(), s.dcat.data(), N, C, C);
  }
  for (int k = n_in; k >= 0; --k) {  // middle block, then input blocks
    if (k < n_in) add_into(s.dx.data(), s.dskips[k].data(), n);  // the skip taken from block k
    zero(s.dprev, n);
    layer_backward(k, s.dprev.data(), s.dx.data(), layer_input(k));
    std::swap(s.dx, s.dprev);
  }
  add_into(dinp, s.dx.data(), n);
}

int half_layers(int layers) {
  assert(layers >= 1 && layers % 2 == 1);
  return (layers - 1) / 2;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// parameter groups

LinearParams add_linear(ParamStore& store, const std::string& prefix, int C, int OC, bool bias) {
  LinearParams p;
  p.C = C;
  p.OC = OC;
  p.w = store.add(prefix + ".weight", {OC, C}, Init::xavier_uniform());
  if (bias) p.b = store.add(prefix + ".bias", {OC}, Init::uniform(1.f / std::sqrt(float(C))));
  return p;
}

LayerNormParams add_layernorm(ParamStore& store, const std::string& prefix, int C) {
  LayerNormParams p;
  p.C = C;
  p.w = store.add(prefix + ".weight", {C}, Init::ones());
  p.b = store.add(prefix + ".bias", {C}, Init::zeros());
  return p;
}

AttentionParams add_attention(ParamStore& store, const std::string& prefix, int C) {
  AttentionParams p;
  p.in_w = store.add(prefix + ".in_proj_weight", {3 * C, C}, Init::xavier_uniform());
  p.in_b = store.add(prefix + ".in_proj_bias", {3 * C}, Init::zeros());
  p.out_w = store.add(prefix + ".out_proj.weight", {C, C}, Init::xavier_uniform());
  p.out_b = store.add(prefix + ".out_proj.bias", {C}, Init::zeros());
  return p;
}

void linear_apply(float* out, const float* inp, const ParamStore& store, const LinearParams& p,
                  int N, FlopCounter* flops) {
  linear_forward(out, inp, store.value(p.w), optional_value(store, p.b), N, p.C, p.OC);
  if (flops) flops->flops += 2.0 * N * p.C * p.OC;
}

void linear_apply_backward(float* dinp, ParamStore& store, const LinearParams& p,
                           const float* dout, const float* inp, int N) {
  linear_backward(dinp, store.grad(p.w), optional_grad(store, p.b), dout, inp, store.value(p.w),
                  N, p.C, p.OC);
}

double attention_flops(int B, int Tq, int Tk, int C, int H) {
  const double hd = double(C) / H;
  const double projections = 2.0 * B * Tq * C * C + 2.0 * 2.0 * B * Tk * C * C + 2.0 * B * Tq * C * C;
  const double scores_and_context = 2.0 * 2.0 * B * H * double(Tq) * Tk * hd;
  return projections + scores_and_context;
}

// ---------------------------------------------------------------------------------------------
// layers

EncoderLayer add_encoder_layer(ParamStore& store, const std::string& prefix,
                               const TransformerDims& dims) {
  EncoderLayer l;
  l.self_attn = add_attention(store, prefix + ".self_attn", dims.C);
  l.linear1 = add_linear(store, prefix + ".linear1", dims.C, dims.FF);
  l.linear2 = add_linear(store, prefix + ".linear2", dims.FF, dims.C);
  l.norm1 = add_layernorm(store, prefix + ".norm1", dims.C);
  l.norm2 = add_layernorm(store, prefix + ".norm2", dims.C);
  return l;
}

DecoderLayer add_decoder_layer(ParamStore& store, const std::string& prefix,
                               const TransformerDims& dims) {
  DecoderLayer l;
  l.self_attn = add_attention(store, prefix + ".self_attn", dims.C);
  l.cross_attn = add_attention(store, prefix + ".multihead_attn", dims.C);
  l.linear1 = add_linear(store, prefix + ".linear1", dims.C, dims.FF);
  l.linear2 = add_linear(store, prefix + ".linear2", dims.FF, dims.C);
  l.norm1 = add_layernorm(store, prefix + ".norm1", dims.C);
  l.norm2 = add_layernorm(store, prefix + ".norm2", dims.C);
  l.norm3 = add_layernorm(store, prefix + ".norm3", dims.C);
  return l;
}

void encoder_layer_forward(EncoderLayerActs& acts, const float* inp, const int* lengths,
                           const ParamStore& store, const EncoderLayer& layer, int B, int T,
                           const TransformerDims& dims, RunMode mode, FlopCounter* flops) {
  const int N = B * T;
  // x1 = LN1(x + drop(SelfAttn(x)))
  resize(acts.r1.inner, int64_t{N} * dims.C);
  attention_apply(acts.r1.inner.data(), acts.attn, inp, inp, lengths, store, layer.self_attn, B, T,
                  T, dims, mode, flops);
  residual_norm_forward(acts.r1, inp, store, layer.norm1, N, dims, mode);
  // out = LN2(x1 + drop(FFN(x1)))
  feed_forward_forward(acts.r2.inner, acts.ff, acts.r1.out.data(), store, layer.linear1,
                       layer.linear2, N, dims, mode, flops);
  residual_norm_forward(acts.r2, acts.r1.out.data(), store, layer.norm2, N, dims, mode);
}

void encoder_layer_backward(float* dinp, ParamStore& store, TransformerScratch& s,
                            const float* dout, const EncoderLayerActs& acts, const float* inp,
                            const int* lengths, const EncoderLayer& layer, int B, int T,
                            const TransformerDims& dims) {
  const int N = B * T;
  const int64_t n = int64_t{N} * dims.C;
  // out = LN2(x1 + drop(FFN(x1)))
  zero(s.dx1, n);
  residual_norm_backward(s.dx1.data(), store, s, dout, acts.r2, layer.norm2, N, dims.C);
  feed_forward_backward(s.dx1.data(), store, s, s.dinner.data(), acts.ff, acts.r1.out.data(),
                        layer.linear1, layer.linear2, N, dims);
  // x1 = LN1(x + drop(SelfAttn(x)))
  residual_norm_backward(dinp, store, s, s.dx1.data(), acts.r1, layer.norm1, N, dims.C);
  attention_apply_backward(dinp, dinp, store, s, s.dinner.data(), acts.attn, inp, inp, lengths,
                           layer.self_attn, B, T, T, dims);
}

void decoder_layer_forward(DecoderLayerActs& acts, const float* inp, const int* lengths,
                           const float* memory, const int* memory_lengths, const ParamStore& store,
                           const DecoderLayer& layer, int B, int T, int Tm,
                           const TransformerDims& dims, RunMode mode, FlopCounter* flops) {
  const int N = B * T;
  // x1 = LN1(x + drop(SelfAttn(x)))
  resize(acts.r1.inner, int64_t{N} * dims.C);
  attention_apply(acts.r1.inner.data(), acts.self_attn, inp, inp, lengths, store, layer.self_attn,
                  B, T, T, dims, mode, flops);
  residual_norm_forward(acts.r1, inp, store, layer.norm1, N, dims, mode);
  // x2 = LN2(x1 + drop(CrossAttn(x1, memory)))
  resize(acts.r2.inner, int64_t{N} * dims.C);
  attention_apply(acts.r2.inner.data(), acts.cross_attn, acts.r1.out.data(), memory,
                  memory_lengths, store, layer.cross_attn, B, T, Tm, dims, mode, flops);
  residual_norm_forward(acts.r2, acts.r1.out.data(), store, layer.norm2, N, dims, mode);
  // out = LN3(x2 + drop(FFN(x2)))
  feed_forward_forward(acts.r3.inner, acts.ff, acts.r2.out.data(), store, layer.linear1,
                       layer.linear2, N, dims, mode, flops);
  residual_norm_forward(acts.r3, acts.r2.out.data(), store, layer.norm3, N, dims, mode);
}

void decoder_layer_backward(float* dinp, float* dmemory, ParamStore& store, TransformerScratch& s,
                            const float* dout, const DecoderLayerActs& acts, const float* inp,
                            const int* lengths, const float* memory, const int* memory_lengths,
                            const DecoderLayer& layer, int B, int T, int Tm,
                            const TransformerDims& dims) {
  const int N = B * T;
  const int64_t n = int64_t{N} * dims.C;
  // out = LN3(x2 + drop(FFN(x2)))
  zero(s.dx2, n);
  residual_norm_backward(s.dx2.data(), store, s, dout, acts.r3, layer.norm3, N, dims.C);
  feed_forward_backward(s.dx2.data(), store, s, s.dinner.data(), acts.ff, acts.r2.out.data(),
                        layer.linear1, layer.linear2, N, dims);
  // x2 = LN2(x1 + drop(CrossAttn(x1, memory)))
  zero(s.dx1, n);
  residual_norm_backward(s.dx1.data(), store, s, s.dx2.data(), acts.r2, layer.norm2, N, dims.C);
  attention_apply_backward(s.dx1.data(), dmemory, store, s, s.dinner.data(), acts.cross_attn,
                           acts.r1.out.data(), memory, memory_lengths, layer.cross_attn, B, T, Tm,
                           dims);
  // x1 = LN1(x + drop(SelfAttn(x)))
  residual_norm_backward(dinp, store, s, s.dx1.data(), acts.r1, layer.norm1, N, dims.C);
  attention_apply_backward(dinp, dinp, store, s, s.dinner.data(), acts.self_attn, inp, inp,
                           lengths, layer.self_attn, B, T, T, dims);
}

// ---------------------------------------------------------------------------------------------
// stacks

EncoderStack add_encoder_stack(ParamStore& store, const std::string& prefix,
                               const TransformerDims& dims, int layers, bool final_norm) {
  EncoderStack stack;
  stack.dims = dims;
  for (int i = 0; i < layers; ++i)
    stack.layers.push_back(add_encoder_layer(store, prefix + ".layers." + std::to_string(i), dims));
  if (final_norm) stack.norm = add_layernorm(store, prefix + ".norm", dims.C);
  return stack;
}

void encoder_stack_forward(EncoderStackActs& acts, const float* inp, const int* lengths,
                           const ParamStore& store, const EncoderStack& stack, int B, int T,
                           RunMode mode, FlopCounter* flops) {
  const int N = B * T;
  const int64_t n = int64_t{N} * stack.dims.C;
  acts.layers.resize(stack.layers.size());
  const float* x = inp;
  for (size_t i = 0; i < stack.layers.size(); ++i) {
    encoder_layer_forward(acts.layers[i], x, lengths, store, stack.layers[i], B, T, stack.dims,
                          mode, flops);
    x = acts.layers[i].output();
  }
  resize(acts.out, n);
  if (stack.norm.w < 0) {
    std::copy(x, x + n, acts.out.begin());
    return;
  }
  resize(acts.norm_mean, N);
  resize(acts.norm_rstd, N);
  layernorm_forward(acts.out.data(), acts.norm_mean.data(), acts.norm_rstd.data(), x,
                    store.value(stack.norm.w), store.value(stack.norm.b), N, stack.dims.C);
}

void encoder_stack_backward(float* dinp, ParamStore& store, TransformerScratch& s,
                            const float* dout, const EncoderStackActs& acts, const float* inp,
                            const int* lengths, const EncoderStack& stack, int B, int T) {
  const int N = B * T;
  const int64_t n = int64_t{N} * stack.dims.C;
  const int L = static_cast<int>(stack.layers.size());
  auto layer_input = [&](int i) { return i == 0 ? inp : acts.layers[i - 1].output(); };
  zero(s.dx, n);
  if (stack.norm.w < 0) {
    add_into(s.dx.data(), dout, n);
  } else {
    const float* x_last = L > 0 ? acts.layers.back().output() : inp;
    layernorm_backward(s.dx.data(), store.grad(stack.norm.w), store.grad(stack.norm.b), dout,
                       x_last, store.value(stack.norm.w), acts.norm_mean.data(),
                       acts.norm_rstd.data(), N, stack.dims.C);
  }
  for (int i = L - 1; i >= 0; --i) {
    zero(s.dprev, n);
    encoder_layer_backward(s.dprev.data(), store, s, s.dx.data(), acts.layers[i], layer_input(i),
                           lengths, stack.layers[i], B, T, stack.dims);
    std::swap(s.dx, s.dprev);
  }
  add_into(dinp, s.dx.data(), n);
}

namespace {

// Registers a SkipTransformer's parameters in execution order; add_layer(store, prefix, dims)
// adds one encoder or decoder layer (the only difference between the two networks).
template <typename Net, typename AddLayer>
Net add_skip_net(ParamStore& store, const std::string& prefix, const TransformerDims& dims,
                 int layers, AddLayer&& add_layer) {
  const int half = half_layers(layers);
  Net net;
  net.dims = dims;
  for (int i = 0; i < half; ++i)
    net.input_blocks.push_back(add_layer(store, prefix + ".input_blocks." + std::to_string(i), dims));
  net.middle_block = add_layer(store, prefix + ".middle_block", dims);
  for (int i = 0; i < half; ++i)
    net.output_blocks.push_back(
        add_layer(store, prefix + ".output_blocks." + std::to_string(i), dims));
  for (int i = 0; i < half; ++i)
    net.linear_blocks.push_back(
        add_linear(store, prefix + ".linear_blocks." + std::to_string(i), 2 * dims.C, dims.C));
  net.norm = add_layernorm(store, prefix + ".norm", dims.C);
  return net;
}

}  // namespace

SkipEncoder add_skip_encoder(ParamStore& store, const std::string& prefix,
                             const TransformerDims& dims, int layers) {
  return add_skip_net<SkipEncoder>(store, prefix, dims, layers, add_encoder_layer);
}

SkipDecoder add_skip_decoder(ParamStore& store, const std::string& prefix,
                             const TransformerDims& dims, int layers) {
  return add_skip_net<SkipDecoder>(store, prefix, dims, layers, add_decoder_layer);
}

namespace {

// The k-th layer in execution order: input blocks, middle block, output blocks.
template <typename Net>
const auto& layer_at(const Net& net, int k) {
  const int n_in = static_cast<int>(net.input_blocks.size());
  if (k < n_in) return net.input_blocks[k];
  if (k == n_in) return net.middle_block;
  return net.output_blocks[k - n_in - 1];
}

}  // namespace

void skip_encoder_forward(SkipEncoderActs& acts, const float* inp, const int* lengths,
                          const ParamStore& store, const SkipEncoder& net, int B, int T,
                          RunMode mode, FlopCounter* flops) {
  const int n_in = static_cast<int>(net.input_blocks.size());
  skip_forward(acts, inp, n_in, n_in, net.linear_blocks, net.norm, store, B * T, net.dims.C, flops,
               [&](int k, EncoderLayerActs& layer_acts, const float* x) {
                 encoder_layer_forward(layer_acts, x, lengths, store, layer_at(net, k), B, T,
                                       net.dims, mode, flops);
               });
}

void skip_encoder_backward(float* dinp, ParamStore& store, TransformerScratch& scratch,
                           const float* dout, const SkipEncoderActs& acts, const float* inp,
                           const int* lengths, const SkipEncoder& net, int B, int T) {
  const int n_in = static_cast<int>(net.input_blocks.size());
  skip_backward(dinp, store, scratch, dout, acts, inp, n_in, n_in, net.linear_blocks, net.norm,
                B * T, net.dims.C, [&](int k, float* dx, const float* dy, const float* x) {
                  encoder_layer_backward(dx, store, scratch, dy, acts.layers[k], x, lengths,
                                         layer_at(net, k), B, T, net.dims);
                });
}

void skip_decoder_forward(SkipDecoderActs& acts, const float* inp, const int* lengths,
                          const float* memory, const int* memory_lengths, const ParamStore& store,
                          const SkipDecoder& net, int B, int T, int Tm, RunMode mode,
                          FlopCounter* flops) {
  const int n_in = static_cast<int>(net.input_blocks.size());
  skip_forward(acts, inp, n_in, n_in, net.linear_blocks, net.norm, store, B * T, net.dims.C, flops,
               [&](int k, DecoderLayerActs& layer_acts, const float* x) {
                 decoder_layer_forward(layer_acts, x, lengths, memory, memory_lengths, store,
                                       layer_at(net, k), B, T, Tm, net.dims, mode, flops);
               });
}

void skip_decoder_backward(float* dinp, float* dmemory, ParamStore& store,
                           TransformerScratch& scratch, const float* dout,
                           const SkipDecoderActs& acts, const float* inp, const int* lengths,
                           const float* memory, const int* memory_lengths, const SkipDecoder& net,
                           int B, int T, int Tm) {
  const int n_in = static_cast<int>(net.input_blocks.size());
  skip_backward(dinp, store, scratch, dout, acts, inp, n_in, n_in, net.linear_blocks, net.norm,
                B * T, net.dims.C, [&](int k, float* dx, const float* dy, const float* x) {
                  decoder_layer_backward(dx, dmemory, store, scratch, dy, acts.layers[k], x,
                                         lengths, memory, memory_lengths, layer_at(net, k), B, T,
                                         Tm, net.dims);
                });
}

}  // namespace umf::nn
