// Locomotion: path -> gait clock -> footsteps -> pelvis -> foot states -> IK -> Motion.
#include "umf/generator/corpus/locomotion.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <string>

#include "pose_control.h"
#include "umf/motion/error.h"

namespace umf::corpus {

using Eigen::Vector2d;
using Eigen::Vector3d;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
constexpr double kGravity = 9.81;      // m/s^2
constexpr double kPlanReach = 0.99;    // footsteps are planned within this fraction of leg length
constexpr double kToeOffReach = 0.93;  // hip-ankle distance at toe-off, fraction of leg length
constexpr double kMinSwingToe_m = 0.09;  // swing toe peak above the floor, at least
constexpr double kLandReach = 0.975;  // flat landing within this fraction (slack for late swing)
constexpr double kMaxPitch = 75 * kDeg;  // foot bone below horizontal, at most
constexpr double kRollSplit = 0.4;     // stance fraction where landing roll ends and heel-off begins
constexpr double kStartDuty = 0.6;     // jog / run duty factor at rest (walking-like double support)
constexpr double kFirstLiftOff_s = 0.3;  // start standing: the lead foot leaves its spot
constexpr double kStopDelay_s = 0.1;   // end standing: the pelvis stops after the last landing
constexpr double kSettle_s = 0.45;     // ... the weight settles after the last landing
constexpr double kHold_s = 0.25;       // ... and the standing pose is held to the end
// sanity bound on any joint's speed (check_motion): this plus 3 times the path speed, m/s (a
// swing foot moves at up to about twice the body's speed)
constexpr double kMaxJointSpeed_mps = 12.0;

// integral of s5 over [0, u], u clamped to [0, 1] (0.5 at u = 1)
double s5_integral(double u) {
  u = std::clamp(u, 0.0, 1.0);
  const double u2 = u * u;
  return u2 * u2 * (2.5 + u * (-3.0 + u));
}

// quintic smoothstep on [0, 1] (clamped): zero first and second derivatives at both ends
double s5(double u) {
  u = std::clamp(u, 0.0, 1.0);
  return u * u * u * (10.0 + u * (-15.0 + 6.0 * u));
}

// C2 bump on [0, 1], peak 1 at u = 0.5, zero outside
double bump3(double u) {
  if (u <= 0.0 || u >= 1.0) return 0.0;
  const double v = u * (1.0 - u);
  return 64.0 * v * v * v;
}

double wrap_angle(double a) { return std::remainder(a, 2.0 * kPi); }

Vector2d heading_dir(double heading) { return {std::cos(heading), std::sin(heading)}; }
Vector2d left_dir(double heading) { return {-std::sin(heading), std::cos(heading)}; }

struct GaitSpec {
  double duty = 0.6;            // stance fraction of the stride
  double height_frac = 0.97;    // hip-ankle distance at mid-stance, fraction of leg length
                                // (walking: the knee stays off full extension, lower jerk)
  double bob_m = 0.035;         // vertical bob, peak to peak (walking: at least what reach needs)
  bool bob_high_mid_stance = true;  // walking vaults over the stance leg; jog/run compress
  double sway_m = 0.025;        // lateral sway amplitude towards the stance foot, metres
  double yaw_rad = 4 * kDeg;    // pelvis yaw amplitude
  double clearance_m = 0.07;    // toe clearance above its foot-flat height at mid-swing
  double arm_swing_rad = 18 * kDeg;  // shoulder flexion amplitude
  double elbow_rad = 15 * kDeg;      // mean elbow flexion
  double lean_per_mps = 2.0 * kDeg;  // forward torso lean per m/s of forward speed
  double heel_off_rad = 12 * kDeg;   // nominal extra foot pitch at toe-off
  double dorsi_rad = 8 * kDeg;       // mid-swing toe lift (pitch reduction; < 0: toes down)
  double half_width_m = 0.11;        // lateral foot offset from the path, metres
  double plant_back_m = 0.0;         // footsteps further back (landing closer under the body)
};

GaitSpec gait_spec(LocomotionKind kind, Gait gait) {
  GaitSpec spec;
  if (kind == LocomotionKind::kStraight || kind == LocomotionKind::kCurved) {
    if (gait == Gait::kJog) {
      spec.duty = 0.4;
      spec.height_frac = 0.93;
      spec.bob_m = 0.05;
      spec.bob_high_mid_stance = false;
      spec.sway_m = 0.012;
      spec.yaw_rad = 5 * kDeg;
      spec.clearance_m = 0.11;
      spec.arm_swing_rad = 28 * kDeg;
      spec.elbow_rad = 75 * kDeg;
      spec.heel_off_rad = 18 * kDeg;
      spec.dorsi_rad = -10 * kDeg;  // the foot trails the flexed knee
      spec.half_width_m = 0.08;
      spec.plant_back_m = 0.025;
    } else if (gait == Gait::kRun) {
      spec.duty = 0.28;  // with the 1.25 m step (1.05 m before): a lower cadence, lower jerk
      spec.height_frac = 0.91;
      spec.bob_m = 0.07;
      spec.bob_high_mid_stance = false;
      spec.sway_m = 0.008;
      spec.yaw_rad = 6 * kDeg;
      spec.clearance_m = 0.16;
      spec.arm_swing_rad = 38 * kDeg;
      spec.elbow_rad = 90 * kDeg;
      spec.heel_off_rad = 22 * kDeg;
      spec.dorsi_rad = -15 * kDeg;
      spec.half_width_m = 0.07;
      spec.plant_back_m = -0.05;  // forward: the hip does not over-extend behind a long stride
    }
  } else if (kind == LocomotionKind::kBackward) {
    spec.duty = 0.62;
    spec.arm_swing_rad = 10 * kDeg;
    spec.clearance_m = 0.06;
    spec.heel_off_rad = 6 * kDeg;
  } else if (kind == LocomotionKind::kSideways) {
    spec.duty = 0.6;
    spec.sway_m = 0.0;
    spec.yaw_rad = 0.0;
    spec.arm_swing_rad = 4 * kDeg;
    spec.clearance_m = 0.06;
    spec.heel_off_rad = 4 * kDeg;
    spec.dorsi_rad = 4 * kDeg;
  } else if (kind == LocomotionKind::kTurnInPlace) {
    spec.duty = 0.62;
    spec.bob_m = 0.01;
    spec.sway_m = 0.02;
    spec.yaw_rad = 0.0;
    spec.arm_swing_rad = 5 * kDeg;
    spec.clearance_m = 0.05;
    spec.heel_off_rad = 4 * kDeg;
    spec.dorsi_rad = 4 * kDeg;
    spec.half_width_m = 0.12;
  } else {  // idle
    spec.bob_m = 0.0;
    spec.sway_m = 0.02;
    spec.yaw_rad = 0.0;
    spec.arm_swing_rad = 0.0;
    spec.elbow_rad = 10 * kDeg;
    spec.half_width_m = 0.12;
  }
  return spec;
}

// One planted footstep of one foot: stance k spans gait phase [k, k + duty).
struct Footstep {
  Vector3d p_toe_W;          // planted toe joint
  double yaw = 0.0;          // foot heading
  double pitch_land = 0.0;   // extra pitch at landing (toe first), decays to flat by kRollSplit
  double pitch_off = 0.0;    // extra pitch at toe-off (heel-off), rises from kRollSplit
};

class Synthesizer {
 public:
  Synthesizer(const LocomotionParams& params, const GaitStyle& style)
      : params_(params), style_(style), character_(character_make(params.height_factor)),
        spec_(gait_spec(params.kind, params.gait)) {
    const double hf = params.height_factor;
    const bool translating = params.kind != LocomotionKind::kTurnInPlace &&
                             params.kind != LocomotionKind::kIdle;
    speed_ = params.speed_mps > 0 ? params.speed_mps
                                  : locomotion_default_speed(params.kind, params.gait);
    if (!translating) speed_ = 0.0;
    step_ = params.step_length_m > 0
                ? params.step_length_m
                : hf * locomotion_default_step_length(params.kind, params.gait, speed_);
    stride_s_ = translating ? 2.0 * step_ / speed_ : 1.1;
    turn_sign_ = params.turn_left ? 1.0 : -1.0;
    walk_like_ = !(params.kind == LocomotionKind::kStraight || params.kind == LocomotionKind::kCurved) ||
                 params.gait == Gait::kWalk;
    standing_z_ = ctl::standing_pelvis_z(character_);
    plan_transitions(translating);
    half_width_ = hf * spec_.half_width_m + style.stance_width_m;
    if (params.kind == LocomotionKind::kSideways)  // feet never closer than 0.15 m
      half_width_ = std::max(half_width_, 0.5 * (0.15 * hf + step_));
    leg_m_ = std::min(character_.thigh_m[0] + character_.shank_m[0],
                      character_.thigh_m[1] + character_.shank_m[1]);
    // the foot's midpoint sits under the hip at mid-stance
    plant_back_m_ = 0.5 * character_.foot_m[0] * std::cos(character_.foot_flat_pitch_rad[0]) +
                    hf * spec_.plant_back_m;
    fit_pelvis_height();
  }

