// Procedural corpus clips (see clips.h).
#include "umf/generator/corpus/clips.h"

#include <algorithm>
#include <cmath>

#include "umf/generator/corpus/captions.h"
#include "umf/motion/error.h"

namespace umf::corpus {
namespace {

// A speed adverb matching how fast the gait goes relative to its default.
std::string speed_words(const LocomotionParams& p) {
  const double nominal = locomotion_default_speed(p.kind, p.gait);
  const double speed = p.speed_mps > 0 ? p.speed_mps : nominal;
  if (speed < 0.85 * nominal) return "{ slowly| at a slow pace| leisurely|}";
  if (speed > 1.15 * nominal) return "{ quickly| fast| at a brisk pace|}";
  return "{| at a steady pace| at a normal pace}";
}

std::string gait_verbs(Gait gait) {
  switch (gait) {
    case Gait::kWalk: return "{walks|strolls|steps}";
    case Gait::kJog: return "{jogs|runs slowly|trots}";
    case Gait::kRun: return "{runs|sprints|races}";
  }
  return "{walks}";
}

}  // namespace

uint64_t clip_seed(uint64_t seed, int64_t index) {
  uint64_t z = seed * 0x9E3779B97F4A7C15ull + static_cast<uint64_t>(index) + 0x632BE59BD9B4E019ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

std::string locomotion_caption_template(const LocomotionParams& p) {
  const std::string side = p.turn_left ? "left" : "right";
  const std::string spin = p.turn_left ? "counterclockwise" : "clockwise";
  switch (p.kind) {
    case LocomotionKind::kStraight:
      return gait_verbs(p.gait) + " {forward|ahead|straight ahead|in a straight line}" +
             speed_words(p);
    case LocomotionKind::kCurved:
      return gait_verbs(p.gait) + " {in a {curve|circle|arc} to the " + side + "|around " + spin +
             "|in a " + spin + " circle|along a curved path to the " + side + "}" + speed_words(p);
    case LocomotionKind::kBackward:
      return "{walks|steps|moves} {backwards|backward}{ slowly| carefully|}";
    case LocomotionKind::kSideways:
      return "{steps|walks|shuffles|moves} sideways to the " +
             std::string(p.move_left ? "left" : "right");
    case LocomotionKind::kTurnInPlace:
      return "{turns|turns around|rotates|spins slowly} {in place|on the spot} to the " + side;
    case LocomotionKind::kIdle:
      return "{stands still|stands in place|stands idle|waits in place|stands and waits|"
             "stands {quietly|calmly}}";
  }
  return "moves";
}

std::string locomotion_action_name(const LocomotionParams& p) {
  const char* gait = p.gait == Gait::kWalk ? "walk" : p.gait == Gait::kJog ? "jog" : "run";
  switch (p.kind) {
    case LocomotionKind::kStraight: return gait;
    case LocomotionKind::kCurved: return std::string(gait) + "_curved";
    case LocomotionKind::kBackward: return "walk_backward";
    case LocomotionKind::kSideways: return "walk_sideways";
    case LocomotionKind::kTurnInPlace: return "turn_in_place";
    case LocomotionKind::kIdle: return "stand_idle";
  }
  return "?";
}

nlohmann::json locomotion_params_json(const LocomotionParams& p) {
  return {{"speed_m_per_s", p.speed_mps > 0 ? p.speed_mps : locomotion_default_speed(p.kind, p.gait)},
          {"turn_radius_m", p.turn_radius_m},
          {"turn_left", p.turn_left},
          {"move_left", p.move_left},
          {"turn_rate_rad_per_s", p.turn_rate_rps},
          {"duration_s", p.duration_s},
          {"height_factor", p.height_factor},
          {"heading_rad", p.heading_rad}};
}

namespace {

constexpr double kMinClipSeconds = 2.0;
constexpr double kMaxClipSeconds = 10.0;

// Draws `count` distinct captions from make_caption (a few extra tries for duplicates).
template <typename MakeCaption>
std::vector<std::string> distinct_captions(int count, MakeCaption&& make_caption) {
  std::vector<std::string> out;
  for (int i = 0; i < count * 4 && static_cast<int>(out.size()) < count; ++i) {
    std::string caption = make_caption();
    if (std::find(out.begin(), out.end(), caption) == out.end()) out.push_back(std::move(caption));
  }
  return out;
}

}  // namespace

GeneratedClip generate_action_clip(nn::Rng& rng, int captions) {
  const Character character =
      character_make(rng.uniform(float(kMinHeightFactor), float(kMaxHeightFactor)));
  Placement placement;
  placement.p_W = Eigen::Vector2d(rng.uniform(-2.f, 2.f), rng.uniform(-2.f, 2.f));
  placement.heading_rad = rng.uniform(-3.14159265f, 3.14159265f);
  const int wanted = rng.uniform() < 0.7f ? 1 : (rng.uniform() < 0.67f ? 2 : 3);
  const auto& actions = single_actions();
  const int max_frames = static_cast<int>(kMaxClipSeconds * kActionFps) + 1;

  std::vector<Pose> poses;
  std::vector<ActionParams> done;
  // add actions until `wanted` are in (and the clip lasts at least 2 s), never beyond 10 s
  for (int attempt = 0; attempt < 20 && (static_cast<int>(done.size()) < wanted ||
                                         poses.size() < kMinClipSeconds * kActionFps + 1);
       ++attempt) {
    if (done.size() >= 3) break;
    const ActionInfo& info = actions[rng.below(actions.size())];
    const ActionParams params = info.sample_params(rng);
    std::vector<Pose> next = info.generate(character, params, placement, rng);
    const size_t joined = poses.empty() ? next.size() : poses.size() + next.size() - 1;
    if (joined > static_cast<size_t>(max_frames)) continue;  // too long: draw another
    poses.insert(poses.end(), next.begin() + (poses.empty() ? 0 : 1), next.end());
    done.push_back(params);
  }
  // still short of 2 s (only very quick actions drawn): stand still at the end
  while (poses.size() < kMinClipSeconds * kActionFps + 1) poses.push_back(poses.back());

  GeneratedClip clip;
  clip.scene.people.push_back(motion_from_poses(character, poses, kActionFps));
  clip.scene.source = {{"kind", "umf-corpus"}, {"generator", "actions"}};
  clip.scene.texts = distinct_captions(captions, [&] {
    std::vector<std::string> phrases;
    for (const ActionParams& params : done)
      phrases.push_back(expand_template(action_caption(params), rng));
    return sentence(singular_subject(rng), join_sequence(phrases, rng));
  });
  nlohmann::json person = nlohmann::json::array();
  for (const ActionParams& params : done)
    person.push_back({{"name", params.action}, {"params", params_json(params)}});
  clip.actions = nlohmann::json::array({person});
  return clip;
}

namespace {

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

GeneratedClip generate_locomotion_clip(nn::Rng& rng, int captions) {
  // kinds weighted towards forward travel, as in real captioned data
  static const LocomotionKind kKinds[] = {
      LocomotionKind::kStraight, LocomotionKind::kStraight, LocomotionKind::kCurved,
      LocomotionKind::kBackward, LocomotionKind::kSideways, LocomotionKind::kTurnInPlace,
      LocomotionKind::kIdle};
  const LocomotionKind kind = kKinds[rng.below(std::size(kKinds))];
  const bool travels = kind == LocomotionKind::kStraight || kind == LocomotionKind::kCurved;
  const Gait gait = travels ? static_cast<Gait>(rng.below(3)) : Gait::kWalk;
  const LocomotionParams params = locomotion_sample_params(kind, gait, rng);
  LocomotionResult result = locomotion_generate(params, rng);

  GeneratedClip clip;
  clip.scene.people.push_back(std::move(result.motion));
  clip.scene.source = {{"kind", "umf-corpus"}, {"generator", "locomotion"}};
  const std::string verbs = locomotion_caption_template(params);
  clip.scene.texts = distinct_captions(
      captions, [&] { return sentence(singular_subject(rng), expand_template(verbs, rng)); });
  clip.actions = nlohmann::json::array(
      {nlohmann::json::array({{{"name", locomotion_action_name(params)},
                               {"params", locomotion_params_json(params)}}})});
  return clip;
}

}  // namespace umf::corpus
