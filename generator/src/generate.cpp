// Text to N people's motion (generate.h).
#include "umf/generator/generate.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "umf/generator/vae/vae.h"
#include "umf/motion/error.h"
#include "umf/motion/features.h"
#include "umf/motion/foot_lock.h"
#include "umf/motion/kinematics.h"

namespace umf::gen {
namespace {

std::string seconds_text(double s) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.2f", s);
  return text;
}

// foot_lock.h's corrections as DecodeOptions::foot_lock describes them: heights and swings
// only for a grounded person (whose floor is known).
FootLockOptions clean_contacts(bool grounded) {
  FootLockOptions o;
  if (!grounded) return o;
  o.rest_toe_height_m = kRestToeHeight_m;
  o.hold_height = true;
  o.use_labels = false;
  o.pelvis_speed_fraction = kContactToePelvisSpeed;
  o.max_flight_s = kMaxFlight_s;
  o.swing_clearance_m = kSwingToeClearance_m;
  o.anchor_double_support = true;
  return o;
}

// Every person's decoded features: the first person from P-Flow, then each further one drawn
// from S-Flow up to `candidates` times (GenerateOptions::response_candidates): the first draw
// that keeps kOverlapPelvis_m from everyone before it is taken, else the draw that comes least
// close. Placement is judged on the decoded pelvis, before grounding and the foot clean-up
// (which holds a person gliding on both feet back, so the final distances can differ from the
// judged ones). Each draw is decoded once; the chosen draws' features are what is returned.
std::vector<FeatureMatrix> sample_placed_people(
    const vae::VaeModel& vae, const flow::FlowNets& nets, const flow::TextCondition& text,
    int people, int candidates, int rows, const flow::SamplerBudget& budget, nn::Rng& rng,
    flow::SamplerCounts* counts, nn::FlopCounter* flops, vae::VaeActs& acts) {
  const auto decode = [&](const std::vector<float>& z) {
    return decode_features(vae, z, rows, acts, flops);
  };
  std::vector<FeatureMatrix> features;
  if (candidates <= 1 || people == 1) {
    for (const std::vector<float>& z :
         flow::sample_people(nets, text, people, budget, rng, counts, flops))
      features.push_back(decode(z));
    return features;
  }
  const auto path_of = [&](const FeatureMatrix& f) {
    return pelvis_path_xy(person_from_features(f, vae.config.fps, {false, false}));
  };
  std::vector<std::vector<float>> latents = {
      flow::sample_prior(nets, text, 1, budget, rng, counts, flops)};
  features.push_back(decode(latents[0]));
  std::vector<std::vector<Eigen::Vector2d>> paths = {path_of(features[0])};
  while (static_cast<int>(latents.size()) < people) {
    std::vector<float> best;
    FeatureMatrix best_features;
    std::vector<Eigen::Vector2d> best_path;
    double best_closest = -1;
    for (int k = 0; k < candidates && best_closest < kOverlapPelvis_m; ++k) {
      std::vector<float> z = flow::sample_response(nets, text, latents, budget, rng, counts, flops);
      FeatureMatrix f = decode(z);
      std::vector<Eigen::Vector2d> path = path_of(f);
      const double closest = closest_approach(path, paths);
      if (k == 0 || closest > best_closest) {  // a NaN distance never wins over a number
        best = std::move(z);
        best_features = std::move(f);
        best_path = std::move(path);
        best_closest = closest;
      }
    }
    latents.push_back(std::move(best));
    features.push_back(std::move(best_features));
    paths.push_back(std::move(best_path));
  }
  return features;
}

}  // namespace

FeatureMatrix decode_features(const vae::VaeModel& vae, const std::vector<float>& latent, int rows,
                              vae::VaeActs& acts, nn::FlopCounter* flops) {
  vae::vae_decode(acts, latent.data(), &rows, vae.store, vae.vae, 1, rows, {}, flops);
  vae::denormalise_features(acts.out.data(), rows, vae.stats);
  FeatureMatrix features(rows, kFeatureDim);
  std::copy_n(acts.out.data(), static_cast<size_t>(rows) * kFeatureDim, features.data());
  return features;
}

Motion person_from_features(const FeatureMatrix& features, double fps,
                            const DecodeOptions& options) {
  Motion motion = motion_from_features(features, CanonicalFrame{}, fps);
  // the decoder's bones stretch by centimetres from frame to frame; on one rigid skeleton
  // the feet that are cleaned below are the feet a retargeted humanoid can follow
  if (options.foot_lock) motion = motion_rigidify(motion);
  if (options.ground) motion_shift_z(motion, kRestToeHeight_m - motion_lowest_z(motion));
  if (options.foot_lock)
    lock_feet(motion, contacts_from_features(features), clean_contacts(options.ground));
  return motion;
}

