// Procedural corpus clips (see clips.h).
#include "umf/generator/corpus/clips.h"

#include <algorithm>
#include <cmath>

#include "umf/generator/corpus/captions.h"
#include "umf/motion/error.h"

namespace umf::corpus {
namespace {

// How fast the gait goes relative to its default: -1 slow, 0 normal, +1 fast.
int speed_class(const LocomotionParams& p) {
  const double nominal = locomotion_default_speed(p.kind, p.gait);
  const double speed = p.speed_mps > 0 ? p.speed_mps : nominal;
  return speed < 0.85 * nominal ? -1 : speed > 1.15 * nominal ? 1 : 0;
}

// A speed adverb matching the speed class (the verbs below never contradict it).
std::string speed_words(const LocomotionParams& p) {
  switch (speed_class(p)) {
    case -1: return p.gait == Gait::kWalk ? "{ slowly| at a slow pace| leisurely|}"
                                          : "{ slowly| at a slow pace|}";
    case 1: return p.gait == Gait::kWalk ? "{ quickly| fast| at a brisk pace|}"
                                         : "{ quickly| fast| at full speed|}";
    default: return "{| at a steady pace| at a normal pace}";
  }
}

// Verbs of a gait that agree with its speed: strolling is slow, sprinting and racing fast.
std::string gait_verbs(Gait gait, int speed) {
  switch (gait) {
    case Gait::kWalk: return speed < 0 ? "{walks|strolls}" : "{walks}";
    case Gait::kJog: return "{jogs|trots}";
    case Gait::kRun: return speed > 0 ? "{runs|sprints|races}" : "{runs}";
  }
  return "{walks}";
}

// The fastest any joint moves between two frames, m/s.
double max_joint_speed_mps(const Motion& motion) {
  double fastest = 0.0;
  for (int64_t t = 0; t + 1 < motion.num_frames(); ++t)
    for (int j = 0; j < kNumJoints; ++j)
      fastest = std::max(fastest, (motion.joint_d(t + 1, j) - motion.joint_d(t, j)).norm());
  return fastest * motion.fps;
}

// sequence locomotion segments faster than this (any joint, m/s) are drawn again (the corpus
// validity limit is 15 m/s)
constexpr double kMaxSegmentJointSpeed_mps = 14.5;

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
      return gait_verbs(p.gait, speed_class(p)) +
             " {forward|ahead|straight ahead|in a straight line}" + speed_words(p);
    case LocomotionKind::kCurved:
      return gait_verbs(p.gait, speed_class(p)) + " {in a {curve|circle|arc} to the " + side +
             "|around " + spin + "|in a " + spin + " circle|along a curved path to the " + side +
             "}" + speed_words(p);
    case LocomotionKind::kBackward:
      return "{walks|steps|moves} {backwards|backward}" +
             std::string(speed_class(p) > 0 ? "{ quickly|}" : "{ slowly| carefully|}");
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
  nlohmann::json j = {
      {"speed_m_per_s", p.speed_mps > 0 ? p.speed_mps : locomotion_default_speed(p.kind, p.gait)},
      {"turn_radius_m", p.turn_radius_m},
      {"turn_left", p.turn_left},
      {"move_left", p.move_left},
      {"turn_rate_rad_per_s", p.turn_rate_rps},
      {"duration_s", p.duration_s},
      {"height_factor", p.height_factor},
      {"heading_rad", p.heading_rad}};
  // only when set, so plain locomotion keeps its JSON
  if (p.start_standing) j["start_standing"] = true;
  if (p.end_standing) j["end_standing"] = true;
  if (p.distance_m > 0) j["distance_m"] = p.distance_m;
  return j;
}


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
    // travelling actions (jump_forward, spin): the next one starts where this one ended
    placement = info.end_placement(character, params, placement);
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

GeneratedClip generate_sequence_clip(nn::Rng& rng, int captions) {
  const double hf = rng.uniform(float(kMinHeightFactor), float(kMaxHeightFactor));
  const Character character = character_make(hf);
  Placement placement;
  placement.p_W = Eigen::Vector2d(rng.uniform(-2.f, 2.f), rng.uniform(-2.f, 2.f));
  placement.heading_rad = rng.uniform(-3.14159265f, 3.14159265f);
  const int wanted = rng.uniform() < 0.6f ? 2 : 3;
  const int loco_at = static_cast<int>(rng.below(static_cast<uint64_t>(wanted)));  // at least one
  const int max_frames = static_cast<int>(kMaxClipSeconds * kActionFps) + 1;
  const auto& actions = single_actions();
  // locomotion kinds of a sequence: travel weighted towards walking
  static const LocomotionKind kKinds[] = {
      LocomotionKind::kStraight, LocomotionKind::kStraight, LocomotionKind::kStraight,
      LocomotionKind::kCurved,   LocomotionKind::kCurved,   LocomotionKind::kBackward,
      LocomotionKind::kSideways, LocomotionKind::kTurnInPlace};

  struct Segment {
    std::string verbs;     // caption template
    nlohmann::json entry;  // {"name", "params"}
  };
  std::vector<Pose> poses;
  std::vector<Segment> done;
  for (int attempt = 0; attempt < 30 && static_cast<int>(done.size()) < wanted; ++attempt) {
    const int i = static_cast<int>(done.size());
    const int left_frames = max_frames - static_cast<int>(poses.size());
    // frames kept for the segments after this one: 2.6 s for the locomotion, 1.5 s an action
    int reserved = 0;
    for (int j = i + 1; j < wanted; ++j) reserved += j == loco_at ? 78 : 45;
    // a locomotion segment where it was drawn, otherwise an action or (now and then) locomotion
    const bool loco = i == loco_at || (i != loco_at && rng.uniform() < 0.25f);
    std::vector<Pose> next;
    Segment seg;
    if (loco) {
      const LocomotionKind kind = kKinds[rng.below(std::size(kKinds))];
      const bool travels = kind == LocomotionKind::kStraight || kind == LocomotionKind::kCurved;
      const float r = rng.uniform();
      const Gait gait = !travels ? Gait::kWalk : r < 0.55f ? Gait::kWalk : r < 0.85f ? Gait::kJog
                                                                                    : Gait::kRun;
      LocomotionParams p = locomotion_sample_params(kind, gait, rng);
      p.height_factor = hf;
      p.start_xy = placement.p_W;
      p.heading_rad = placement.heading_rad;
      p.start_standing = p.end_standing = true;
      p.duration_s = rng.uniform(2.5f, 5.0f);
      const double room_s = (left_frames - 1 - reserved) / kActionFps;
      if (room_s < 2.5) continue;
      p.duration_s = std::min(p.duration_s, room_s);
      LocomotionResult result;
      try {
        result = locomotion_generate(p, rng);
      } catch (const Error&) {
        continue;  // too short to start and stop at this gait: draw again
      }
      // a short fast run from standing to standing swings its feet fastest: draw again when a
      // joint would pass the corpus limit of 15 m/s between two frames
      if (max_joint_speed_mps(result.motion) > kMaxSegmentJointSpeed_mps) continue;
      next = std::move(result.poses);
      seg.verbs = locomotion_caption_template(p);
      seg.entry = {{"name", locomotion_action_name(p)}, {"params", locomotion_params_json(p)}};
      placement = result.end_placement;
    } else {
      const ActionInfo& info = actions[rng.below(actions.size())];
      const ActionParams params = info.sample_params(rng);
      next = info.generate(character, params, placement, rng);
      const size_t joined = poses.empty() ? next.size() : poses.size() + next.size() - 1;
      if (joined + reserved > static_cast<size_t>(max_frames)) continue;
      seg.verbs = action_caption(params);
      seg.entry = {{"name", params.action}, {"params", params_json(params)}};
      placement = info.end_placement(character, params, placement);
    }
    poses.insert(poses.end(), next.begin() + (poses.empty() ? 0 : 1), next.end());
    done.push_back(std::move(seg));
  }
  while (poses.size() < kMinClipSeconds * kActionFps + 1) poses.push_back(poses.back());

  GeneratedClip clip;
  clip.scene.people.push_back(motion_from_poses(character, poses, kActionFps));
  clip.scene.source = {{"kind", "umf-corpus"}, {"generator", "sequence"}};
  clip.scene.texts = distinct_captions(captions, [&] {
    std::vector<std::string> phrases;
    for (const Segment& seg : done) phrases.push_back(expand_template(seg.verbs, rng));
    return sentence(singular_subject(rng), join_sequence(phrases, rng));
  });
  nlohmann::json person = nlohmann::json::array();
  for (const Segment& seg : done) person.push_back(seg.entry);
  clip.actions = nlohmann::json::array({person});
  return clip;
}

}  // namespace umf::corpus
