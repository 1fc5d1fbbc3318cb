// S-Flow against known data (response_eval.h).
#include "umf/generator/response_eval.h"

#include <algorithm>
#include <cmath>

#include "umf/generator/generate.h"
#include "umf/motion/error.h"

namespace umf::gen {
namespace {

// The persons of a window as decoded pelvis paths (without grounding or foot clean-up: only
// the horizontal placement is compared).
std::vector<std::vector<Eigen::Vector2d>> decoded_paths(
    const vae::VaeModel& vae, const std::vector<std::vector<float>>& latents, int rows) {
  const Scene scene = decode_people(vae, latents, rows, {false, false});
  std::vector<std::vector<Eigen::Vector2d>> paths;
  for (const Motion& m : scene.people) paths.push_back(pelvis_path_xy(m));
  return paths;
}

// The caption a window is sampled with: its clip's first, or the first containing `wanted`
// (empty when none does).
std::string window_caption(const std::vector<std::string>& captions, const std::string& wanted) {
  if (wanted.empty()) return captions.front();
  for (const std::string& c : captions)
    if (c.find(wanted) != std::string::npos) return c;
  return {};
}

}  // namespace

ResponseEvalFigures evaluate_responses(const vae::VaeModel& vae, const flow::FlowModel& flows,
                                       const text::Vocab& vocab, const flow::LatentSet& set,
                                       const ResponseEvalOptions& options) {
  if (flows.trained != "pflow+sflow")
    fail("evaluate responses", "the flows have no trained S-Flow");
  const flow::FlowNets nets = flow::flow_nets(flows);
  const size_t PR = static_cast<size_t>(set.P) * set.R;
  ResponseEvalFigures f;
  double squared = 0;
  std::vector<double> sum(PR, 0.0), sum_squares(PR, 0.0);  // of the true responders
  const flow::ResponseOrder order = flows.config.response_order;
  for (const flow::LatentWindow& w : set.windows) {
    if (!flow::response_window(w, order)) continue;
    const std::string caption = window_caption(set.captions[w.clip], options.caption_contains);
    if (caption.empty()) continue;
    ++f.windows;
    std::vector<std::vector<float>> people;  // in the order S-Flow was trained on
    for (int n : flow::response_persons(w, order, nullptr))
      people.emplace_back(w.z.begin() + n * PR, w.z.begin() + (n + 1) * PR);
    const auto data_paths = decoded_paths(vae, people, set.frames);
    const flow::TextCondition text = flow::encode_condition(flows, vocab, caption);
    const int last = std::min(w.persons - 1, options.max_responders);
    for (int m = 1; m <= last; ++m) {
      const std::vector<std::vector<float>> before(people.begin(), people.begin() + m);
      const std::vector<std::vector<Eigen::Vector2d>> before_paths(data_paths.begin(),
                                                                   data_paths.begin() + m);
      const double data = closest_approach(data_paths[m], before_paths);
      for (const uint64_t seed : options.seeds) {
        // a stream per window, responder and seed: the figures do not depend on the order
        nn::Rng rng(seed * 1000003ull + static_cast<uint64_t>(f.windows) * 17ull + m);
        const std::vector<float> z = flow::sample_response(nets, text, before, options.budget, rng);
        const double model =
            closest_approach(decoded_paths(vae, {z}, set.frames).front(), before_paths);
        for (size_t i = 0; i < PR; ++i) {
          squared += std::pow(z[i] - people[m][i], 2);
          sum[i] += people[m][i];
          sum_squares[i] += std::pow(people[m][i], 2);
        }
        f.closest_data_m += data;
        f.closest_model_m += model;
        f.closest_error_m += std::abs(model - data);
        f.overlap_data += data < kOverlapPelvis_m;
        f.overlap_model += model < kOverlapPelvis_m;
        ++f.responders;
      }
    }
  }
  if (f.responders == 0)
    fail("evaluate responses",
         "the split has no window of two or more people" +
             (options.caption_contains.empty()
                  ? std::string()
                  : " with a caption containing '" + options.caption_contains + "'"));
  const double n = f.responders;
  f.closest_data_m /= n;
  f.closest_model_m /= n;
  f.closest_error_m /= n;
  f.overlap_data /= n;
  f.overlap_model /= n;
  f.latent_rmse = std::sqrt(squared / (n * PR));
  double variance = 0;
  for (size_t i = 0; i < PR; ++i)
    variance += std::max(0.0, sum_squares[i] / n - std::pow(sum[i] / n, 2));
  f.latent_spread = std::sqrt(variance / PR);
  return f;
}

}  // namespace umf::gen
