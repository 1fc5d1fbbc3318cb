// Two-person interactions of the procedural corpus (see interactions.h).
//
// Standing interactions are two Persons on the pose-control rig (pose_control.h). Each frame is
// built in two passes: the body (pelvis, spine, neck, legs and arm angles) of both persons first,
// whose joints give the shoulders and the trunk the arms aim at; then the arms by wrist IK, with
// targets computed in W (a shared meeting point, or the partner's body) and taken into each
// person's heading frame H. Feet stay planted except in deliberate steps (a toe lifted along a
// smooth arc and re-planted, the pelvis following the feet).
#include "umf/generator/corpus/interactions.h"

#include <algorithm>
#include <cmath>
#include <functional>

#include "pose_control.h"
#include "umf/generator/corpus/captions.h"
#include "umf/motion/error.h"

namespace umf::corpus {

namespace {

using namespace ctl;
using Eigen::Vector2d;
using Joints = std::array<Vector3d, kNumJoints>;  // joint positions of one frame, W, metres

// ---- shared helpers -----------------------------------------------------------------------

// Pads a pose sequence to `frames` by holding its last pose (actions end standing still).
void hold_to(std::vector<Pose>& poses, size_t frames) {
  while (poses.size() < frames) poses.push_back(poses.back());
}

nlohmann::json locomotion_action(const LocomotionParams& params, const std::string& role) {
  return nlohmann::json::array({{{"name", locomotion_action_name(params)},
                                 {"role", role},
                                 {"params", locomotion_params_json(params)}}});
}

nlohmann::json role_action(const std::string& name, const std::string& role,
                           const nlohmann::json& params) {
  return nlohmann::json::array({{{"name", name}, {"role", role}, {"params", params}}});
}

double height_sample(nn::Rng& rng) { return uni(rng, kMinHeightFactor, kMaxHeightFactor); }

const char* side_name(int s) { return s == 0 ? "left" : "right"; }

// Frames of a clip of at least `duration_s` (and at least kMinClipSeconds), 30 fps.
int64_t frame_count(double duration_s) {
  const double d = std::clamp(duration_s, kMinClipSeconds + 0.05, kMaxClipSeconds - 0.05);
  return static_cast<int64_t>(std::ceil(d * kActionFps)) + 1;
}

// One person of a standing interaction: the rig, its per-clip constants and its placement.
// Not copyable: the Ctx points at the Character.
struct Person {
  Character ch;
  Ctx c;
  Placement pl;
  Matrix3d R_WH = Matrix3d::Identity();
  Vector3d o_W = Vector3d::Zero();
  Joints stand_H;  // joints of the neutral standing pose in H

  Person(double height_factor, nn::Rng& rng) : ch(character_make(height_factor)) {
    c = ctx_make(ch, ActionParams{}, 0.0, uni(rng, -1.0, 1.0));
    stand_H = fk_frame(ch.skeleton, build_pose(c, Placement{}, Ctl{}));
  }
  Person(const Person&) = delete;
  Person& operator=(const Person&) = delete;

