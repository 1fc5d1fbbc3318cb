// Two-person interactions of the procedural corpus (see interactions.h).
#include "umf/generator/corpus/interactions.h"

#include <algorithm>
#include <cmath>

#include "pose_control.h"
#include "umf/generator/corpus/captions.h"
#include "umf/motion/error.h"

namespace umf::corpus {

namespace {

using namespace ctl;

// Pads a pose sequence to `frames` by holding its last pose (actions end standing still).
void hold_to(std::vector<Pose>& poses, size_t frames) {
  while (poses.size() < frames) poses.push_back(poses.back());
}

nlohmann::json locomotion_action(const LocomotionParams& params, const std::string& role) {
  return nlohmann::json::array({{{"name", locomotion_action_name(params)},
                                 {"role", role},
                                 {"params", locomotion_params_json(params)}}});
}

// Two people walking (or jogging) the same straight path: side by side, or one behind the other.
GeneratedClip travel_together(nn::Rng& rng, bool side_by_side, int captions) {
  const Gait gait = rng.uniform() < 0.75f ? Gait::kWalk : Gait::kJog;
  LocomotionParams a = locomotion_sample_params(LocomotionKind::kStraight, gait, rng);
  a.speed_mps = locomotion_default_speed(a.kind, gait) * rng.uniform(0.85f, 1.1f);
  LocomotionParams b = locomotion_sample_params(LocomotionKind::kStraight, gait, rng);
  b.speed_mps = a.speed_mps;
  b.duration_s = a.duration_s;
  b.heading_rad = a.heading_rad;
  const Eigen::Vector2d forward(std::cos(a.heading_rad), std::sin(a.heading_rad));
  const Eigen::Vector2d left(-forward.y(), forward.x());
  b.start_xy = side_by_side ? Eigen::Vector2d(a.start_xy + left * rng.uniform(0.9f, 1.4f))
                            : Eigen::Vector2d(a.start_xy - forward * rng.uniform(1.6f, 2.6f));
  GeneratedClip clip;
  clip.scene.people.push_back(locomotion_generate(a, rng).motion);
  clip.scene.people.push_back(locomotion_generate(b, rng).motion);
  const std::string verb = gait == Gait::kWalk ? "{walk|stroll}" : "{jog|run}";
  const std::string verb_s = gait == Gait::kWalk ? "{walks|strolls}" : "{jogs|runs}";
  if (side_by_side) {
    clip.scene.texts = distinct_captions(captions, [&] {
      return sentence(group_subject(2, rng),
                      expand_template(verb + " {side by side|next to each other|together} "
                                             "{forward|ahead|}", rng));
    });
    clip.actions = {locomotion_action(a, "right of pair"), locomotion_action(b, "left of pair")};
  } else {
    clip.scene.texts = distinct_captions(captions, [&] {
      return expand_template("{one person|someone|a person} " + verb_s +
                                 " {forward|ahead} {while|and} {the other|another person|a second "
                                 "person} follows {behind|close behind|a few steps behind}.",
                             rng);
    });
    clip.actions = {locomotion_action(a, "leader"), locomotion_action(b, "follower")};
  }
  return clip;
}

// Two people facing each other `distance` apart, both doing the same kind of action.
GeneratedClip facing_pair(nn::Rng& rng, const std::string& action, double min_distance_m,
                          double max_distance_m, const std::string& verb_template, int captions) {
  const Character ca = character_make(rng.uniform(float(kMinHeightFactor), float(kMaxHeightFactor)));
  const Character cb = character_make(rng.uniform(float(kMinHeightFactor), float(kMaxHeightFactor)));
  Placement pa, pb;
  pa.p_W = Eigen::Vector2d(rng.uniform(-2.f, 2.f), rng.uniform(-2.f, 2.f));
  pa.heading_rad = rng.uniform(-3.14159265f, 3.14159265f);
  const double distance = rng.uniform(float(min_distance_m), float(max_distance_m));
  pb.p_W = pa.p_W + distance * Eigen::Vector2d(std::cos(pa.heading_rad), std::sin(pa.heading_rad));
  pb.heading_rad = pa.heading_rad + 3.14159265358979;
  const ActionInfo& info = single_action(action);
  const ActionParams params_a = info.sample_params(rng);
  const ActionParams params_b = info.sample_params(rng);
  std::vector<Pose> poses_a = info.generate(ca, params_a, pa, rng);
  std::vector<Pose> poses_b = info.generate(cb, params_b, pb, rng);
  const size_t frames = std::max({poses_a.size(), poses_b.size(),
                                  static_cast<size_t>(kMinClipSeconds * kActionFps) + 1});
  hold_to(poses_a, frames);
  hold_to(poses_b, frames);
  GeneratedClip clip;
  clip.scene.people.push_back(motion_from_poses(ca, poses_a, kActionFps));
  clip.scene.people.push_back(motion_from_poses(cb, poses_b, kActionFps));
  clip.scene.texts = distinct_captions(
      captions, [&] { return sentence(group_subject(2, rng), expand_template(verb_template, rng)); });
  auto entry = [&](const ActionParams& params) {
    return nlohmann::json::array(
        {{{"name", action}, {"role", "facing partner"}, {"params", params_json(params)}}});
  };
  clip.actions = {entry(params_a), entry(params_b)};
  return clip;
}

}  // namespace

const std::vector<std::string>& composed_interactions() {
  static const std::vector<std::string> names = {"walk_side_by_side", "follow",
                                                 "wave_at_each_other", "bow_to_each_other",
                                                 "dance_facing"};
  return names;
}

GeneratedClip generate_interaction_clip(nn::Rng& rng, const std::string& name, int captions) {
  const std::string chosen =
      name.empty() ? composed_interactions()[rng.below(composed_interactions().size())] : name;
  GeneratedClip clip;
  if (chosen == "walk_side_by_side" || chosen == "follow") {
    clip = travel_together(rng, chosen == "walk_side_by_side", captions);
  } else if (chosen == "wave_at_each_other") {
    clip = facing_pair(rng, "wave", 2.5, 5.0,
                       "wave {at|to} each other {from a distance|from afar|across the room|}", captions);
  } else if (chosen == "bow_to_each_other") {
    clip = facing_pair(rng, "bow", 1.8, 2.4, "bow to each other{ politely| deeply|}", captions);
  } else if (chosen == "dance_facing") {
    clip = facing_pair(rng, "dance_sway", 1.2, 1.6,
                       "{dance|sway} {facing each other|face to face|opposite each other}", captions);
  } else {
    throw Error("unknown interaction '" + chosen + "'");
  }
  clip.scene.source = {{"kind", "umf-corpus"}, {"generator", "interaction"}, {"interaction", chosen}};
  return clip;
}

}  // namespace umf::corpus
