// Group activities of three to six people (see groups.h): formations of locomotion paths that
// never cross, standing groups doing an action each with their own timing, and a ring dance
// built frame by frame on the shared pose controls, with hands held by arm IK.
#include "umf/generator/corpus/groups.h"

#include <algorithm>
#include <cmath>

#include "pose_control.h"
#include "umf/generator/corpus/captions.h"
#include "umf/motion/error.h"
#include "umf/motion/metrics.h"

namespace umf::corpus {

namespace {

using namespace ctl;
using Eigen::Vector2d;

constexpr double kFps = kActionFps;  // every clip: 30 frames per second
constexpr int64_t kMaxClipFrames = static_cast<int64_t>(kMaxClipSeconds * kFps) + 1;
constexpr int64_t kMinClipFrames = static_cast<int64_t>(kMinClipSeconds * kFps) + 1;

Vector2d dir2(double heading) { return {std::cos(heading), std::sin(heading)}; }
Vector2d left2(double heading) { return {-std::sin(heading), std::cos(heading)}; }

double draw_height_factor(nn::Rng& rng) { return uni(rng, kMinHeightFactor, kMaxHeightFactor); }

nlohmann::json xy_json(const Vector2d& p) { return nlohmann::json::array({p.x(), p.y()}); }

// ---- captions ---------------------------------------------------------------------------------

// The verb phrases of one variant of an activity: for a plural subject ("four people walk") and
// for a singular one ("a group of four walks").
struct VerbPhrases {
  std::string plural, singular;
};

// Every variant of every activity, by index (the generators pick theirs; the tests expand all).
std::vector<VerbPhrases> activity_phrases(const std::string& name) {
  if (name == "walk_in_line")
    return {
        // 0: a column
        {"{{walk|stroll|march} {in a line|in single file|in a column|one behind the "
         "other|one after another}{ forward| ahead|}|{walk|move} forward in a line, one behind "
         "the other|follow each other in a line}",
         "{{walks|strolls|marches} {in a line|in single file|in a column|one behind the "
         "other|one after another}{ forward| ahead|}|{walks|moves} forward in a line, one behind "
         "the other}"},
        // 1: a row
        {"{walk|stroll|march} {side by side|next to each other|in a row|shoulder to shoulder|in "
         "a line side by side}{ forward| ahead|}",
         "{walks|strolls|marches} {side by side|in a row|in a line side by side}{ forward| "
         "ahead|}"}};
  if (name == "ring_dance")
    return {
        // 0: swaying in place
        {"{{dance|sway} in a {circle|ring} holding hands|hold hands and {dance|sway} in a "
         "{circle|ring}|stand in a {circle|ring} holding hands and sway{ together| from side to "
         "side|}|join hands in a {circle|ring} and dance{ together|}}",
         "{{dances|sways} in a {circle|ring} holding hands|holds hands and {dances|sways} in a "
         "{circle|ring}|stands in a {circle|ring} holding hands and sways{ together| from side "
         "to side|}}"},
        // 1: side-stepping around, counterclockwise seen from above: to everyone's right
        {"{{dance|step|move} around in a {circle|ring} holding hands|hold hands and {step|move} "
         "{to the right|sideways to the right|sideways} around the {circle|ring}|hold hands and "
         "dance in a {circle|ring}, stepping to the right}",
         "{{dances|steps|moves} around in a {circle|ring} holding hands|holds hands and "
         "{steps|moves} {to the right|sideways to the right|sideways} around the {circle|ring}}"},
        // 2: clockwise: to everyone's left
        {"{{dance|step|move} around in a {circle|ring} holding hands|hold hands and {step|move} "
         "{to the left|sideways to the left|sideways} around the {circle|ring}|hold hands and "
         "dance in a {circle|ring}, stepping to the left}",
         "{{dances|steps|moves} around in a {circle|ring} holding hands|holds hands and "
         "{steps|moves} {to the left|sideways to the left|sideways} around the {circle|ring}}"}};
  if (name == "group_wave")
    return {
        // 0: together
        {"{wave{ hello| goodbye|}{ together| at the same time|}|stand together and wave|all "
         "wave{ hello|}|stand in a group and wave{ their hands|}}",
         "{waves{ hello| goodbye|}{ together| at the same time|}|stands together and "
         "waves|stands in a group and waves}"},
        // 1: one after another
        {"{wave {one after another|one by one|in turn}|take turns waving{ hello|}|stand "
         "together and wave one after another}",
         "{waves {one after another|one by one|in turn}|takes turns waving{ hello|}}"}};
  if (name == "gather")
    return {{"{{gather|come together|meet} in the {middle|center}|walk {towards|toward|to} the "
             "{middle|center}{ from different directions|}|walk towards each other and "
             "{gather|meet} in the middle|come together from different directions}",
             "{{gathers|comes together|meets} in the {middle|center}|walks {towards|toward|to} "
             "the {middle|center}{ from different directions|}}"}};
  if (name == "scatter")
    return {// 0: walking on, 1: stopping farther apart (the same words fit both)
            {"{scatter{ in different directions| in all directions|}|walk away from each "
             "other{ in different directions|}|spread out{ in different directions| in all "
             "directions|}|walk {outward|away} in different directions|split up and walk away}",
             "{spreads out{ in different directions| in all directions|}|splits up and "
             "walks away{ in different directions|}|breaks up and walks off in different "
             "directions}"},
            {"{{scatter|spread out|walk away from each other} {in different directions|in all "
             "directions} and {stop|then stop|come to a stop}|walk {outward|away} in different "
             "directions and stop}",
             "{spreads out|splits up} {in different directions|in all directions} and "
             "{stops|then stops|comes to a stop}"}};
  if (name == "follow_the_leader")
    return {
        // 0: counterclockwise (turning left)
        {"{follow the leader{ around| around in a circle| in a circle|}|walk in a circle "
         "{one behind the other|in a line|following the leader}|walk {counterclockwise|to the "
         "left} in a circle{ one behind the other| following the leader|}}",
         "{follows the leader{ around| around in a circle| in a circle|}|walks in a circle "
         "{one behind the other|in a line|following the leader}}"},
        // 1: clockwise (turning right)
        {"{follow the leader{ around| around in a circle| in a circle|}|walk in a circle "
         "{one behind the other|in a line|following the leader}|walk {clockwise|to the right} "
         "in a circle{ one behind the other| following the leader|}}",
         "{follows the leader{ around| around in a circle| in a circle|}|walks in a circle "
         "{one behind the other|in a line|following the leader}}"}};
  if (name == "line_up")
    return {{"{line up{ side by side| in a row|}|walk forward and line up{ side by side| in a "
             "row|}|form a line side by side|walk into a row{ side by side|}|walk up and stand in "
             "a line{ side by side|}}",
             "{lines up{ side by side| in a row|}|walks forward and lines up{ side by side| in a "
             "row|}|forms a line side by side}"}};
  if (name == "group_clap")
    return {{"{clap{ their hands| together| along|}|stand together and clap{ their "
             "hands|}|applaud{ together|}|stand in a group and clap}",
             "{claps{ their hands| together| along|}|stands together and claps|applauds}"}};
  fail("groups", "unknown group activity '" + name + "'");
}

// "a group of five" takes a singular verb; "a group of five people", "five friends" a plural one
bool singular_subject_form(const std::string& subject) {
  return subject.rfind("a group of ", 0) == 0 && subject.find(" people") == std::string::npos;
}

std::vector<std::string> group_captions(nn::Rng& rng, int n, const VerbPhrases& phrases,
                                        int count) {
  return distinct_captions(count, [&] {
    const std::string subject = group_subject(n, rng);
    return sentence(subject, expand_template(
                                 singular_subject_form(subject) ? phrases.singular : phrases.plural,
                                 rng));
  });
}

// ---- locomotion formations --------------------------------------------------------------------

nlohmann::json locomotion_entry(const LocomotionParams& p, const std::string& role,
                                const nlohmann::json& extra) {
  nlohmann::json params = locomotion_params_json(p);
  params["start_xy"] = xy_json(p.start_xy);
  params["gait"] = p.gait == Gait::kWalk ? "walk" : p.gait == Gait::kJog ? "jog" : "run";
  for (const auto& [key, value] : extra.items()) params[key] = value;
  return nlohmann::json::array(
      {{{"name", locomotion_action_name(p)}, {"role", role}, {"params", params}}});
}

// Walking speeds, m/s per unit of height factor: jerk grows with the step frequency, so the
// speed follows the leg length (mean jitter stays under 150 m/s^3 for every height factor)
constexpr double kWalkSpeedMin = 0.8, kWalkSpeedMax = 1.2;

// a walking speed for a person of height factor hf
double walk_speed(nn::Rng& rng, double hf) { return hf * uni(rng, kWalkSpeedMin, kWalkSpeedMax); }

// a straight walk of duration_s from start_xy along heading_rad at speed_mps
LocomotionParams straight_walk(double hf, const Vector2d& start_xy, double heading_rad,
                               double speed_mps, double duration_s) {
  LocomotionParams p;
  p.kind = LocomotionKind::kStraight;
  p.gait = Gait::kWalk;
  p.speed_mps = speed_mps;
  p.duration_s = duration_s;
  p.fps = kFps;
  p.height_factor = hf;
  p.heading_rad = heading_rad;
  p.start_xy = start_xy;
  return p;
}

// locomotion_generate, with the gait style drawn again (up to 3 more times) while the toes skate
// (GMD skating ratio > 0.04): the smallest characters (height factor below about 0.88) skate
// with some styles
LocomotionResult walk_generate(const LocomotionParams& p, nn::Rng& rng) {
  LocomotionResult result = locomotion_generate(p, rng);
  for (int retry = 0; retry < 3 && motion_metrics(result.motion).skating_ratio > 0.04; ++retry)
    result = locomotion_generate(p, rng);
  return result;
}

void add_locomotion(GeneratedClip& clip, nn::Rng& rng, const LocomotionParams& p,
                    const std::string& role, const nlohmann::json& extra) {
  clip.scene.people.push_back(walk_generate(p, rng).motion);
  clip.actions.push_back(locomotion_entry(p, role, extra));
}

// a whole number of frames: duration (frames - 1) / fps
double frame_duration(double seconds) {
  return static_cast<double>(std::llround(seconds * kFps)) / kFps;
}

// walk together in a column (one behind another) or a row (side by side)
GeneratedClip walk_in_line(nn::Rng& rng, int n, int variant) {
  const bool column = variant == 0;
  const double heading = uni(rng, -kPi, kPi);
  std::vector<double> hf(n);
  for (double& h : hf) h = draw_height_factor(rng);
  // one speed for all: what suits the shortest legs
  const double speed = walk_speed(rng, *std::min_element(hf.begin(), hf.end()));
  const double duration = frame_duration(uni(rng, 3.0, 8.0));
  const double spacing = column ? uni(rng, 1.5, 2.0) : uni(rng, 0.95, 1.25);
  const Vector2d front(uni(rng, -2.0, 2.0), uni(rng, -2.0, 2.0));
  GeneratedClip clip;
  for (int k = 0; k < n; ++k) {
    // column: person k is k spacings behind the first, a little off the line; row: k spacings
    // to the right of the leftmost, a little ahead or behind
    const double along = column ? -k * spacing : uni(rng, -0.15, 0.15);
    const double across =
        column ? uni(rng, -0.1, 0.1) : ((n - 1) / 2.0 - k) * spacing;
    const Vector2d start = front + along * dir2(heading) + across * left2(heading);
    const LocomotionParams p = straight_walk(hf[k], start, heading, speed, duration);
    const std::string role = column ? (k == 0 ? "leader" : "follower") : "member";
    add_locomotion(clip, rng, p, role,
                   {{"formation", column ? "column" : "row"}, {"spacing_m", spacing},
                    {"position", k}});
  }
  return clip;
}

// angles around a circle, evenly spaced with a random jitter; returns the smallest gap
std::vector<double> circle_angles(nn::Rng& rng, int n, double jitter, double& min_gap) {
  const double base = uni(rng, -kPi, kPi), step = 2.0 * kPi / n;
  std::vector<double> angles(n);
  for (int k = 0; k < n; ++k) angles[k] = base + k * step + jitter * step * uni(rng, -0.5, 0.5);
  min_gap = 2.0 * kPi;
  for (int k = 0; k < n; ++k)
    min_gap = std::min(min_gap, angles[(k + 1) % n] - angles[k] + (k + 1 == n ? 2.0 * kPi : 0.0));
  return angles;
}

// the radius at which neighbours `angle_gap` apart are `chord_m` apart
double radius_for_chord(double chord_m, double angle_gap) {
  return chord_m / (2.0 * std::sin(0.5 * angle_gap));
}

// One walker of a formation that starts and/or stops standing: the walk and when it starts.
struct Walker {
  LocomotionParams params;
  LocomotionResult result;
  int64_t delay = 0;  // standing frames before the walk starts (needs start_standing)
  std::string role;
  nlohmann::json extra;
};

// Walks `distance_m` (> 0) or for `duration_s` from standing and/or to standing.
Walker walker_make(nn::Rng& rng, LocomotionParams p, int64_t delay, const std::string& role,
                   nlohmann::json extra) {
  Walker w;
  w.params = p;
  w.result = walk_generate(p, rng);
  w.delay = delay;
  w.role = role;
  w.extra = std::move(extra);
  return w;
}

// Everyone on one clock: standing before a delayed start, standing after an early stop, all to
// the frame count of the longest (at least 2 s). A walker only waits standing (start_standing)
// and only holds its last pose when it ended standing (end_standing).
void add_walkers(GeneratedClip& clip, std::vector<Walker>& walkers) {
  int64_t frames = kMinClipFrames;
  for (const Walker& w : walkers)
    frames = std::max<int64_t>(frames, w.delay + static_cast<int64_t>(w.result.poses.size()));
  for (Walker& w : walkers) {
    const std::vector<Pose>& walk = w.result.poses;
    std::vector<Pose> poses(static_cast<size_t>(w.delay), walk.front());
    poses.insert(poses.end(), walk.begin(), walk.end());
    poses.resize(static_cast<size_t>(frames), walk.back());
    nlohmann::json extra = w.extra;
    extra["delay_s"] = static_cast<double>(w.delay) / kFps;
    extra["start_standing"] = w.params.start_standing;
    extra["end_standing"] = w.params.end_standing;
    if (w.params.distance_m > 0) extra["distance_m"] = w.params.distance_m;
    extra["walk_duration_s"] = w.result.duration_s;
    LocomotionParams shown = w.params;
    shown.speed_mps = w.result.speed_mps;
    shown.duration_s = w.result.duration_s;
    clip.scene.people.push_back(motion_from_poses(w.result.character, poses, kFps));
    clip.actions.push_back(locomotion_entry(shown, w.role, extra));
  }
}

// A straight walk of distance_m from standing to standing, `delay` frames late, that ends by
// 10 s: the distance shrinks until it fits, the start moving up (keep_end) or the end back.
Walker stop_and_go(nn::Rng& rng, LocomotionParams p, int64_t delay, bool keep_end,
                   const std::string& role, nlohmann::json extra) {
  p.start_standing = p.end_standing = true;
  for (;;) {
    Walker w = walker_make(rng, p, delay, role, extra);
    if (delay + static_cast<int64_t>(w.result.poses.size()) <= kMaxClipFrames ||
        p.distance_m < 0.5)
      return w;
    if (keep_end) {
      p.start_xy += 0.15 * p.distance_m * dir2(p.heading_rad);
      if (extra.contains("start_radius_m"))
        extra["start_radius_m"] = extra["start_radius_m"].get<double>() - 0.15 * p.distance_m;
    }
    p.distance_m *= 0.85;
  }
}

// spread out on a wide circle, everyone starts walking towards the centre (a little apart in
// time) and stops on a small circle (neighbours >= 0.95 m apart), facing the middle
GeneratedClip gather(nn::Rng& rng, int n) {
  double min_gap = 0.0;
  const std::vector<double> angles = circle_angles(rng, n, 0.4, min_gap);
  const Vector2d centre(uni(rng, -2.0, 2.0), uni(rng, -2.0, 2.0));
  const double end_spacing = uni(rng, 0.95, 1.25);
  const double end_radius = std::max(0.8, radius_for_chord(end_spacing, min_gap));
  const double walk_s = uni(rng, 2.5, 6.0);  // about how long the walk lasts at full speed
  std::vector<Walker> walkers;
  for (int k = 0; k < n; ++k) {
    const double hf = draw_height_factor(rng), speed = walk_speed(rng, hf);
    const double r_end = end_radius + uni(rng, 0.0, 0.3);
    const double r_start = r_end + speed * walk_s * uni(rng, 0.8, 1.2);
    LocomotionParams p =
        straight_walk(hf, centre + r_start * dir2(angles[k]), angles[k] + kPi, speed, 4.0);
    p.distance_m = r_start - r_end;
    const int64_t delay = std::llround(uni(rng, 0.0, 0.6) * kFps);
    walkers.push_back(stop_and_go(rng, p, delay, true, "member",
                                  {{"centre_xy", xy_json(centre)}, {"start_radius_m", r_start},
                                   {"end_radius_m", r_end}, {"end_spacing_m", end_spacing}}));
  }
  GeneratedClip clip;
  add_walkers(clip, walkers);
  return clip;
}

// standing close together on a small circle (neighbours >= 1 m apart), everyone sets off
// outward, each in their own direction (a little apart in time); variant 1 stops after a while
GeneratedClip scatter(nn::Rng& rng, int n, bool stop) {
  double min_gap = 0.0;
  const std::vector<double> angles = circle_angles(rng, n, 0.4, min_gap);
  const Vector2d centre(uni(rng, -2.0, 2.0), uni(rng, -2.0, 2.0));
  const double start_spacing = uni(rng, 1.0, 1.25);
  const double start_radius = std::max(0.7, radius_for_chord(start_spacing, min_gap));
  const double total_s = frame_duration(uni(rng, 3.5, 7.0));  // without stopping: the clip
  const double walk_s = uni(rng, 2.5, 5.5);                   // stopping: about the walk
  std::vector<Walker> walkers;
  for (int k = 0; k < n; ++k) {
    const double hf = draw_height_factor(rng), speed = walk_speed(rng, hf);
    const double r_start = start_radius + uni(rng, 0.0, 0.2);
    const int64_t delay = std::llround(uni(rng, 0.0, 0.6) * kFps);
    LocomotionParams p = straight_walk(hf, centre + r_start * dir2(angles[k]), angles[k], speed,
                                       total_s - static_cast<double>(delay) / kFps);
    const nlohmann::json extra = {{"centre_xy", xy_json(centre)}, {"start_radius_m", r_start},
                                  {"start_spacing_m", start_spacing}};
    if (stop) {
      p.distance_m = speed * walk_s * uni(rng, 0.8, 1.2);
      walkers.push_back(stop_and_go(rng, p, delay, false, "member", extra));
    } else {
      p.start_standing = true;
      walkers.push_back(walker_make(rng, p, delay, "member", extra));
    }
  }
  GeneratedClip clip;
  add_walkers(clip, walkers);
  return clip;
}

// a column on one circle: same centre, radius and speed, each started `gap` further behind on
// the arc
GeneratedClip follow_the_leader(nn::Rng& rng, int n, int variant) {
  const bool turn_left = variant == 0;
  const double sign = turn_left ? 1.0 : -1.0;
  const double gap = uni(rng, 1.5, 2.0);  // arc length between neighbours, metres
  // the leader never catches up with the last one: circumference >= 1.3 n gaps
  const double radius = std::max(uni(rng, 2.5, 4.5), 1.3 * n * gap / (2.0 * kPi));
  std::vector<double> hf(n);
  for (double& h : hf) h = draw_height_factor(rng);
  const double speed = walk_speed(rng, *std::min_element(hf.begin(), hf.end()));
  const double duration = frame_duration(uni(rng, 4.0, 9.0));
  const Vector2d centre(uni(rng, -1.5, 1.5), uni(rng, -1.5, 1.5));
  const double leader_heading = uni(rng, -kPi, kPi);
  GeneratedClip clip;
  for (int k = 0; k < n; ++k) {
    // on a curved path the pelvis is at centre - sign r left(heading)
    const double heading = leader_heading - sign * k * gap / radius;
    LocomotionParams p =
        straight_walk(hf[k], centre - sign * radius * left2(heading), heading, speed, duration);
    p.kind = LocomotionKind::kCurved;
    p.turn_radius_m = radius;
    p.turn_left = turn_left;
    add_locomotion(clip, rng, p, k == 0 ? "leader" : "follower",
                   {{"centre_xy", xy_json(centre)}, {"gap_m", gap}, {"position", k}});
  }
  return clip;
}

// from staggered distances behind a line, everyone walks straight into their slot (starting a
// little apart in time) and stops there: a line side by side, everyone facing the same way
GeneratedClip line_up(nn::Rng& rng, int n) {
  const double heading = uni(rng, -kPi, kPi);
  const double spacing = uni(rng, 0.95, 1.25);
  const Vector2d line_centre(uni(rng, -2.0, 2.0), uni(rng, -2.0, 2.0));
  std::vector<Walker> walkers;
  for (int k = 0; k < n; ++k) {
    const double hf = draw_height_factor(rng), speed = walk_speed(rng, hf);
    const double depth = uni(rng, 2.0, 7.5);  // start behind the line, metres
    const Vector2d slot = line_centre + ((n - 1) / 2.0 - k) * spacing * left2(heading);
    LocomotionParams p = straight_walk(hf, slot - depth * dir2(heading), heading, speed, 4.0);
    p.distance_m = depth;
    const int64_t delay = std::llround(uni(rng, 0.0, 1.0) * kFps);
    walkers.push_back(stop_and_go(rng, p, delay, true, "member",
                                  {{"slot_xy", xy_json(slot)}, {"spacing_m", spacing},
                                   {"slot", k}}));
  }
  GeneratedClip clip;
  add_walkers(clip, walkers);
  return clip;
}

// ---- standing groups --------------------------------------------------------------------------

// n placements in a loose group (pelvis points >= min_distance_m apart) facing about one way
std::vector<Placement> loose_group(nn::Rng& rng, int n, double min_distance_m, double facing) {
  const Vector2d centre(uni(rng, -2.0, 2.0), uni(rng, -2.0, 2.0));
  double disc = 0.75 * min_distance_m * std::sqrt(static_cast<double>(n));
  std::vector<Placement> out;
  while (static_cast<int>(out.size()) < n) {
    bool placed = false;
    for (int attempt = 0; attempt < 100 && !placed; ++attempt) {
      const double r = disc * std::sqrt(uni(rng, 0.0, 1.0)), a = uni(rng, -kPi, kPi);
      Placement pl;
      pl.p_W = centre + r * dir2(a);
      pl.heading_rad = facing + uni(rng, -0.35, 0.35);
      placed = std::all_of(out.begin(), out.end(), [&](const Placement& o) {
        return (o.p_W - pl.p_W).norm() >= min_distance_m;
      });
      if (placed) out.push_back(pl);
    }
    if (!placed) disc *= 1.15;  // crowded: widen the group
  }
  return out;
}

// a loose group standing, everyone doing `action` (own parameters: hand, repetitions, tempo),
// starting together (delays up to 0.4 s) or one after another in order across the group
GeneratedClip standing_group(nn::Rng& rng, int n, const std::string& action, double min_distance_m,
                             bool in_turn) {
  const double facing = uni(rng, -kPi, kPi);
  std::vector<Placement> places = loose_group(rng, n, min_distance_m, facing);
  // one after another from the group's left to its right
  std::sort(places.begin(), places.end(), [&](const Placement& a, const Placement& b) {
    return a.p_W.dot(left2(facing)) > b.p_W.dot(left2(facing));
  });
  const ActionInfo& info = single_action(action);
  std::vector<Character> characters;
  std::vector<ActionParams> params;
  std::vector<std::vector<Pose>> poses;
  size_t longest = 0;
  for (int k = 0; k < n; ++k) {
    characters.push_back(character_make(draw_height_factor(rng)));
    params.push_back(info.sample_params(rng));
    poses.push_back(info.generate(characters[k], params[k], places[k], rng));
    longest = std::max(longest, poses[k].size());
  }
  // delays in frames, so that everyone ends by 10 s
  const int64_t room = std::max<int64_t>(0, kMaxClipFrames - static_cast<int64_t>(longest));
  std::vector<int64_t> delay(n, 0);
  int64_t gap = 0;
  if (in_turn) gap = std::min<int64_t>(std::llround(uni(rng, 0.5, 1.0) * kFps), room / (n - 1));
  for (int k = 0; k < n; ++k)
    delay[k] = in_turn ? k * gap : std::min<int64_t>(room, std::llround(uni(rng, 0.0, 0.4) * kFps));
  int64_t frames = kMinClipFrames;
  for (int k = 0; k < n; ++k)
    frames = std::max(frames, delay[k] + static_cast<int64_t>(poses[k].size()));
  frames = std::min<int64_t>(frames + std::llround(uni(rng, 0.0, 0.5) * kFps), kMaxClipFrames);

  GeneratedClip clip;
  for (int k = 0; k < n; ++k) {
    // stand still before the action starts and after it ends (actions start and end standing)
    std::vector<Pose> timed(static_cast<size_t>(delay[k]), poses[k].front());
    timed.insert(timed.end(), poses[k].begin(), poses[k].end());
    timed.resize(static_cast<size_t>(frames), poses[k].back());
    clip.scene.people.push_back(motion_from_poses(characters[k], timed, kFps));
    nlohmann::json p = params_json(params[k]);
    p["delay_s"] = static_cast<double>(delay[k]) / kFps;
    p["placement_xy"] = xy_json(places[k].p_W);
    p["heading_rad"] = places[k].heading_rad;
    p["min_distance_m"] = min_distance_m;
    p["in_turn"] = in_turn;
    clip.actions.push_back(nlohmann::json::array(
        {{{"name", action}, {"role", in_turn ? "turn " + std::to_string(k + 1) : "member"},
          {"params", p}}}));
  }
  return clip;
}

// ---- ring dance -------------------------------------------------------------------------------

// One dancer of the ring: character, pose controls, angle on the ring.
struct Dancer {
  Character ch;
  Ctx ctx;
  double theta = 0.0;       // angle of the placement around the centre at ring rotation 0
  double drop_right = 0.0;  // extra drop of the hands held with the right-hand neighbour, metres
};

struct Ring {
  Vector2d centre = Vector2d::Zero();
  double radius = 1.0;
  double hand_drop = 0.3;   // hands below the mean shoulder height of the pair, metres
  double hand_in = 0.08;    // hands ahead of the shoulder line, towards the centre, metres
  double wrist_gap = 0.08;  // between the two held wrists, metres
};

// the placement of dancer d with the ring turned by psi (counterclockwise)
Placement ring_placement(const Ring& ring, const Dancer& d, double psi) {
  Placement pl;
  pl.p_W = ring.centre + ring.radius * dir2(d.theta + psi);
  pl.heading_rad = d.theta + psi + kPi;  // facing the centre
  return pl;
}

Vector3d to_W(const Placement& pl, const Vector3d& p_H) {
  return Vector3d(pl.p_W.x(), pl.p_W.y(), 0.0) + heading_rotation(pl.heading_rad) * p_H;
}
Vector3d to_H(const Placement& pl, const Vector3d& p_W) {
  return heading_rotation(pl.heading_rad).transpose() * (p_W - Vector3d(pl.p_W.x(), pl.p_W.y(), 0.0));
}

// The held wrists between dancer a's right hand and dancer b's left hand (b is a's right-hand
// neighbour), W, with the ring turned by psi and the hands moved by (in, up) from their rest
// spot. [0] = a's right wrist, [1] = b's left wrist.
std::array<Vector3d, 2> held_wrists(const Ring& ring, const Dancer& a, const Dancer& b, double psi,
                                    double hands_in, double hands_up) {
  const Placement pa = ring_placement(ring, a, psi), pb = ring_placement(ring, b, psi);
  const Vector3d sa = to_W(pa, a.ctx.shoulder_H[1]), sb = to_W(pb, b.ctx.shoulder_H[0]);
  Vector3d m = 0.5 * (sa + sb);
  const Vector2d inward = (ring.centre - m.head<2>()).normalized();
  m.head<2>() += (ring.hand_in + hands_in) * inward;
  m.z() += hands_up - ring.hand_drop - a.drop_right;
  Vector3d across = sb - sa;
  across.z() = 0.0;
  across.normalize();
  return {m - 0.5 * ring.wrist_gap * across, m + 0.5 * ring.wrist_gap * across};
}

// the longer shoulder-to-wrist distance of a held pair at rest, as a fraction of the arm
double pair_reach(const Ring& ring, const Dancer& a, const Dancer& b) {
  const auto w = held_wrists(ring, a, b, 0.0, 0.0, 0.0);
  const Vector3d sa = to_W(ring_placement(ring, a, 0.0), a.ctx.shoulder_H[1]);
  const Vector3d sb = to_W(ring_placement(ring, b, 0.0), b.ctx.shoulder_H[0]);
  return std::max((w[0] - sa).norm() / (a.ch.upper_arm_m[1] + a.ch.forearm_m[1]),
                  (w[1] - sb).norm() / (b.ch.upper_arm_m[0] + b.ch.forearm_m[0]));
}

// the largest pair_reach over the ring
double ring_reach(const Ring& ring, const std::vector<Dancer>& dancers) {
  const int n = static_cast<int>(dancers.size());
  double worst = 0.0;
  for (int k = 0; k < n; ++k)
    worst = std::max(worst, pair_reach(ring, dancers[k], dancers[(k + 1) % n]));
  return worst;
}

// The swing of a stepping foot: toe from `from` to `to` (W, flat heights) with clearance, u in
// [0, 1]; it rises before it moves and is over its spot before it comes down.
Vector3d swing_toe(const Vector3d& from, const Vector3d& to, double clearance_m, double u) {
  const double w = s5((u - 0.15) / 0.7);
  const double rise = s5(u / 0.3) * s5((1.0 - u) / 0.3);
  Vector3d p = from + w * (to - from);
  p.z() += clearance_m * rise;
  return p;
}

// a ring facing the centre, hands held with both neighbours; mode 0 sways and bobs in place,
// modes 1 (counterclockwise) and 2 (clockwise) side-step around the ring
GeneratedClip ring_dance(nn::Rng& rng, int n, int mode) {
  const bool stepping = mode != 0;
  const double direction = mode == 2 ? -1.0 : 1.0;  // ring rotation sense
  const double tempo = uni(rng, 0.8, 1.2);
  const double amplitude = uni(rng, 0.6, 1.0);
  std::vector<Dancer> dancers(n);
  const double theta0 = uni(rng, -kPi, kPi);
  for (int k = 0; k < n; ++k) {
    // ordered counterclockwise: dancer k's right-hand neighbour is k + 1
    dancers[k].ch = character_make(draw_height_factor(rng));
    dancers[k].theta = theta0 + 2.0 * kPi * k / n;
  }
  for (Dancer& d : dancers) {
    ActionParams p;
    p.action = "dance_sway";
    d.ctx = ctx_make(d.ch, p, 0.0, uni(rng, -1.0, 1.0));
  }
  Ring ring;
  ring.centre = Vector2d(uni(rng, -2.0, 2.0), uni(rng, -2.0, 2.0));
  ring.hand_drop = uni(rng, 0.22, 0.32);
  ring.hand_in = uni(rng, 0.03, 0.08);
  // the radius at which the farthest reach is `reach` of an arm (bisection; reach grows with R)
  const double reach = uni(rng, 0.9, 0.95);
  double lo = 0.3, hi = 3.0;
  for (int i = 0; i < 50; ++i) {
    ring.radius = 0.5 * (lo + hi);
    (ring_reach(ring, dancers) > reach ? hi : lo) = ring.radius;
  }
  ring.radius = lo;
  // neighbours' pelvises at least min_chord apart (side steps need room for the feet); a wider
  // ring holds hands higher, at the same reach
  const double min_chord = stepping ? 0.95 : 0.8;
  const double min_radius = radius_for_chord(min_chord, 2.0 * kPi / n);
  if (ring.radius < min_radius) {
    ring.radius = min_radius;
    double drop_lo = 0.05, drop_hi = ring.hand_drop;
    for (int i = 0; i < 50; ++i) {
      ring.hand_drop = 0.5 * (drop_lo + drop_hi);
      (ring_reach(ring, dancers) > reach ? drop_hi : drop_lo) = ring.hand_drop;
    }
    ring.hand_drop = drop_lo;
  }
  // pairs of long arms hold their hands lower, so that every arm reaches about as far
  for (int k = 0; k < n; ++k) {
    Dancer& a = dancers[k];
    const Dancer& b = dancers[(k + 1) % n];
    double extra_lo = 0.0, extra_hi = 0.15;
    for (int i = 0; i < 40; ++i) {
      a.drop_right = 0.5 * (extra_lo + extra_hi);
      (pair_reach(ring, a, b) > reach ? extra_hi : extra_lo) = a.drop_right;
    }
    a.drop_right = extra_lo;
  }

  // timing: sway cycles, or side-step cycles (lead foot, then the trailing foot closes)
  const double period = (stepping ? 1.1 : 1.3) / tempo;
  const double blend = 0.6;
  const int max_cycles = static_cast<int>((kMaxClipSeconds - 2.0 * blend) / period);
  const int cycles = std::min(max_cycles, stepping ? uni_int(rng, 3, 7) : uni_int(rng, 3, 6));
  const double duration = frame_duration(2.0 * blend + cycles * period);
  const double step_m = stepping ? uni(rng, 0.2, 0.28) : 0.0;
  const double step_rad = direction * step_m / ring.radius;
  const double sway_rad = stepping ? 0.0 : 0.06 * amplitude / ring.radius;
  const int64_t frames = std::llround(duration * kFps) + 1;
  // the lead foot is on the side the ring turns to: counterclockwise = everyone's right
  const int lead = direction > 0 ? 1 : 0;

  GeneratedClip clip;
  for (int k = 0; k < n; ++k) {
    const Dancer& d = dancers[k];
    const Dancer& right = dancers[(k + 1) % n];
    const Dancer& left = dancers[(k + n - 1) % n];
    std::vector<Pose> poses;
    poses.reserve(frames);
    for (int64_t f = 0; f < frames; ++f) {
      const double t = static_cast<double>(f) / kFps;
      const double env = pulse(t, 0.0, blend, duration - 2.0 * blend, blend);
      const double u_all = std::clamp((t - blend) / period, 0.0, static_cast<double>(cycles));
      const int64_t cycle = std::min<int64_t>(static_cast<int64_t>(u_all), cycles - 1);
      const double u = u_all - static_cast<double>(cycle);  // phase within the cycle
      const double phase = 2.0 * kPi * (t - blend) / period;
      // ring rotation of the bodies: sway, or step by step
      double psi = env * sway_rad * std::sin(phase);
      double bob = 0.0, hands_up = 0.0, hands_in = 0.0;
      if (stepping) {
        psi = step_rad * (static_cast<double>(cycle) + s5((u - 0.1) / 0.8));
        bob = 0.022 * env + 0.012 * env * std::sin(kPi * u) * std::sin(kPi * u);
        hands_up = 0.04 * amplitude * env * std::sin(phase);
      } else {
        bob = 0.025 * amplitude * env * 0.5 * (1.0 - std::cos(2.0 * phase));
        hands_up = 0.06 * amplitude * env * std::sin(phase);
        hands_in = 0.04 * amplitude * env * std::sin(2.0 * phase);
      }
      const Placement pl = ring_placement(ring, d, psi);
      Ctl c;
      const double osc = stepping ? 0.0 : env * std::sin(phase);
      c.pelvis_H = Vector3d(0.0, 0.0, -bob);
      c.pelvis = deg(0.0, 2.5 * osc);
      c.spine = deg(3.0 * env, -4.0 * osc, 3.0 * osc);
      c.neck = deg(0.0, 3.0 * osc);
      // hands: both neighbours' bodies move the same way, so each pair's wrists stay together
      const auto with_right = held_wrists(ring, d, right, psi, hands_in, hands_up - bob);
      const auto with_left = held_wrists(ring, left, d, psi, hands_in, hands_up - bob);
      c.arm[0].ik_w = c.arm[1].ik_w = 1.0;
      c.arm[0].wrist_H = to_H(pl, with_left[1]);
      c.arm[1].wrist_H = to_H(pl, with_right[0]);
      c.arm[0].pole_H = c.arm[1].pole_H = Vector3d(-0.3, 0.25, -1.0);
      Pose pose = build_pose(d.ctx, pl, c);
      // feet: planted spots of the ring at whole steps (in place: step 0); a step swings a foot
      // to the next spot, the lead foot in the first half of the cycle, the other in the second
      for (int s = 0; s < 2; ++s) {
        const double start = s == lead ? 0.0 : 0.5;
        const double uf = std::clamp((u - start) / 0.45, 0.0, 1.0);
        const double from_psi = step_rad * static_cast<double>(cycle);
        const Placement from = ring_placement(ring, d, from_psi);
        const Placement to = ring_placement(ring, d, from_psi + step_rad);
        const Vector3d toe_from = to_W(from, d.ctx.toe_H[s]), toe_to = to_W(to, d.ctx.toe_H[s]);
        const Vector3d p_toe =
            stepping ? swing_toe(toe_from, toe_to, 0.05 * d.ch.height_factor, uf) : toe_from;
        const double yaw = from.heading_rad + (stepping ? s5(uf) * step_rad : 0.0);
        const Vector3d p_ankle = ankle_from_toe(d.ch, s, p_toe, yaw, d.ch.foot_flat_pitch_rad[s]);
        const Vector3d pole(std::cos(yaw), std::sin(yaw), 0.0);
        const Side side = s == 0 ? Side::kLeft : Side::kRight;
        pose_leg_ik(d.ch, pose, side, p_ankle, pole);
        pose_foot_ik(d.ch, pose, side, p_toe);
      }
      poses.push_back(pose);
    }
    clip.scene.people.push_back(motion_from_poses(d.ch, poses, kFps));
    nlohmann::json p = {{"mode", stepping ? "circle" : "sway"},
                        {"direction", stepping ? (direction > 0 ? "counterclockwise" : "clockwise")
                                               : "none"},
                        {"tempo", tempo},
                        {"amplitude", amplitude},
                        {"cycles", cycles},
                        {"cycle_s", period},
                        {"duration_s", duration},
                        {"step_m", step_m},
                        {"radius_m", ring.radius},
                        {"hand_drop_m", ring.hand_drop},
                        {"reach", reach},
                        {"centre_xy", xy_json(ring.centre)},
                        {"angle_rad", d.theta},
                        {"height_factor", d.ch.height_factor}};
    clip.actions.push_back(
        nlohmann::json::array({{{"name", "ring_dance"}, {"role", "member"}, {"params", p}}}));
  }
  return clip;
}

void check_people(int people) {
  if (people < kMinGroupPeople || people > kMaxGroupPeople)
    fail("groups", "a group activity needs 3 to 6 people, got " + std::to_string(people));
}

}  // namespace

const std::vector<std::string>& group_activities() {
  static const std::vector<std::string> names = {
      "walk_in_line", "ring_dance", "group_wave", "gather",
      "scatter",      "follow_the_leader", "line_up", "group_clap"};
  return names;
}

std::vector<std::string> group_caption_templates(const std::string& name, int people) {
  check_people(people);
  const std::string count(count_word(people));
  std::vector<std::string> out;
  for (const VerbPhrases& v : activity_phrases(name)) {
    out.push_back("{" + count + " people|" + count + " persons|" + count + " friends|a group of " +
                  count + " people|the " + count + " of them} " + v.plural + ".");
    out.push_back("a group of " + count + " " + v.singular + ".");
  }
  return out;
}

GeneratedClip generate_group_clip(nn::Rng& rng, int people, const std::string& name,
                                  int captions) {
  check_people(people);
  const std::vector<std::string>& names = group_activities();
  const std::string chosen = name.empty() ? names[rng.below(names.size())] : name;
  const std::vector<VerbPhrases> phrases = activity_phrases(chosen);  // throws when unknown
  int variant = 0;
  GeneratedClip clip;
  clip.actions = nlohmann::json::array();
  if (chosen == "walk_in_line") {
    variant = static_cast<int>(rng.below(2));
    clip = walk_in_line(rng, people, variant);
  } else if (chosen == "ring_dance") {
    variant = static_cast<int>(rng.below(3));
    clip = ring_dance(rng, people, variant);
  } else if (chosen == "group_wave") {
    variant = static_cast<int>(rng.below(2));
    clip = standing_group(rng, people, "wave", 1.3, variant == 1);
  } else if (chosen == "gather") {
    clip = gather(rng, people);
  } else if (chosen == "scatter") {
    variant = static_cast<int>(rng.below(2));
    clip = scatter(rng, people, variant == 1);
  } else if (chosen == "follow_the_leader") {
    variant = static_cast<int>(rng.below(2));
    clip = follow_the_leader(rng, people, variant);
  } else if (chosen == "line_up") {
    clip = line_up(rng, people);
  } else if (chosen == "group_clap") {
    clip = standing_group(rng, people, "clap", 1.1, false);
  }
  clip.scene.texts = group_captions(rng, people, phrases[variant], captions);
  clip.scene.source = {{"kind", "umf-corpus"}, {"generator", "group"}, {"activity", chosen}};
  if (chosen == "ring_dance") clip.scene.source["contact_parts"] = {"forearm"};
  return clip;
}

}  // namespace umf::corpus