  double duration() const { return duration_; }
  double distance() const {
    if (params_.kind == LocomotionKind::kTurnInPlace || params_.kind == LocomotionKind::kIdle)
      return 0.0;
    return speed_ * travel(duration_);
  }
  double speed() const { return speed_; }
  Placement start_placement() const { return {params_.start_xy, params_.heading_rad}; }
  Placement end_placement() const { return {path_xy(duration_), path_heading(duration_)}; }

  LocomotionResult run() {
    const int64_t frames = frames_;
    LocomotionResult result;
    result.character = character_;
    result.poses.reserve(frames);
    for (int64_t f = 0; f < frames; ++f) {
      const double t = static_cast<double>(f) / params_.fps;
      Pose pose = upper_body_pose(t);
      for (int s = 0; s < 2; ++s) {
        const Side side = s == 0 ? Side::kLeft : Side::kRight;
        Vector3d p_toe, p_ankle;
        double yaw = 0.0;
        const bool stance = foot_state(s, t, p_toe, p_ankle, yaw);
        if (!stance) soften_reach(s, pose, p_toe, p_ankle);
        const Vector3d pole(std::cos(yaw), std::sin(yaw), 0.0);
        const IkResult leg = pose_leg_ik(character_, pose, side, p_ankle, pole);
        if (!leg.reached && stance) ++result.ik_clamped;
        pose_foot_ik(character_, pose, side, p_toe);
      }
      result.poses.push_back(pose);
    }
    result.motion = motion_from_poses(character_, result.poses, params_.fps);
    check_motion(result);
    return result;
  }

 private:
  // a last guard against a broken synthesis (a garbage height, a non-finite angle): throws
  // Error instead of returning a motion whose joints fly apart. Every pose has unit quaternions
  // and a finite root, the pelvis stays between a deep crouch and a jump off the standing
  // height, bone lengths are the skeleton's and no joint moves implausibly fast.
  void check_motion(const LocomotionResult& result) const {
    const auto bad = [](const std::string& what) { fail("locomotion", "broken motion: " + what); };
    for (const Pose& pose : result.poses) {
      if (!pose.p_root.allFinite()) bad("a non-finite pelvis position");
      if (!(pose.p_root.z() > 0.5 * standing_z_ && pose.p_root.z() < 1.3 * standing_z_))
        bad("pelvis height " + std::to_string(pose.p_root.z()) + " m (standing " +
            std::to_string(standing_z_) + " m)");
      for (const auto& q : pose.q_local)
        if (!q.coeffs().allFinite() || std::abs(q.norm() - 1.0) > 1e-6)
          bad("a non-unit joint rotation");
    }
    const Motion& m = result.motion;
    const double max_speed_mps = kMaxJointSpeed_mps + 3.0 * speed_;
    const double max_step_m = max_speed_mps / params_.fps;
    for (int64_t t = 0; t < m.num_frames(); ++t)
      for (int j = 0; j < kNumJoints; ++j) {
        const Vector3d p = m.joint_d(t, j);
        if (!p.allFinite()) bad("a non-finite joint position");
        if (j > 0 && std::abs((p - m.joint_d(t, kParents[j])).norm() -
                              character_.skeleton.offsets[j].norm()) > 1e-3)
          bad("a bone changes length");
        if (t > 0 && (p - m.joint_d(t - 1, j)).norm() > max_step_m)
          bad("a joint moves faster than " + std::to_string(max_speed_mps) + " m/s");
      }
  }

