// The character rig: scaled skeleton, anatomical joint rotations, two-bone IK, joint ranges.
#include "umf/generator/corpus/rig.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <string>

#include "umf/motion/error.h"

namespace umf::corpus {

using Eigen::AngleAxisd;
using Eigen::Matrix3d;
using Eigen::Quaterniond;
using Eigen::Vector3d;

namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

// +1 for left joints, -1 for right joints, 0 for centre joints.
double joint_side(int joint) {
  switch (joint) {
    case kLeftHip: case kLeftKnee: case kLeftAnkle: case kLeftFoot: case kLeftCollar:
    case kLeftShoulder: case kLeftElbow: case kLeftWrist:
      return 1.0;
    case kRightHip: case kRightKnee: case kRightAnkle: case kRightFoot: case kRightCollar:
    case kRightShoulder: case kRightElbow: case kRightWrist:
      return -1.0;
    default:
      return 0.0;
  }
}

Matrix3d frame_from(const Vector3d& a, const Vector3d& b) {
  Matrix3d frame;
  frame.col(0) = a;
  frame.col(1) = b;
  frame.col(2) = a.cross(b);
  return frame;
}

// A unit vector perpendicular to u, as close as possible to `hint` (hint need not be unit).
Vector3d perpendicular_towards(const Vector3d& u, const Vector3d& hint) {
  Vector3d v = hint - hint.dot(u) * u;
  if (v.norm() < 1e-9) v = u.unitOrthogonal();
  return v.normalized();
}

// Shared two-bone solver. Chain root r (its parent's global rotation G_parent), middle m, end e.
// The middle joint is a hinge about hinge_local (in r's frame); pole_W says where m points.
IkResult two_bone_ik(const Character& character, Pose& pose, int root, int middle, int end,
                     const Vector3d& hinge_local, const Vector3d& target_W,
                     const Vector3d& pole_W, double max_flexion_rad) {
  const Skeleton& skeleton = character.skeleton;
  const auto p = fk_frame(skeleton, pose);
  const auto g = pose_global_rotations(pose);
  const Quaterniond g_parent = g[kParents[root]];
  const Vector3d o1 = skeleton.offsets[middle];
  const Vector3d o2 = skeleton.offsets[end];
  const double l1 = o1.norm(), l2 = o2.norm();

  // middle angle from the law of cosines (the rest chain is straight: theta = 0 is extended)
  Vector3d to_target = target_W - p[root];
  double d = to_target.norm();
  const double cos_theta = (d * d - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
  const double theta = std::acos(std::clamp(cos_theta, std::cos(max_flexion_rad), 1.0));
  const Quaterniond q_middle(AngleAxisd(theta, hinge_local));

  // root rotation: local (chain direction, hinge) -> world (target direction, pole x direction)
  const Vector3d v_local = o1 + q_middle * o2;
  const Vector3d u_local = v_local.normalized();
  if (d < 1e-9) to_target = g_parent * u_local, d = 1.0;
  const Vector3d u_W = to_target / d;
  // hinge_W = pole x u: then local (u x hinge), the side the middle joint bends towards, maps
  // onto the pole's component perpendicular to u (u x (pole x u) = pole_perp)
  Vector3d hinge_W = pole_W.cross(u_W);
  if (hinge_W.norm() < 1e-9) hinge_W = g_parent * hinge_local;  // pole along the chain
  hinge_W = perpendicular_towards(u_W, hinge_W);
  const Vector3d hinge_l = perpendicular_towards(u_local, hinge_local);
  const Matrix3d g_root = frame_from(u_W, hinge_W) * frame_from(u_local, hinge_l).transpose();
  pose.q_local[root] = (g_parent.conjugate() * Quaterniond(g_root)).normalized();
  pose.q_local[middle] = q_middle;

  const auto p_after = fk_frame(skeleton, pose);
  IkResult result;
  result.error_m = (p_after[end] - target_W).norm();
  result.reached = result.error_m < 1e-6;
  return result;
}

JointLimits make_limits(std::array<double, 2> f, std::array<double, 2> a,
                        std::array<double, 2> t) {
  JointLimits limits;
  limits.flexion_deg = f;
  limits.abduction_deg = a;
  limits.twist_deg = t;
  limits.limited = true;
  return limits;
}

std::array<JointLimits, kNumJoints> build_limits() {
  std::array<JointLimits, kNumJoints> limits{};
  const JointLimits spine = make_limits({-25, 40}, {-25, 25}, {-30, 30});
  limits[kSpine1] = limits[kSpine2] = limits[kSpine3] = spine;
  limits[kNeck] = make_limits({-50, 60}, {-40, 40}, {-70, 70});
  limits[kLeftHip] = limits[kRightHip] = make_limits({-30, 125}, {-30, 50}, {-45, 45});
  limits[kLeftKnee] = limits[kRightKnee] = make_limits({0, 150}, {-5, 5}, {-10, 10});
  limits[kLeftAnkle] = limits[kRightAnkle] = make_limits({-85, 35}, {-35, 35}, {-30, 30});
  limits[kLeftCollar] = limits[kRightCollar] = make_limits({-25, 25}, {-20, 35}, {-30, 30});
  limits[kLeftShoulder] = limits[kRightShoulder] = make_limits({-60, 180}, {-30, 180}, {-90, 90});
  limits[kLeftElbow] = limits[kRightElbow] = make_limits({0, 150}, {-10, 10}, {-90, 90});
  return limits;
}

}  // namespace

Character character_make(double height_factor) {
  if (!(height_factor >= kMinHeightFactor && height_factor <= kMaxHeightFactor))
    fail("character_make", "height factor " + std::to_string(height_factor) + " outside [" +
                               std::to_string(kMinHeightFactor) + ", " +
                               std::to_string(kMaxHeightFactor) + "]");
  Character c;
  c.height_factor = height_factor;
  c.skeleton = humanml3d_skeleton(/*zup=*/true, height_factor);
  c.ankle_height_m = kAnkleHeight_m * height_factor;
  c.toe_height_m = kToeHeight_m * height_factor;
  for (int s = 0; s < 2; ++s) {
    const bool left = s == 0;
    c.thigh_m[s] = c.skeleton.offsets[left ? kLeftKnee : kRightKnee].norm();
    c.shank_m[s] = c.skeleton.offsets[left ? kLeftAnkle : kRightAnkle].norm();
    c.foot_m[s] = c.skeleton.offsets[left ? kLeftFoot : kRightFoot].norm();
    c.foot_flat_pitch_rad[s] = std::asin((c.ankle_height_m - c.toe_height_m) / c.foot_m[s]);
    c.upper_arm_m[s] = c.skeleton.offsets[left ? kLeftElbow : kRightElbow].norm();
    c.forearm_m[s] = c.skeleton.offsets[left ? kLeftWrist : kRightWrist].norm();
  }
  return c;
}

JointAxes joint_axes(int joint) {
  assert(joint >= 0 && joint < kNumJoints);
  const double s = joint_side(joint);
  const Vector3d x = Vector3d::UnitX(), y = Vector3d::UnitY(), z = Vector3d::UnitZ();
  switch (joint) {
    case kPelvis: case kSpine1: case kSpine2: case kSpine3: case kNeck: case kHead:
      return {y, -x, z};
    case kLeftKnee: case kRightKnee:
      return {y, s * x, -s * z};
    case kLeftAnkle: case kRightAnkle:
      return {-y, s * z, s * x};
    default:  // hips, collars, shoulders, elbows, leaves
      return {-y, s * x, -s * z};
  }
}

Quaterniond joint_rotation(int joint, const JointAngles& angles) {
  const JointAxes axes = joint_axes(joint);
  return (Quaterniond(AngleAxisd(angles.flexion_rad, axes.flexion)) *
          Quaterniond(AngleAxisd(angles.abduction_rad, axes.abduction)) *
          Quaterniond(AngleAxisd(angles.twist_rad, axes.twist)))
      .normalized();
}

JointAngles joint_angles(int joint, const Quaterniond& q_local) {
  const JointAxes axes = joint_axes(joint);
  // make the basis right-handed by flipping the twist axis (and the twist angle with it)
  Vector3d t = axes.twist;
  double twist_sign = 1.0;
  if (axes.flexion.cross(axes.abduction).dot(t) < 0) t = -t, twist_sign = -1.0;
  Matrix3d basis;
  basis << axes.flexion, axes.abduction, t;
  // R' = B^T R B = Rx(flexion) Ry(abduction) Rz(twist)
  const Matrix3d r = basis.transpose() * q_local.normalized().toRotationMatrix() * basis;
  JointAngles angles;
  angles.abduction_rad = std::asin(std::clamp(r(0, 2), -1.0, 1.0));
  angles.flexion_rad = std::atan2(-r(1, 2), r(2, 2));
  angles.twist_rad = twist_sign * std::atan2(-r(0, 1), r(0, 0));
  return angles;
}

Pose pose_rest() {
  Pose pose;
  pose.p_root.setZero();
  for (auto& q : pose.q_local) q.setIdentity();
  return pose;
}

void pose_set_angles(Pose& pose, int joint, const JointAngles& angles) {
  pose.q_local[joint] = joint_rotation(joint, angles);
}

void pose_set_root(Pose& pose, const Vector3d& p_root_W, double heading_rad,
                   const JointAngles& pelvis_angles) {
  pose.p_root = p_root_W;
  pose.q_local[kPelvis] = (Quaterniond(AngleAxisd(heading_rad, Vector3d::UnitZ())) *
                           joint_rotation(kPelvis, pelvis_angles))
                              .normalized();
}

std::array<Quaterniond, kNumJoints> pose_global_rotations(const Pose& pose) {
  std::array<Quaterniond, kNumJoints> g;
  for (int j = 0; j < kNumJoints; ++j)
    g[j] = kParents[j] < 0 ? pose.q_local[j] : g[kParents[j]] * pose.q_local[j];
  return g;
}

IkResult pose_leg_ik(const Character& character, Pose& pose, Side side,
                     const Vector3d& p_ankle_W, const Vector3d& knee_pole_W) {
  const bool left = side == Side::kLeft;
  // knee flexion is about +Y (the shank swings back), so the knee bends forward: its pole
  return two_bone_ik(character, pose, left ? kLeftHip : kRightHip, left ? kLeftKnee : kRightKnee,
                     left ? kLeftAnkle : kRightAnkle, Vector3d::UnitY(), p_ankle_W, knee_pole_W,
                     150.0 * kDeg);
}

IkResult pose_arm_ik(const Character& character, Pose& pose, Side side,
                     const Vector3d& p_wrist_W, const Vector3d& elbow_pole_W) {
  const bool left = side == Side::kLeft;
  // elbow flexion is about -Y (the forearm swings forward), so the elbow points backward
  return two_bone_ik(character, pose, left ? kLeftShoulder : kRightShoulder,
                     left ? kLeftElbow : kRightElbow, left ? kLeftWrist : kRightWrist,
                     -Vector3d::UnitY(), p_wrist_W, elbow_pole_W, 150.0 * kDeg);
}

IkResult pose_foot_ik(const Character& character, Pose& pose, Side side, const Vector3d& p_toe_W) {
  const bool left = side == Side::kLeft;
  const int ankle = left ? kLeftAnkle : kRightAnkle;
  const int toe = left ? kLeftFoot : kRightFoot;
  const auto p = fk_frame(character.skeleton, pose);
  const auto g = pose_global_rotations(pose);
  Vector3d forward_W = p_toe_W - p[ankle];
  if (forward_W.norm() < 1e-9) forward_W = g[ankle] * Vector3d::UnitX();
  forward_W.normalize();
  // lateral axis horizontal (no roll); local frame: toe offset along +X, lateral +Y
  const Vector3d lateral_W = perpendicular_towards(forward_W, Vector3d::UnitZ().cross(forward_W));
  const Vector3d forward_local = character.skeleton.offsets[toe].normalized();
  const Vector3d lateral_local = perpendicular_towards(forward_local, Vector3d::UnitY());
  const Matrix3d g_ankle =
      frame_from(forward_W, lateral_W) * frame_from(forward_local, lateral_local).transpose();
  pose.q_local[ankle] = (g[kParents[ankle]].conjugate() * Quaterniond(g_ankle)).normalized();
  IkResult result;
  result.error_m = (fk_frame(character.skeleton, pose)[toe] - p_toe_W).norm();
  result.reached = result.error_m < 1e-6;
  return result;
}

const JointLimits& joint_limits(int joint) {
  static const std::array<JointLimits, kNumJoints> limits = build_limits();
  assert(joint >= 0 && joint < kNumJoints);
  return limits[joint];
}

std::vector<int> pose_range_violations(const Pose& pose, double tolerance_deg) {
  std::vector<int> violations;
  for (int j = 0; j < kNumJoints; ++j) {
    const JointLimits& limits = joint_limits(j);
    if (!limits.limited) continue;
    const JointAngles a = joint_angles(j, pose.q_local[j]);
    const auto outside = [tolerance_deg](double angle_rad, const std::array<double, 2>& range) {
      const double deg = angle_rad / kDeg;
      return deg < range[0] - tolerance_deg || deg > range[1] + tolerance_deg;
    };
    if (outside(a.flexion_rad, limits.flexion_deg) ||
        outside(a.abduction_rad, limits.abduction_deg) || outside(a.twist_rad, limits.twist_deg))
      violations.push_back(j);
  }
  return violations;
}

Motion motion_from_poses(const Character& character, const std::vector<Pose>& poses, double fps) {
  Motion motion(static_cast<int64_t>(poses.size()), fps);
  for (size_t t = 0; t < poses.size(); ++t) {
    const auto p = fk_frame(character.skeleton, poses[t]);
    for (int j = 0; j < kNumJoints; ++j) motion.joint(static_cast<int64_t>(t), j) = p[j].cast<float>();
  }
  return motion;
}

}  // namespace umf::corpus
