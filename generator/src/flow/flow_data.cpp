// Latent training sets of the flows (flow_data.h).
#include "umf/generator/flow/flow_data.h"

#include <cmath>

#include "umf/generator/data/dataset.h"
#include "umf/generator/vae/vae.h"
#include "umf/generator/vae/vae_train.h"
#include "umf/motion/error.h"

namespace umf::flow {
namespace {

// Every window of one clip (all persons' features in one canonical frame), once per leader.
void add_windows(LatentSet& set, const vae::VaeModel& vae, const std::vector<FeatureMatrix>& persons,
                 size_t clip) {
  const int T = set.frames, P = set.P, R = set.R;
  const int n = static_cast<int>(persons.size());
  vae::VaeActs acts;
  const std::vector<int> lengths(n, T);
  for (int64_t start = 0; start + T <= persons[0].rows(); start += T / 2) {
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
      set.windows.push_back(std::move(w));
    }
  }
}

}  // namespace

LatentSet encode_latent_set(const vae::VaeModel& vae, const std::filesystem::path& root,
                            const std::string& split, bool with_mirrored) {
  LatentSet set;
  set.P = vae.config.latent_tokens;
  set.R = vae.config.latent_dim;
  set.frames = vae.config.train.crop_frames;
  const data::DatasetIndex index = data::dataset_open(root, split);
  for (size_t i = 0; i < index.ids.size(); ++i) {
    const Scene clip = data::dataset_clip(index, i);
    ++set.clips;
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
