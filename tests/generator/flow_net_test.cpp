// The flows' denoiser (P-Flow and S-Flow): shapes at every pyramid stage, the condition tokens
// matter, and the hand-written backward against finite differences (every tensor and the pooled
// text).
#include <gtest/gtest.h>

#include <cmath>

#include "errors.h"
#include "flow_fixtures.h"
#include "gradcheck.h"
#include "umf/generator/flow/flow_net.h"
#include "umf/generator/nn/rng.h"

namespace umf::flow {
namespace {

FlowNetDims tiny_dims() { return test::tiny_flow_dims(); }

struct Fixture {
  nn::ParamStore store;
  FlowNet net;
  Fixture(const FlowNetDims& d, FlowKind kind) {
    net = add_flow_net(store, kind == FlowKind::kPrior ? "pflow" : "sflow", d, kind);
    store.allocate(true);
    nn::Rng rng(1);
    store.initialise(rng);
  }
};

using test::randoms;

TEST(FlowNetTest, VelocityAtEveryStageAndTheConditionsMatter) {
  Fixture f(tiny_dims(), FlowKind::kPrior);
  const int B = 2, R = 4;
  const std::vector<float> t = {0.1f, 0.7f}, text = randoms(B * 8, 2);
  const std::vector<int> dataset = {0, 1};
  for (int side : {1, 2, 4}) {
    const std::vector<float> x = randoms(B * side * side * R, 3);
    FlowActs a;
    flow_net_forward(a, x.data(), t.data(), text.data(), dataset.data(), B, side, f.store, f.net, {});
    ASSERT_EQ(a.v.size(), size_t(B) * side * side * R);
    for (float v : a.v) ASSERT_TRUE(std::isfinite(v));
    // each condition changes the velocity of the sample it belongs to
    const std::vector<float> base = a.v;
    const std::vector<float> other_t = {0.5f, 0.7f};
    flow_net_forward(a, x.data(), other_t.data(), text.data(), dataset.data(), B, side, f.store,
                  f.net, {});
    EXPECT_NE(a.v[0], base[0]);
    EXPECT_EQ(a.v.back(), base.back());  // sample 1's time did not change
    const std::vector<int> swapped = {1, 1};
    flow_net_forward(a, x.data(), t.data(), text.data(), swapped.data(), B, side, f.store, f.net, {});
    EXPECT_NE(a.v[0], base[0]);
  }
}

TEST(FlowNetTest, TheResponseFlowTakesBothHalvesAndNoDatasetToken) {
  Fixture f(tiny_dims(), FlowKind::kResponse);
  EXPECT_EQ(f.net.dataset_embedding, -1);
  EXPECT_EQ(f.net.channels, 2 * 4);
  EXPECT_EQ(condition_tokens(f.net), 2);
  const int B = 2;
  const std::vector<float> t = {0.1f, 0.7f}, x = randoms(B * 16 * 8, 3);
  std::vector<float> text = randoms(B * 8, 2);
  FlowActs a;
  flow_net_forward(a, x.data(), t.data(), text.data(), nullptr, B, 4, f.store, f.net, {});
  ASSERT_EQ(a.v.size(), size_t(B) * 16 * 8);
  const std::vector<float> base = a.v;
  text[0] += 1.f;  // sample 0's text
  flow_net_forward(a, x.data(), t.data(), text.data(), nullptr, B, 4, f.store, f.net, {});
  EXPECT_NE(a.v[0], base[0]);
  EXPECT_EQ(a.v.back(), base.back());
}

// With the context as an input (FlowNetDims::context_input) S-Flow reads (P, 3R) and still
// returns the state's velocity (P, 2R); the third half matters; P-Flow cannot have it.
TEST(FlowNetTest, TheResponseFlowCanTakeTheContextAsAThirdHalf) {
  FlowNetDims d = tiny_dims();
  d.context_input = true;
  Fixture f(d, FlowKind::kResponse);
  EXPECT_EQ(f.net.channels, 2 * 4);
  EXPECT_EQ(f.net.input_channels, 3 * 4);
  const int B = 1;
  const std::vector<float> t = {0.3f}, text = randoms(B * 8, 2);
  std::vector<float> x = randoms(B * 16 * 12, 3);
  FlowActs a;
  flow_net_forward(a, x.data(), t.data(), text.data(), nullptr, B, 4, f.store, f.net, {});
  ASSERT_EQ(a.v.size(), size_t(B) * 16 * 8);
  const std::vector<float> base = a.v;
  x[8] += 1.f;  // token 0's first context channel
  flow_net_forward(a, x.data(), t.data(), text.data(), nullptr, B, 4, f.store, f.net, {});
  EXPECT_NE(a.v[0], base[0]);
  nn::ParamStore store;
  EXPECT_NE(test::error_of([&] {
              add_flow_net(store, "pflow", d, FlowKind::kPrior);
            }).find("only S-Flow"),
            std::string::npos);
}

TEST(FlowNetTest, ANonSquareTokenCountIsRefused) {
  FlowNetDims d = tiny_dims();
  d.latent_tokens = 12;
  nn::ParamStore store;
  EXPECT_EQ(test::error_of([&] { add_flow_net(store, "pflow", d, FlowKind::kPrior); }),
            "pflow: 12 latent tokens do not form a square grid");
}

// L = sum(w * v) for fixed random w, so dL/dv = w.
double loss_of(Fixture& f, const std::vector<float>& x, const std::vector<float>& t,
               const std::vector<float>& text, const std::vector<int>& dataset, int side,
               const std::vector<float>& w) {
  FlowActs a;
  flow_net_forward(a, x.data(), t.data(), text.data(), dataset.empty() ? nullptr : dataset.data(),
                   2, side, f.store, f.net, {});
  double loss = 0;
  for (size_t i = 0; i < w.size(); ++i) loss += double{w[i]} * a.v[i];
  return loss;
}

TEST(FlowNetTest, GradientsMatchFiniteDifferences) {
  struct Case {
    FlowKind kind;
    int side;
    bool context_input = false;
  };
  for (const Case c : {Case{FlowKind::kPrior, 2}, Case{FlowKind::kPrior, 4},
                       Case{FlowKind::kResponse, 4}, Case{FlowKind::kResponse, 4, true}}) {
    FlowNetDims d = tiny_dims();
    d.context_input = c.context_input;
    Fixture f(d, c.kind);
    const int B = 2, side = c.side, K = f.net.channels, Ki = f.net.input_channels;
    const std::vector<float> t = {0.2f, 0.9f};
    std::vector<float> text = randoms(B * 8, 5);
    const std::vector<int> dataset =
        c.kind == FlowKind::kPrior ? std::vector<int>{1, 0} : std::vector<int>{};
    std::vector<float> x = randoms(B * side * side * Ki, 6);
    const std::vector<float> w = randoms(B * side * side * K, 7);
    FlowActs a;
    FlowScratch s;
    f.store.zero_grad();
    flow_net_forward(a, x.data(), t.data(), text.data(),
                     dataset.empty() ? nullptr : dataset.data(), B, side, f.store, f.net, {});
    std::vector<float> dtext(text.size(), 0.f), dx(x.size(), 0.f);
    flow_net_backward(dtext.data(), dx.data(), f.store, s, w.data(), a, f.net);

    const auto loss = [&] { return loss_of(f, x, t, text, dataset, side, w); };
    for (int i = 0; i < f.store.size(); ++i)
      EXPECT_LE(test::grad_check_direction(f.store.value(i), f.store.grad(i), f.store.numel(i),
                                           loss, i),
                1.0)
          << f.store.name(i) << " side " << side;
    EXPECT_LE(test::grad_check_norm(text.data(), dtext.data(), text.size(), loss), 5e-3)
        << "pooled text, side " << side;
    EXPECT_LE(test::grad_check_direction(x.data(), dx.data(), x.size(), loss, 77), 1.0)
        << "input state, side " << side;
  }
}

}  // namespace
}  // namespace umf::flow