  // soft IK for a swing foot: beyond the planning reach the ankle target is drawn towards the hip
  // along a saturating curve, so the knee straightens smoothly instead of snapping (the toe moves
  // with the ankle)
  void soften_reach(int s, const Pose& pose, Vector3d& p_toe, Vector3d& p_ankle) const {
    const Vector3d hip = pose.p_root + pose.q_local[kPelvis] *
                                           character_.skeleton.offsets[s == 0 ? kLeftHip : kRightHip];
    const Vector3d d = p_ankle - hip;
    const double soft_start = kPlanReach * leg_m_, full = leg_m_ * 0.9995;
    const double n = d.norm();
    if (n <= soft_start) return;
    const double span = full - soft_start;
    const double n_soft = soft_start + span * (1.0 - std::exp(-(n - soft_start) / span));
    const Vector3d shift = d * (n_soft / n) - d;
    p_ankle += shift;
    p_toe += shift;
  }

  // --- path: ground position of the pelvis and heading at time t (s), analytic for any t
  Vector2d path_xy(double t) const {
    const double h0 = params_.heading_rad;
    const Vector2d start = params_.start_xy;
    const double s = speed_ * travel(t);
    switch (params_.kind) {
      case LocomotionKind::kStraight: return start + s * heading_dir(h0);
      case LocomotionKind::kBackward: return start - s * heading_dir(h0);
      case LocomotionKind::kSideways:
        return start + (params_.move_left ? 1.0 : -1.0) * s * left_dir(h0);
      case LocomotionKind::kCurved: {
        const double r = params_.turn_radius_m;
        const Vector2d centre = start + turn_sign_ * r * left_dir(h0);
        return centre - turn_sign_ * r * left_dir(path_heading(t));
      }
      default: return start;
    }
  }

  double path_heading(double t) const {
    switch (params_.kind) {
      case LocomotionKind::kCurved:
        return params_.heading_rad + turn_sign_ * speed_ / params_.turn_radius_m * travel(t);
      case LocomotionKind::kTurnInPlace:
        return params_.heading_rad + turn_sign_ * params_.turn_rate_rps * travel(t);
      default: return params_.heading_rad;
    }
  }

  // --- starting and stopping
  // activity a(t) in [0, 1]: the fraction of the path speed (turn rate); ramps up from rest over
  // [0, acc_s_] (start standing) and down to rest over [stop_t_ - dec_s_, stop_t_] (end standing)
  double activity(double t) const {
    double a = 1.0;
    if (params_.start_standing) a *= s5(t / acc_s_);
    if (params_.end_standing) a *= 1.0 - s5((t - (stop_t_ - dec_s_)) / dec_s_);
    return a;
  }
  // integral of the activity from 0 to t, seconds (the ramps never overlap)
  double travel(double t) const {
    double u = params_.start_standing ? acc_s_ * s5_integral(t / acc_s_) + std::max(0.0, t - acc_s_)
                                      : t;
    if (params_.end_standing) {
      const double t0 = stop_t_ - dec_s_;
      u -= dec_s_ * s5_integral((t - t0) / dec_s_) + std::max(0.0, t - stop_t_);
    }
    return u;
  }
  // gait weight: 0 in the standing posture, 1 in the full gait (bob, sway, swing, lean)
  double gait_weight(double t) const {
    double g = 1.0;
    if (params_.start_standing) g *= s5(t / acc_s_);
    if (params_.end_standing) g *= 1.0 - s5((t - blend_out_t_) / (still_t_ - blend_out_t_));
    return g;
  }
  bool transitions() const { return params_.start_standing || params_.end_standing; }

  // the ramps, the phase of the first lift-off, the last footsteps and the stop time
  void plan_transitions(bool translating) {
    const double fps = params_.fps;
    acc_nominal_ = translating ? (walk_like_ ? 1.2 : params_.gait == Gait::kJog ? 1.4 : 1.7) : 0.8;
    acc_s_ = dec_s_ = acc_nominal_;
    if (params_.start_standing && stepping()) {
      // the lead foot (from the style's phase) ends its standing stance at kFirstLiftOff_s
      lead_ = style_.phase0 < 0.5 ? 0 : 1;
      phase0_ = duty_at_rest() - kFirstLiftOff_s / stride_s_ - 0.5 * lead_;
      for (int s = 0; s < 2; ++s)
        first_k_[s] = static_cast<int64_t>(std::floor(phase(s, kFirstLiftOff_s)));
    } else {
      phase0_ = style_.phase0;
    }
    const auto frames_for = [&](double duration_s) {
      return static_cast<int64_t>(std::llround(duration_s * fps)) + 1;
    };
    frames_ = frames_for(params_.duration_s);
    const bool by_distance = params_.distance_m > 0.0 && translating;
    if (by_distance) {
      // the shortest clip whose path covers the distance at the nominal speed
      const double ramps = (params_.start_standing ? 0.5 * acc_s_ : 0.0) +
                           (params_.end_standing ? 0.5 * dec_s_ : 0.0);
      double guess = params_.distance_m / speed_ + ramps +
                     (params_.end_standing ? kSettle_s + kHold_s : 0.0);
      frames_ = std::max<int64_t>(frames_for(std::max(guess, 0.5)), 2);
      for (int i = 0; i < 400; ++i) {
        plan_stop(frames_);
        const double end_t = params_.end_standing ? stop_t_ : duration_;
        if (stop_ok_ && speed_ * travel(end_t) >= params_.distance_m) break;
        frames_ += std::max<int64_t>(1, std::llround(0.05 * fps));
      }
      const double end_t = params_.end_standing ? stop_t_ : duration_;
      speed_ = params_.distance_m / travel(end_t);
    } else {
      plan_stop(frames_);
    }
    if (!stop_ok_)
      fail("locomotion", "duration_s too short to start and stop standing (each foot needs a step)");
  }

