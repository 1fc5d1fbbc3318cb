// S-Flow's Context Adapter: 1..15 previous persons, padded slots ignored, the order of the persons
// irrelevant, and the backward against finite differences.
#include <gtest/gtest.h>

#include <cmath>

#include "flow_fixtures.h"
#include "gradcheck.h"
#include "umf/generator/flow/context_adapter.h"
#include "umf/generator/nn/rng.h"

namespace umf::flow {
namespace {

constexpr int P = 4, R = 3;

struct Fixture {
  nn::ParamStore store;
  ContextAdapter net;
  explicit Fixture(int layers = 2) {
    ContextAdapterDims d;
    d.transformer = {16, 2, 32, 0.f};
    d.layers = layers;
    d.latent_tokens = P;
    d.latent_dim = R;
    net = add_context_adapter(store, "sflow.context", d);
    store.allocate(true);
    nn::Rng rng(1);
    store.initialise(rng);
  }
  std::vector<float> context(const std::vector<float>& z, const std::vector<int>& persons, int M) {
    ContextAdapterActs a;
    context_adapter_forward(a, z.data(), persons.data(), static_cast<int>(persons.size()), M,
                            store, net, {});
    return a.context;
  }
};

using test::randoms;

TEST(ContextAdapterTest, OneToFifteenPersonsAndPaddedSlotsIgnored) {
  Fixture f;
  const int M = 15;
  for (int m = 1; m <= M; ++m) {
    std::vector<float> z = randoms(static_cast<size_t>(M) * P * R, m);
    const std::vector<float> c = f.context(z, {m}, M);
    ASSERT_EQ(c.size(), size_t(P) * R);
    for (float v : c) ASSERT_TRUE(std::isfinite(v));
    // whatever the slots beyond m hold, the context is the same
    for (size_t i = static_cast<size_t>(m) * P * R; i < z.size(); ++i) z[i] = 100.f;
    EXPECT_EQ(f.context(z, {m}, M), c) << m << " persons";
    // and the same as with no padded slots at all
    z.resize(static_cast<size_t>(m) * P * R);
    const std::vector<float> tight = f.context(z, {m}, m);
    for (size_t i = 0; i < c.size(); ++i) EXPECT_NEAR(tight[i], c[i], 1e-5) << m << " persons";
  }
}

// The "no context adapter" ablation (layers 0): no tensors, the context is the latents' mean.
TEST(ContextAdapterTest, WithoutTheAdapterTheContextIsTheMeanOfTheLatents) {
  Fixture f(0);
  EXPECT_EQ(f.store.size(), 0);
  const int M = 5;
  for (int m = 1; m <= M; ++m) {
    const std::vector<float> z = randoms(static_cast<size_t>(M) * P * R, 10 + m);
    const std::vector<float> c = f.context(z, {m}, M);
    ASSERT_EQ(c.size(), size_t(P) * R);
    for (int i = 0; i < P * R; ++i) {
      double mean = 0;
      for (int k = 0; k < m; ++k) mean += z[static_cast<size_t>(k) * P * R + i];
      EXPECT_NEAR(c[i], mean / m, 1e-6) << m << " persons, element " << i;
    }
  }
  // its backward has nothing to do, and does it without touching the (empty) store
  ContextAdapterActs a;
  const std::vector<float> z = randoms(static_cast<size_t>(2) * P * R, 3);
  const int persons = 2;
  context_adapter_forward(a, z.data(), &persons, 1, 2, f.store, f.net, {});
  ContextAdapterScratch scratch;
  const std::vector<float> dcontext(static_cast<size_t>(P) * R, 1.f);
  context_adapter_backward(f.store, scratch, dcontext.data(), a, f.net);
}

TEST(ContextAdapterTest, TheOrderOfThePersonsDoesNotMatter) {
  Fixture f;
  const std::vector<float> z = randoms(3 * P * R, 4);
  std::vector<float> swapped(z.size());
  const int order[3] = {2, 0, 1};
  for (int m = 0; m < 3; ++m)
    std::copy_n(&z[order[m] * P * R], P * R, &swapped[m * P * R]);
  const std::vector<float> a = f.context(z, {3}, 3), b = f.context(swapped, {3}, 3);
  for (size_t i = 0; i < a.size(); ++i) EXPECT_NEAR(a[i], b[i], 1e-5);
  // but who is there matters
  const std::vector<float> two = f.context(z, {2}, 3);
  EXPECT_GT(std::abs(two[0] - a[0]), 1e-4);
}

TEST(ContextAdapterTest, GradientsMatchFiniteDifferences) {
  Fixture f;
  const int B = 2, M = 3;
  const std::vector<int> persons = {3, 1};
  const std::vector<float> z = randoms(static_cast<size_t>(B) * M * P * R, 5);
  const std::vector<float> w = randoms(static_cast<size_t>(B) * P * R, 6);
  const auto loss = [&] {
    const std::vector<float> c = f.context(z, persons, M);
    double l = 0;
    for (size_t i = 0; i < c.size(); ++i) l += double{w[i]} * c[i];
    return l;
  };
  ContextAdapterActs a;
  ContextAdapterScratch s;
  f.store.zero_grad();
  context_adapter_forward(a, z.data(), persons.data(), B, M, f.store, f.net, {});
  context_adapter_backward(f.store, s, w.data(), a, f.net);
  for (int i = 0; i < f.store.size(); ++i)
    EXPECT_LE(test::grad_check_direction(f.store.value(i), f.store.grad(i), f.store.numel(i), loss,
                                         i),
              1.0)
        << f.store.name(i);
}

}  // namespace
}  // namespace umf::flow
