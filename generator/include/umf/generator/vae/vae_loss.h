// The VAE's training loss and its gradients, the feature normalisation it trains on, and the
// reconstruction error it is judged by.
//
// Loss of a batch (rows t < len_b are valid; x and out are normalised features):
//   reconstruction = SmoothL1(out, x), the mean over valid rows and the 262 dims
//   kl             = loss.kl * KL(N(mu, exp(logvar)) || N(0, I)) / (P * R)   (a per-element mean,
//                    MLD's and UMF's convention for their weight 1e-4)
//   position       = loss.position * mean over valid rows and 66 coordinates of h(p^ - p)
//   trajectory     = loss.trajectory * the same for the pelvis' 3 coordinates (where the person
//                    is: the other geometric terms do not see it)
//   velocity       = loss.velocity * the same for p[t+1] - p[t] over valid pairs of rows
//   bone_length    = loss.bone_length * mean over valid rows and the 21 bones of h(l^ - l)
//   foot_contact   = loss.foot_contact * mean over valid pairs, the 4 contact joints and 3 axes
//                    of c * h(p^[t+1] - p^[t] - (p[t+1] - p[t])), c = the data's contact
//                    flag at t: a foot in contact moves as the data's does (InterGen pulls it
//                    to zero, but the flag allows up to ~3 cm per frame, and that pull froze the
//                    feet of our first trained VAE metres behind the body)
// where p^ / p are the decoded / data joint positions in metres (features [0:66) de-normalised,
// the window frame of vae_train.h), l the bone lengths |p_j - p_parent(j)|, and h the SmoothL1
// of beta kGeometricBeta_m (metres): the features' positions spread over metres, and a squared
// error would stop pulling long before the millimetres the VAE is judged by.
#pragma once

#include <vector>

#include "umf/generator/vae/vae.h"
#include "umf/motion/features.h"

namespace umf::vae {

// Per-dimension mean and standard deviation of the training features (std floored at
// kMinFeatureStd: constant dims would otherwise blow up).
inline constexpr float kMinFeatureStd = 0.01f;
inline constexpr double kGeometricBeta_m = 0.01;
struct FeatureStats {
  std::vector<float> mean;  // (262)
  std::vector<float> std;   // (262)
  bool operator==(const FeatureStats&) const = default;
};

// Statistics over every row of every sequence (accumulated in double). Throws Error when there
// are no rows.
FeatureStats feature_stats(const std::vector<FeatureMatrix>& sequences);

// The same, fed row blocks one at a time.
class FeatureStatsAccumulator {
 public:
  void add(const float* rows, int64_t n);  // rows: (n, 262)
  FeatureStats stats() const;

 private:
  std::vector<double> sum_ = std::vector<double>(kFeatureDim, 0.0);
  std::vector<double> sum_sq_ = std::vector<double>(kFeatureDim, 0.0);
  int64_t rows_ = 0;
};
nlohmann::json feature_stats_json(const FeatureStats& stats);
FeatureStats feature_stats_from_json(const nlohmann::json& json, const std::string& where);

// (x - mean) / std and back, row by row: rows (n, 262).
void normalise_features(float* rows, int64_t n, const FeatureStats& stats);
void denormalise_features(float* rows, int64_t n, const FeatureStats& stats);

struct VaeLossTerms {
  double total = 0, reconstruction = 0, kl = 0, position = 0, trajectory = 0, velocity = 0,
         bone_length = 0, foot_contact = 0;
};

// The loss of a training forward (acts after vae_encode with sample + vae_decode of acts.z) and
// its gradients: dout (B, T, F) w.r.t. acts.out, dmu / dlogvar (B, P, R); all three are resized
// and overwritten. x: (B, T, F) the normalised input.
VaeLossTerms vae_loss(const VaeActs& acts, const float* x, const FeatureStats& stats,
                      const VaeConfig& config, std::vector<float>& dout, std::vector<float>& dmu,
                      std::vector<float>& dlogvar);

// Reconstruction error of acts.out against x: the sum over valid rows of the mean joint position
// error (metres, over the 22 joints), and the number of valid rows (so batches can be pooled).
struct PositionError {
  double sum_m = 0;
  int64_t rows = 0;
  double mean_mm() const { return rows > 0 ? 1e3 * sum_m / rows : 0.0; }
};
PositionError vae_position_error(const VaeActs& acts, const float* x, const FeatureStats& stats);

}  // namespace umf::vae