  // the last footsteps, the stop time and the ramp times for a clip of `frames` frames
  void plan_stop(int64_t frames) {
    duration_ = static_cast<double>(frames - 1) / params_.fps;
    stop_ok_ = true;
    if (!params_.end_standing) {
      stop_t_ = duration_;
      fit_ramps(duration_);
      return;
    }
    still_t_ = duration_ - kHold_s;
    const double land_limit = still_t_ - kSettle_s;
    if (stepping()) {
      double last = -1e9, first = 1e9;
      for (int s = 0; s < 2; ++s) {
        // the latest landing no later than land_limit
        last_k_[s] = static_cast<int64_t>(std::floor(phase(s, land_limit)));
        const double t_land = phase_time(s, static_cast<double>(last_k_[s]));
        last = std::max(last, t_land);
        first = std::min(first, t_land);
        if (params_.start_standing && last_k_[s] <= first_k_[s]) stop_ok_ = false;
      }
      stop_t_ = last + kStopDelay_s;
      blend_out_t_ = std::max(0.0, std::min(first - 0.3, still_t_ - 0.6));
    } else {
      stop_t_ = still_t_ - kSettle_s;
      blend_out_t_ = std::max(0.0, still_t_ - 1.0);
    }
    if (stop_t_ <= 0.2) stop_ok_ = false;
    fit_ramps(stop_t_);
  }

  // shortens the ramps (in proportion) when both do not fit before time `end`
  void fit_ramps(double end) {
    acc_s_ = dec_s_ = acc_nominal_;
    const double need = (params_.start_standing ? acc_s_ : 0.0) + (params_.end_standing ? dec_s_ : 0.0);
    if (need > end && end > 0.0) {
      const double f = end / need;
      acc_s_ *= f;
      dec_s_ *= f;
    }
  }

  // duty factor of jog and run at rest; walking gaits keep theirs
  double duty_at_rest() const { return walk_like_ ? spec_.duty : kStartDuty; }
  // duty factor of stance k of foot s: jog and run blend from walking-like double support at
  // rest to their own duty factor with the speed at the landing
  double duty(int s, int64_t k) const {
    if (walk_like_ || !transitions()) return spec_.duty;
    const double w = activity(phase_time(s, static_cast<double>(k)));
    if (w >= 1.0) return spec_.duty;
    return kStartDuty + (spec_.duty - kStartDuty) * w;
  }
  // footsteps on the standing spots: before the first lift-off and from the last landing on
  bool start_spot(int s, int64_t k) const { return params_.start_standing && k <= first_k_[s]; }
  bool end_spot(int s, int64_t k) const { return params_.end_standing && k >= last_k_[s]; }

  // heel-off weight (0..1) of stance k of foot s at stance fraction u: it rises over the last
  // (1 - kRollSplit) of the stance; on the start spot over that much time before the lift-off,
  // from rest at the earliest (the stance there has no beginning)
  double heel_off_weight(int s, int64_t k, double u) const {
    if (!start_spot(s, k)) return s5((u - kRollSplit) / (1.0 - kRollSplit));
    const double d = duty(s, k);
    const double t = phase_time(s, static_cast<double>(k) + u * d);
    const double lift = phase_time(s, static_cast<double>(k) + d);
    const double begin = std::max(0.0, lift - (1.0 - kRollSplit) * d * stride_s_);
    return s5((t - begin) / (lift - begin));
  }

  // gait phase of foot s (0 left, 1 right); stance k is [k, k + duty)
  double phase(int s, double t) const { return t / stride_s_ + phase0_ + 0.5 * s; }
  double phase_time(int s, double phi) const { return (phi - phase0_ - 0.5 * s) * stride_s_; }

  bool stepping() const { return params_.kind != LocomotionKind::kIdle; }

  // forward speed along the facing (negative when walking backward)
  double forward_speed() const {
    if (params_.kind == LocomotionKind::kBackward) return -speed_;
    if (params_.kind == LocomotionKind::kStraight || params_.kind == LocomotionKind::kCurved)
      return speed_;
    return 0.0;
  }

  // --- pelvis: position and rotation angles at time t
  struct PelvisState {
    Vector3d p_W;
    double heading = 0.0;     // path heading (the body's facing)
    double yaw_osc = 0.0;     // pelvis yaw oscillation about the facing
    double lateral = 0.0;     // lateral bend into a curve
    double tilt = 0.0;        // anterior pelvic tilt
    double g = 1.0;           // gait weight (0: the standing posture)
  };

  PelvisState pelvis_state(double t) const {
    PelvisState state;
    state.heading = path_heading(t);
    const Vector2d left = left_dir(state.heading);
    double z = pelvis_z_ref_, sway = 0.0;
    if (stepping()) {
      const double phi = phase(0, t) - 0.5 * spec_.duty;  // 0 at left mid-stance
      const double bob = bob_depth_ * bob_weight(t);
      z += spec_.bob_high_mid_stance ? -bob : bob;
      sway = spec_.sway_m * style_.sway * std::cos(2.0 * kPi * phi);
      const double direction = forward_speed() < 0 ? -1.0 : 1.0;
      state.yaw_osc = -direction * spec_.yaw_rad * std::cos(2.0 * kPi * phase(0, t));
    } else {
      // weight shift (about 5 s per cycle) and breathing (about 4 s per cycle)
      sway = spec_.sway_m * style_.sway * std::sin(2.0 * kPi * (t / 5.0 + style_.phase0));
      z += 0.003 * std::sin(2.0 * kPi * t / 4.0);
    }
    if (params_.kind == LocomotionKind::kCurved)
      state.lateral = turn_sign_ * 0.5 * std::atan(speed_ * speed_ / (kGravity * params_.turn_radius_m));
    state.tilt = pelvis_tilt();
    if (transitions()) {
      // blend from and to the standing posture
      const double g = gait_weight(t);
      state.g = g;
      z = standing_z_ + g * (z - standing_z_);
      sway *= g;
      state.yaw_osc *= g;
      state.lateral *= activity(t) * activity(t);
      state.tilt = ctl::kPelvisTilt + g * (state.tilt - ctl::kPelvisTilt);
    }
    const Vector2d xy = path_xy(t) + sway * left;
    state.p_W = Vector3d(xy.x(), xy.y(), z);
    return state;
  }

