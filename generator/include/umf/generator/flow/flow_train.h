// The flows' training losses and gradients for one batch (../shared/docs/UMF-method.md,
// sections 3 and 4). The VAE is frozen: latents come in as data.
//
// P-Flow: each sample draws its own pyramid stage k, t' ~ U(0, 1) and noise at stage k's
// resolution (pyramid.h); samples are grouped by stage, one forward per group;
//   loss = mean over the batch's elements of (v - target)^2.
// S-Flow: each sample (a responder W after m_b earlier persons) draws t ~ U(0, 1) and eps;
//   C = ContextAdapter(earlier persons), input = concat(x_r, x_a) (sflow_paths.h),
//   loss = L_a + lambda_recon L_r, L_a / L_r = mean (v_a - (W - C))^2 / mean (v_r - (C - eps))^2,
// differentiated through every appearance of C (the inputs and both targets) into the adapter.
//
// Text: pooled vectors (B, E) from the flow's text head, already replaced by the null text for the
// samples whose condition was dropped; dtext (B, E) receives their gradient.
#pragma once

#include <vector>

#include "umf/generator/flow/context_adapter.h"
#include "umf/generator/flow/flow_net.h"
#include "umf/generator/flow/pyramid.h"
#include "umf/generator/nn/rng.h"

namespace umf::flow {

// z: (B, P, R) clean first-person latents, dataset: (B). Returns the loss; gradients are added
// into the store, dtext is resized to (B, E) and overwritten.
double prior_loss_and_grad(nn::ParamStore& store, const FlowNet& net,
                           const PyramidSchedule& schedule, const float* z, const float* text,
                           const int* dataset, int B, nn::Rng& rng, std::vector<float>& dtext,
                           nn::RunMode mode);

struct ResponseLoss {
  double total = 0, reaction = 0, context = 0;  // total = reaction + lambda * context
};

// How S-Flow's two paths are trained (FlowConfig's fields of the same names).
struct ResponsePathOptions {
  float lambda_recon = 1.f;   // the context path's weight
  float start_noise = 0.f;    // the reaction path's start noise sigma (sflow_paths.h; 0: C)
  float time_exponent = 1.f;  // t = u^k, u ~ U(0, 1) (sflow_paths.h, sflow_time; 1: uniform)
};

// W: (B, P, R) responders' latents, previous: (B, M, P, R) with persons (B) valid slots each.
ResponseLoss response_loss_and_grad(nn::ParamStore& store, const FlowNet& net,
                                    const ContextAdapter& adapter, const float* W,
                                    const float* previous, const int* persons, int B, int M,
                                    const float* text, const ResponsePathOptions& paths,
                                    nn::Rng& rng, std::vector<float>& dtext, nn::RunMode mode);

}  // namespace umf::flow
