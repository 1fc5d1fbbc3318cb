// Transformer blocks of the UMF engine: post-norm encoder and decoder layers, plain stacks and
// the SkipTransformer of MLD / UMF, each a forward / backward pair over a batch of padded
// sequences (llm.c style: no hidden state, caches owned by the caller, backward adds into grads).
//
// Dimensions: B = batch, T = tokens per sample (padded), Tm = memory tokens (decoder), N = B*T,
// C = width, H = heads, FF = feed-forward width, L = layers.
//
// Encoder layer (torch.nn.TransformerEncoderLayer, norm_first = False, activation GELU):
//   x1  = LN1(x + drop(SelfAttn(x)))
//   out = LN2(x1 + drop(W2 drop(GELU(W1 x1 + b1)) + b2))
// Decoder layer (torch.nn.TransformerDecoderLayer, norm_first = False, activation GELU):
//   x1  = LN1(x + drop(SelfAttn(x)))
//   x2  = LN2(x1 + drop(CrossAttn(x1, memory)))
//   out = LN3(x2 + drop(FFN(x2)))
// Self-attention masks keys beyond each sample's length; cross-attention masks memory tokens
// beyond each sample's memory length. Padded rows are computed but meaningless (callers mask
// their losses, so their gradients arrive as zeros).
//
// SkipTransformer (MLD's SkipTransformerEncoder / SkipTransformerDecoder), L odd:
//   (L-1)/2 input blocks, each output pushed on a stack; a middle block; (L-1)/2 output blocks,
//   block j: x = Layer_j(Linear_j(concat(x, stack.pop()))) with Linear_j: 2C -> C; final LN.
//
// Parameter names follow the PyTorch modules so checkpoints convert one to one, e.g.
// "<prefix>.input_blocks.0.self_attn.in_proj_weight", "<prefix>.middle_block.linear1.weight",
// "<prefix>.output_blocks.1.multihead_attn.out_proj.bias", "<prefix>.linear_blocks.0.weight",
// "<prefix>.norm.weight". Initialisation as MLD's _reset_parameters: Xavier uniform for every
// matrix; attention biases 0; Linear biases U(-1/sqrt(C_in), 1/sqrt(C_in)) (PyTorch's default);
// LayerNorm weight 1, bias 0.
//
// FLOPs: forwards add 2 x (multiply-adds of every matrix product) to a FlopCounter when given;
// elementwise work (LayerNorm, GELU, softmax) is not counted.
#pragma once

#include <string>
#include <vector>

#include "umf/generator/nn/attention.h"
#include "umf/generator/nn/params.h"
#include "umf/generator/nn/rng.h"