  // 1 at either foot's landing, 0 half a step later (about mid-stance)
  double bob_weight(double t) const {
    return 0.5 * (1.0 + std::cos(4.0 * kPi * phase(0, t)));
  }

  // anterior pelvic tilt, growing with speed
  double pelvis_tilt() const { return 4 * kDeg + 3.0 * kDeg * std::abs(forward_speed()); }

  void set_pelvis(Pose& pose, const PelvisState& state) const {
    JointAngles tilt;
    tilt.flexion_rad = state.tilt;
    tilt.twist_rad = state.yaw_osc;
    pose_set_root(pose, state.p_W, state.heading, tilt);
  }

  Vector3d hip_position(int s, double t) const {
    Pose pose = pose_rest();
    set_pelvis(pose, pelvis_state(t));
    return pose.p_root + pose.q_local[kPelvis] * character_.skeleton.offsets[s == 0 ? kLeftHip : kRightHip];
  }

  // --- footsteps
  // the flat-foot ankle of a footstep from its toe and yaw
  Vector3d ankle_from_toe(int s, const Vector3d& p_toe, double yaw, double pitch) const {
    const double l = character_.foot_m[s];
    const Vector2d f = heading_dir(yaw);
    return {p_toe.x() - l * std::cos(pitch) * f.x(), p_toe.y() - l * std::cos(pitch) * f.y(),
            p_toe.z() + l * std::sin(pitch)};
  }

  // the planned footstep position (no pitch plan) of stance k of foot s; on_path: where a
  // footstep of the gait would be even on a standing spot (for fitting the pelvis height)
  Footstep plant(int s, int64_t k, bool on_path = false) const {
    const double side = s == 0 ? 1.0 : -1.0;
    Footstep step;
    if (!on_path && (start_spot(s, k) || end_spot(s, k) || (!stepping() && transitions()))) {
      // the standing spot at the start or end placement
      const Placement pl = end_spot(s, k) ? end_placement() : start_placement();
      step.yaw = pl.heading_rad;
      step.p_toe_W = Vector3d(pl.p_W.x(), pl.p_W.y(), 0.0) +
                     ctl::heading_rotation(pl.heading_rad) * ctl::toe_H_of(character_, s);
      return step;
    }
    const double t_mid = phase_time(s, static_cast<double>(k) + 0.5 * duty(s, k));
    const double yaw_path = path_heading(t_mid);
    step.yaw = yaw_path + side * style_.toe_out_rad;
    Vector2d xy;
    if (params_.kind == LocomotionKind::kIdle) {
      xy = params_.start_xy + side * half_width_ * left_dir(yaw_path);
    } else {
      xy = path_xy(t_mid) + side * half_width_ * left_dir(yaw_path);
    }
    // toe ahead of the foot's midpoint, midpoint under the hip
    xy += (character_.foot_m[s] * std::cos(character_.foot_flat_pitch_rad[s]) - plant_back_m_) *
          heading_dir(step.yaw);
    step.p_toe_W = Vector3d(xy.x(), xy.y(), character_.toe_height_m);
    return step;
  }

  // smallest extra pitch (0..kMaxPitch - flat) that keeps the ankle within plan reach of the hip
  double required_pitch(int s, const Footstep& step, const Vector3d& p_hip,
                        double reach_frac = kPlanReach) const {
    const double flat = character_.foot_flat_pitch_rad[s];
    const double reach = reach_frac * leg_m_;
    const auto ok = [&](double extra) {
      return (ankle_from_toe(s, step.p_toe_W, step.yaw, flat + extra) - p_hip).norm() <= reach;
    };
    if (ok(0.0)) return 0.0;
    const double max_extra = kMaxPitch - flat;
    double lo = 0.0, hi = -1.0;
    for (int i = 1; i <= 30; ++i) {
      const double e = max_extra * i / 30.0;
      if (ok(e)) { hi = e; break; }
      lo = e;
    }
    if (hi < 0.0) return max_extra;
    for (int i = 0; i < 30; ++i) {
      const double mid = 0.5 * (lo + hi);
      (ok(mid) ? hi : lo) = mid;
    }
    return hi;
  }

  // the toe and foot yaw during the swing from footstep prev to next, u in [0, 1]
  Footstep swing_toe(const Footstep& prev, const Footstep& next, double u,
                     double clearance) const {
    constexpr double kLiftDelay = 0.035;  // the toe rises before it moves forward
    constexpr double kArrive = 0.965;    // ... and is over its footstep before it comes down
    const double w = s5((u - kLiftDelay) / (kArrive - kLiftDelay));
    // the toe is up within the first quarter of the swing and comes down over the last 35 %
    // (the horizontal move is slow while the toe is low: no skating as it lifts off and lands),
    // and its peak is at least kMinSwingToe_m above the floor (small characters too)
    const double rise = s5(u / 0.25) * s5((1.0 - u) / 0.35);
    Footstep toe;
    toe.p_toe_W = prev.p_toe_W + w * (next.p_toe_W - prev.p_toe_W);
    const double lift = std::max(clearance * style_.clearance * params_.height_factor,
                                 kMinSwingToe_m - character_.toe_height_m);
    toe.p_toe_W.z() = character_.toe_height_m + lift * rise;
    toe.yaw = prev.yaw + s5(u) * wrap_angle(next.yaw - prev.yaw);
    return toe;
  }