std::vector<Eigen::Vector2d> pelvis_path_xy(const Motion& person) {
  std::vector<Eigen::Vector2d> path(static_cast<size_t>(person.num_frames()));
  for (int64_t t = 0; t < person.num_frames(); ++t) path[t] = person.joint_d(t, 0).head<2>();
  return path;
}

double closest_approach(const std::vector<Eigen::Vector2d>& person,
                        const std::vector<std::vector<Eigen::Vector2d>>& others) {
  double closest = INFINITY;
  for (const std::vector<Eigen::Vector2d>& other : others)
    for (size_t t = 0; t < std::min(person.size(), other.size()); ++t)
      closest = std::min(closest, (person[t] - other[t]).norm());
  return closest;
}

double max_seconds(const vae::VaeModel& vae) {
  return vae.config.train.crop_frames / vae.config.fps;
}

Scene decode_people(const vae::VaeModel& vae, const std::vector<std::vector<float>>& latents,
                    int rows, const DecodeOptions& options, nn::FlopCounter* flops,
                    vae::VaeActs* workspace) {
  vae::VaeActs local;
  vae::VaeActs& acts = workspace ? *workspace : local;
  // person by person: one person's activations stay in cache, where N at once would not
  Scene scene;
  for (const std::vector<float>& z : latents)
    scene.people.push_back(
        person_from_features(decode_features(vae, z, rows, acts, flops), vae.config.fps, options));
  return scene;
}

Generator::Generator(const vae::VaeModel& vae, const flow::FlowModel& flows,
                     const text::Vocab& vocab)
    : vae_(vae), flows_(flows), vocab_(vocab) {
  if (flows.vae_fingerprint != flow::weights_fingerprint(vae.store))
    fail("generate", "the flows were trained on another VAE's latents than the one given");
}

Scene Generator::generate(const GenerateOptions& o, GenerateStats* stats) const {
  const vae::VaeModel& vae = vae_;
  const flow::FlowModel& flows = flows_;
  const int max_people = flows.config.max_people;
  if (o.people < 1 || o.people > max_people)
    fail("generate", "--people " + std::to_string(o.people) + ": this model makes 1 to " +
                         std::to_string(max_people) + " people");
  if (flows.trained == "none" || (o.people > 1 && flows.trained != "pflow+sflow"))
    fail("generate", std::string("the flows' ") + (flows.trained == "none" ? "P-Flow" : "S-Flow") +
                         " is not trained (it is needed for " + std::to_string(o.people) +
                         " people)");
  const double longest = max_seconds(vae);
  const double seconds = o.seconds > 0 ? o.seconds : longest;
  const int rows = static_cast<int>(std::lround(seconds * vae.config.fps));
  if (!(seconds > 0) || rows < 2 || rows > vae.config.train.crop_frames)
    fail("generate", "--seconds " + seconds_text(seconds) + ": this model makes motions of " +
                         seconds_text(2.0 / vae.config.fps) + " to " + seconds_text(longest) +
                         " s (its VAE was trained on windows of " +
                         std::to_string(vae.config.train.crop_frames) + " frames)");
  if (!(o.budget.stage_ratio >= 1) || !std::isfinite(o.budget.stage_ratio))
    fail("generate",
         "the stage ratio must be a finite number >= 1 (steps of a pyramid stage "
         "over those of the next finer one)");
  if (o.response_candidates < 1)
    fail("generate", "--response-candidates " + std::to_string(o.response_candidates) +
                         ": at least one S-Flow sample per further person");
  if (o.budget.prior_steps < flows.schedule.stages() || o.budget.response_steps < 1)
    fail("generate", "the budget needs at least one step per pyramid stage (" +
                         std::to_string(flows.schedule.stages()) + ") and per S-Flow pass");

  const std::lock_guard<std::mutex> lock(workspace_->mutex);
  const flow::TextCondition condition = flow::encode_condition(flows, vocab_, o.text);
  nn::Rng rng(o.seed);
  nn::FlopCounter flops;
  flow::SamplerCounts counts;
  const std::vector<FeatureMatrix> features =
      sample_placed_people(vae, flow::flow_nets(flows), condition, o.people, o.response_candidates,
                           rows, o.budget, rng, &counts, &flops, workspace_->decode);
  Scene scene;
  for (const FeatureMatrix& f : features)
    scene.people.push_back(person_from_features(f, vae.config.fps, {o.ground, o.foot_lock}));
  scene.texts = {o.text};
  scene.seed = o.seed;
  if (stats) {
    stats->counts = counts;
    stats->flops = flops.flops;
  }
  return scene;
}

Scene generate_scene(const vae::VaeModel& vae, const flow::FlowModel& flows,
                     const text::Vocab& vocab, const GenerateOptions& options,
                     GenerateStats* stats) {
  return Generator(vae, flows, vocab).generate(options, stats);
}

}  // namespace umf::gen
