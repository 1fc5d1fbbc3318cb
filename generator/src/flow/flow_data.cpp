// Latent training sets of the flows (flow_data.h).
#include "umf/generator/flow/flow_data.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "umf/generator/data/dataset.h"
#include "umf/generator/flow/response_order.h"
#include "umf/generator/vae/vae.h"
#include "umf/generator/vae/vae_train.h"
#include "umf/motion/error.h"

namespace umf::flow {
namespace {

// A person's pelvis on the floor (x, z) at `row`, in `frame`.
Eigen::Vector2d pelvis_at(const FeatureMatrix& person, int64_t row, const vae::WindowFrame& frame) {
  std::vector<float> r(person.row(row).data(), person.row(row).data() + kFeatureDim);
  vae::to_window_frame(r.data(), 1, frame);
  return {r[kFeaturePosOffset], r[kFeaturePosOffset + 2]};
}

// Every window of one clip (all persons' features in one canonical frame), once per leader.
void add_windows(LatentSet& set, const vae::VaeModel& vae, const std::vector<FeatureMatrix>& persons,
                 size_t clip) {
  const int T = set.frames, P = set.P, R = set.R;
  const int n = static_cast<int>(persons.size());
  vae::VaeActs acts;
  const std::vector<int> lengths(n, T);
  for (int64_t start = 0; start + T <= persons[0].rows(); start += T / 2) {
    std::vector<double> scores;
    for (int leader = 0; leader < n; ++leader) {
      std::vector<const FeatureMatrix*> seqs = {&persons[leader]};
      for (int p = 0; p < n; ++p)
        if (p != leader) seqs.push_back(&persons[p]);
      const std::vector<vae::WindowFrame> frames(n, vae::window_frame(persons[leader], start));
      const vae::VaeBatch batch = vae::make_batch(seqs, std::vector<int64_t>(n, start), lengths,
                                                  vae.stats, &frames);
      vae::vae_encode(acts, batch.x.data(), batch.lengths.data(), vae.store, vae.vae, n, T, false,
                      {}, nullptr);
      LatentWindow w;
      w.clip = clip;
      w.persons = n;
      w.z.assign(acts.mu.begin(), acts.mu.begin() + static_cast<size_t>(n) * P * R);
      // in the window's person order: the leader, then the others
      std::vector<Eigen::Vector2d> p_L;
      for (const FeatureMatrix* m : seqs) p_L.push_back(pelvis_at(*m, start, frames[0]));
      scores.push_back(leader_score(p_L));
      w.spatial_order = spatial_order(p_L);
      set.windows.push_back(std::move(w));
    }
    const std::vector<bool> leaders = spatial_leaders(scores);
    for (int leader = 0; leader < n; ++leader)
      set.windows.end()[leader - n].spatial_leader = leaders[leader];
  }
}

// The scene with every person's last frame repeated until it has `frames` frames.
Scene held_to(const Scene& clip, int64_t frames) {
  Scene held = clip;
  for (Motion& m : held.people) {
    const int64_t T = m.num_frames();
    Motion longer(frames, m.fps);
    for (int64_t t = 0; t < frames; ++t)
      for (int j = 0; j < kNumJoints; ++j) longer.joint(t, j) = m.joint(std::min(t, T - 1), j);
    m = std::move(longer);
  }
  return held;
}

}  // namespace

bool response_window(const LatentWindow& w, ResponseOrder order) {
  return w.persons >= 2 && (order != ResponseOrder::kSpatial || w.spatial_leader);
}

std::vector<int> response_persons(const LatentWindow& w, ResponseOrder order, nn::Rng* rng) {
  std::vector<int> persons(w.persons);
  std::iota(persons.begin(), persons.end(), 0);
  if (order == ResponseOrder::kSpatial)
    std::copy(w.spatial_order.begin(), w.spatial_order.end(), persons.begin() + 1);
  else if (rng)
    for (int i = w.persons - 1; i > 1; --i)
      std::swap(persons[i], persons[1 + rng->below(static_cast<uint64_t>(i))]);
  return persons;
}

LatentSet encode_latent_set(const vae::VaeModel& vae, const std::filesystem::path& root,
                            const std::string& split, bool with_mirrored, bool hold_short) {
  LatentSet set;
  set.P = vae.config.latent_tokens;
  set.R = vae.config.latent_dim;
  set.frames = vae.config.train.crop_frames;
  const data::DatasetIndex index = data::dataset_open(root, split);
  for (size_t i = 0; i < index.ids.size(); ++i) {
    Scene clip = data::dataset_clip(index, i);
    ++set.clips;
    // feature rows at the VAE's rate: (frames at its fps) - 1; a window needs set.frames of them
    const double seconds = clip.num_frames() > 0 ? (clip.num_frames() - 1) / clip.fps() : 0.0;
    const double window_s = set.frames / vae.config.fps;
    if (hold_short && seconds < window_s && seconds >= 0.5 * window_s) {
      // one frame of margin at the clip's own rate, so the resampled clip covers the window
      clip = held_to(clip, static_cast<int64_t>(std::ceil(window_s * clip.fps())) + 2);
      ++set.held_clips;
    }
    std::vector<Scene> variants = {clip};
    if (with_mirrored) variants.push_back(data::scene_mirror(clip));
    for (const Scene& scene : variants) {
      if (scene.num_frames() < 3) break;
      const std::vector<FeatureMatrix> persons = vae::person_features(scene, vae.config.fps);
      if (persons.empty() || persons[0].rows() < set.frames) {
        ++set.short_clips;
        break;
      }
      set.captions.push_back(scene.texts);
      add_windows(set, vae, persons, set.captions.size() - 1);
    }
  }
  if (set.windows.empty())
    fail(root.string(), "split '" + split + "' has no clip of at least " +
                            std::to_string(set.frames + 1) + " frames at " +
                            std::to_string(vae.config.fps) + " fps (one latent window)");
  return set;
}

}  // namespace umf::flow