  const Footstep& footstep(int s, int64_t k) {
    auto it = steps_[s].find(k);
    if (it != steps_[s].end()) return it->second;
    Footstep step = plant(s, k);
    if (stepping()) {
      // pitch plan: landing roll decays over [0, kRollSplit), heel-off rises over (kRollSplit, 1]
      const double max_extra = kMaxPitch - character_.foot_flat_pitch_rad[s];
      double land = 0.0, off = spec_.heel_off_rad;
      constexpr int kSamples = 40;
      const double d = duty(s, k);
      for (int i = 0; i <= kSamples; ++i) {
        const double u = static_cast<double>(i) / kSamples;
        const double t = phase_time(s, static_cast<double>(k) + u * d);
        // at toe-off the knee is already bent (slack for the early swing)
        const double need =
            required_pitch(s, step, hip_position(s, t), i == kSamples ? kToeOffReach : kPlanReach);
        if (need <= 0.0) continue;
        if (u < kRollSplit) {
          const double w = 1.0 - s5(u / kRollSplit);
          land = std::max(land, w > 1e-3 ? need / w : max_extra);
        } else {
          const double w = heel_off_weight(s, k, u);
          off = std::max(off, w > 1e-3 ? need / w : max_extra);
        }
      }
      step.pitch_land = start_spot(s, k) ? 0.0 : std::min(land, max_extra);
      step.pitch_off = end_spot(s, k) ? 0.0 : std::min(off, max_extra);
    }
    return steps_[s].emplace(k, step).first->second;
  }

  // horizontal distance and height difference from the hip to the flat ankle of a footstep
  void hip_to_flat_ankle(int s, const Footstep& step, double t, double& horizontal,
                         double& hip_rel_z) const {
    const Vector3d ankle =
        ankle_from_toe(s, step.p_toe_W, step.yaw, character_.foot_flat_pitch_rad[s]);
    const Vector3d hip = hip_position(s, t);
    horizontal = (ankle - hip).head<2>().norm();
    hip_rel_z = hip.z() - pelvis_state(t).p_W.z();
  }

  // pelvis height: the stance leg at height_frac of its length at mid-stance; walking bobs down
  // in double support as deep as the front foot needs (flat-foot landing), running rises in
  // flight no higher than touch-down and lift-off allow
  void fit_pelvis_height() {
    pelvis_z_ref_ = 0.0;
    bob_depth_ = 0.0;
    const double ankle_z = character_.ankle_height_m;
    const double mid_reach = spec_.height_frac * leg_m_;
    const double reach = kLandReach * leg_m_;
    const auto allowed = [&](double horizontal, double r) {
      return ankle_z + std::sqrt(std::max(r * r - horizontal * horizontal, 0.0));
    };
    const int64_t k_end = static_cast<int64_t>(std::ceil(duration_ / stride_s_)) + 2;
    constexpr double kNoFit_m = 1e8;  // z_ref before any footstep constrains it
    double z_ref = 1e9;
    if (!stepping() && transitions()) {  // standing with sway and breathing
      pelvis_z_ref_ = standing_z_;
      return;
    }
    if (!stepping()) {
      for (int s = 0; s < 2; ++s)
        for (double t = 0.0; t <= duration_ + 0.05; t += 0.05) {
          double h = 0.0, rel = 0.0;
          hip_to_flat_ankle(s, plant(s, 0), t, h, rel);
          z_ref = std::min(z_ref, allowed(h, mid_reach) - rel - pelvis_state(t).p_W.z());
        }
      pelvis_z_ref_ = z_ref;
      return;
    }
    // (the standing spots of starting and stopping are left to the blend with the standing pose)
    for (int s = 0; s < 2; ++s)
      for (int64_t k = -2; k <= k_end; ++k) {
        if (start_spot(s, k) || end_spot(s, k)) continue;
        const double t = phase_time(s, static_cast<double>(k) + 0.5 * duty(s, k));
        double h = 0.0, rel = 0.0;
        hip_to_flat_ankle(s, plant(s, k), t, h, rel);
        z_ref = std::min(z_ref, allowed(h, mid_reach) - rel);
      }
    if (z_ref > kNoFit_m) {
      // no footstep between the standing spots (a short clip: each foot steps once, from its
      // start spot straight to its end spot): the height the gait would have with its
      // footsteps on the path
      for (int s = 0; s < 2; ++s)
        for (int64_t k = -2; k <= k_end; ++k) {
          const double t = phase_time(s, static_cast<double>(k) + 0.5 * duty(s, k));
          double h = 0.0, rel = 0.0;
          hip_to_flat_ankle(s, plant(s, k, /*on_path=*/true), t, h, rel);
          z_ref = std::min(z_ref, allowed(h, mid_reach) - rel);
        }
    }
    if (!(z_ref < kNoFit_m)) fail("locomotion", "no footstep to fit the pelvis height to");
    pelvis_z_ref_ = z_ref;
    double bob = spec_.bob_m * style_.bob;
    double bob_cap = 1e9;
    for (int s = 0; s < 2; ++s)
      for (int64_t k = -2; k <= k_end; ++k) {
        if (start_spot(s, k) || end_spot(s, k)) continue;
        const Footstep step = plant(s, k);
        for (double u : {0.0, 1.0}) {
          const double t = phase_time(s, static_cast<double>(k) + u * duty(s, k));
          const Vector3d d = ankle_from_toe(s, step.p_toe_W, step.yaw,
                                            character_.foot_flat_pitch_rad[s]) -
                             hip_position(s, t);
          if (d.head<2>().dot(heading_dir(path_heading(t))) < -0.1 * params_.height_factor)
            continue;  // a rear foot: heel-off and toe-first landing handle it
          double h = 0.0, rel = 0.0;
          hip_to_flat_ankle(s, step, t, h, rel);
          const double w = bob_weight(t);
          if (w < 0.05) continue;
          const double excess = z_ref + rel - allowed(h, reach);  // > 0: must come down
          if (spec_.bob_high_mid_stance)
            bob = std::max(bob, excess / w);
          else
            bob_cap = std::min(bob_cap, -excess / w);
        }
      }
    bob_depth_ = std::clamp(std::min(bob, bob_cap), 0.0, 0.12 * params_.height_factor);
  }

