// The hinge table: axis orders, anatomical limits, names and the angle decomposition.
#include "umf/retarget/hinges.h"

#include <cassert>
#include <cmath>
#include <numbers>

namespace umf {
namespace {

using Eigen::Matrix3d;
using Eigen::Quaterniond;
using Eigen::Vector3d;

constexpr int kX = 0, kY = 1, kZ = 2;
constexpr char kAxisNames[3] = {'x', 'y', 'z'};

// Twist axis (the rest direction of the bone a joint turns) per joint; -1 for the pelvis.
constexpr std::array<int, kNumJoints> kTwistAxis = {
    -1, kZ, kZ,  // pelvis, hips
    kZ, kZ, kZ,  // spine1, knees
    kZ, kX, kX,  // spine2, ankles
    kZ, kX, kX,  // spine3, feet (toes)
    kX, kZ, kZ,  // neck, collars
    kX, kZ, kZ,  // head, shoulders
    kZ, kZ,      // elbows
    kZ, kZ};     // wrists

// Limits in degrees per axis (x, y, z) for the centre and left joints, [lo, hi]; right joints
// mirror them (x and z change sign under the left-right mirror y -> -y, y does not).
struct AxisLimits {
  std::array<std::array<double, 2>, 3> deg;  // [axis][lo, hi]
};

// See retarget/README.md for the meaning of every axis (flexion, abduction, twist).
std::array<AxisLimits, kNumJoints> left_limits() {
  std::array<AxisLimits, kNumJoints> t{};
  t[kSpine1] = t[kSpine2] = t[kSpine3] = {{{{-40, 40}, {-45, 90}, {-50, 50}}}};
  t[kNeck] = {{{{-60, 60}, {-160, 20}, {-70, 70}}}};  // rest head bone points forward: upright is y ~ -70
  t[kHead] = {{{{-50, 50}, {-60, 60}, {-50, 50}}}};
  t[kLeftHip] = {{{{-50, 90}, {-150, 50}, {-70, 70}}}};
  t[kLeftKnee] = {{{{-40, 40}, {-10, 165}, {-60, 60}}}};
  t[kLeftAnkle] = {{{{-50, 50}, {-60, 90}, {-70, 70}}}};
  t[kLeftFoot] = {{{{-30, 30}, {-70, 50}, {-30, 30}}}};
  t[kLeftCollar] = {{{{-30, 150}, {-60, 60}, {-60, 60}}}};  // rest shoulder hangs below the collar: real is x ~ +60..+120
  t[kLeftShoulder] = {{{{-150, 150}, {-180, 180}, {-90, 90}}}};
  t[kLeftElbow] = {{{{-60, 60}, {-170, 30}, {-90, 90}}}};
  t[kLeftWrist] = {{{{-80, 80}, {-80, 80}, {-90, 90}}}};
  return t;
}

std::array<Hinge, kNumHinges> build_hinges() {
  const auto left = left_limits();
  std::array<Hinge, kNumHinges> hinges{};
  int h = 0;
  for (int j : humanoid_body_order()) {
    if (j == kPelvis) continue;
    const int m = kMirror[j];
    const bool right = m != j && std::string_view(kJointNames[j]).starts_with("right_");
    const AxisLimits& src = right ? left[m] : left[j];
    for (int axis : hinge_axis_order(j)) {
      double lo = src.deg[axis][0], hi = src.deg[axis][1];
      if (right && axis != kY) {
        const double l = lo;
        lo = -hi;
        hi = -l;
      }
      hinges[h++] = {j, axis, lo * std::numbers::pi / 180.0, hi * std::numbers::pi / 180.0};
    }
  }
  assert(h == kNumHinges);
  return hinges;
}

Vector3d unit_axis(int axis) { return Vector3d::Unit(axis); }

void depth_first(int j, std::array<int, kNumJoints>& order, int& n) {
  order[n++] = j;
  for (int c = j + 1; c < kNumJoints; ++c)
    if (kParents[c] == j) depth_first(c, order, n);
}

}  // namespace

const std::array<int, kNumJoints>& humanoid_body_order() {
  static const std::array<int, kNumJoints> order = [] {
    std::array<int, kNumJoints> o{};
    int n = 0;
    depth_first(kPelvis, o, n);
    assert(n == kNumJoints);
    return o;
  }();
  return order;
}

const std::array<Hinge, kNumHinges>& humanoid_hinges() {
  static const std::array<Hinge, kNumHinges> hinges = build_hinges();
  return hinges;
}

std::array<int, 3> hinge_axis_order(int joint) {
  assert(joint >= 1 && joint < kNumJoints);
  const int t = kTwistAxis[joint];
  if (t == kZ) return {kX, kZ, kY};
  if (t == kX) return {kY, kX, kZ};
  return {kX, kY, kZ};
}

std::string hinge_name(const Hinge& hinge, const std::string& prefix) {
  return prefix + std::string(kJointNames[hinge.joint]) + "_" + kAxisNames[hinge.axis];
}

std::vector<std::string> humanoid_qpos_names(const std::string& prefix) {
  std::vector<std::string> names;
  for (const char* n : {"root_x", "root_y", "root_z", "root_qw", "root_qx", "root_qy", "root_qz"})
    names.push_back(prefix + n);
  for (const Hinge& h : humanoid_hinges()) names.push_back(hinge_name(h, prefix));
  return names;
}

std::vector<std::string> humanoid_qvel_names(const std::string& prefix) {
  std::vector<std::string> names;
  for (const char* n : {"root_vx", "root_vy", "root_vz", "root_wx", "root_wy", "root_wz"})
    names.push_back(prefix + n);
  for (const Hinge& h : humanoid_hinges()) names.push_back(hinge_name(h, prefix));
  return names;
}

std::vector<std::string> humanoid_actuator_names(const std::string& prefix) {
  std::vector<std::string> names;
  for (const Hinge& h : humanoid_hinges()) names.push_back(hinge_name(h, prefix));
  return names;
}

Quaterniond hinge_rotation(int joint, const Vector3d& angles_xyz_rad) {
  Quaterniond q = Quaterniond::Identity();
  for (int axis : hinge_axis_order(joint))
    q = q * Quaterniond(Eigen::AngleAxisd(angles_xyz_rad[axis], unit_axis(axis)));
  return q.normalized();
}

Vector3d hinge_angles(int joint, const Quaterniond& q_local) {
  // R = R_i(a) R_j(b) R_k(c) with (i, j, k) the hinge order; s = +1 for cyclic orders
  const auto [i, j, k] = hinge_axis_order(joint);
  const double s = ((j - i + 3) % 3 == 1) ? 1.0 : -1.0;
  const Matrix3d R = q_local.normalized().toRotationMatrix();
  const double sb = std::clamp(s * R(i, k), -1.0, 1.0);
  double a, b = std::asin(sb), c;
  if (std::abs(sb) < 1.0 - 1e-12) {
    a = std::atan2(-s * R(j, k), R(k, k));
    c = std::atan2(-s * R(i, j), R(i, i));
  } else {  // gimbal lock: only a + c (or a - c) is defined; put it all in a
    a = std::atan2(s * R(k, j), R(j, j));
    c = 0.0;
  }
  Vector3d out;
  out[i] = a;
  out[j] = b;
  out[k] = c;
  return out;
}

}  // namespace umf
