// The UMF motion VAE: shapes, masks, the KL term, sampling, gradients, overfitting real motion,
// model files, configs and resumable training.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "cli_run.h"
#include "ema_check.h"
#include "errors.h"
#include "fixtures.h"
#include "test_paths.h"
#include "umf/generator/corpus/build.h"
#include "umf/generator/vae/vae_roundtrip.h"
#include "umf/generator/vae/vae_train.h"
#include "umf/motion/io.h"

namespace umf::vae {
namespace {

using nlohmann::json;
using test::error_of;

VaeConfig tiny_config() {
  VaeConfig c;
  c.name = "tiny";
  c.max_frames = 48;
  c.width = 32;
  c.layers = 3;
  c.heads = 2;
  c.ff = 64;
  c.latent_tokens = 4;
  c.latent_dim = 8;
  c.train.batch = 4;
  c.train.crop_frames = 40;
  c.train.warmup_steps = 0;
  return c;
}

// Standard-normal-ish features (already "normalised"), zero beyond each length.
std::vector<float> random_batch(int B, int T, const std::vector<int>& lengths, uint64_t seed) {
  nn::Rng rng(seed);
  std::vector<float> x(static_cast<size_t>(B) * T * kFeatureDim, 0.f);
  for (int b = 0; b < B; ++b)
    for (int i = 0; i < lengths[b] * kFeatureDim; ++i)
      x[static_cast<size_t>(b) * T * kFeatureDim + i] = rng.normal();
  return x;
}

FeatureStats unit_stats() {
  return {std::vector<float>(kFeatureDim, 0.f), std::vector<float>(kFeatureDim, 1.f)};
}

TEST(VaeTest, ShapesAndPaddingDoesNotChangeRealFrames) {
  VaeModel m = make_vae_model(tiny_config(), unit_stats(), false);
  const int B = 2, T = 20, P = 4, R = 8;
  const std::vector<int> lengths = {20, 12};
  std::vector<float> x = random_batch(B, T, lengths, 1);
  VaeActs a;
  vae_encode(a, x.data(), lengths.data(), m.store, m.vae, B, T, false, {}, nullptr);
  vae_decode(a, a.z.data(), lengths.data(), m.store, m.vae, B, T, {});
  ASSERT_EQ(a.mu.size(), size_t(B) * P * R);
  ASSERT_EQ(a.out.size(), size_t(B) * T * kFeatureDim);
  EXPECT_EQ(a.z, a.mu);  // deterministic encoding
  for (int t = 12; t < T; ++t)  // padded rows are zero
    for (int d = 0; d < kFeatureDim; ++d) EXPECT_EQ(a.out[(T + t) * kFeatureDim + d], 0.f);
  const std::vector<float> mu = a.mu, out = a.out;

  // garbage in the padded rows changes nothing
  nn::Rng rng(9);
  for (int i = 12 * kFeatureDim; i < T * kFeatureDim; ++i) x[T * kFeatureDim + i] = 100 * rng.normal();
  vae_encode(a, x.data(), lengths.data(), m.store, m.vae, B, T, false, {}, nullptr);
  vae_decode(a, a.z.data(), lengths.data(), m.store, m.vae, B, T, {});
  EXPECT_EQ(a.mu, mu);
  EXPECT_EQ(a.out, out);

  // and sample 1 alone, unpadded, gives the same (to rounding: other matrix shapes)
  VaeActs alone;
  const int len1 = 12;
  vae_encode(alone, &x[T * kFeatureDim], &len1, m.store, m.vae, 1, 12, false, {}, nullptr);
  vae_decode(alone, alone.z.data(), &len1, m.store, m.vae, 1, 12, {});
  for (int i = 0; i < P * R; ++i) EXPECT_NEAR(alone.mu[i], mu[P * R + i], 1e-5);
  for (int i = 0; i < 12 * kFeatureDim; ++i)
    EXPECT_NEAR(alone.out[i], out[T * kFeatureDim + i], 1e-5);
}

TEST(VaeTest, TheLatentCarriesTheMotionAndTheOutputTheLatent) {
  VaeModel m = make_vae_model(tiny_config(), unit_stats(), false);
  const std::vector<int> lengths = {20};
  std::vector<float> x = random_batch(1, 20, lengths, 1);
  VaeActs a, b;
  vae_encode(a, x.data(), lengths.data(), m.store, m.vae, 1, 20, false, {}, nullptr);
  vae_decode(a, a.z.data(), lengths.data(), m.store, m.vae, 1, 20, {});
  for (int d = 0; d < kFeatureDim; ++d) x[7 * kFeatureDim + d] += 1.f;  // one frame changes
  vae_encode(b, x.data(), lengths.data(), m.store, m.vae, 1, 20, false, {}, nullptr);
  vae_decode(b, b.z.data(), lengths.data(), m.store, m.vae, 1, 20, {});
  double dmu = 0, dout = 0;
  for (size_t i = 0; i < a.mu.size(); ++i) dmu += std::abs(a.mu[i] - b.mu[i]);
  for (size_t i = 0; i < a.out.size(); ++i) dout += std::abs(a.out[i] - b.out[i]);
  EXPECT_GT(dmu / a.mu.size(), 1e-3);
  EXPECT_GT(dout / a.out.size(), 1e-3);
}

TEST(VaeTest, KlTermMatchesItsClosedForm) {
  VaeConfig c = tiny_config();
  c.loss.kl = 0.5f;
  VaeModel m = make_vae_model(c, unit_stats(), false);
  const std::vector<int> lengths = {10, 7, 3};
  const std::vector<float> x = random_batch(3, 10, lengths, 2);
  VaeActs a;
  nn::Rng rng(3);
  vae_encode(a, x.data(), lengths.data(), m.store, m.vae, 3, 10, true, {}, &rng);
  vae_decode(a, a.z.data(), lengths.data(), m.store, m.vae, 3, 10, {});
  std::vector<float> dout, dmu, dlogvar;
  const VaeLossTerms terms = vae_loss(a, x.data(), m.stats, c, dout, dmu, dlogvar);
  double kl = 0;  // sum over elements of KL(N(mu, s^2) || N(0, 1)), then the mean over elements
  for (size_t i = 0; i < a.mu.size(); ++i)
    kl += 0.5 * (std::exp(a.logvar[i]) + a.mu[i] * a.mu[i] - 1.0 - a.logvar[i]);
  EXPECT_NEAR(terms.kl, 0.5 * kl / a.mu.size(), 1e-6);
  EXPECT_GT(terms.kl, 0.0);
  for (size_t i = 0; i < a.mu.size(); ++i)
    EXPECT_NEAR(dmu[i], 0.5 * a.mu[i] / (4 * 8) / 3.0, 1e-7);  // w / (P R) / B * mu
}

TEST(VaeTest, SamplingIsDeterministicForASeed) {
  VaeModel m = make_vae_model(tiny_config(), unit_stats(), false);
  const std::vector<int> lengths = {16, 9};
  const std::vector<float> x = random_batch(2, 16, lengths, 4);
  auto sample = [&](uint64_t seed) {
    VaeActs a;
    nn::Rng rng(seed);
    vae_encode(a, x.data(), lengths.data(), m.store, m.vae, 2, 16, true, {}, &rng);
    return a;
  };
  const VaeActs a = sample(5), b = sample(5), c = sample(6);
  EXPECT_EQ(a.z, b.z);
  EXPECT_NE(a.z, c.z);
  for (size_t i = 0; i < a.z.size(); ++i)
    EXPECT_FLOAT_EQ(a.z[i], a.mu[i] + std::exp(0.5f * a.logvar[i]) * a.eps[i]);
}

// The loss of a fixed batch with fixed noise, as a function of the weights.
double loss_of(VaeModel& m, const std::vector<float>& x, const std::vector<int>& lengths, int T) {
  VaeActs a;
  nn::Rng rng(11);
  vae_encode(a, x.data(), lengths.data(), m.store, m.vae, static_cast<int>(lengths.size()), T,
             true, {}, &rng);
  vae_decode(a, a.z.data(), lengths.data(), m.store, m.vae, static_cast<int>(lengths.size()), T,
             {});
  std::vector<float> dout, dmu, dlogvar;
  return vae_loss(a, x.data(), m.stats, m.config, dout, dmu, dlogvar).total;
}

// Regression: the foot-contact term once pulled flagged feet to zero velocity, though the data's
// flag (velocity^2 < 0.001) allows ~3 cm per frame; the VAE learnt to freeze the feet and left them
// metres behind the body. A perfect reconstruction of a foot sliding 2 cm per frame in contact
// costs nothing and gets no gradient.
TEST(VaeTest, PerfectReconstructionOfAMovingFootInContactCostsNothing) {
  VaeConfig c = tiny_config();
  const int T = 10;
  VaeActs a;
  a.B = 1;
  a.T = T;
  a.lengths = {T};
  a.mu.assign(static_cast<size_t>(c.latent_tokens) * c.latent_dim, 0.f);
  a.logvar = a.mu;
  std::vector<float> x(static_cast<size_t>(T) * kFeatureDim, 0.f);
  for (int t = 0; t < T; ++t) {
    float* row = &x[static_cast<size_t>(t) * kFeatureDim];
    for (int j = 0; j < kNumJoints; ++j) row[kFeaturePosOffset + 3 * j + 1] = 0.1f * j;
    row[kFeaturePosOffset + 3 * kContactJoints[0] + 2] = 0.02f * t;  // left ankle slides along +Z
    for (int k = 0; k < kFeatureContactDim; ++k) row[kFeatureContactOffset + k] = 1.f;
  }
  a.out = x;
  std::vector<float> dout, dmu, dlogvar;
  const VaeLossTerms l = vae_loss(a, x.data(), unit_stats(), c, dout, dmu, dlogvar);
  EXPECT_EQ(l.foot_contact, 0.0);
  EXPECT_NEAR(l.total, 0.0, 1e-9);  // float rounding in the other terms
  for (float g : dout) ASSERT_NEAR(g, 0.f, 1e-6f);
}

TEST(VaeTest, GradientsMatchFiniteDifferences) {
  // (adapter, the position and velocity terms' SmoothL1 beta): the default, no adapter, wide
  // quadratic parts
  for (const auto& [adapter, beta] :
       {std::pair{true, 0.01}, std::pair{false, 0.01}, std::pair{true, 0.3}}) {
    VaeConfig c = tiny_config();
    c.dropout = 0.f;
    c.latent_adapter = adapter;
    c.loss.position_beta_m = beta;
    c.loss.velocity_beta_m = beta;
    if (!adapter) c.latent_dim = c.width;
    c.loss.kl = 0.1f;  // make every term count
    // real-looking statistics so that the geometric terms see metres
    FeatureStats stats = unit_stats();
    for (float& s : stats.std) s = 0.2f;
    VaeModel m = make_vae_model(c, stats, true);
    const std::vector<int> lengths = {9, 6};
    const int T = 9;
    std::vector<float> x = random_batch(2, T, lengths, 7);
    for (int b = 0; b < 2; ++b)  // contact flags of 0 / 1 in data units
      for (int t = 0; t < lengths[b]; ++t)
        for (int k = 0; k < 4; ++k)
          x[(b * T + t) * kFeatureDim + kFeatureContactOffset + k] = ((t + k) % 2) * 5.f;

    VaeActs a;
    VaeScratch s;
    nn::Rng rng(11);
    m.store.zero_grad();
    vae_encode(a, x.data(), lengths.data(), m.store, m.vae, 2, T, true, {}, &rng);
    vae_decode(a, a.z.data(), lengths.data(), m.store, m.vae, 2, T, {});
    std::vector<float> dout, dmu, dlogvar;
    vae_loss(a, x.data(), m.stats, c, dout, dmu, dlogvar);
    vae_backward(m.store, s, dout.data(), dmu.data(), dlogvar.data(), a, x.data(), m.vae);

    nn::Rng pick(13);
    int checked = 0;
    for (int i = 0; i < m.store.size(); ++i) {
      const std::string& name = m.store.name(i);
      for (int k = 0; k < 2; ++k) {
        const int64_t j = static_cast<int64_t>(pick.below(static_cast<uint64_t>(m.store.numel(i))));
        float& w = m.store.value(i)[j];
        const float saved = w, h = 1e-2f;
        w = saved + h;
        const double up = loss_of(m, x, lengths, T);
        w = saved - h;
        const double down = loss_of(m, x, lengths, T);
        w = saved;
        const double numeric = (up - down) / (2 * h), analytic = m.store.grad(i)[j];
        EXPECT_NEAR(analytic, numeric, 2e-3 + 0.05 * std::abs(numeric))
            << name << "[" << j << "] adapter " << adapter;
        ++checked;
      }
    }
    EXPECT_GT(checked, 40);
  }
}

// The position term is the SmoothL1 of loss.position_beta_m: a wrist 0.5 m off in one
// coordinate costs 0.5 - beta / 2 per coordinate with the default 1 cm, 0.5^2 / (2 beta) with a
// beta of 1 m (inside the quadratic part); the velocity term likewise with velocity_beta_m.
TEST(VaeTest, ThePositionAndVelocityTermsUseTheirSmoothL1Betas) {
  const int T = 6;
  VaeActs a;
  a.B = 1;
  a.T = T;
  a.lengths = {T};
  VaeConfig c = tiny_config();
  a.mu.assign(static_cast<size_t>(c.latent_tokens) * c.latent_dim, 0.f);
  a.logvar = a.mu;
  std::vector<float> x(static_cast<size_t>(T) * kFeatureDim, 0.f);
  for (int t = 0; t < T; ++t)
    for (int j = 0; j < kNumJoints; ++j)
      x[t * kFeatureDim + kFeaturePosOffset + 3 * j + 1] = 0.1f * j;
  a.out = x;
  for (int t = 0; t < T; ++t) a.out[t * kFeatureDim + kFeaturePosOffset + 3 * kRightWrist] += 0.5f;
  std::vector<float> dout, dmu, dlogvar;
  const double n_pos = T * 66.0;
  EXPECT_NEAR(vae_loss(a, x.data(), unit_stats(), c, dout, dmu, dlogvar).position,
              c.loss.position * T * (0.5 - 0.005) / n_pos, 1e-5);
  c.loss.position_beta_m = 1.0;
  EXPECT_NEAR(vae_loss(a, x.data(), unit_stats(), c, dout, dmu, dlogvar).position,
              c.loss.position * T * (0.25 / 2) / n_pos, 1e-5);

  // the velocity term the same way: the wrist 0.5 m off in every other frame moves 0.5 m a frame
  // off T - 1 times
  a.out = x;
  for (int t = 0; t < T; t += 2)
    a.out[t * kFeatureDim + kFeaturePosOffset + 3 * kRightWrist] += 0.5f;
  const double n_vel = (T - 1) * 66.0;
  EXPECT_NEAR(vae_loss(a, x.data(), unit_stats(), c, dout, dmu, dlogvar).velocity,
              c.loss.velocity * (T - 1) * (0.5 - 0.005) / n_vel, 1e-5);
  c.loss.velocity_beta_m = 1.0;
  EXPECT_NEAR(vae_loss(a, x.data(), unit_stats(), c, dout, dmu, dlogvar).velocity,
              c.loss.velocity * (T - 1) * (0.25 / 2) / n_vel, 1e-5);
}

// Four windows of the real HumanML3D clip (at 30 fps), as one-person clips.
SequenceSet four_real_clips() {
  Motion m = motion_resample(test::humanml3d_fixture_W(), 30.0);
  SequenceSet set;
  for (int k = 0; k < 4; ++k) {
    Scene s;
    s.people.push_back(motion_crop(m, 30 * k, 41));
    set.sequences.push_back(scene_features(s)[0]);
    set.leader.push_back(static_cast<size_t>(k));
  }
  return set;
}

TEST(VaeTest, TinyVaeOverfitsFourRealClips) {
  UMF_REQUIRE_SHARED_DATA();
  const SequenceSet clips = four_real_clips();
  VaeConfig c = tiny_config();
  c.width = 64;
  c.ff = 128;
  c.dropout = 0.f;
  c.latent_dim = 16;
  c.train.lr = 2e-3f;
  VaeModel m = make_vae_model(c, window_feature_stats(clips, c), true);
  VaeTrainer trainer(m);
  std::vector<const FeatureMatrix*> seqs;
  std::vector<WindowFrame> frames;
  for (const FeatureMatrix& f : clips.sequences) {
    seqs.push_back(&f);
    frames.push_back(window_frame(f, 0));
  }
  const VaeBatch batch = make_batch(seqs, {0, 0, 0, 0}, {40, 40, 40, 40}, m.stats, &frames);
  const double before = evaluate_vae(m, clips).mean_mm();
  double after = before;
  for (int step = 0; step < 1500 && after >= 10.0; ++step) {
    nn::Rng rng(static_cast<uint64_t>(step));
    trainer.step(batch, c.train.lr, rng);
    if (step % 100 == 99) after = evaluate_vae(m, clips).mean_mm();
  }
  EXPECT_GT(before, 100.0);
  EXPECT_LT(after, 10.0) << "from " << before << " mm";
}

// The input clamp of the round trip: none by default, one far outside the data changes nothing,
// a tight one changes the reconstruction, and a negative or NaN one is refused.
TEST(VaeTest, RoundTripInputLimitClampsOnlyOutOfRangeFeatures) {
  UMF_REQUIRE_SHARED_DATA();
  Scene s;
  s.people.push_back(motion_crop(motion_resample(test::humanml3d_fixture_W(), 30.0), 0, 60));
  VaeConfig c = tiny_config();
  const VaeModel m = make_vae_model(c, unit_stats(), true);
  const std::vector<float> plain = vae_roundtrip(m, s).scene.people[0].p_W;
  EXPECT_EQ(vae_roundtrip(m, s, {1e6f}).scene.people[0].p_W, plain);
  EXPECT_NE(vae_roundtrip(m, s, {0.01f}).scene.people[0].p_W, plain);
  for (const float bad : {-1.f, std::nanf("")})
    EXPECT_NE(error_of([&] { vae_roundtrip(m, s, {bad}); }).find("input limit"),
              std::string::npos);
}

TEST(VaeTest, WindowFramesPutTheLeaderAtTheOriginFacingForward) {
  UMF_REQUIRE_SHARED_DATA();
  Scene s;
  s.people.push_back(motion_resample(test::humanml3d_fixture_W(), 30.0));
  const FeatureMatrix f = scene_features(s)[0];
  const int64_t row = 100;  // the fixture walks: well away from where it started
  const WindowFrame frame = window_frame(f, row);
  FeatureMatrix w = f.middleRows(row, 20);
  to_window_frame(w.data(), w.rows(), frame);
  const auto p = [&](int j, int k) { return w(0, 3 * j + k); };
  EXPECT_NEAR(p(kPelvis, 0), 0.f, 1e-5);
  EXPECT_NEAR(p(kPelvis, 2), 0.f, 1e-5);
  EXPECT_FLOAT_EQ(p(kPelvis, 1), f(row, 1));  // heights stay
  const float across_x = p(kRightHip, 0) - p(kLeftHip, 0) + p(kRightShoulder, 0) - p(kLeftShoulder, 0);
  const float across_z = p(kRightHip, 2) - p(kLeftHip, 2) + p(kRightShoulder, 2) - p(kLeftShoulder, 2);
  EXPECT_LT(across_x, 0.f);  // forward = (across_z, -across_x) = +Z
  EXPECT_NEAR(across_z, 0.f, 1e-5);
  // velocities turn with the positions, rotations and contacts stay, and the way back is exact
  EXPECT_NEAR(w(0, kFeatureVelOffset) , w(1, 0) - w(0, 0), 1e-5);
  EXPECT_EQ(w.block(0, kFeatureRotOffset, 20, kFeatureRotDim + kFeatureContactDim),
            f.block(row, kFeatureRotOffset, 20, kFeatureRotDim + kFeatureContactDim));
  from_window_frame(w.data(), w.rows(), frame);
  EXPECT_TRUE(w.isApprox(f.middleRows(row, 20), 1e-5f));
}

// train.turn_probability's move: the window frame, then the window turned about its first pelvis
// and that pelvis put where asked; a rigid motion in the floor plane, undone exactly.
TEST(VaeTest, PlacedWindowFramesMoveTheWindowRigidly) {
  UMF_REQUIRE_SHARED_DATA();
  Scene s;
  s.people.push_back(motion_resample(test::humanml3d_fixture_W(), 30.0));
  const FeatureMatrix f = scene_features(s)[0];
  const int64_t row = 100;
  const WindowFrame frame = window_frame(f, row);
  FeatureMatrix plain = f.middleRows(row, 20);
  to_window_frame(plain.data(), plain.rows(), frame);
  const float yaw = 2.0f, x = 1.5f, z = -0.7f;
  const WindowFrame placed = placed_window_frame(frame, f.row(row).data(), yaw, x, z);
  FeatureMatrix moved = f.middleRows(row, 20);
  to_window_frame(moved.data(), moved.rows(), placed);
  EXPECT_NEAR(moved(0, 3 * kPelvis), x, 1e-5);
  EXPECT_NEAR(moved(0, 3 * kPelvis + 2), z, 1e-5);
  const float c = std::cos(yaw), sn = std::sin(yaw);
  for (int r = 0; r < 20; ++r)
    for (int j = 0; j < kNumJoints; ++j) {
      // about the first pelvis: (dx, dz) turned as the window frame turns (yaw_xz's sense)
      const float dx = plain(r, 3 * j) - plain(0, 3 * kPelvis);
      const float dz = plain(r, 3 * j + 2) - plain(0, 3 * kPelvis + 2);
      EXPECT_NEAR(moved(r, 3 * j), x + c * dx + sn * dz, 1e-4);
      EXPECT_NEAR(moved(r, 3 * j + 2), z - sn * dx + c * dz, 1e-4);
      EXPECT_FLOAT_EQ(moved(r, 3 * j + 1), plain(r, 3 * j + 1));  // heights stay
      const float vx = plain(r, kFeatureVelOffset + 3 * j),
                  vz = plain(r, kFeatureVelOffset + 3 * j + 2);
      EXPECT_NEAR(moved(r, kFeatureVelOffset + 3 * j), c * vx + sn * vz, 1e-5);
      EXPECT_NEAR(moved(r, kFeatureVelOffset + 3 * j + 2), -sn * vx + c * vz, 1e-5);
    }
  EXPECT_EQ(moved.rightCols(kFeatureRotDim + kFeatureContactDim),
            plain.rightCols(kFeatureRotDim + kFeatureContactDim));
  from_window_frame(moved.data(), moved.rows(), placed);
  EXPECT_TRUE(moved.isApprox(f.middleRows(row, 20), 1e-5f));
  // no turn, the pelvis left where it was: the window frame itself
  const WindowFrame same = placed_window_frame(frame, f.row(row).data(), 0.f, plain(0, 3 * kPelvis),
                                               plain(0, 3 * kPelvis + 2));
  EXPECT_NEAR(same.cos_yaw, frame.cos_yaw, 1e-6);
  EXPECT_NEAR(same.sin_yaw, frame.sin_yaw, 1e-6);
  EXPECT_NEAR(same.origin_x, frame.origin_x, 1e-5);
  EXPECT_NEAR(same.origin_z, frame.origin_z, 1e-5);
}

TEST(VaeTest, ReconstructionWindowsAreFullLengthAndOverlapByHalf) {
  const VaeConfig c = tiny_config();  // crop_frames 40
  const int W = c.train.crop_frames;
  for (const int64_t rows : {2, 39, 40, 41, 60, 61, 81, 100, 123, 300}) {
    SCOPED_TRACE(rows);
    const auto windows = vae_blend_windows(c, rows);
    ASSERT_FALSE(windows.empty());
    EXPECT_EQ(windows.front().first, 0);
    EXPECT_EQ(windows.back().first + windows.back().second, rows);
    std::vector<int> cover(static_cast<size_t>(rows), 0);
    for (size_t k = 0; k < windows.size(); ++k) {
      const auto [start, length] = windows[k];
      EXPECT_EQ(length, std::min<int64_t>(rows, W));  // never a short window the model never saw
      if (k > 0) {
        EXPECT_GT(start, windows[k - 1].first);
        EXPECT_LE(start - windows[k - 1].first, W / 2);  // every seam is inside another window
      }
      for (int i = 0; i < length; ++i) ++cover[static_cast<size_t>(start + i)];
    }
    for (const int n : cover) {
      EXPECT_GE(n, 1);
      EXPECT_LE(n, 3);
    }
  }
  // the partition the statistics use: consecutive, the last one shorter
  const auto parts = vae_windows(c, 100);
  ASSERT_EQ(parts.size(), 3u);
  EXPECT_EQ(parts[2], (std::pair<int64_t, int>{80, 20}));
}

TEST(VaeTest, ModelFileRoundTripsBitForBitAndRefusesAnotherConfig) {
  const auto dir = test::scratch_dir();
  FeatureStats stats = unit_stats();
  stats.mean[3] = 0.25f;
  stats.std[7] = 3.5f;
  const VaeModel m = make_vae_model(tiny_config(), stats, false);
  save_vae_model(dir / "vae.safetensors", m, {{"epoch", "3"}});
  const VaeModel back = load_vae_model(dir / "vae.safetensors");
  EXPECT_EQ(back.config, m.config);
  EXPECT_EQ(back.stats, m.stats);
  const std::vector<int> lengths = {14};
  const std::vector<float> x = random_batch(1, 14, lengths, 8);
  VaeActs a, b;
  vae_encode(a, x.data(), lengths.data(), m.store, m.vae, 1, 14, false, {}, nullptr);
  vae_decode(a, a.z.data(), lengths.data(), m.store, m.vae, 1, 14, {});
  vae_encode(b, x.data(), lengths.data(), back.store, back.vae, 1, 14, false, {}, nullptr);
  vae_decode(b, b.z.data(), lengths.data(), back.store, back.vae, 1, 14, {});
  EXPECT_EQ(a.out, b.out);

  VaeConfig other = tiny_config();
  other.width = 64;
  EXPECT_NE(error_of([&] { load_vae_model(dir / "vae.safetensors", &other); })
                .find("holds the VAE tiny (width 32, 3 layers, 2 heads, ff 64, 4 x 8 latent, "
                      "adapter), expected tiny (width 64"),
            std::string::npos);
  write_file_atomic(dir / "other.safetensors", "garbage");
  EXPECT_NE(error_of([&] { load_vae_model(dir / "other.safetensors"); }).find("other.safetensors"),
            std::string::npos);
}

TEST(VaeTest, ConfigJsonIsStrict) {
  const VaeConfig c = tiny_config();
  EXPECT_EQ(vae_config_from_json(vae_config_json(c), "c.json"), c);
  json j = vae_config_json(c);
  j["widht"] = 3;
  EXPECT_EQ(error_of([&] { vae_config_from_json(j, "c.json"); }), "c.json: unknown key 'widht'");
  j = vae_config_json(c);
  j["layers"] = 4;
  EXPECT_NE(error_of([&] { vae_config_from_json(j, "c.json"); }).find("layers must be odd"),
            std::string::npos);
  j = vae_config_json(c);
  j["latent_adapter"] = false;
  EXPECT_NE(error_of([&] { vae_config_from_json(j, "c.json"); }).find("latent_dim must equal width"),
            std::string::npos);
  j = vae_config_json(c);
  j["train"].erase("ema");  // optional: no average, the last weights are the model
  EXPECT_EQ(vae_config_from_json(j, "c.json").train.ema, 0.f);
  j["train"]["ema"] = 1.0;
  EXPECT_NE(error_of([&] { vae_config_from_json(j, "c.json"); }).find("c.json: train: key 'ema'"),
            std::string::npos);
  j = vae_config_json(c);
  j["train"].erase("turn_probability");  // optional: no window moved
  j["train"].erase("turn_radius_m");
  EXPECT_EQ(vae_config_from_json(j, "c.json").train.turn_probability, 0.f);
  j["train"]["turn_probability"] = 1.5;
  EXPECT_NE(error_of([&] {
              vae_config_from_json(j, "c.json");
            }).find("c.json: train: key 'turn_probability'"),
            std::string::npos);
  j = vae_config_json(c);
  j["train"].erase("seed");
  EXPECT_EQ(error_of([&] { vae_config_from_json(j, "c.json"); }),
            "c.json: train: missing key 'seed'");
}

TEST(VaeTest, BundledConfigsLoad) {
  for (const char* name : {"umf-small", "umf-paper", "umf-release", "ablation-single-token",
                           "ablation-no-adapter"}) {
    const VaeConfig c =
        read_vae_config(test::source_dir() / "models" / "configs" / (std::string(name) + ".json"));
    EXPECT_EQ(c.name, name);
    EXPECT_EQ(c.fps, 30.0);
  }
}

// A small corpus of one- and two-person clips in dir / "corpus".
void build_small_corpus(const std::filesystem::path& dir, int clips, uint64_t seed) {
  corpus::CorpusBuildOptions corpus;
  corpus.out = dir / "corpus";
  corpus.clips = clips;
  corpus.seed = seed;
  corpus.max_people = 2;
  corpus.threads = 1;
  corpus::corpus_build(corpus);
}

// Two epochs of tiny_config() on `corpus`, no validation.
VaeTrainOptions two_epochs_of_a_tiny_vae(const std::filesystem::path& corpus) {
  VaeTrainOptions o;
  o.data = corpus;
  o.config = tiny_config();
  o.config.train.epochs = 2;
  o.eval_sequences = 0;
  return o;
}

// Trains o into dir / "straight" in one go and into dir / "chunked" one epoch, then resumed, and
// expects the same model file to the bit; a fresh run into the half-done folder is refused.
void expect_resumed_run_equals_straight(VaeTrainOptions o, const std::filesystem::path& dir) {
  o.out = dir / "straight";
  EXPECT_TRUE(train_vae(o).complete);
  o.out = dir / "chunked";
  o.max_minutes = 1e-9;  // stop after the first epoch
  const VaeTrainResult first = train_vae(o);
  EXPECT_EQ(first.epochs_done, 1);
  EXPECT_FALSE(first.complete);
  EXPECT_NE(error_of([&] { train_vae(o); }).find("use --resume"), std::string::npos);
  o.resume = true;
  o.max_minutes = 0;
  EXPECT_TRUE(train_vae(o).complete);
  EXPECT_EQ(test::slurp(dir / "chunked" / "vae.safetensors"),
            test::slurp(dir / "straight" / "vae.safetensors"));
}

TEST(VaeTest, ResumedTrainingEqualsAnUninterruptedRun) {
  const auto dir = test::scratch_dir();
  build_small_corpus(dir, 10, 3);

  VaeTrainOptions o = two_epochs_of_a_tiny_vae(dir / "corpus");
  expect_resumed_run_equals_straight(o, dir);
  o.out = dir / "chunked";
  const auto lines = [](const std::string& text) { return std::count(text.begin(), text.end(), '\n'); };
  EXPECT_EQ(lines(test::slurp(dir / "chunked" / "log.jsonl")), 2);
  EXPECT_EQ(lines(test::slurp(dir / "straight" / "log.jsonl")), 2);

  // resuming with other settings is refused
  o.resume = true;
  o.config.width = 64;
  EXPECT_NE(error_of([&] { train_vae(o); }).find("resume with the same config"),
            std::string::npos);
}

// Regression: a learning rate at its lower bound (1e-8) was accepted in a config but not read
// back from the model file it trained, where the float kept is written as 9.99999994e-09.
TEST(VaeTest, AConfigAtItsBoundsReadsBackFromItsJson) {
  VaeConfig c = tiny_config();
  c.train.lr = 1e-8f;
  c.train.weight_decay = 1.f;
  EXPECT_EQ(vae_config_from_json(vae_config_json(c), "test"), c);
  c.train.lr = 0.5e-8f;
  EXPECT_NE(error_of([&] {
              vae_config_from_json(vae_config_json(c), "test");
            }).find("key 'lr': expected a number in [1e-08, 1]"),
            std::string::npos);
}

// A run with init starts from that model's weights and statistics: at a vanishing learning rate
// it ends where the model was, though its own data would give other statistics and its seed other
// weights; a model of another network is refused before anything is written.
TEST(VaeTest, FineTuningStartsFromTheModelGiven) {
  const auto dir = test::scratch_dir();
  build_small_corpus(dir / "a", 6, 5);
  build_small_corpus(dir / "b", 6, 6);

  VaeTrainOptions o = two_epochs_of_a_tiny_vae(dir / "a" / "corpus");
  o.out = dir / "base";
  ASSERT_TRUE(train_vae(o).complete);
  const VaeModel base = load_vae_model(dir / "base" / "vae.safetensors");

  o.data = dir / "b" / "corpus";
  o.config.train.epochs = 1;
  o.config.train.lr = 1e-8f;  // at its bound: the model file must read back (above)
  o.config.train.seed = 9;    // a fresh run's weights would differ from the base's
  o.init = dir / "base" / "vae.safetensors";
  o.out = dir / "tuned";
  ASSERT_TRUE(train_vae(o).complete);
  const VaeModel tuned = load_vae_model(dir / "tuned" / "vae.safetensors");
  EXPECT_EQ(tuned.stats, base.stats);
  EXPECT_EQ(tuned.config.train.seed, 9u);
  float largest_change = 0;
  for (int64_t i = 0; i < base.store.buffer_numel(); ++i)
    largest_change =
        std::max(largest_change, std::abs(tuned.store.values()[i] - base.store.values()[i]));
  EXPECT_LT(largest_change, 1e-4f);

  o.init.clear();
  o.out = dir / "fresh";
  ASSERT_TRUE(train_vae(o).complete);
  const VaeModel fresh = load_vae_model(dir / "fresh" / "vae.safetensors");
  EXPECT_NE(fresh.stats, base.stats);

  o.init = dir / "base" / "vae.safetensors";
  o.config.width = 64;
  o.out = dir / "other";
  EXPECT_NE(error_of([&] { train_vae(o); }).find("not the network of the config given"),
            std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(dir / "other" / "checkpoint.safetensors"));
}

// With train.ema the model file holds the average (the checkpoint's "ema." tensors), the
// checkpoint also the last step's weights, and a resumed run still equals an uninterrupted one.
TEST(VaeTest, TrainingWithAnEmaSavesTheAverageAndResumesExactly) {
  const auto dir = test::scratch_dir();
  build_small_corpus(dir, 6, 4);

  VaeTrainOptions o = two_epochs_of_a_tiny_vae(dir / "corpus");
  o.config.train.ema = 0.9f;
  expect_resumed_run_equals_straight(o, dir);

  const VaeModel model = load_vae_model(dir / "straight" / "vae.safetensors");
  EXPECT_EQ(model.config.train.ema, 0.9f);
  test::expect_model_holds_the_average(model.store, dir / "straight" / "checkpoint.safetensors");
}

// The placement augmentation changes what the VAE trains on, and a run with it resumes exactly.
TEST(VaeTest, MovedWindowsTrainOtherWeightsAndResumeExactly) {
  const auto dir = test::scratch_dir();
  build_small_corpus(dir, 6, 4);

  VaeTrainOptions o = two_epochs_of_a_tiny_vae(dir / "corpus");
  o.out = dir / "plain";
  EXPECT_TRUE(train_vae(o).complete);
  o.config.train.turn_probability = 1.f;
  o.config.train.turn_radius_m = 2.f;
  expect_resumed_run_equals_straight(o, dir);
  EXPECT_NE(test::slurp(dir / "straight" / "vae.safetensors"),
            test::slurp(dir / "plain" / "vae.safetensors"));
  EXPECT_EQ(load_vae_model(dir / "straight" / "vae.safetensors").config.train.turn_probability,
            1.f);
}

}  // namespace
}  // namespace umf::vae
