// BVH export of a Motion on the SMPL-22 skeleton.
//
// The file is in frame H (Y-up, as BVH viewers expect) and metres. The skeleton is
// skeleton_fit(motion) converted to H; every frame is ik_solve_frame against it, written as the
// root position and ZYX Euler angles of every joint's local rotation. The hierarchy is written
// depth first in joint order, and frame values follow that same order.
#include <Eigen/Geometry>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "umf/motion/bvh.h"
#include "umf/motion/error.h"
#include "umf/motion/io.h"
#include "umf/motion/kinematics.h"

namespace umf {
namespace {

using Eigen::Matrix3d;
using Eigen::Quaterniond;
using Eigen::Vector3d;

constexpr double kDegPerRad = 180.0 / std::numbers::pi;

// Below this cos(y) the ZYX decomposition is at gimbal lock (y = +-90 deg): z and x turn about
// the same axis, so z is set to 0 and x takes the whole turn. The error this makes is O(cos y)
// radians, under a micrometre per metre of bone.
constexpr double kGimbalLockCos = 1e-6;

// End Site lengths of the leaf joints, metres: a marker along the leaf's bone that shows the
// joint's extent in viewers (the crown above the head joint, the toes, the hand).
double end_site_length_m(int j) {
  switch (j) {
    case kHead:
      return 0.10;
    case kLeftFoot:
    case kRightFoot:
      return 0.05;
    default:
      return 0.08;  // wrists
  }
}

// "%.6f": micrometres for metres, 1e-6 degrees for angles; far below the 1 mm round trip.
void append_number(std::string& out, double v) {
  char buffer[64];
  const int n = std::snprintf(buffer, sizeof buffer, "%.6f", v == 0.0 ? 0.0 : v);  // no "-0"
  out.append(buffer, static_cast<size_t>(n));
}

void append_vector(std::string& out, const Vector3d& v) {
  for (int i = 0; i < 3; ++i) {
    out += ' ';
    append_number(out, v[i]);
  }
}

bool is_leaf(int j) {
  for (int c = j + 1; c < kNumJoints; ++c)
    if (kParents[c] == j) return false;
  return true;
}

// Writes joint j and its subtree; appends the joints in the order their channels appear.
void write_joint(std::string& out, const Skeleton& skeleton_H, int j, int depth,
                 std::vector<int>& channel_order) {
  const std::string indent(depth, '\t');
  out += indent + (j == kPelvis ? "ROOT " : "JOINT ") + std::string(kJointNames[j]) + "\n";
  out += indent + "{\n" + indent + "\tOFFSET";
  append_vector(out, j == kPelvis ? Vector3d::Zero() : skeleton_H.offsets[j]);
  out += "\n" + indent + "\tCHANNELS ";
  out += j == kPelvis ? "6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n"
                      : "3 Zrotation Yrotation Xrotation\n";
  channel_order.push_back(j);
  for (int c = j + 1; c < kNumJoints; ++c)
    if (kParents[c] == j) write_joint(out, skeleton_H, c, depth + 1, channel_order);
  if (is_leaf(j)) {
    const Vector3d bone = skeleton_H.offsets[j];
    const Vector3d direction = bone.norm() > 1e-9 ? Vector3d(bone.normalized())
                                                  : Vector3d(kRestDirections_H[j]);
    out += indent + "\tEnd Site\n" + indent + "\t{\n" + indent + "\t\tOFFSET";
    append_vector(out, direction * end_site_length_m(j));
    out += "\n" + indent + "\t}\n";
  }
  out += indent + "}\n";
}

Skeleton skeleton_to_yup(const Skeleton& skeleton_W) {
  Skeleton skeleton_H;
  for (int j = 0; j < kNumJoints; ++j) skeleton_H.offsets[j] = zup_to_yup(skeleton_W.offsets[j]);
  return skeleton_H;
}

// Appends one frame line: root position, then ZYX angles of every joint in channel order.
void write_frame(std::string& out, const Motion& motion, int64_t t, const Skeleton& skeleton_H,
                 const std::vector<int>& channel_order) {
  std::array<Vector3d, kNumJoints> p_H;
  for (int j = 0; j < kNumJoints; ++j) p_H[j] = zup_to_yup(motion.joint_d(t, j));
  const Pose pose = ik_solve_frame(skeleton_H, p_H);
  std::string line;
  append_vector(line, pose.p_root);
  for (int j : channel_order) append_vector(line, bvh_euler_zyx_deg(pose.q_local[j]));
  out.append(line, 1, std::string::npos);  // drop the leading blank
  out += '\n';
}

// Shortest text that reads back as the same double, so 1 / fps survives exactly.
std::string shortest(double v) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, v);
  return std::string(buffer, result.ptr);
}

}  // namespace

Vector3d bvh_euler_zyx_deg(const Quaterniond& q) {
  // R = Rz(z) Ry(y) Rx(x):  R(2,0) = -sin y,  R(1,0) / R(0,0) = tan z,  R(2,1) / R(2,2) = tan x
  const Matrix3d R = q.normalized().toRotationMatrix();
  const double cos_y = std::hypot(R(0, 0), R(1, 0));
  const double y = std::atan2(-R(2, 0), cos_y);
  double z = 0.0;
  double x = 0.0;
  if (cos_y > kGimbalLockCos) {
    z = std::atan2(R(1, 0), R(0, 0));
    x = std::atan2(R(2, 1), R(2, 2));
  } else {
    // z = 0: R = Ry(+-90) Rx(x), whose second row is (0, cos x, -sin x)
    x = std::atan2(-R(1, 2), R(1, 1));
  }
  return Vector3d(z, y, x) * kDegPerRad;
}

std::string bvh_from_motion(const Motion& motion) {
  motion_validate(motion, "bvh_from_motion");
  const Skeleton skeleton_H = skeleton_to_yup(skeleton_fit(motion));

  std::string out = "HIERARCHY\n";
  std::vector<int> channel_order;  // joints in the order of their channels
  write_joint(out, skeleton_H, kPelvis, 0, channel_order);
  out += "MOTION\nFrames: " + std::to_string(motion.num_frames()) + "\n";
  out += "Frame Time: " + shortest(1.0 / motion.fps) + "\n";
  for (int64_t t = 0; t < motion.num_frames(); ++t)
    write_frame(out, motion, t, skeleton_H, channel_order);
  return out;
}

void bvh_write(const std::filesystem::path& path, const Motion& motion) {
  write_file_atomic(path, bvh_from_motion(motion));
}

}  // namespace umf
