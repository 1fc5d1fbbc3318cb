// The VAE's loss, feature statistics and reconstruction error (vae_loss.h).
#include "umf/generator/vae/vae_loss.h"

#include <algorithm>
#include <cmath>

#include "umf/generator/nn/ops.h"
#include "umf/motion/error.h"
#include "umf/motion/skeleton.h"

namespace umf::vae {
namespace {

using nlohmann::json;

constexpr int F = kFeatureDim;
constexpr int J = kNumJoints;

size_t at(int b, int T, int t) { return (static_cast<size_t>(b) * T + t) * F; }

// SmoothL1 with a transition at kGeometricBeta_m: quadratic below a centimetre, linear above, so
// the pull towards the data does not fade as errors shrink from metres to millimetres (a squared
// error in metres gives a 1 cm error a gradient 100 times smaller than a 1 m one).
static_assert(VaeLossWeights{}.position_beta_m == kGeometricBeta_m &&
                  VaeLossWeights{}.velocity_beta_m == kGeometricBeta_m,
              "the position and velocity terms' default betas are the other geometric terms'");

inline double huber(double e, double beta = kGeometricBeta_m) {
  const double a = std::abs(e);
  return a < beta ? 0.5 * e * e / beta : a - 0.5 * beta;
}
inline double huber_grad(double e, double beta = kGeometricBeta_m) {
  return std::abs(e) < beta ? e / beta : (e > 0 ? 1.0 : -1.0);
}

// Joint j's position in metres from a normalised feature row.
inline void position_of(const float* row, int j, const FeatureStats& s, float p[3]) {
  for (int k = 0; k < 3; ++k) {
    const int d = kFeaturePosOffset + 3 * j + k;
    p[k] = row[d] * s.std[d] + s.mean[d];
  }
}

// The geometric terms on de-normalised positions, with their gradient w.r.t. the decoded
// positions added into dp (B, T, 66) in metres.
struct GeometricTerms {
  double position = 0, trajectory = 0, velocity = 0, bone_length = 0, foot_contact = 0;
};

GeometricTerms geometric_terms(const VaeActs& a, const float* x, const FeatureStats& s,
                               const VaeLossWeights& w, std::vector<float>& dp) {
  const int B = a.B, T = a.T;
  int64_t frames = 0, pairs = 0;
  for (int b = 0; b < B; ++b) {
    frames += a.lengths[b];
    pairs += a.lengths[b] - 1;
  }
  GeometricTerms g;
  dp.assign(static_cast<size_t>(B) * T * 66, 0.f);
  const double n_pos = static_cast<double>(frames) * 66, n_bone = static_cast<double>(frames) * 21;
  const double n_traj = static_cast<double>(frames) * 3;
  const double n_vel = std::max<int64_t>(pairs, 1) * 66.0, n_fc = std::max<int64_t>(pairs, 1) * 4.0;
  for (int b = 0; b < B; ++b) {
    for (int t = 0; t < a.lengths[b]; ++t) {
      const float* out = &a.out[at(b, T, t)];
      const float* ref = x + at(b, T, t);
      float* d = &dp[(static_cast<size_t>(b) * T + t) * 66];
      float ph[J][3], pr[J][3];
      for (int j = 0; j < J; ++j) {
        position_of(out, j, s, ph[j]);
        position_of(ref, j, s, pr[j]);
      }
      // positions
      for (int j = 0; j < J; ++j)
        for (int k = 0; k < 3; ++k) {
          const double e = ph[j][k] - pr[j][k];
          g.position += huber(e, w.position_beta_m);
          d[3 * j + k] += static_cast<float>(w.position * huber_grad(e, w.position_beta_m) / n_pos);
          if (j != kPelvis) continue;
          g.trajectory += huber(e);
          d[k] += static_cast<float>(w.trajectory * huber_grad(e) / n_traj);
        }
      // bone lengths
      for (int j = 1; j < J; ++j) {
        const int q = kParents[j];
        double vh[3], lh = 0, lr = 0;
        for (int k = 0; k < 3; ++k) {
          vh[k] = ph[j][k] - ph[q][k];
          lh += vh[k] * vh[k];
          lr += (pr[j][k] - pr[q][k]) * (pr[j][k] - pr[q][k]);
        }
        lh = std::sqrt(lh);
        lr = std::sqrt(lr);
        const double e = lh - lr;
        g.bone_length += huber(e);
        if (lh < 1e-9) continue;
        for (int k = 0; k < 3; ++k) {
          const float gk = static_cast<float>(w.bone_length * huber_grad(e) / n_bone * vh[k] / lh);
          d[3 * j + k] += gk;
          d[3 * q + k] -= gk;
        }
      }
      if (t + 1 >= a.lengths[b]) continue;
      // velocities and foot contacts over the pair (t, t + 1)
      const float* out1 = &a.out[at(b, T, t + 1)];
      const float* ref1 = x + at(b, T, t + 1);
      float* d1 = &dp[(static_cast<size_t>(b) * T + t + 1) * 66];
      for (int j = 0; j < J; ++j) {
        float qh[3], qr[3];
        position_of(out1, j, s, qh);
        position_of(ref1, j, s, qr);
        for (int k = 0; k < 3; ++k) {
          const double e = (qh[k] - ph[j][k]) - (qr[k] - pr[j][k]);
          g.velocity += huber(e, w.velocity_beta_m);
          const float gk =
              static_cast<float>(w.velocity * huber_grad(e, w.velocity_beta_m) / n_vel);
          d1[3 * j + k] += gk;
          d[3 * j + k] -= gk;
        }
      }
      for (int c = 0; c < kFeatureContactDim; ++c) {
        const int dim = kFeatureContactOffset + c;
        if (ref[dim] * s.std[dim] + s.mean[dim] < 0.5f) continue;  // the data's flag: not in contact
        const int j = kContactJoints[c];
        // against the data's own displacement, not against zero: the flag allows up to ~3 cm
        // per frame, and a pull towards standing still on every flagged frame outweighs the
        // velocity term and leaves the feet behind the body (metres by a window's end)
        float qh[3], qr[3];
        position_of(out1, j, s, qh);
        position_of(ref1, j, s, qr);
        for (int k = 0; k < 3; ++k) {
          const double e = (qh[k] - ph[j][k]) - (qr[k] - pr[j][k]);
          g.foot_contact += huber(e);
          const float gk = static_cast<float>(w.foot_contact * huber_grad(e) / n_fc);
          d1[3 * j + k] += gk;
          d[3 * j + k] -= gk;
        }
      }
    }
  }
  g.position = frames > 0 ? w.position * g.position / n_pos : 0.0;
  g.trajectory = frames > 0 ? w.trajectory * g.trajectory / n_traj : 0.0;
  g.bone_length = frames > 0 ? w.bone_length * g.bone_length / n_bone : 0.0;
  g.velocity = w.velocity * g.velocity / n_vel;
  g.foot_contact = w.foot_contact * g.foot_contact / n_fc;
  return g;
}

}  // namespace

void FeatureStatsAccumulator::add(const float* rows, int64_t n) {
  for (int64_t r = 0; r < n; ++r, ++rows_)
    for (int d = 0; d < F; ++d) {
      const double v = rows[r * F + d];
      sum_[d] += v;
      sum_sq_[d] += v * v;
    }
}

FeatureStats FeatureStatsAccumulator::stats() const {
  if (rows_ == 0) fail("feature statistics", "no feature rows");
  FeatureStats s;
  s.mean.resize(F);
  s.std.resize(F);
  for (int d = 0; d < F; ++d) {
    const double mean = sum_[d] / rows_;
    const double var = std::max(0.0, sum_sq_[d] / rows_ - mean * mean);
    s.mean[d] = static_cast<float>(mean);
    s.std[d] = std::max(kMinFeatureStd, static_cast<float>(std::sqrt(var)));
  }
  return s;
}

FeatureStats feature_stats(const std::vector<FeatureMatrix>& sequences) {
  FeatureStatsAccumulator acc;
  for (const FeatureMatrix& m : sequences) acc.add(m.data(), m.rows());
  return acc.stats();
}

json feature_stats_json(const FeatureStats& s) { return {{"mean", s.mean}, {"std", s.std}}; }

FeatureStats feature_stats_from_json(const json& j, const std::string& where) {
  FeatureStats s;
  const auto read = [&](const char* key, std::vector<float>& out) {
    if (!j.is_object() || !j.contains(key) || !j[key].is_array() || j[key].size() != F)
      fail(where, std::string("feature statistics: '") + key + "' must be 262 numbers");
    for (const json& v : j[key]) {
      if (!v.is_number() || !std::isfinite(v.get<double>()))
        fail(where, std::string("feature statistics: '") + key + "' holds a non-number");
      out.push_back(v.get<float>());
    }
  };
  read("mean", s.mean);
  read("std", s.std);
  for (float v : s.std)
    if (!(v > 0)) fail(where, "feature statistics: a standard deviation is not positive");
  return s;
}

void normalise_features(float* rows, int64_t n, const FeatureStats& s) {
  for (int64_t r = 0; r < n; ++r)
    for (int d = 0; d < F; ++d) rows[r * F + d] = (rows[r * F + d] - s.mean[d]) / s.std[d];
}

void denormalise_features(float* rows, int64_t n, const FeatureStats& s) {
  for (int64_t r = 0; r < n; ++r)
    for (int d = 0; d < F; ++d) rows[r * F + d] = rows[r * F + d] * s.std[d] + s.mean[d];
}

VaeLossTerms vae_loss(const VaeActs& a, const float* x, const FeatureStats& s,
                      const VaeConfig& config, std::vector<float>& dout, std::vector<float>& dmu,
                      std::vector<float>& dlogvar) {
  const int B = a.B, T = a.T, P = config.latent_tokens, R = config.latent_dim;
  const size_t n = static_cast<size_t>(B) * T;
  std::vector<float> mask(n, 0.f);
  for (int b = 0; b < B; ++b) std::fill_n(&mask[static_cast<size_t>(b) * T], a.lengths[b], 1.f);

  VaeLossTerms terms;
  dout.assign(n * F, 0.f);
  terms.reconstruction =
      nn::smooth_l1_forward(a.out.data(), x, mask.data(), static_cast<int>(n), F);
  nn::smooth_l1_backward(dout.data(), nullptr, a.out.data(), x, mask.data(), static_cast<int>(n),
                         F);

  const float kl_scale = config.loss.kl / static_cast<float>(P * R);
  terms.kl = kl_scale * nn::kl_forward(a.mu.data(), a.logvar.data(), B, P * R);
  dmu.assign(a.mu.size(), 0.f);
  dlogvar.assign(a.logvar.size(), 0.f);
  nn::kl_backward(dmu.data(), dlogvar.data(), a.mu.data(), a.logvar.data(), B, P * R, kl_scale);

  std::vector<float> dp;
  const GeometricTerms g = geometric_terms(a, x, s, config.loss, dp);
  terms.position = g.position;
  terms.trajectory = g.trajectory;
  terms.velocity = g.velocity;
  terms.bone_length = g.bone_length;
  terms.foot_contact = g.foot_contact;
  // p^ = out * std + mean: chain into the normalised outputs
  for (size_t r = 0; r < n; ++r)
    for (int d = 0; d < 66; ++d) dout[r * F + d] += dp[r * 66 + d] * s.std[kFeaturePosOffset + d];

  terms.total = terms.reconstruction + terms.kl + terms.position + terms.trajectory + terms.velocity +
                terms.bone_length + terms.foot_contact;
  return terms;
}

PositionError vae_position_error(const VaeActs& a, const float* x, const FeatureStats& s) {
  PositionError e;
  for (int b = 0; b < a.B; ++b)
    for (int t = 0; t < a.lengths[b]; ++t) {
      double row = 0;
      for (int j = 0; j < J; ++j) {
        float ph[3], pr[3];
        position_of(&a.out[at(b, a.T, t)], j, s, ph);
        position_of(x + at(b, a.T, t), j, s, pr);
        row += std::sqrt((ph[0] - pr[0]) * (ph[0] - pr[0]) + (ph[1] - pr[1]) * (ph[1] - pr[1]) +
                         (ph[2] - pr[2]) * (ph[2] - pr[2]));
      }
      e.sum_m += row / J;
      ++e.rows;
    }
  return e;
}

}  // namespace umf::vae
