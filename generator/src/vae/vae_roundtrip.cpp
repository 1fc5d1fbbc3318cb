// Whole scenes through the VAE (vae_roundtrip.h).
#include "umf/generator/vae/vae_roundtrip.h"

#include <algorithm>
#include <cmath>

#include "umf/generator/vae/vae_train.h"
#include "umf/motion/error.h"
#include "umf/motion/features.h"

namespace umf::vae {
namespace {

constexpr int F = kFeatureDim;

// How much a window's decoded row `i` (of `rows`) counts where windows overlap: least at its
// edges, which see the least context, so the seams fade from one window into the next.
float blend_weight(int i, int rows) {
  return std::min(static_cast<float>(i) + 0.5f, static_cast<float>(rows - i) - 0.5f);
}

// The decoded features of one sequence, window by window (vae_blend_windows), each in the
// frame of the leader (person 0) at its first row (vae_train.h), overlapping rows averaged.
FeatureMatrix reconstruct(const VaeModel& model, const FeatureMatrix& features,
                          const FeatureMatrix& leader, float input_limit_std) {
  FeatureMatrix out = FeatureMatrix::Zero(features.rows(), F);
  std::vector<float> weight_sum(static_cast<size_t>(features.rows()), 0.0f);
  VaeActs acts;
  for (const auto& [start, rows] : vae_blend_windows(model.config, features.rows())) {
    const std::vector<WindowFrame> frame = {window_frame(leader, start)};
    VaeBatch batch = make_batch({&features}, {start}, {rows}, model.stats, &frame);
    if (input_limit_std > 0)
      for (float& x : batch.x) x = std::clamp(x, -input_limit_std, input_limit_std);
    vae_encode(acts, batch.x.data(), batch.lengths.data(), model.store, model.vae, 1, rows, false,
               {}, nullptr);
    vae_decode(acts, acts.z.data(), batch.lengths.data(), model.store, model.vae, 1, rows, {});
    denormalise_features(acts.out.data(), rows, model.stats);
    from_window_frame(acts.out.data(), rows, frame[0]);
    for (int i = 0; i < rows; ++i) {
      const float w = blend_weight(i, rows);
      const float* row = acts.out.data() + static_cast<size_t>(i) * F;
      float* dst = out.data() + (start + i) * F;
      for (int k = 0; k < F; ++k) dst[k] += w * row[k];
      weight_sum[static_cast<size_t>(start + i)] += w;
    }
  }
  for (int64_t t = 0; t < out.rows(); ++t) out.row(t) /= weight_sum[static_cast<size_t>(t)];
  return out;
}

// The motion at `fps` with exactly `frames` frames (the last one repeated or dropped: resampling
// rounds the duration).
Motion at_rate(const Motion& m, double fps, int64_t frames) {
  Motion r = std::abs(m.fps - fps) > 1e-9 ? motion_resample(m, fps) : m;
  Motion out(frames, fps);
  for (int64_t t = 0; t < frames; ++t) {
    const int64_t s = std::min(t, r.num_frames() - 1);
    std::copy_n(&r.p_W[s * kNumJoints * 3], kNumJoints * 3, &out.p_W[t * kNumJoints * 3]);
  }
  return out;
}

}  // namespace

std::vector<std::pair<int64_t, int>> vae_windows(const VaeConfig& config, int64_t rows) {
  const int window = config.train.crop_frames;
  std::vector<std::pair<int64_t, int>> out;
  for (int64_t start = 0; start < rows; start += window)
    out.push_back({start, static_cast<int>(std::min<int64_t>(window, rows - start))});
  return out;
}

std::vector<std::pair<int64_t, int>> vae_blend_windows(const VaeConfig& config, int64_t rows) {
  const int window = config.train.crop_frames;
  if (rows <= window) return {{0, static_cast<int>(rows)}};
  const int hop = std::max(1, window / 2);
  std::vector<std::pair<int64_t, int>> out;
  for (int64_t start = 0; start + window < rows; start += hop) out.push_back({start, window});
  out.push_back({rows - window, window});
  return out;
}

RoundtripResult vae_roundtrip(const VaeModel& model, const Scene& scene,
                              const RoundtripOptions& options) {
  if (!(options.input_limit_std >= 0) || !std::isfinite(options.input_limit_std))
    fail("vae roundtrip", "the input limit must be a finite number of standard deviations >= 0");
  Scene resampled = scene;
  for (Motion& m : resampled.people)
    if (std::abs(m.fps - model.config.fps) > 1e-9) m = motion_resample(m, model.config.fps);
  if (resampled.num_frames() < 3)
    fail("vae roundtrip", "the scene has " + std::to_string(resampled.num_frames()) +
                              " frames at " + std::to_string(model.config.fps) +
                              " fps; at least 3 are needed");
  CanonicalFrame frame;
  const std::vector<FeatureMatrix> features = scene_features(resampled, &frame);

  RoundtripResult result;
  result.scene = scene;
  result.scene.extra_arrays.clear();  // qpos and the like describe the input's joints, not these
  double sum = 0;
  int64_t count = 0;
  for (int n = 0; n < scene.num_people(); ++n) {
    const FeatureMatrix rec = reconstruct(model, features[n], features[0], options.input_limit_std);
    const Motion decoded = motion_from_features(rec, frame, model.config.fps);
    Motion back = at_rate(decoded, scene.fps(), scene.num_frames());
    const Motion& in = scene.people[n];
    double person = 0;
    for (int64_t t = 0; t < in.num_frames(); ++t)
      for (int j = 0; j < kNumJoints; ++j) person += (back.joint_d(t, j) - in.joint_d(t, j)).norm();
    const int64_t samples = in.num_frames() * kNumJoints;
    result.person_error_mm.push_back(1e3 * person / samples);
    sum += person;
    count += samples;
    result.scene.people[n] = std::move(back);
  }
  result.error_mm = 1e3 * sum / count;
  return result;
}

}  // namespace umf::vae
