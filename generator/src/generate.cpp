// Text to N people's motion (generate.h).
#include "umf/generator/generate.h"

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

}  // namespace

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
  for (const std::vector<float>& z : latents) {
    vae::vae_decode(acts, z.data(), &rows, vae.store, vae.vae, 1, rows, {}, flops);
    vae::denormalise_features(acts.out.data(), rows, vae.stats);
    FeatureMatrix features(rows, kFeatureDim);
    std::copy_n(acts.out.data(), static_cast<size_t>(rows) * kFeatureDim, features.data());
    Motion motion = motion_from_features(features, CanonicalFrame{}, vae.config.fps);
    // the decoder's bones stretch by centimetres from frame to frame; on one rigid skeleton
    // the feet that are cleaned below are the feet a retargeted humanoid can follow
    if (options.foot_lock) motion = motion_rigidify(motion);
    if (options.ground) motion_shift_z(motion, kRestToeHeight_m - motion_lowest_z(motion));
    if (options.foot_lock)
      lock_feet(motion, contacts_from_features(features), clean_contacts(options.ground));
    scene.people.push_back(std::move(motion));
  }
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
  if (o.budget.prior_steps < flows.schedule.stages() || o.budget.response_steps < 1)
    fail("generate", "the budget needs at least one step per pyramid stage (" +
                         std::to_string(flows.schedule.stages()) + ") and per S-Flow pass");

  const std::lock_guard<std::mutex> lock(workspace_->mutex);
  const flow::TextCondition condition = flow::encode_condition(flows, vocab_, o.text);
  nn::Rng rng(o.seed);
  nn::FlopCounter flops;
  flow::SamplerCounts counts;
  const std::vector<std::vector<float>> latents = flow::sample_people(
      flow::flow_nets(flows), condition, o.people, o.budget, rng, &counts, &flops);
  Scene scene =
      decode_people(vae, latents, rows, {o.ground, o.foot_lock}, &flops, &workspace_->decode);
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