  void place(const Placement& placement) {
    pl = placement;
    R_WH = heading_rotation(pl.heading_rad);
    o_W = Vector3d(pl.p_W.x(), pl.p_W.y(), 0.0);
  }
  Vector3d to_H(const Vector3d& p_W) const { return R_WH.transpose() * (p_W - o_W); }
  Vector3d to_W(const Vector3d& p_H) const { return o_W + R_WH * p_H; }
  Vector3d dir_W(const Vector3d& d_H) const { return R_WH * d_H; }
  double hf() const { return ch.height_factor; }
  double arm_m(int s) const { return ch.upper_arm_m[s] + ch.forearm_m[s]; }
};

int shoulder_joint(int s) { return s == 0 ? kLeftShoulder : kRightShoulder; }

// The forward distance (H, metres) at which a wrist target at lateral y_H and height z_H is
// `frac` of the arm's length from the standing shoulder of side s (the shoulder's own x when the
// target is out of reach in that plane).
double reach_x(const Person& p, int s, double y_H, double z_H, double frac) {
  const Vector3d& sh = p.stand_H[shoulder_joint(s)];
  const double r = frac * p.arm_m(s);
  const double rest = r * r - (sh.y() - y_H) * (sh.y() - y_H) - (sh.z() - z_H) * (sh.z() - z_H);
  return sh.x() + std::sqrt(std::max(0.0, rest));
}

// A wrist target drawn in, smoothly, to at most 0.97 of the arm's length from the shoulder (so
// the arm straightens without a kink when the target runs away).
Vector3d soft_reach(const Vector3d& shoulder, const Vector3d& target, double arm_m) {
  const Vector3d d = target - shoulder;
  const double n = d.norm(), soft_start = 0.85 * arm_m, full = 0.97 * arm_m;
  if (n <= soft_start) return target;
  const double span = full - soft_start;
  return shoulder + d * ((soft_start + span * (1.0 - std::exp(-(n - soft_start) / span))) / n);
}

// Facing placements `distance` apart (b in front of a, looking back at a), shifted `lateral`
// to a's left.
void place_facing(Person& a, Person& b, double distance, double lateral, nn::Rng& rng) {
  Placement pa;
  pa.p_W = Vector2d(uni(rng, -2.0, 2.0), uni(rng, -2.0, 2.0));
  pa.heading_rad = uni(rng, -kPi, kPi);
  const Vector2d forward(std::cos(pa.heading_rad), std::sin(pa.heading_rad));
  const Vector2d left(-forward.y(), forward.x());
  Placement pb;
  pb.p_W = pa.p_W + distance * forward + lateral * left;
  pb.heading_rad = pa.heading_rad + kPi;
  a.place(pa);
  b.place(pb);
}

// A foot move: foot `s` swings from its offset `from` to `to` (H, metres, from its planted
// spot) over [t0, t0 + d]; the toe rises before it moves and is over its new spot before it
// comes down (as in lunge, a little earlier so the knee does not swing forward).
struct FootMove {
  int s = 0;
  double t0 = 0.0, d = 0.5;
  Vector2d from = Vector2d::Zero(), to = Vector2d::Zero();
};

// The toe offsets (H) of both feet at t from a list of moves, the pelvis weight shift towards
// the stance foot and how much a foot is in the air (0..1).
struct StepState {
  std::array<Vector3d, 2> lift_H{Vector3d::Zero(), Vector3d::Zero()};
  double shift_y = 0.0;  // lateral pelvis shift towards the stance foot, metres
  double air = 0.0;      // 0..1, a foot is off the ground
};

StepState steps_at(const std::vector<FootMove>& moves, double t, double lift_m, double shift_m) {
  StepState st;
  std::array<Vector2d, 2> xy{Vector2d::Zero(), Vector2d::Zero()};
  std::array<bool, 2> set{false, false};
  for (const FootMove& m : moves) {
    if (set[m.s] && t < m.t0) continue;  // an earlier move of this foot decides
    const double u = (t - m.t0) / m.d;
    if (u < 0.0 && set[m.s]) continue;
    const double forward = s5((u - 0.1) / 0.75);
    const double rise = (u > 0.0 && u < 1.0) ? s5(u / 0.25) * s5((1.0 - u) / 0.25) : 0.0;
    xy[m.s] = m.from + forward * (m.to - m.from);
    st.lift_H[m.s].z() = lift_m * rise;
    set[m.s] = true;
    // the weight moves over the stance foot before the lift and back after the landing
    const double w = pulse(t, m.t0 - 0.25 * m.d, 0.45 * m.d, 0.6 * m.d, 0.45 * m.d);
    st.shift_y += side_sign(1 - m.s) * shift_m * w;
    st.air = std::max(st.air, rise);
  }
  for (int s = 0; s < 2; ++s) st.lift_H[s].head<2>() = xy[s];
  return st;
}

// The pelvis lowering (metres) that keeps both legs within reach when the feet are `spread`
// apart along the walking direction.
double step_drop(const Person& p, double spread) {
  const double leg = kStandReach * std::min(p.ch.thigh_m[0] + p.ch.shank_m[0],
                                            p.ch.thigh_m[1] + p.ch.shank_m[1]);
  const double h = 0.5 * spread;
  return leg - std::sqrt(std::max(0.0, leg * leg - h * h)) + 0.012 * p.hf() * s5(spread / 0.15);
}

// Builds every frame of a person: body controls first (arms by angles), then `arms` may add
// IK targets knowing the body joints of both persons at that frame.
using BodyFn = std::function<void(double t, Ctl& d)>;
using ArmFn = std::function<void(int64_t f, double t, const Joints& own, Ctl& d)>;

std::vector<Ctl> body_controls(int64_t frames, const BodyFn& body) {
  std::vector<Ctl> ctl(static_cast<size_t>(frames));
  for (int64_t f = 0; f < frames; ++f) body(static_cast<double>(f) / kActionFps, ctl[f]);
  return ctl;
}

std::vector<Joints> body_joints(const Person& p, const std::vector<Ctl>& ctl) {
  std::vector<Joints> out;
  out.reserve(ctl.size());
  for (const Ctl& d : ctl) out.push_back(fk_frame(p.ch.skeleton, build_pose(p.c, p.pl, d)));
  return out;
}

std::vector<Pose> arm_poses(const Person& p, std::vector<Ctl>& ctl, const std::vector<Joints>& own,
                            const ArmFn& arms) {
  std::vector<Pose> poses;
  poses.reserve(ctl.size());
  for (size_t f = 0; f < ctl.size(); ++f) {
    if (arms) arms(static_cast<int64_t>(f), static_cast<double>(f) / kActionFps, own[f], ctl[f]);
    poses.push_back(build_pose(p.c, p.pl, ctl[f]));
  }
  return poses;
}

// Sets arm s on the wrist target p_W (soft-clamped to the arm's reach), blended in by w.
void arm_to(const Person& p, const Joints& own, int s, const Vector3d& p_W, double w,
            const Vector3d& pole_H, Ctl& d) {
  const Vector3d target = soft_reach(own[shoulder_joint(s)], p_W, p.arm_m(s));
  d.arm[s].ik_w = std::clamp(w, 0.0, 1.0);
  d.arm[s].wrist_H = p.to_H(target);
  d.arm[s].pole_H = pole_H;
}

// Sets arm s by IK along a straight path from its hanging wrist (moving with the shoulder) to
// p_W, w of the way (0..1), the elbow turning from backward to pole_H: the hand comes up without
// the forward swing of an angle blend.
void arm_path(const Person& p, const Joints& own, int s, const Vector3d& p_W, double w,
              const Vector3d& pole_H, Ctl& d) {
  const int sh = shoulder_joint(s), wr = s == 0 ? kLeftWrist : kRightWrist;
  const Vector3d rest_W = own[sh] + p.dir_W(p.stand_H[wr] - p.stand_H[sh]);
  const Vector3d target = rest_W + std::clamp(w, 0.0, 1.0) * (p_W - rest_W);
  arm_to(p, own, s, target, 1.0, Vector3d(-1.0, 0.3, -0.2) + w * (pole_H - Vector3d(-1.0, 0.3, -0.2)), d);
}

InteractionResult finish(const Person& a, const Person& b, std::vector<Pose> pa,
                         std::vector<Pose> pb, nlohmann::json action_a, nlohmann::json action_b,
                         std::vector<std::string> texts) {
  const size_t frames = std::max(pa.size(), pb.size());
  hold_to(pa, frames);
  hold_to(pb, frames);
  InteractionResult r;
  r.clip.scene.people.push_back(motion_from_poses(a.ch, pa, kActionFps));
  r.clip.scene.people.push_back(motion_from_poses(b.ch, pb, kActionFps));
  r.clip.scene.texts = std::move(texts);
  r.clip.actions = {std::move(action_a), std::move(action_b)};
  r.characters = {a.ch, b.ch};
  r.poses = {std::move(pa), std::move(pb)};
  return r;
}

// Captions: one of several templates, expanded; distinct ones.
std::vector<std::string> captions_from(const std::vector<std::string>& templates, int count,
                                       nn::Rng& rng) {
  return distinct_captions(count, [&] {
    return expand_template(templates[rng.below(templates.size())], rng);
  });
}

// subjects and objects of the two roles
const std::string kOne = "{a person|someone|a man|a woman|one person}";
const std::string kOther = "{another person|the other person|a friend|their partner|someone "
                           "else|a woman|a man|the other}";
const std::string kPair = "{two people|two persons|a pair of people|two friends|two men|two "
                          "women|a man and a woman|the pair|the two}";

std::string hand_words(int s) {
  return std::string("{the|their} ") + side_name(s) + " hand";
}

// ---- travel together and facing pairs (the first interactions) ------------------------------

// Two people walking (or jogging) the same straight path: side by side, or one behind the other.
InteractionResult travel_together(nn::Rng& rng, bool side_by_side, int captions) {
  // walks at 0.9..1.12 m/s or a slow run with long steps (the synthesizer's jerk grows fast
  // with cadence)
  const Gait gait = rng.uniform() < 0.75f ? Gait::kWalk : Gait::kRun;
  LocomotionParams a = locomotion_sample_params(LocomotionKind::kStraight, gait, rng);
  a.speed_mps = gait == Gait::kWalk ? uni(rng, 0.9, 1.12) : uni(rng, 1.9, 2.05);
  LocomotionParams b = locomotion_sample_params(LocomotionKind::kStraight, gait, rng);
  b.speed_mps = a.speed_mps;
  if (gait == Gait::kRun) {
    a.step_length_m = 0.98 * a.height_factor;
    b.step_length_m = 0.98 * b.height_factor;
  }
  b.duration_s = a.duration_s;
  b.heading_rad = a.heading_rad;
  const Eigen::Vector2d forward(std::cos(a.heading_rad), std::sin(a.heading_rad));
  const Eigen::Vector2d left(-forward.y(), forward.x());
  b.start_xy = side_by_side ? Eigen::Vector2d(a.start_xy + left * rng.uniform(0.9f, 1.4f))
                            : Eigen::Vector2d(a.start_xy - forward * rng.uniform(1.6f, 2.6f));
  LocomotionResult ra = locomotion_generate(a, rng);
  LocomotionResult rb = locomotion_generate(b, rng);
  InteractionResult r;
  r.clip.scene.people = {ra.motion, rb.motion};
  const std::string verb = gait == Gait::kWalk ? "{walk|stroll}" : "{jog|run}";
  const std::string verb_s = gait == Gait::kWalk ? "{walks|strolls}" : "{jogs|runs}";
  if (side_by_side) {
    r.clip.scene.texts = distinct_captions(captions, [&] {
      return sentence(group_subject(2, rng),
                      expand_template(verb + " {side by side|next to each other|together} "
                                             "{forward|ahead|}", rng));
    });
    r.clip.actions = {locomotion_action(a, "right of pair"), locomotion_action(b, "left of pair")};
  } else {
    r.clip.scene.texts = distinct_captions(captions, [&] {
      return expand_template("{one person|someone|a person} " + verb_s +
                                 " {forward|ahead} {while|and} {the other|another person|a second "
                                 "person} follows {behind|close behind|a few steps behind}.",
                             rng);
    });
    r.clip.actions = {locomotion_action(a, "leader"), locomotion_action(b, "follower")};
  }
  r.characters = {ra.character, rb.character};
  r.poses = {std::move(ra.poses), std::move(rb.poses)};
  return r;
}

// Two people facing each other `distance` apart, both doing the same kind of action.
InteractionResult facing_pair(nn::Rng& rng, const std::string& action, double min_distance_m,
                              double max_distance_m, const std::string& verb_template,
                              int captions) {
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
  InteractionResult r;
  r.clip.scene.people.push_back(motion_from_poses(ca, poses_a, kActionFps));
  r.clip.scene.people.push_back(motion_from_poses(cb, poses_b, kActionFps));
  r.clip.scene.texts = distinct_captions(
      captions, [&] { return sentence(group_subject(2, rng), expand_template(verb_template, rng)); });
  auto entry = [&](const ActionParams& params) {
    return nlohmann::json::array(
        {{{"name", action}, {"role", "facing partner"}, {"params", params_json(params)}}});
  };
  r.clip.actions = {entry(params_a), entry(params_b)};
  r.characters = {ca, cb};
  r.poses = {std::move(poses_a), std::move(poses_b)};
  return r;
}

const std::string kWaveVerbs =
    "wave {at|to} each other {from a distance|from afar|across the room|}";
const std::string kBowVerbs = "bow to each other{ politely| deeply|}";
const std::string kDanceVerbs =
    "{dance|sway} {facing each other|face to face|opposite each other}";

// ---- handshake ------------------------------------------------------------------------------

std::vector<std::string> handshake_templates(int s) {
  const std::string hands = s == 1 ? "{ with their right hands|}" : " with their left hands";
  const std::string hand = s == 1 ? "{ with the right hand|}" : " with the left hand";
  return {
      kPair + " {shake hands|shake hands with each other|greet each other with a handshake}" +
          hands + ".",
      kPair + " {meet and shake hands|exchange a handshake|shake hands firmly}" + hands + ".",
      kOne + " {offers a hand to|reaches out to} " + kOther + "{ and they shake hands|, and "
                                                              "the two shake hands}.",
      kOne + " shakes hands with " + kOther + hand + ".",
  };
}

InteractionResult handshake(nn::Rng& rng, int captions) {
  Person a(height_sample(rng), rng), b(height_sample(rng), rng);
  const int s = rng.uniform() < 0.85f ? 1 : 0;  // both right hands (or both left)
  const double tempo = uni(rng, 0.8, 1.25), amplitude = uni(rng, 0.6, 1.0);
  const int pumps = uni_int(rng, 2, 4);
  const double hold_s = uni(rng, 0.0, 0.6), delay_s = uni(rng, 0.1, 0.35);
  const double frac = uni(rng, 0.8, 0.9);
  const double hfm = 0.5 * (a.hf() + b.hf());
  const double z_m = 0.5 * (a.c.pelvis_z + b.c.pelvis_z) + uni(rng, 0.04, 0.14) * hfm;
  const double gap = 0.09 * hfm;  // wrist to wrist, the palms overlap
  const double x_a = reach_x(a, s, 0.0, z_m, frac), x_b = reach_x(b, s, 0.0, z_m, frac);
  const double distance = x_a + x_b + gap;
  place_facing(a, b, distance, 0.0, rng);

  const double reach = 0.75 / tempo, period = 0.45 / tempo;
  const double ta = 0.25, tb = ta + delay_s, grip = tb + reach;
  const double pump0 = grip + 0.1, pump1 = pump0 + pumps * period;
  const double release = pump1 + hold_s;
  const double end = release + reach + 0.35;
  const int64_t frames = frame_count(end);
  const double pump_m = (0.025 + 0.02 * amplitude) * hfm;
  // the grip point in W (a's frame: ahead of a's wrist by half the gap, on the centre line)
  const auto grip_W = [&](double t) {
    const double env = pulse(t, pump0 - 0.1, 0.25 * period, pump1 - pump0, 0.25 * period);
    const double z = z_m - pump_m * env * std::sin(2.0 * kPi * (t - pump0) / period);
    return a.to_W(Vector3d(x_a + 0.5 * gap, 0.0, z));
  };
  const auto weight = [&](double t, double t0, double t_off) {
    return pulse(t, t0, reach, std::max(0.0, t_off - t0 - reach), reach);
  };
  const auto body = [&](double t0, double t_off, int sign) {
    return [=, &weight](double t, Ctl& d) {
      const double w = weight(t, t0, t_off);
      d.spine = scaled(deg(6.0, 0.0, -side_sign(s) * 8.0), w);
      d.neck = scaled(deg(6.0), w);
      d.pelvis_H = Vector3d(0.015 * w, 0.0, 0.0);
      d.arm[1 - s].elbow = scaled(deg(12.0), w);
      (void)sign;
    };
  };
  std::vector<Ctl> ca = body_controls(frames, body(ta, release, 1));
  std::vector<Ctl> cb = body_controls(frames, body(tb, release + 0.1, -1));
  const std::vector<Joints> ja = body_joints(a, ca), jb = body_joints(b, cb);
  const Vector3d fwd_W = a.dir_W(Vector3d::UnitX());
  const Vector3d pole(-0.35, 0.45, -1.0);
  std::vector<Pose> pa = arm_poses(a, ca, ja, [&](int64_t, double t, const Joints& own, Ctl& d) {
    arm_to(a, own, s, grip_W(t) - 0.5 * gap * fwd_W, weight(t, ta, release), pole, d);
  });
  std::vector<Pose> pb = arm_poses(b, cb, jb, [&](int64_t, double t, const Joints& own, Ctl& d) {
    arm_to(b, own, s, grip_W(t) + 0.5 * gap * fwd_W, weight(t, tb, release + 0.1), pole, d);
  });

  const nlohmann::json params = {{"hand", side_name(s)},     {"distance_m", distance},
                                 {"tempo", tempo},           {"amplitude", amplitude},
                                 {"pumps", pumps},           {"hold_s", hold_s},
                                 {"delay_s", delay_s},       {"grip_height_m", z_m}};
  return finish(a, b, std::move(pa), std::move(pb), role_action("handshake", "initiator", params),
                role_action("handshake", "responder", params),
                captions_from(handshake_templates(s), captions, rng));
}

// ---- high five ------------------------------------------------------------------------------

std::vector<std::string> high_five_templates(int limb) {
  // limb: 0 / 1 the initiator's left / right hand (the partner's other), 2 both
  const std::string hands = limb == 2 ? "{ with both hands|}" : "";
  const std::string hand = limb == 2 ? "{ with both hands|}" : " with " + hand_words(limb);
  const std::string noun = limb == 2 ? "{a double high five|a high ten}" : "a high five";
  return {
      kPair + " {give each other " + noun + "|high five each other|slap hands in the air}" +
          hands + ".",
      kPair + " {raise their hands and high five|celebrate with " + noun + "}" + hands + ".",
      kOne + " {gives|shares} " + noun + " {with|to} " + kOther + hand + ".",
      kOne + " {raises|lifts} " + (limb == 2 ? "{both hands|their hands}" : hand_words(limb)) +
          " and {slaps hands with|gives a high five to} " + kOther + ".",
  };
}

InteractionResult high_five(nn::Rng& rng, int captions) {
  Person a(height_sample(rng), rng), b(height_sample(rng), rng);
  const int limb = rng.uniform() < 0.2f ? 2 : static_cast<int>(rng.below(2));
  const double tempo = uni(rng, 0.8, 1.25), amplitude = uni(rng, 0.6, 1.0);
  const double hold_s = uni(rng, 0.0, 0.3), frac = uni(rng, 0.86, 0.94);
  const double hfm = 0.5 * (a.hf() + b.hf());
  const double head_z = std::min(a.stand_H[kHead].z(), b.stand_H[kHead].z());
  const double z_w = head_z + (0.02 + 0.08 * amplitude) * hfm - 0.06 * hfm;  // wrist height
  const double y_m = uni(rng, 0.13, 0.2) * hfm;  // lateral of the centre line
  const double gap = 0.08 * hfm;
  std::vector<int> sides_a = limb == 2 ? std::vector<int>{0, 1} : std::vector<int>{limb};
  double x_a = 1e9, x_b = 1e9;
  for (int s : sides_a) {
    x_a = std::min(x_a, reach_x(a, s, side_sign(s) * y_m, z_w, frac));
    x_b = std::min(x_b, reach_x(b, 1 - s, side_sign(1 - s) * y_m, z_w, frac));
  }
  const double distance = x_a + x_b + gap;
  place_facing(a, b, distance, 0.0, rng);

  const double raise = 0.55 / tempo, swing = 0.22 / tempo, lower = 0.7 / tempo;
  const double t0 = 0.2, hit = t0 + raise + swing, release = hit + 0.08 + hold_s;
  const double end = release + lower + 0.4;
  const int64_t frames = frame_count(end);
  const auto weight = [&](double t) { return pulse(t, t0, raise, release - t0 - raise, lower); };
  // the hit points (W) of a's side s
  const auto hit_W = [&](int s) {
    return a.to_W(Vector3d(x_a + 0.5 * gap, side_sign(s) * y_m, z_w));
  };
  const auto body = [&](double t, Ctl& d) {
    const double w = weight(t);
    d.spine = scaled(deg(-3.0), w);
    d.neck = scaled(deg(-8.0), w);
    d.pelvis_H = Vector3d(0.01 * w, 0.0, 0.0);
  };
  std::vector<Ctl> ca = body_controls(frames, body), cb = body_controls(frames, body);
  const std::vector<Joints> ja = body_joints(a, ca), jb = body_joints(b, cb);
  const Vector3d fwd_W = a.dir_W(Vector3d::UnitX());
  const Vector3d pole(-0.25, 0.75, -1.0);
  // a person's wrist: from a ready point beside the head into the hit point, and back
  const auto hand_path = [&](const Person& p, const Joints& own, int s, const Vector3d& hit_p,
                             double t, Ctl& d) {
    const Vector3d& sh = own[shoulder_joint(s)];
    const Vector3d ready = p.to_W(p.to_H(sh) + p.hf() * Vector3d(0.12, side_sign(s) * 0.06, 0.22));
    const double u = s5((t - (hit - swing)) / swing);
    const double back = pulse(t, release, 0.5 * lower, 0.0, 0.5 * lower);  // the rebound
    const Vector3d target = ready + u * (hit_p - ready) - 0.08 * back * p.dir_W(Vector3d::UnitX());
    arm_to(p, own, s, target, weight(t), pole, d);
  };
  std::vector<Pose> pa = arm_poses(a, ca, ja, [&](int64_t, double t, const Joints& own, Ctl& d) {
    for (int s : sides_a) hand_path(a, own, s, hit_W(s) - 0.5 * gap * fwd_W, t, d);
  });
  std::vector<Pose> pb = arm_poses(b, cb, jb, [&](int64_t, double t, const Joints& own, Ctl& d) {
    for (int s : sides_a) hand_path(b, own, 1 - s, hit_W(s) + 0.5 * gap * fwd_W, t, d);
  });

  const char* limb_name = limb == 2 ? "both" : side_name(limb);
  const char* partner_limb = limb == 2 ? "both" : side_name(1 - limb);
  const nlohmann::json common = {{"distance_m", distance}, {"tempo", tempo},
                                 {"amplitude", amplitude}, {"hold_s", hold_s},
                                 {"hit_height_m", z_w}};
  nlohmann::json params_a = common, params_b = common;
  params_a["hand"] = limb_name;
  params_b["hand"] = partner_limb;
  return finish(a, b, std::move(pa), std::move(pb), role_action("high_five", "initiator", params_a),
                role_action("high_five", "partner", params_b),
                captions_from(high_five_templates(limb), captions, rng));
}

// ---- hand over ------------------------------------------------------------------------------

std::vector<std::string> hand_over_templates(int s) {
  const std::string hand = "{ with " + hand_words(s) + "|}";
  return {
      kOne + " {hands|gives|passes} {something|an object|a small object} to " + kOther + hand +
          ".",
      kOne + " {reaches out and hands|holds out and gives} {something|an object} to " + kOther +
          ", who takes it.",
      kOne + " {hands over|passes over} {something|an object} to " + kOther + hand + ".",
      kOne + " {takes|receives} {something|an object} from " + kOther + ".",
      kPair + " {pass|hand} {something|an object} from one to the other.",
  };
}

InteractionResult hand_over(nn::Rng& rng, int captions) {
  Person a(height_sample(rng), rng), b(height_sample(rng), rng);
  const int s_a = rng.uniform() < 0.75f ? 1 : 0;  // the giver's hand
  const int s_b = rng.uniform() < 0.75f ? 1 : 0;  // the receiver's hand
  const double tempo = uni(rng, 0.8, 1.2), hold_s = uni(rng, 0.2, 0.7);
  const double delay_s = uni(rng, 0.15, 0.45), frac_a = uni(rng, 0.72, 0.88);
  const double frac_b = uni(rng, 0.72, 0.88);
  const double hfm = 0.5 * (a.hf() + b.hf());
  const double z_m = 0.5 * (a.c.pelvis_z + b.c.pelvis_z) + uni(rng, 0.1, 0.25) * hfm;
  const double gap = 0.12 * hfm;  // the object between the wrists
  const double y_a = side_sign(s_a) * 0.04 * hfm;  // the meeting point leans to the giver's hand
  const double x_a = reach_x(a, s_a, y_a, z_m, frac_a);
  const double x_b = reach_x(b, s_b, -y_a, z_m, frac_b);
  const double distance = x_a + x_b + gap;
  place_facing(a, b, distance, 0.0, rng);

  const double reach = 0.8 / tempo, back = 0.8 / tempo;
  const double ta = 0.3, meet = ta + reach, tb = meet + delay_s - reach;
  const double give_off = meet + delay_s + hold_s;       // the giver lets go
  const double draw = give_off + 0.15;                    // the receiver draws it in
  const double end = draw + back + uni(rng, 0.3, 0.8);
  const int64_t frames = frame_count(end);
  const Vector3d meet_W = a.to_W(Vector3d(x_a + 0.5 * gap, y_a, z_m));
  const Vector3d fwd_W = a.dir_W(Vector3d::UnitX());
  const auto w_a = [&](double t) { return pulse(t, ta, reach, give_off - ta - reach, back); };
  const auto w_b = [&](double t) { return ramp(t, tb, reach); };
  std::vector<Ctl> ca = body_controls(frames, [&](double t, Ctl& d) {
    const double w = w_a(t);
    d.spine = scaled(deg(6.0, 0.0, -side_sign(s_a) * 8.0), w);
    d.neck = scaled(deg(12.0), w);
  });
  std::vector<Ctl> cb = body_controls(frames, [&](double t, Ctl& d) {
    const double w = w_b(t), hold = ramp(t, draw, back);
    d.spine = scaled(deg(6.0 - 3.0 * hold, 0.0, -side_sign(s_b) * 8.0 * (1.0 - hold)), w);
    d.neck = scaled(deg(12.0 + 8.0 * hold), w);
  });
  const std::vector<Joints> ja = body_joints(a, ca), jb = body_joints(b, cb);
  const Vector3d pole(-0.35, 0.45, -1.0);
  std::vector<Pose> pa = arm_poses(a, ca, ja, [&](int64_t, double t, const Joints& own, Ctl& d) {
    arm_to(a, own, s_a, meet_W - 0.5 * gap * fwd_W, w_a(t), pole, d);
  });
  std::vector<Pose> pb = arm_poses(b, cb, jb, [&](int64_t, double t, const Joints& own, Ctl& d) {
    // from the meeting point to a holding point in front of the belly
    const Vector3d holding =
        b.to_W(b.hf() * Vector3d(0.3, side_sign(s_b) * 0.06, 0.0) +
               Vector3d(0.0, 0.0, b.c.pelvis_z + 0.12 * b.hf()));
    const double u = ramp(t, draw, back);
    arm_to(b, own, s_b, meet_W + 0.5 * gap * fwd_W + u * (holding - meet_W - 0.5 * gap * fwd_W),
           w_b(t), Vector3d(-0.5, 0.4, -1.0), d);
  });

  const nlohmann::json common = {{"distance_m", distance}, {"tempo", tempo},
                                 {"hold_s", hold_s},       {"delay_s", delay_s},
                                 {"height_m", z_m}};
  nlohmann::json params_a = common, params_b = common;
  params_a["hand"] = side_name(s_a);
  params_b["hand"] = side_name(s_b);
  // the receiver's templates name the receiver first
  std::vector<std::string> templates = hand_over_templates(s_a);
  return finish(a, b, std::move(pa), std::move(pb), role_action("give", "giver", params_a),
                role_action("receive", "receiver", params_b),
                captions_from(templates, captions, rng));
}

// ---- hug --------------------------------------------------------------------------------------

std::vector<std::string> hug_templates() {
  return {
      kPair + " {hug|embrace|hug each other|embrace each other|give each other a hug}.",
      kPair + " {step towards each other and hug|walk up to each other and embrace|come together "
              "for a hug}.",
      kPair + " {hug|embrace} {warmly|tightly|for a moment} {and then let go|and step back|}.",
      kOne + " {hugs|embraces|gives a hug to} " + kOther + ".",
      kOne + " and " + kOther + " {hug|embrace|share a hug}.",
  };
}

InteractionResult hug(nn::Rng& rng, int captions) {
  Person a(height_sample(rng), rng), b(height_sample(rng), rng);
  const int high = static_cast<int>(rng.below(2));  // both persons' arm over the shoulder
  const double tempo = uni(rng, 0.8, 1.15), hold_s = uni(rng, 0.8, 2.2);
  const double sway = uni(rng, 0.0, 1.0);           // side-to-side rocking
  const double step_a = uni(rng, 0.18, 0.28) * a.hf(), step_b = uni(rng, 0.18, 0.28) * b.hf();
  const double close = uni(rng, 0.41, 0.45);        // pelvis to pelvis in the hug
  const double lateral = uni(rng, 0.13, 0.16);      // heads pass beside each other
  // the partner stands offset to side o of the initiator (0 left, 1 right); the thighs on side o
  // of both are then in line, so side o leads the steps (its knee swings while still apart) and
  // the heads turn to the other side
  const int o = static_cast<int>(rng.below(2));
  const int lead_a = o, lead_b = o;
  const bool step_back = rng.uniform() < 0.7f;
  const double distance = close + step_a + step_b;
  place_facing(a, b, distance, side_sign(o) * lateral, rng);

  // timeline: step in, arms around, hold (sway), let go, step back
  const double move = 0.5 / tempo, wrap = 0.65 / tempo;
  const double t_in = 0.2, t_wrap = t_in + 1.3 * move, t_hold = t_wrap + wrap;
  const double t_free = t_hold + hold_s, t_back = t_free + 0.6 * wrap;
  const double end = (step_back ? t_back + 2.2 * move : t_free + wrap) + 0.3;
  const int64_t frames = frame_count(end);
  const auto steps = [&](double step, int lead) {
    std::vector<FootMove> m = {
        {lead, t_in, move, Vector2d::Zero(), Vector2d(step, 0.0)},
        {1 - lead, t_in + 0.7 * move, move, Vector2d::Zero(), Vector2d(step, 0.0)}};
    if (step_back) {
      m.push_back({1 - lead, t_back, move, Vector2d(step, 0.0), Vector2d::Zero()});
      m.push_back({lead, t_back + 0.7 * move, move, Vector2d(step, 0.0), Vector2d::Zero()});
    }
    return m;
  };
  const std::vector<FootMove> moves_a = steps(step_a, lead_a), moves_b = steps(step_b, lead_b);
  const auto arms_w = [&](double t) { return pulse(t, t_wrap - 0.3 * wrap, wrap, hold_s + 0.3 * wrap, wrap); };
  const auto body = [&](const Person& p, const std::vector<FootMove>& moves) {
    return [&p, &moves, &arms_w, sway, t_hold, t_free, o](double t, Ctl& d) {
      const StepState st = steps_at(moves, t, 0.06 * p.hf(), 0.35 * p.c.half_width);
      const double w = arms_w(t);
      const double spread = std::abs(st.lift_H[0].x() - st.lift_H[1].x());
      d.pelvis_H = Vector3d(0.5 * (st.lift_H[0].x() + st.lift_H[1].x()) - 0.03 * w, st.shift_y,
                            -step_drop(p, spread) - 0.01 * w);
      for (int s = 0; s < 2; ++s) d.leg[s].lift_H = st.lift_H[s];
      // the hold: rock gently side to side (both persons turn the same way about +Z)
      const double rock = sway * pulse(t, t_hold - 0.2, 0.5, t_free - t_hold - 0.3, 0.5) *
                          std::sin(2.0 * kPi * (t - t_hold) / 1.6);
      d.pelvis = scaled(deg(-3.0), w);
      const double away = side_sign(1 - o);
      d.spine = scaled(deg(2.0, 5.0 * away, 0.0), w) + deg(0.0, 0.0, 6.0 * rock);
      // the head leans and turns away from side o, beside the partner's head, from the approach on
      const double look = pulse(t, moves.front().t0, 0.6, t_free - moves.front().t0, 0.8);
      d.neck = scaled(deg(4.0, 10.0 * away, 40.0 * away), look);
    };
  };
  std::vector<Ctl> ca = body_controls(frames, body(a, moves_a));
  std::vector<Ctl> cb = body_controls(frames, body(b, moves_b));
  const std::vector<Joints> ja = body_joints(a, ca), jb = body_joints(b, cb);
  // the arms go around the partner's back: the high arm over the shoulder to the upper back,
  // the other under the arm to the middle of the back
  const auto wrap_arms = [&](const Person& p, const Person& q, const std::vector<Joints>& jq) {
    return [&, high](int64_t f, double t, const Joints& own, Ctl& d) {
      const Joints& other = jq[f];
      const double w = arms_w(t);
      const Vector3d back = -q.dir_W(Vector3d::UnitX());  // the partner's backward direction
      for (int s = 0; s < 2; ++s) {
        // my side s is the partner's side 1 - s
        const Vector3d side_W = q.dir_W(Vector3d(0.0, side_sign(1 - s), 0.0));
        Vector3d target;
        Vector3d pole;
        if (s == high) {
          target = other[kSpine3] + 0.11 * back + 0.05 * side_W + Vector3d(0.0, 0.0, 0.04);
          pole = Vector3d(-0.2, 0.8, -0.6);
        } else {
          target = other[kSpine2] + 0.1 * back + 0.1 * side_W - Vector3d(0.0, 0.0, 0.02);
          pole = Vector3d(-0.3, 0.7, -1.0);
        }
        arm_to(p, own, s, target, w, pole, d);
      }
    };
  };
  std::vector<Pose> pa = arm_poses(a, ca, ja, wrap_arms(a, b, jb));
  std::vector<Pose> pb = arm_poses(b, cb, jb, wrap_arms(b, a, ja));

  const nlohmann::json common = {{"tempo", tempo},         {"hold_s", hold_s},
                                 {"sway", sway},           {"hug_distance_m", close},
                                 {"start_distance_m", distance},
                                 {"high_arm", side_name(high)}, {"step_back", step_back}};
  nlohmann::json params_a = common, params_b = common;
  params_a["step_m"] = step_a;
  params_a["lead_foot"] = side_name(lead_a);
  params_a["partner_side"] = side_name(o);
  params_b["step_m"] = step_b;
  params_b["lead_foot"] = side_name(lead_b);
  return finish(a, b, std::move(pa), std::move(pb), role_action("hug", "initiator", params_a),
                role_action("hug", "partner", params_b),
                captions_from(hug_templates(), captions, rng));
}

// ---- push -------------------------------------------------------------------------------------

std::vector<std::string> push_templates(int limb) {
  const std::string hands = limb == 2 ? "{ with both hands|}" : " with " + hand_words(limb);
  return {
      kOne + " {pushes|shoves} " + kOther + hands + ", who {stumbles|staggers} {backwards|back}.",
      kOne + " {pushes|shoves} the other person{ hard|}" + hands +
          " and they {stumble|stagger} {backwards|back} a {step|few steps}.",
      kOne + " {gets pushed|is pushed|is shoved} by " + kOther +
          " and {stumbles|staggers} {backwards|back}.",
      kOne + " {steps forward and pushes|steps in and shoves} " + kOther + hands + ".",
      "{one person|someone} pushes the other, who {stumbles|staggers} backwards{ and recovers| and "
      "catches their balance|}.",
  };
}

InteractionResult push(nn::Rng& rng, int captions) {
  Person a(height_sample(rng), rng), b(height_sample(rng), rng);
  const int limb = rng.uniform() < 0.7f ? 2 : static_cast<int>(rng.below(2));
  const double tempo = uni(rng, 0.85, 1.2), amplitude = uni(rng, 0.6, 1.0);
  const double step_in = uni(rng, 0.15, 0.25) * a.hf();
  const int front = static_cast<int>(rng.below(2));      // the pusher's stepping foot
  const int first = static_cast<int>(rng.below(2));      // the pushed person's first foot back
  const int moves_back = rng.uniform() < 0.5f ? 2 : 3;    // foot moves of the stumble
  const double stumble = uni(rng, 0.22, 0.34) * b.hf() * (0.8 + 0.25 * amplitude);
  const double frac = uni(rng, 0.74, 0.82);               // arm extension at contact
  const std::vector<int> sides = limb == 2 ? std::vector<int>{0, 1} : std::vector<int>{limb};
  // where the hands meet the chest: from the pushed person's standing chest
  const Vector3d& chest_b = b.stand_H[kSpine3];
  const double chest_z = chest_b.z() - 0.05 * b.hf();
  double x_a = 1e9;
  for (int s : sides) x_a = std::min(x_a, reach_x(a, s, side_sign(s) * 0.09 * b.hf(), chest_z, frac));
  const double surface = 0.16;  // wrist in front of the chest axis (torso radius + palm)
  const double distance =
      std::max(x_a + step_in * 0.55 + surface - chest_b.x(), 0.52 * b.hf() + step_in);
  place_facing(a, b, distance, 0.0, rng);

  // timeline: reach and step in, contact, the shove (the chest recoils), release; the pushed
  // person stumbles back and recovers
  const double reach = 0.55 / tempo, shove = 0.3 / tempo, step_d = 0.42 / tempo;
  const double t_reach = 0.3, t_contact = t_reach + reach, t_release = t_contact + shove;
  const double t_step = t_contact + 0.12 / tempo;
  const double gap = 0.28 / tempo;
  const double t_join = t_release + 0.9 / tempo;  // the pusher's rear foot joins
  std::vector<FootMove> moves_a = {
      {front, t_reach, reach + 0.1, Vector2d::Zero(), Vector2d(step_in, 0.0)},
      {1 - front, t_join, 0.5 / tempo, Vector2d::Zero(), Vector2d(step_in, 0.0)}};
  std::vector<FootMove> moves_b = {
      {first, t_step, step_d, Vector2d::Zero(), Vector2d(-stumble, 0.0)}};
  double x_end = -stumble;
  if (moves_back == 2) {
    moves_b.push_back({1 - first, t_step + gap, step_d, Vector2d::Zero(), Vector2d(-stumble, 0.0)});
  } else {
    x_end = -1.7 * stumble;
    moves_b.push_back({1 - first, t_step + gap, step_d, Vector2d::Zero(), Vector2d(x_end, 0.0)});
    moves_b.push_back(
        {first, t_step + 2.0 * gap + 0.1, step_d, Vector2d(-stumble, 0.0), Vector2d(x_end, 0.0)});
  }
  const double t_landed = moves_b.back().t0 + step_d;
  const double end = std::max(t_landed + 0.9 / tempo, t_join + 0.5 / tempo) + 0.3;
  const int64_t frames = frame_count(end);

  // the pushed person: torso recoils, arms fly up, steps back, recovers
  std::vector<Ctl> cb = body_controls(frames, [&](double t, Ctl& d) {
    const StepState st = steps_at(moves_b, t, 0.06 * b.hf(), 0.3 * b.c.half_width);
    const double hit = ramp(t, t_contact, shove + 0.05);
    const double recover = ramp(t, t_landed - 0.1, 0.8 / tempo);
    const double recoil = hit * (1.0 - recover);
    const double spread = std::abs(st.lift_H[0].x() - st.lift_H[1].x());
    // the pelvis is pushed back ahead of the feet and they catch up with it
    const double lead = -0.06 * b.hf() * amplitude * recoil;
    const double feet_x = 0.5 * (st.lift_H[0].x() + st.lift_H[1].x());
    d.pelvis_H = Vector3d(feet_x + lead, st.shift_y,
                          -step_drop(b, spread + 0.12 * recoil) - 0.02 * b.hf() * recoil);
    for (int s = 0; s < 2; ++s) d.leg[s].lift_H = st.lift_H[s];
    d.pelvis = scaled(deg(-4.0 * amplitude), recoil);
    d.spine = scaled(deg(-14.0 * amplitude), recoil);
    d.neck = scaled(deg(16.0 * amplitude), recoil);
    for (int s = 0; s < 2; ++s) {
      d.arm[s].shoulder = scaled(deg(22.0 * amplitude, 38.0 * amplitude), recoil);
      d.arm[s].elbow = scaled(deg(45.0), recoil);
    }
  });
  const std::vector<Joints> jb = body_joints(b, cb);
  std::vector<Pose> pb = arm_poses(b, cb, jb, nullptr);

  // the pusher: step in, lean, hands on the chest following it, release
  const auto hands_w = [&](double t) {
    return pulse(t, t_reach, reach, shove, 0.6 / tempo);
  };
  std::vector<Ctl> ca = body_controls(frames, [&](double t, Ctl& d) {
    const StepState st = steps_at(moves_a, t, 0.05 * a.hf(), 0.3 * a.c.half_width);
    const double lean = pulse(t, t_reach, reach, shove, 0.8 / tempo);
    const double drive = pulse(t, t_contact, shove, 0.0, 0.7 / tempo);
    const double spread = std::abs(st.lift_H[0].x() - st.lift_H[1].x());
    d.pelvis_H = Vector3d(0.5 * (st.lift_H[0].x() + st.lift_H[1].x()) + 0.03 * a.hf() * drive,
                          st.shift_y, -step_drop(a, spread));
    for (int s = 0; s < 2; ++s) d.leg[s].lift_H = st.lift_H[s];
    d.leg[1 - front].heel_rad = 10.0 * kDeg * drive;
    d.spine = scaled(deg(5.0 + 4.0 * amplitude), lean) + scaled(deg(3.0), drive);
    d.neck = scaled(deg(-6.0), lean);
    if (limb != 2) d.spine.twist_rad += -side_sign(limb) * 14.0 * kDeg * lean;
  });
  const std::vector<Joints> ja = body_joints(a, ca);
  std::vector<Pose> pa = arm_poses(a, ca, ja, [&](int64_t f, double t, const Joints& own, Ctl& d) {
    const Joints& other = jb[f];
    // the chest of the pushed person, towards the pusher
    const Vector3d toward = (own[kSpine3] - other[kSpine3]).normalized();
    const Vector3d lateral = Vector3d::UnitZ().cross(toward).normalized();  // the pusher's right
    for (int s : sides) {
      const Vector3d target = 0.6 * other[kSpine3] + 0.4 * other[kSpine2] + surface * toward -
                              side_sign(s) * (limb == 2 ? 0.09 : 0.02) * b.hf() * lateral;
      arm_to(a, own, s, target, hands_w(t), Vector3d(-0.3, 0.35, -1.0), d);
    }
  });

  const nlohmann::json common = {{"distance_m", distance}, {"tempo", tempo},
                                 {"amplitude", amplitude}};
  nlohmann::json params_a = common, params_b = common;
  params_a["hands"] = limb == 2 ? "both" : side_name(limb);
  params_a["step_in_m"] = step_in;
  params_a["front_foot"] = side_name(front);
  params_b["stumble_m"] = -x_end;
  params_b["foot_moves"] = moves_back;
  params_b["first_foot"] = side_name(first);
  return finish(a, b, std::move(pa), std::move(pb), role_action("push", "pusher", params_a),
                role_action("stumble_back", "pushed", params_b),
                captions_from(push_templates(limb), captions, rng));
}

// ---- punch and dodge (or block) ------------------------------------------------------------

enum Defense : int { kLeanBack = 0, kDuck = 1, kSlip = 2, kBlock = 3 };
const char* defense_name(int d) {
  static const char* names[] = {"lean_back", "duck", "slip", "block"};
  return names[d];
}

std::vector<std::string> punch_dodge_templates(int s, int defense) {
  const std::string punch = "{throws a punch at|swings at|punches at|jabs at}";
  const std::string punch_hand = "{ with " + hand_words(s) + "|}";
  std::string react;
  switch (defense) {
    case kLeanBack: react = "{leans back to dodge it|leans back out of the way|dodges by leaning back}"; break;
    case kDuck: react = "{ducks|ducks under it|ducks to avoid it|crouches to dodge it}"; break;
    case kSlip: react = "{dodges to the side|leans to the side to dodge it|slips the punch}"; break;
    default: react = "{blocks it with their forearms|blocks it with both arms|raises their arms to block it}";
  }
  const std::string noun = defense == kBlock ? "{blocks|blocks a punch from}" : "{dodges a punch from|avoids a punch from}";
  return {
      kOne + " " + punch + " " + kOther + punch_hand + ", who " + react + ".",
      "{someone|one person} throws a punch and the other person " + react + ".",
      kOne + " {punches|throws a punch}" + punch_hand + " and " + kOther + " " + react + ".",
      kOne + " " + noun + " " + kOther + ".",
  };
}

InteractionResult punch_dodge(nn::Rng& rng, int captions) {
  Person a(height_sample(rng), rng), b(height_sample(rng), rng);
  const int s = rng.uniform() < 0.7f ? 1 : 0;  // the punching hand
  const int defense = static_cast<int>(rng.below(4));
  const int punches = uni_int(rng, 1, 2);
  const double tempo = uni(rng, 0.85, 1.2), amplitude = uni(rng, 0.7, 1.0);
  const double frac = uni(rng, 0.9, 0.95);
  const bool block = defense == kBlock;
  // the aim: the defender's face (dodges) or raised forearms (block), in the defender's frame
  const Vector3d& head = b.stand_H[kHead];
  const double guard_x = head.x() + 0.2 * b.hf();
  const double aim_ahead = block ? guard_x + 0.09 : head.x() + 0.18;  // the wrist stops here
  // a much taller defender is hit lower (the attacker's fist rises at most 0.25 m above the
  // shoulder), except when ducking (the punch goes over the head)
  const double aim_z =
      defense == kDuck ? head.z() + 0.04 * b.hf()
                       : std::min(block ? head.z() - 0.02 * b.hf() : head.z(),
                                  a.stand_H[shoulder_joint(s)].z() + 0.25 * a.hf());
  const double step_in = uni(rng, 0.12, 0.22) * a.hf();  // the lead foot (not the punching side)
  const int lead = 1 - s;
  const double x_reach = reach_x(a, s, 0.0, aim_z, frac) + 0.03 * a.hf();
  const double guard_a = 0.2 * a.hf(), guard_b = 0.18 * b.hf();  // guards ahead of the shoulders
  const double distance = std::max(x_reach + aim_ahead + 0.5 * step_in,
                                   guard_a + guard_b + 0.5 * step_in + 0.3);
  place_facing(a, b, distance, 0.0, rng);

  // timeline: both raise guards; each punch out and back; the defender moves just before it
  const double guard = 0.5, p = 0.7 / tempo, gap = uni(rng, 0.45, 0.7);
  std::vector<double> t_punch;
  for (int k = 0; k < punches; ++k) t_punch.push_back(guard + 0.15 + k * (p + gap));
  const double end = t_punch.back() + p + 0.6 + uni(rng, 0.3, 0.7);
  const int64_t frames = frame_count(end);
  const double t_down = frame_count(end) / kActionFps - 0.6;
  const auto guard_w = [&](double t) { return pulse(t, 0.0, guard, t_down - guard, 0.5); };
  const auto strike = [&](double t) {
    double v = 0.0;
    for (double tk : t_punch) v += pulse(t - tk, 0.0, 0.42 * p, 0.08 * p, 0.45 * p);
    return v;
  };
  // the defence: starts before the fist arrives, held while it is out
  const auto evade = [&](double t) {
    double v = 0.0;
    for (double tk : t_punch) v += pulse(t, tk - 0.22, 0.38 * p + 0.12, 0.5 * p, 0.55 * p);
    return v;
  };

  // the defender's body
  std::vector<Ctl> cb = body_controls(frames, [&](double t, Ctl& d) {
    const double q = evade(t) * amplitude;
    switch (defense) {
      case kLeanBack:
        d.pelvis_H = b.hf() * Vector3d(-0.07 * q, 0.0, -0.03 * q);
        d.pelvis = deg(-6.0 * q);
        d.spine = deg(-20.0 * q);
        d.neck = deg(10.0 * q);
        break;
      case kDuck:
        d.pelvis_H = b.hf() * Vector3d(-0.15 * q, 0.0, -0.3 * q);
        d.pelvis = deg(14.0 * q);
        d.spine = deg(10.0 * q);
        d.neck = deg(-12.0 * q);
        for (int j = 0; j < 2; ++j) d.leg[j].knee_out = 0.35 * q;
        break;
      case kSlip:
        d.pelvis_H = b.hf() * Vector3d(0.0, side_sign(s) * 0.06 * q, -0.05 * q);
        d.pelvis = deg(0.0, side_sign(s) * 5.0 * q);
        d.spine = deg(8.0 * q, side_sign(s) * 20.0 * q, -side_sign(s) * 8.0 * q);
        d.neck = deg(0.0, side_sign(s) * 8.0 * q);
        for (int j = 0; j < 2; ++j) d.leg[j].knee_out = 0.15 * q;
        break;
      default: {
        const double brace = strike(t);
        d.pelvis_H = b.hf() * Vector3d(-0.02 * brace, 0.0, -0.02 * guard_w(t));
        d.spine = deg(6.0 * guard_w(t) - 4.0 * brace);
        d.neck = deg(8.0 * guard_w(t));
      }
    }
  });
  const std::vector<Joints> jb = body_joints(b, cb);
  std::vector<Pose> pb = arm_poses(b, cb, jb, [&](int64_t, double t, const Joints& own, Ctl& d) {
    for (int j = 0; j < 2; ++j) {
      const Vector3d& sh = b.stand_H[shoulder_joint(j)];
      Vector3d g_H;
      Vector3d pole;
      if (block) {  // forearms up in front of the face, elbows down
        g_H = Vector3d(guard_x, side_sign(j) * 0.07 * b.hf(), head.z() + 0.02 * b.hf());
        pole = Vector3d(-0.2, 0.25, -1.0);
      } else {  // a low guard close to the chest, out of the punch's way
        g_H = Vector3d(sh.x() + 0.6 * guard_b, side_sign(j) * 0.15 * b.hf(), sh.z() - 0.04 * b.hf());
        pole = Vector3d(-0.2, 0.5, -1.0);
      }
      // the guard moves with the trunk: offset by the shoulder's motion
      const Vector3d moved = b.to_W(g_H) + (own[shoulder_joint(j)] - b.to_W(sh));
      arm_path(b, own, j, moved, guard_w(t), pole, d);
    }
  });
  const std::vector<Joints> jb_full = [&] {
    std::vector<Joints> out;
    for (const Pose& pose : pb) out.push_back(fk_frame(b.ch.skeleton, pose));
    return out;
  }();

  // the attacker: guard, jabs with the twist of the trunk
  const std::vector<FootMove> moves_a = {
      {lead, t_punch.front() - 0.3, 0.45, Vector2d::Zero(), Vector2d(step_in, 0.0)},
      {lead, t_punch.back() + p + 0.05, 0.45, Vector2d(step_in, 0.0), Vector2d::Zero()}};
  std::vector<Ctl> ca = body_controls(frames, [&](double t, Ctl& d) {
    const double k = strike(t), g = guard_w(t);
    const StepState st = steps_at(moves_a, t, 0.05 * a.hf(), 0.25 * a.c.half_width);
    const double spread = std::abs(st.lift_H[0].x() - st.lift_H[1].x());
    for (int j = 0; j < 2; ++j) d.leg[j].lift_H = st.lift_H[j];
    d.spine = deg(4.0 * g + 4.0 * k, 0.0, -side_sign(s) * 22.0 * k);
    d.pelvis = deg(0.0, 0.0, -side_sign(s) * 6.0 * k);
    d.pelvis_H = Vector3d(0.5 * (st.lift_H[0].x() + st.lift_H[1].x()) + 0.03 * a.hf() * k,
                          st.shift_y, -0.015 * a.hf() * g - step_drop(a, spread));
    d.neck = deg(-4.0 * g);
    for (int j = 0; j < 2; ++j) d.leg[j].knee_out = 0.1 * g;
  });
  const std::vector<Joints> ja = body_joints(a, ca);
  const Vector3d aim_dodge_W = b.to_W(Vector3d(aim_ahead, 0.0, aim_z));
  std::vector<Pose> pa = arm_poses(a, ca, ja, [&](int64_t f, double t, const Joints& own, Ctl& d) {
    const double k = strike(t);
    for (int j = 0; j < 2; ++j) {
      const Vector3d& sh = a.stand_H[shoulder_joint(j)];
      const Vector3d g_H(sh.x() + guard_a, side_sign(j) * 0.13 * a.hf(), sh.z() + 0.1 * a.hf());
      const Vector3d g_W = a.to_W(g_H) + (own[shoulder_joint(j)] - a.to_W(sh));
      Vector3d target = g_W;
      if (j == s) {
        Vector3d aim = aim_dodge_W;
        if (block) {  // the defender's forearms, just below the wrists, towards the attacker
          const Joints& o = jb_full[f];
          aim = 0.5 * (0.75 * (o[kLeftWrist] + o[kRightWrist]) +
                       0.25 * (o[kLeftElbow] + o[kRightElbow])) +
                0.09 * b.dir_W(Vector3d::UnitX());
        }
        target = g_W + k * (aim - g_W);
      }
      arm_path(a, own, j, target, guard_w(t), Vector3d(-0.2, 0.5, -1.0), d);
    }
  });

  const nlohmann::json common = {{"distance_m", distance}, {"tempo", tempo},
                                 {"punches", punches}, {"amplitude", amplitude}};
  nlohmann::json params_a = common, params_b = common;
  params_a["hand"] = side_name(s);
  params_a["step_in_m"] = step_in;
  params_b["defense"] = defense_name(defense);
  return finish(a, b, std::move(pa), std::move(pb), role_action("punch", "attacker", params_a),
                role_action(block ? "block" : "dodge", "defender", params_b),
                captions_from(punch_dodge_templates(s, defense), captions, rng));
}

// ---- circle each other ----------------------------------------------------------------------

std::vector<std::string> circle_templates(bool gaze) {
  const std::string look = gaze ? "{ facing each other| keeping their eyes on each other| watching "
                                  "each other|}"
                                : "{ on opposite sides| slowly|}";
  return {
      kPair + " {circle each other|circle around each other|walk in a circle around each "
              "other}" + look + ".",
      kPair + " {walk around|circle} a {shared|common} {centre|center} on opposite sides" +
          (gaze ? "{, looking at each other|}" : "") + ".",
      kOne + " and " + kOther + " {circle each other|walk in a circle}" + look + ".",
  };
}

InteractionResult circle_each_other(nn::Rng& rng, int captions) {
  const double radius = uni(rng, 1.0, 1.6), speed = uni(rng, 0.7, 1.05);
  const bool ccw = rng.below(2) == 0;
  const bool gaze = rng.uniform() < 0.6f;
  const double duration = uni(rng, 4.0, 8.0);
  const Vector2d centre(uni(rng, -2.0, 2.0), uni(rng, -2.0, 2.0));
  const double phi0 = uni(rng, -kPi, kPi);
  std::array<LocomotionParams, 2> params;
  std::array<LocomotionResult, 2> res;
  for (int i = 0; i < 2; ++i) {
    LocomotionParams& lp = params[i];
    lp.kind = LocomotionKind::kCurved;
    lp.gait = Gait::kWalk;
    lp.speed_mps = speed;
    lp.turn_radius_m = radius;
    lp.turn_left = ccw;
    lp.duration_s = duration;
    lp.fps = kActionFps;
    lp.height_factor = height_sample(rng);
    const double phi = phi0 + i * kPi;
    lp.start_xy = centre + radius * Vector2d(std::cos(phi), std::sin(phi));
    lp.heading_rad = phi + (ccw ? 0.5 : -0.5) * kPi;
    res[i] = locomotion_generate(lp, rng);
  }
  if (gaze) {
    // the trunk and head turn towards the partner across the circle (towards the centre)
    const double turn = (ccw ? 1.0 : -1.0) * uni(rng, 0.8, 1.0);
    for (auto& r : res)
      for (Pose& pose : r.poses) {
        for (int j : {kSpine1, kSpine2, kSpine3}) {
          JointAngles ang = joint_angles(j, pose.q_local[j]);
          ang.twist_rad += turn * 9.0 * kDeg;
          pose_set_angles(pose, j, ang);
        }
        JointAngles neck = joint_angles(kNeck, pose.q_local[kNeck]);
        neck.twist_rad += turn * 38.0 * kDeg;
        pose_set_angles(pose, kNeck, neck);
      }
  }
  InteractionResult r;
  for (int i = 0; i < 2; ++i) {
    r.clip.scene.people.push_back(motion_from_poses(res[i].character, res[i].poses, kActionFps));
    nlohmann::json j = locomotion_params_json(params[i]);
    j["gaze"] = gaze ? "each other" : "path";
    j["centre"] = {centre.x(), centre.y()};
    r.clip.actions.push_back(role_action(locomotion_action_name(params[i]),
                                         i == 0 ? "circler" : "opposite circler", j));
    r.characters.push_back(res[i].character);
    r.poses.push_back(std::move(res[i].poses));
  }
  r.clip.scene.texts = captions_from(circle_templates(gaze), captions, rng);
  return r;
}

// ---- chase ----------------------------------------------------------------------------------

std::vector<std::string> chase_templates(bool run) {
  const std::string runs = run ? "{runs|runs away|sprints}" : "{jogs|jogs away|runs}";
  return {
      kOne + " {chases|runs after|is chasing} " + kOther + ".",
      kOne + " " + runs + " {while|and} " + kOther + " {chases them|runs after them|follows "
                                                     "close behind}.",
      "{one person|someone} {chases|runs after} another{ and catches up| and closes in|}.",
      kPair + " run, one chasing the other.",
      kOne + " {is chased|is being chased} by " + kOther + ".",
  };
}

InteractionResult chase(nn::Rng& rng, int captions) {
  const bool fast = rng.uniform() < 0.5f;  // caption words only
  // a run at 1.75..1.9 m/s with long, low-cadence steps (the synthesizer's jerk grows fast with
  // cadence); the chaser up to 6 % faster
  const Gait gait = Gait::kRun;
  const double duration = uni(rng, 3.0, 7.0);
  const double v1 = uni(rng, 1.75, 1.9);
  const double gap_end = uni(rng, 1.35, 1.9);
  double v2 = v1 * uni(rng, 1.0, 1.06);
  double gap_start = gap_end + (v2 - v1) * duration;
  if (gap_start > 5.0) {
    gap_start = 5.0;
    v2 = v1 + (gap_start - gap_end) / duration;
  }
  const bool curved = rng.uniform() < 0.35f;
  const double radius = uni(rng, 5.0, 9.0);
  const bool ccw = rng.below(2) == 0;
  LocomotionParams runner;
  runner.kind = curved ? LocomotionKind::kCurved : LocomotionKind::kStraight;
  runner.gait = gait;
  runner.speed_mps = v1;
  runner.turn_radius_m = radius;
  runner.turn_left = ccw;
  runner.duration_s = duration;
  runner.fps = kActionFps;
  runner.height_factor = height_sample(rng);
  runner.step_length_m = 0.98 * runner.height_factor;
  runner.heading_rad = uni(rng, -kPi, kPi);
  runner.start_xy = Vector2d(uni(rng, -2.0, 2.0), uni(rng, -2.0, 2.0));
  LocomotionParams chaser = runner;
  chaser.speed_mps = v2;
  chaser.height_factor = height_sample(rng);
  chaser.step_length_m = 0.98 * chaser.height_factor;
  if (curved) {
    // the same circle, gap_start of arc behind
    const double sign = ccw ? 1.0 : -1.0;
    const Vector2d left(-std::sin(runner.heading_rad), std::cos(runner.heading_rad));
    const Vector2d centre = runner.start_xy + sign * radius * left;
    chaser.heading_rad = runner.heading_rad - sign * gap_start / radius;
    const Vector2d left_c(-std::sin(chaser.heading_rad), std::cos(chaser.heading_rad));
    chaser.start_xy = centre - sign * radius * left_c;
  } else {
    chaser.start_xy = runner.start_xy -
                      gap_start * Vector2d(std::cos(runner.heading_rad), std::sin(runner.heading_rad));
  }
  LocomotionResult ra = locomotion_generate(runner, rng);
  LocomotionResult rc = locomotion_generate(chaser, rng);
  InteractionResult r;
  r.clip.scene.people = {ra.motion, rc.motion};
  nlohmann::json jr = locomotion_params_json(runner), jc = locomotion_params_json(chaser);
  jr["gap_start_m"] = jc["gap_start_m"] = gap_start;
  jr["gap_end_m"] = jc["gap_end_m"] = gap_end;
  r.clip.actions = {role_action(locomotion_action_name(runner), "runner", jr),
                    role_action(locomotion_action_name(chaser), "chaser", jc)};
  r.clip.scene.texts = captions_from(chase_templates(fast), captions, rng);
  r.characters = {ra.character, rc.character};
  r.poses = {std::move(ra.poses), std::move(rc.poses)};
  return r;
}

}  // namespace

// ---- the registry ---------------------------------------------------------------------------

const std::vector<std::string>& composed_interactions() {
  static const std::vector<std::string> names = {
      "walk_side_by_side", "follow", "wave_at_each_other", "bow_to_each_other", "dance_facing",
      "handshake", "hug", "high_five", "push", "punch_dodge", "hand_over",
      "circle_each_other", "chase"};
  return names;
}

InteractionResult generate_interaction(nn::Rng& rng, const std::string& name, int captions) {
  const std::string chosen =
      name.empty() ? composed_interactions()[rng.below(composed_interactions().size())] : name;
  InteractionResult r;
  nlohmann::json contact;
  if (chosen == "walk_side_by_side" || chosen == "follow") {
    r = travel_together(rng, chosen == "walk_side_by_side", captions);
  } else if (chosen == "wave_at_each_other") {
    r = facing_pair(rng, "wave", 2.5, 5.0, kWaveVerbs, captions);
  } else if (chosen == "bow_to_each_other") {
    r = facing_pair(rng, "bow", 1.8, 2.4, kBowVerbs, captions);
  } else if (chosen == "dance_facing") {
    r = facing_pair(rng, "dance_sway", 1.2, 1.6, kDanceVerbs, captions);
  } else if (chosen == "handshake") {
    r = handshake(rng, captions);
    contact = {"forearm"};
  } else if (chosen == "high_five") {
    r = high_five(rng, captions);
    contact = {"forearm"};
  } else if (chosen == "hug") {
    r = hug(rng, captions);
    contact = {"forearm", "upper_arm"};
  } else if (chosen == "push") {
    r = push(rng, captions);
    contact = {"forearm"};
  } else if (chosen == "punch_dodge") {
    r = punch_dodge(rng, captions);
    if (r.clip.actions[1][0]["params"]["defense"] == "block") contact = {"forearm"};
  } else if (chosen == "circle_each_other") {
    r = circle_each_other(rng, captions);
  } else if (chosen == "chase") {
    r = chase(rng, captions);
  } else if (chosen == "hand_over") {
    r = hand_over(rng, captions);
    contact = {"forearm"};
  } else {
    throw Error("unknown interaction '" + chosen + "'");
  }
  r.clip.scene.source = {{"kind", "umf-corpus"}, {"generator", "interaction"}, {"interaction", chosen}};
  if (!contact.is_null()) r.clip.scene.source["contact_parts"] = contact;
  return r;
}

GeneratedClip generate_interaction_clip(nn::Rng& rng, const std::string& name, int captions) {
  return generate_interaction(rng, name, captions).clip;
}

std::vector<std::string> interaction_caption_templates(const std::string& name) {
  const auto subject_first = [](const std::string& verbs) {
    return std::vector<std::string>{group_subject_template(2) + " " + verbs + "."};
  };
  std::vector<std::string> out;
  const auto add = [&](const std::vector<std::string>& t) { out.insert(out.end(), t.begin(), t.end()); };
  if (name == "walk_side_by_side") {
    add(subject_first("{walk|stroll|jog|run} {side by side|next to each other|together} "
                      "{forward|ahead|}"));
  } else if (name == "follow") {
    add({"{one person|someone|a person} {walks|strolls|jogs|runs} {forward|ahead} {while|and} "
         "{the other|another person|a second person} follows {behind|close behind|a few steps "
         "behind}."});
  } else if (name == "wave_at_each_other") {
    add(subject_first(kWaveVerbs));
  } else if (name == "bow_to_each_other") {
    add(subject_first(kBowVerbs));
  } else if (name == "dance_facing") {
    add(subject_first(kDanceVerbs));
  } else if (name == "handshake") {
    add(handshake_templates(0));
    add(handshake_templates(1));
  } else if (name == "high_five") {
    for (int limb = 0; limb < 3; ++limb) add(high_five_templates(limb));
  } else if (name == "hug") {
    add(hug_templates());
  } else if (name == "push") {
    for (int limb = 0; limb < 3; ++limb) add(push_templates(limb));
  } else if (name == "punch_dodge") {
    for (int s = 0; s < 2; ++s)
      for (int d = 0; d < 4; ++d) add(punch_dodge_templates(s, d));
  } else if (name == "circle_each_other") {
    add(circle_templates(false));
    add(circle_templates(true));
  } else if (name == "chase") {
    add(chase_templates(false));
    add(chase_templates(true));
  } else if (name == "hand_over") {
    add(hand_over_templates(0));
    add(hand_over_templates(1));
  } else {
    throw Error("unknown interaction '" + name + "'");
  }
  return out;
}

}  // namespace umf::corpus