  // --- foot state at time t: toe and ankle targets and foot yaw
  // returns true in stance
  bool foot_state(int s, double t, Vector3d& p_toe, Vector3d& p_ankle, double& yaw) {
    const double flat = character_.foot_flat_pitch_rad[s];
    if (!stepping()) {
      const Footstep& step = footstep(s, 0);
      p_toe = step.p_toe_W;
      yaw = step.yaw;
      p_ankle = ankle_from_toe(s, p_toe, yaw, flat);
      return true;
    }
    const double phi = phase(s, t);
    int64_t k = static_cast<int64_t>(std::floor(phi));
    double frac = phi - static_cast<double>(k);
    // before the first lift-off and after the last landing: stance on the standing spot
    if (params_.start_standing && k < first_k_[s]) k = first_k_[s], frac = 0.0;
    if (params_.end_standing && k > last_k_[s]) k = last_k_[s], frac = 0.0;
    const Footstep& step = footstep(s, k);
    const double d = duty(s, k);
    double pitch = flat;
    const bool stance = frac < d || end_spot(s, k);
    if (stance) {
      // stance: the toe is planted exactly
      const double u = std::min(frac / d, 1.0);
      p_toe = step.p_toe_W;
      yaw = step.yaw;
      pitch += step.pitch_land * (1.0 - s5(u / kRollSplit)) +
               step.pitch_off * heel_off_weight(s, k, u);
    } else {
      // swing: a smooth arc to the next footstep
      const Footstep next = footstep(s, k + 1);  // copy: the map may grow
      const Footstep& prev = footstep(s, k);
      const double u = (frac - d) / (1.0 - d);
      double clearance = spec_.clearance_m;
      if (!walk_like_ && transitions())  // a walking clearance at rest
        clearance = 0.07 + (clearance - 0.07) * activity(t);
      const Footstep toe = swing_toe(prev, next, u, clearance);
      p_toe = toe.p_toe_W;
      yaw = toe.yaw;
      pitch += prev.pitch_off * (1.0 - s5(u / 0.8)) + next.pitch_land * s5((u - 0.4) / 0.6) -
               spec_.dorsi_rad * bump3(u);
    }
    p_ankle = ankle_from_toe(s, p_toe, yaw, pitch);
    return stance;
  }

  // --- pelvis, spine, neck and arms at time t (legs are left for IK)
  Pose upper_body_pose(double t) const {
    Pose pose = pose_rest();
    const PelvisState state = pelvis_state(t);
    set_pelvis(pose, state);

    // from the gait's angles towards those of the standing pose (build_pose with no controls)
    const bool blend = transitions();
    const double g = state.g;
    const auto set = [&](int j, const JointAngles& gait, const JointAngles& stand) {
      pose_set_angles(pose, j, blend ? ctl::lerp(stand, gait, g) : gait);
    };

    // torso: lean with speed, counter-rotation, lean into curves, breathing
    const double lean = spec_.lean_per_mps * forward_speed() + style_.lean_rad + 2 * kDeg;
    const double breath = 0.012 * std::sin(2.0 * kPi * t / 4.0);
    for (int j : {kSpine1, kSpine2, kSpine3}) {
      JointAngles a;
      a.flexion_rad = (lean - pelvis_tilt()) / 3.0 + (j == kSpine3 ? -breath : 0.0);
      a.abduction_rad = state.lateral / 3.0;
      a.twist_rad = -0.5 * state.yaw_osc;
      set(j, a, JointAngles{(2 * kDeg - ctl::kPelvisTilt) / 3.0, 0.0, 0.0});
    }
    JointAngles neck;
    neck.flexion_rad = -0.8 * lean + 3 * kDeg;
    neck.abduction_rad = -0.6 * state.lateral;
    neck.twist_rad = 0.5 * state.yaw_osc;
    set(kNeck, neck, ctl::deg(1.5));

    // arms: each shoulder swings with the opposite leg
    const double direction = forward_speed() < 0 ? -1.0 : 1.0;
    const double swing = spec_.arm_swing_rad * style_.arm_swing;
    for (int s = 0; s < 2; ++s) {
      const double opposite = stepping() ? std::cos(2.0 * kPi * phase(1 - s, t) - 0.35) : 0.0;
      JointAngles shoulder;
      shoulder.flexion_rad = direction * swing * opposite + 2 * kDeg;
      shoulder.abduction_rad = 7 * kDeg + 0.05 * spec_.elbow_rad;
      set(s == 0 ? kLeftShoulder : kRightShoulder, shoulder, ctl::deg(2.0, 7.5));
      JointAngles elbow;
      elbow.flexion_rad = spec_.elbow_rad + style_.elbow_rad + 0.4 * swing * (1.0 + opposite) * 0.5;
      set(s == 0 ? kLeftElbow : kRightElbow, elbow, ctl::deg(10.0));
      JointAngles collar;
      collar.flexion_rad = 0.15 * direction * swing * opposite;
      set(s == 0 ? kLeftCollar : kRightCollar, collar, JointAngles{});
    }
    return pose;
  }

