// The shared pose-control rig of the corpus generators (see pose_control.h).
#include "pose_control.h"

#include <algorithm>
#include <cmath>

namespace umf::corpus::ctl {

// ---- profiles ------------------------------------------------------------------------------

// quintic smoothstep of u clamped to [0, 1] (zero velocity and acceleration at both ends)
double s5(double u) {
  u = std::clamp(u, 0.0, 1.0);
  return u * u * u * (10.0 + u * (-15.0 + 6.0 * u));
}
// 0 before t0, rising to 1 over duration d
double ramp(double t, double t0, double d) { return s5((t - t0) / d); }
// up over rise from t0, hold, down over fall
double pulse(double t, double t0, double rise, double hold, double fall) {
  return ramp(t, t0, rise) * (1.0 - ramp(t, t0 + rise + hold, fall));
}

double side_sign(int s) { return s == 0 ? 1.0 : -1.0; }  // +1 left (+Y), -1 right

// arms an action uses: the limb, or both
std::vector<int> limb_sides(Limb limb) {
  if (limb == Limb::kBoth) return {0, 1};
  return {limb == Limb::kLeft ? 0 : 1};
}
int limb_side(Limb limb) { return limb == Limb::kLeft ? 0 : 1; }

JointAngles operator+(const JointAngles& a, const JointAngles& b) {
  return {a.flexion_rad + b.flexion_rad, a.abduction_rad + b.abduction_rad,
          a.twist_rad + b.twist_rad};
}
JointAngles lerp(const JointAngles& a, const JointAngles& b, double w) {
  return {a.flexion_rad + w * (b.flexion_rad - a.flexion_rad),
          a.abduction_rad + w * (b.abduction_rad - a.abduction_rad),
          a.twist_rad + w * (b.twist_rad - a.twist_rad)};
}
JointAngles deg(double flexion, double abduction, double twist) {
  return {flexion * kDeg, abduction * kDeg, twist * kDeg};
}
JointAngles scaled(const JointAngles& a, double w) {
  return {w * a.flexion_rad, w * a.abduction_rad, w * a.twist_rad};
}

// ---- the frame builder ----------------------------------------------------------------------

Matrix3d heading_rotation(double heading) {
  return AngleAxisd(heading, Vector3d::UnitZ()).toRotationMatrix();
}

// the flat-foot ankle from the toe, the foot yaw and its pitch below horizontal
Vector3d ankle_from_toe(const Character& ch, int s, const Vector3d& p_toe, double yaw,
                        double pitch) {
  const double l = ch.foot_m[s];
  return {p_toe.x() - l * std::cos(pitch) * std::cos(yaw),
          p_toe.y() - l * std::cos(pitch) * std::sin(yaw), p_toe.z() + l * std::sin(pitch)};
}

Vector3d toe_H_of(const Character& ch, int s) {
  const double half_width = kHalfWidth * ch.height_factor;
  // the foot's midpoint under the hip
  const double forward = 0.5 * ch.foot_m[s] * std::cos(ch.foot_flat_pitch_rad[s]);
  return {forward, side_sign(s) * half_width, ch.toe_height_m};
}

// neutral standing pelvis height: each hip kStandReach of the leg from its flat ankle
double standing_pelvis_z(const Character& ch) {
  Pose pose = pose_rest();
  pose_set_root(pose, Vector3d::Zero(), 0.0, JointAngles{kPelvisTilt, 0.0, 0.0});
  double z = 1e9;
  for (int s = 0; s < 2; ++s) {
    const Vector3d hip = pose.q_local[kPelvis] * ch.skeleton.offsets[s == 0 ? kLeftHip : kRightHip];
    const Vector3d ankle = ankle_from_toe(ch, s, toe_H_of(ch, s), 0.0, ch.foot_flat_pitch_rad[s]);
    const double horizontal = (ankle - hip).head<2>().norm();
    const double reach = kStandReach * (ch.thigh_m[s] + ch.shank_m[s]);
    z = std::min(z, ankle.z() + std::sqrt(reach * reach - horizontal * horizontal) - hip.z());
  }
  return z;
}

// builds the pose of one frame from its controls
Pose build_pose(const Ctx& c, const Placement& pl, const Ctl& d) {
  const Character& ch = *c.ch;
  const Matrix3d R_WH = heading_rotation(pl.heading_rad);
  const Vector3d o_W(pl.p_W.x(), pl.p_W.y(), 0.0);
  const Vector3d forward_W = R_WH.col(0), left_W = R_WH.col(1);
  Pose pose = pose_rest();

  // pelvis and spine
  const Vector3d p_root_W = o_W + R_WH * (Vector3d(0.0, 0.0, c.pelvis_z) + d.pelvis_H);
  pose_set_root(pose, p_root_W, pl.heading_rad, JointAngles{kPelvisTilt, 0.0, 0.0} + d.pelvis);
  for (int j : {kSpine1, kSpine2, kSpine3}) {
    const JointAngles base{(2 * kDeg - kPelvisTilt) / 3.0, 0.0, 0.0};
    pose_set_angles(pose, j, base + scaled(d.spine, (1.0 + 0.15 * c.style) / 3.0));
  }
  pose_set_angles(pose, kNeck, deg(1.5) + scaled(d.neck, 1.0 + 0.25 * c.style));

  // arms: neutral + angles, then blended towards an IK solution
  for (int s = 0; s < 2; ++s) {
    const ArmCtl& a = d.arm[s];
    const int collar = s == 0 ? kLeftCollar : kRightCollar;
    const int shoulder = s == 0 ? kLeftShoulder : kRightShoulder;
    const int elbow = s == 0 ? kLeftElbow : kRightElbow;
    pose_set_angles(pose, collar, a.collar);
    JointAngles sh = deg(2.0, 7.5) + a.shoulder;
    JointAngles el = deg(10.0) + a.elbow;
    if (a.ik_w > 0.0) {
      Pose solved = pose;
      const Vector3d pole_H(a.pole_H.x(), side_sign(s) * a.pole_H.y(), a.pole_H.z());
      pose_arm_ik(ch, solved, s == 0 ? Side::kLeft : Side::kRight, o_W + R_WH * a.wrist_H,
                  R_WH * pole_H);
      sh = lerp(sh, joint_angles(shoulder, solved.q_local[shoulder]), a.ik_w);
      el = lerp(el, joint_angles(elbow, solved.q_local[elbow]), a.ik_w);
    }
    pose_set_angles(pose, shoulder, sh);
    pose_set_angles(pose, elbow, el);
  }

  // legs: toe and flat ankle targets by IK, then a free leg's extra angles
  for (int s = 0; s < 2; ++s) {
    const LegCtl& l = d.leg[s];
    const Side side = s == 0 ? Side::kLeft : Side::kRight;
    const Vector3d p_toe = o_W + R_WH * (c.toe_H[s] + l.lift_H);
    const double pitch = ch.foot_flat_pitch_rad[s] + l.heel_rad;
    const Vector3d p_ankle = ankle_from_toe(ch, s, p_toe, pl.heading_rad, pitch);
    const Vector3d pole = forward_W + side_sign(s) * l.knee_out * left_W;
    pose_leg_ik(ch, pose, side, p_ankle, pole);
    pose_foot_ik(ch, pose, side, p_toe);
    const int hip = s == 0 ? kLeftHip : kRightHip;
    const int knee = s == 0 ? kLeftKnee : kRightKnee;
    const int ankle = s == 0 ? kLeftAnkle : kRightAnkle;
    const auto add = [&](int j, const JointAngles& delta) {
      if (delta.flexion_rad == 0.0 && delta.abduction_rad == 0.0 && delta.twist_rad == 0.0) return;
      pose_set_angles(pose, j, joint_angles(j, pose.q_local[j]) + delta);
    };
    add(hip, l.hip);
    add(knee, l.knee);
    add(ankle, l.ankle);
  }
  return pose;
}

// ---- jumps: the pelvis and foot heights of crouch, push-off, flight and landing -------------

JumpPlan jump_plan(double t0, double apex_m, double depth_m, double tempo) {
  JumpPlan j;
  j.t0 = t0;
  j.depth = depth_m;
  // the flight does not depend on the tempo; the crouch and the recovery do, a little
  j.crouch_s = 0.45 / std::sqrt(tempo);
  j.v0 = std::sqrt(2.0 * kGravity * apex_m);
  j.push_s = 2.0 * depth_m / j.v0;
  j.flight_s = 2.0 * j.v0 / kGravity;
  j.absorb_s = 2.0 * depth_m / j.v0;
  j.rise_s = 0.5 / std::sqrt(tempo);
  return j;
}

// The state of a jump at t: the pelvis offset; the flight height (the toes rise with the pelvis);
// tuck (0..1, the feet rise further as the knees fold; zero velocity at take-off and landing);
// heel_m, the rise of the ankles by heel raise: during the push it grows as s^4 to half the
// crouch depth, so at take-off the ankles already move at the take-off speed and the knees stop
// extending smoothly; the feet stay pointed in flight and the heels come down as the landing is
// absorbed (toe first).

JumpState jump_state(const JumpPlan& j, double t) {
  JumpState st;
  const double heel_max = 0.5 * j.depth;
  double u = t - j.t0;
  if (u <= 0.0) return st;
  if (u < j.crouch_s) {
    st.pelvis_dz = -j.depth * s5(u / j.crouch_s);
    return st;
  }
  u -= j.crouch_s;
  if (u < j.push_s) {
    const double s = u / j.push_s;
    st.pelvis_dz = -j.depth * (1.0 - s * s);
    st.heel_m = heel_max * s * s * s * s;
    return st;
  }
  u -= j.push_s;
  if (u < j.flight_s) {
    const double w = u / j.flight_s;
    st.flight = j.v0 * u - 0.5 * kGravity * u * u;
    st.pelvis_dz = st.flight;
    st.tuck = 16.0 * w * w * (1.0 - w) * (1.0 - w);
    st.heel_m = heel_max;
    return st;
  }
  u -= j.flight_s;
  if (u < j.absorb_s) {
    const double s = 1.0 - u / j.absorb_s;
    st.pelvis_dz = -j.depth * (1.0 - s * s);
    st.heel_m = heel_max * s * s * s * s;
    return st;
  }
  u -= j.absorb_s;
  st.pelvis_dz = -j.depth * (1.0 - s5(u / j.rise_s));
  return st;
}

// the extra foot pitch about the toe that raises the ankle by rise_m
double heel_pitch(const Character& ch, int s, double rise_m) {
  const double flat = ch.foot_flat_pitch_rad[s];
  return std::asin(std::min(1.0, std::sin(flat) + rise_m / ch.foot_m[s])) - flat;
}

// ---- the actions ----------------------------------------------------------------------------

// uniform in [lo, hi) and integer in [lo, hi]
double uni(nn::Rng& rng, double lo, double hi) {
  return rng.uniform(static_cast<float>(lo), static_cast<float>(hi));
}
int uni_int(nn::Rng& rng, int lo, int hi) {
  return lo + static_cast<int>(rng.below(static_cast<uint64_t>(hi - lo + 1)));
}
Ctx ctx_make(const Character& ch, const ActionParams& p, double duration_s, double style) {
  Ctx c;
  c.ch = &ch;
  c.p = p;
  c.hf = ch.height_factor;
  c.duration_s = duration_s;
  c.style = style;
  c.pelvis_z = standing_pelvis_z(ch);
  c.arm_m = std::min(ch.upper_arm_m[0] + ch.forearm_m[0], ch.upper_arm_m[1] + ch.forearm_m[1]);
  c.half_width = kHalfWidth * c.hf;
  for (int s = 0; s < 2; ++s) c.toe_H[s] = toe_H_of(ch, s);
  const Pose stand = build_pose(c, Placement{}, Ctl{});
  const auto p_W = fk_frame(ch.skeleton, stand);
  c.shoulder_H[0] = p_W[kLeftShoulder];
  c.shoulder_H[1] = p_W[kRightShoulder];
  return c;
}

}  // namespace umf::corpus::ctl