namespace umf::nn {

struct TransformerDims {
  int C = 256;           // width
  int H = 4;             // attention heads (C % H == 0)
  int FF = 1024;         // feed-forward width
  float dropout = 0.1f;  // residual, feed-forward and attention dropout (training only)
};

// Matrix-product FLOPs of the forwards that received it.
struct FlopCounter {
  double flops = 0;
};

// Whether a forward trains (dropout on, drawing from rng) or infers (dropout off, rng unused).
struct RunMode {
  bool train = false;
  Rng* rng = nullptr;  // required when train and dropout > 0
};

// ---------------------------------------------------------------------------------------------
// parameter groups (indices into a ParamStore)

struct LinearParams {
  int w = -1;  // (OC, C)
  int b = -1;  // (OC), -1 without bias
  int C = 0, OC = 0;
};
struct LayerNormParams {
  int w = -1;  // (C)
  int b = -1;  // (C)
  int C = 0;
};
struct AttentionParams {
  int in_w = -1, in_b = -1;    // (3C, C), (3C)
  int out_w = -1, out_b = -1;  // (C, C), (C)
};

LinearParams add_linear(ParamStore& store, const std::string& prefix, int C, int OC,
                        bool bias = true);
LayerNormParams add_layernorm(ParamStore& store, const std::string& prefix, int C);
AttentionParams add_attention(ParamStore& store, const std::string& prefix, int C);

// out: (N, OC) = Linear(inp: (N, C)) with the store's weights.
void linear_apply(float* out, const float* inp, const ParamStore& store, const LinearParams& p,
                  int N, FlopCounter* flops = nullptr);
// dinp: (N, C) or nullptr (added into), grads of p added into the store, dout: (N, OC).
void linear_apply_backward(float* dinp, ParamStore& store, const LinearParams& p,
                           const float* dout, const float* inp, int N);

// ---------------------------------------------------------------------------------------------
// layers

struct EncoderLayer {
  AttentionParams self_attn;
  LinearParams linear1, linear2;  // C -> FF, FF -> C
  LayerNormParams norm1, norm2;
};
struct DecoderLayer {
  AttentionParams self_attn, cross_attn;  // cross: "multihead_attn" as in PyTorch
  LinearParams linear1, linear2;
  LayerNormParams norm1, norm2, norm3;
};

EncoderLayer add_encoder_layer(ParamStore& store, const std::string& prefix,
                               const TransformerDims& dims);
DecoderLayer add_decoder_layer(ParamStore& store, const std::string& prefix,
                               const TransformerDims& dims);

// out = LN(x + drop(inner)): what backward needs.
struct ResidualNormActs {
  std::vector<float> inner;  // (N, C) output of the sublayer (attention or FFN)
  std::vector<float> mask;   // (N, C) dropout scales on inner
  std::vector<float> sum;    // (N, C) x + drop(inner), the LayerNorm input
  std::vector<float> mean;   // (N)
  std::vector<float> rstd;   // (N)
  std::vector<float> out;    // (N, C) LayerNorm output
};
// inner = W2 drop(GELU(W1 x + b1)) + b2.
struct FeedForwardActs {
  std::vector<float> pre;      // (N, FF) W1 x + b1
  std::vector<float> act;      // (N, FF) GELU(pre)
  std::vector<float> mask;     // (N, FF) dropout scales
  std::vector<float> dropped;  // (N, FF) act * mask, the input of W2
};

struct EncoderLayerActs {
  AttentionCache attn;
  ResidualNormActs r1;  // r1.out = x1
  FeedForwardActs ff;
  ResidualNormActs r2;  // r2.out = the layer's output
  const float* output() const { return r2.out.data(); }
};
struct DecoderLayerActs {
  AttentionCache self_attn, cross_attn;
  ResidualNormActs r1, r2;  // r1.out = x1, r2.out = x2
  FeedForwardActs ff;
  ResidualNormActs r3;      // r3.out = the layer's output
  const float* output() const { return r3.out.data(); }
};

// Backward work buffers, shared by every layer of a model (sized on use, grown only).
struct TransformerScratch {
  AttentionScratch attn;
  std::vector<float> dsum, dinner, dx1, dx2;  // (N, C)
  std::vector<float> dff_a, dff_b;            // (N, FF)
  std::vector<float> dcat;                    // (N, 2C) skip concatenations
  std::vector<float> dx, dprev;               // (N, C) running gradients of stacks
  std::vector<std::vector<float>> dskips;     // per input block: (N, C)
};

// The output lands in acts (acts.output()); inp: (B, T, C), lengths: (B) valid tokens or nullptr.
void encoder_layer_forward(EncoderLayerActs& acts, const float* inp, const int* lengths,
                           const ParamStore& store, const EncoderLayer& layer, int B, int T,
                           const TransformerDims& dims, RunMode mode, FlopCounter* flops = nullptr);
// dinp: (B, T, C) or nullptr, added into; grads added into the store; dout: (B, T, C).
void encoder_layer_backward(float* dinp, ParamStore& store, TransformerScratch& scratch,
                            const float* dout, const EncoderLayerActs& acts, const float* inp,
                            const int* lengths, const EncoderLayer& layer, int B, int T,
                            const TransformerDims& dims);

// memory: (B, Tm, C), memory_lengths: (B) valid memory tokens or nullptr.
void decoder_layer_forward(DecoderLayerActs& acts, const float* inp, const int* lengths,
                           const float* memory, const int* memory_lengths, const ParamStore& store,
                           const DecoderLayer& layer, int B, int T, int Tm,
                           const TransformerDims& dims, RunMode mode, FlopCounter* flops = nullptr);
// dinp: (B, T, C) or nullptr, dmemory: (B, Tm, C) or nullptr, both added into.
void decoder_layer_backward(float* dinp, float* dmemory, ParamStore& store,
                            TransformerScratch& scratch, const float* dout,
                            const DecoderLayerActs& acts, const float* inp, const int* lengths,
                            const float* memory, const int* memory_lengths,
                            const DecoderLayer& layer, int B, int T, int Tm,
                            const TransformerDims& dims);

// ---------------------------------------------------------------------------------------------
// stacks

// Plain encoder stack (the text head): L layers, optional final LayerNorm.
struct EncoderStack {
  TransformerDims dims;
  std::vector<EncoderLayer> layers;
  LayerNormParams norm;  // norm.w < 0: none
};
struct EncoderStackActs {
  std::vector<EncoderLayerActs> layers;
  std::vector<float> norm_mean, norm_rstd;  // (N)
  std::vector<float> out;                   // (N, C)
};
EncoderStack add_encoder_stack(ParamStore& store, const std::string& prefix,
                               const TransformerDims& dims, int layers, bool final_norm);
void encoder_stack_forward(EncoderStackActs& acts, const float* inp, const int* lengths,
                           const ParamStore& store, const EncoderStack& stack, int B, int T,
                           RunMode mode, FlopCounter* flops = nullptr);
void encoder_stack_backward(float* dinp, ParamStore& store, TransformerScratch& scratch,
                            const float* dout, const EncoderStackActs& acts, const float* inp,
                            const int* lengths, const EncoderStack& stack, int B, int T);

// SkipTransformer encoder / decoder (layers odd, >= 1).
struct SkipEncoder {
  TransformerDims dims;
  std::vector<EncoderLayer> input_blocks, output_blocks;
  EncoderLayer middle_block;
  std::vector<LinearParams> linear_blocks;  // 2C -> C, one per output block
  LayerNormParams norm;
};
struct SkipDecoder {
  TransformerDims dims;
  std::vector<DecoderLayer> input_blocks, output_blocks;
  DecoderLayer middle_block;
  std::vector<LinearParams> linear_blocks;
  LayerNormParams norm;
};

template <typename LayerActs>
struct SkipActs {
  std::vector<LayerActs> layers;         // execution order: input blocks, middle, output blocks
  std::vector<std::vector<float>> cat;   // per output block: (N, 2C) concat(x, skip)
  std::vector<std::vector<float>> proj;  // per output block: (N, C) Linear(cat), the block input
  std::vector<float> norm_mean, norm_rstd;  // (N)
  std::vector<float> out;                   // (N, C)
};
using SkipEncoderActs = SkipActs<EncoderLayerActs>;
using SkipDecoderActs = SkipActs<DecoderLayerActs>;

SkipEncoder add_skip_encoder(ParamStore& store, const std::string& prefix,
                             const TransformerDims& dims, int layers);
SkipDecoder add_skip_decoder(ParamStore& store, const std::string& prefix,
                             const TransformerDims& dims, int layers);

// Output in acts.out: (B, T, C).
void skip_encoder_forward(SkipEncoderActs& acts, const float* inp, const int* lengths,
                          const ParamStore& store, const SkipEncoder& net, int B, int T,
                          RunMode mode, FlopCounter* flops = nullptr);
void skip_encoder_backward(float* dinp, ParamStore& store, TransformerScratch& scratch,
                           const float* dout, const SkipEncoderActs& acts, const float* inp,
                           const int* lengths, const SkipEncoder& net, int B, int T);

void skip_decoder_forward(SkipDecoderActs& acts, const float* inp, const int* lengths,
                          const float* memory, const int* memory_lengths, const ParamStore& store,
                          const SkipDecoder& net, int B, int T, int Tm, RunMode mode,
                          FlopCounter* flops = nullptr);
void skip_decoder_backward(float* dinp, float* dmemory, ParamStore& store,
                           TransformerScratch& scratch, const float* dout,
                           const SkipDecoderActs& acts, const float* inp, const int* lengths,
                           const float* memory, const int* memory_lengths, const SkipDecoder& net,
                           int B, int T, int Tm);

// Matrix-product FLOPs of one attention forward (for benchmarks and the FLOP counter).
double attention_flops(int B, int Tq, int Tk, int C, int H);

}  // namespace umf::nn