  LocomotionParams params_;
  GaitStyle style_;
  Character character_;
  GaitSpec spec_;
  double speed_ = 0.0;        // m/s along the path
  double step_ = 0.0;         // step length, metres
  double stride_s_ = 1.0;     // stride period, seconds
  double turn_sign_ = 1.0;    // +1 counter-clockwise
  double half_width_ = 0.1;   // lateral foot offset, metres
  double leg_m_ = 0.8;        // shorter leg's hip -> ankle length
  double plant_back_m_ = 0.0; // ankle behind the hip at mid-stance, metres
  double pelvis_z_ref_ = 0.9;  // pelvis height at mid-stance, metres
  double bob_depth_ = 0.0;     // pelvis bob peak to peak, metres
  bool walk_like_ = true;      // a walking gait (duty and clearance do not change with speed)
  double standing_z_ = 0.9;    // pelvis height of the standing pose, metres
  double phase0_ = 0.0;        // gait phase of the left foot at t = 0
  int64_t frames_ = 0;         // frames of the clip
  double duration_ = 0.0;      // (frames_ - 1) / fps, seconds
  // starting and stopping (see activity, gait_weight)
  int lead_ = 0;               // the foot that lifts off first
  double acc_nominal_ = 1.0;   // speed ramp duration before fitting, seconds
  double acc_s_ = 1.0;         // speed ramp up, seconds
  double dec_s_ = 1.0;         // speed ramp down, seconds
  double stop_t_ = 0.0;        // the path comes to rest, seconds
  double blend_out_t_ = 0.0;   // the gait starts blending out, seconds
  double still_t_ = 0.0;       // the standing pose is held from here, seconds
  bool stop_ok_ = true;        // the clip is long enough for its transitions
  int64_t first_k_[2] = {0, 0};  // stance index on the start spot, per foot
  int64_t last_k_[2] = {0, 0};   // stance index of the landing on the end spot, per foot
  std::map<int64_t, Footstep> steps_[2];
};

void validate(const LocomotionParams& p) {
  const auto bad = [](const std::string& what) { fail("locomotion", what); };
  if (p.distance_m == 0.0 && !(p.duration_s >= 0.5 && p.duration_s <= 60.0))
    bad("duration_s must be in [0.5, 60]");
  if (p.distance_m != 0.0 && !(p.distance_m >= 0.2 && p.distance_m <= 50.0))
    bad("distance_m must be 0 or in [0.2, 50]");
  if (!(p.fps > 0.0 && p.fps <= 240.0)) bad("fps must be in (0, 240]");
  if (!(p.speed_mps >= 0.0 && p.speed_mps <= 8.0)) bad("speed_mps must be in [0, 8]");
  if (!(p.step_length_m >= 0.0 && p.step_length_m <= 2.0)) bad("step_length_m must be in [0, 2]");
  if (p.kind == LocomotionKind::kCurved && !(p.turn_radius_m >= 1.0))
    bad("turn_radius_m must be >= 1");
  if (p.kind == LocomotionKind::kTurnInPlace &&
      !(std::abs(p.turn_rate_rps) > 0.0 && std::abs(p.turn_rate_rps) <= 3.0))
    bad("turn_rate_rps must be in (0, 3]");
}

}  // namespace

double locomotion_default_speed(LocomotionKind kind, Gait gait) {
  switch (kind) {
    case LocomotionKind::kBackward: return 0.9;
    case LocomotionKind::kSideways: return 0.5;
    case LocomotionKind::kTurnInPlace: case LocomotionKind::kIdle: return 0.0;
    default: break;
  }
  return gait == Gait::kWalk ? 1.35 : gait == Gait::kJog ? 2.5 : 3.7;
}

double locomotion_default_step_length(LocomotionKind kind, Gait gait, double speed_mps) {
  double base_m = 0.66, base_speed = 1.35;
  switch (kind) {
    case LocomotionKind::kBackward: base_m = 0.45, base_speed = 0.9; break;
    case LocomotionKind::kSideways: base_m = 0.25, base_speed = 0.5; break;
    case LocomotionKind::kTurnInPlace: case LocomotionKind::kIdle: return 0.0;
    default:
      if (gait == Gait::kJog) base_m = 0.8, base_speed = 2.5;
      if (gait == Gait::kRun) base_m = 1.25, base_speed = 3.7;
  }
  // cadence and step length both grow with speed
  return base_m * std::sqrt(std::max(speed_mps, 0.1) / base_speed);
}

GaitStyle gait_style_sample(nn::Rng& rng) {
  GaitStyle style;
  style.phase0 = rng.uniform();
  style.stance_width_m = rng.uniform(-0.015f, 0.02f);
  style.toe_out_rad = rng.uniform(0.f, 10.f) * kDeg;
  style.arm_swing = rng.uniform(0.7f, 1.3f);
  style.bob = rng.uniform(0.7f, 1.2f);
  style.sway = rng.uniform(0.6f, 1.3f);
  style.lean_rad = rng.uniform(-2.f, 3.f) * kDeg;
  style.clearance = rng.uniform(0.85f, 1.2f);
  style.elbow_rad = rng.uniform(-5.f, 15.f) * kDeg;
  return style;
}

LocomotionParams locomotion_sample_params(LocomotionKind kind, Gait gait, nn::Rng& rng) {
  LocomotionParams p;
  p.kind = kind;
  p.gait = gait;
  const double v = locomotion_default_speed(kind, gait);
  p.speed_mps = v * rng.uniform(0.85f, 1.15f);
  p.turn_radius_m = rng.uniform(2.f, 6.f) * (gait == Gait::kWalk ? 1.0 : 1.5);
  p.turn_left = rng.below(2) == 0;
  p.move_left = rng.below(2) == 0;
  p.turn_rate_rps = rng.uniform(0.6f, 1.5f);
  p.duration_s = rng.uniform(2.f, 10.f);
  p.height_factor = rng.uniform(0.88f, 1.12f);
  p.heading_rad = rng.uniform(-static_cast<float>(kPi), static_cast<float>(kPi));
  p.start_xy = Vector2d(rng.uniform(-2.f, 2.f), rng.uniform(-2.f, 2.f));
  return p;
}

LocomotionResult locomotion_synthesize(const LocomotionParams& params, const GaitStyle& style) {
  validate(params);
  Synthesizer synth(params, style);
  LocomotionResult result = synth.run();
  result.duration_s = synth.duration();
  result.speed_mps = synth.speed();
  result.start_placement = synth.start_placement();
  result.end_placement = synth.end_placement();
  result.distance_m = synth.distance();
  return result;
}

LocomotionResult locomotion_generate(const LocomotionParams& params, nn::Rng& rng) {
  return locomotion_synthesize(params, gait_style_sample(rng));
}

}  // namespace umf::corpus
