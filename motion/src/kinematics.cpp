// Forward and inverse kinematics of the 22-joint skeleton (see kinematics.h).
//
// J = 22 joints, T = frames. Everything is computed in double precision; Motion stores float.
#include "umf/motion/kinematics.h"

#include <Eigen/SVD>
#include <cassert>
#include <cmath>

#include "umf/motion/error.h"

namespace umf {
namespace {

using Eigen::Matrix3d;
using Eigen::Quaterniond;
using Eigen::Vector3d;

// Bone vectors shorter than this (metres) carry no direction: the joint keeps its parent's
// rotation.
constexpr double kMinBoneLength_m = 1e-9;

// Children of every joint, derived once from kParents (at most 3 children per joint).
struct ChildTable {
  std::array<std::array<int, 3>, kNumJoints> child;  // (J, 3) child indices, first `count` valid
  std::array<int, kNumJoints> count;                 // (J) number of children
};

const ChildTable& child_table() {
  static const ChildTable table = [] {
    ChildTable t{};
    t.count.fill(0);
    for (int j = 1; j < kNumJoints; ++j) {
      const int parent = kParents[j];
      assert(t.count[parent] < 3);
      t.child[parent][t.count[parent]++] = j;
    }
    return t;
  }();
  return table;
}

// Rotation R that best maps directions a_i onto directions b_i: argmin sum_i |R a_i - b_i|^2 over
// unit vectors (Kabsch). H = sum_i b_i a_i^T = U S V^T gives R = U diag(1, 1, d) V^T with
// d = sign(det(U V^T)), so that R is a rotation and never a reflection.
// Returns false when the directions are (nearly) collinear: then no unique rotation exists.
bool rotation_fit(const Vector3d* a, const Vector3d* b, int n, Matrix3d& R) {
  Matrix3d H = Matrix3d::Zero();
  for (int i = 0; i < n; ++i) H += b[i].normalized() * a[i].normalized().transpose();
  const Eigen::JacobiSVD<Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Vector3d s = svd.singularValues();  // descending
  // two independent directions are enough; with one the rotation about it is undetermined
  if (!(s(1) > 1e-9 * s(0)) || !(s(0) > 0.0)) return false;
  const Matrix3d U = svd.matrixU();
  const Matrix3d V = svd.matrixV();
  Vector3d d(1.0, 1.0, (U * V.transpose()).determinant() < 0.0 ? -1.0 : 1.0);
  R = U * d.asDiagonal() * V.transpose();
  return true;
}

// Local rotation of joint j (relative to G_parent) that aligns its child offsets with the observed
// child vectors v_W = p_child - p_j. Children with a zero-length offset or vector are ignored.
Quaterniond local_rotation(const Skeleton& skeleton, const std::array<Vector3d, kNumJoints>& p,
                           int j, const Quaterniond& G_parent) {
  const ChildTable& table = child_table();
  std::array<Vector3d, 3> offsets;  // child offsets in j's frame
  std::array<Vector3d, 3> v_P;      // observed child vectors in the parent's frame
  int n = 0;
  for (int k = 0; k < table.count[j]; ++k) {
    const int c = table.child[j][k];
    const Vector3d v = p[c] - p[j];
    if (v.norm() < kMinBoneLength_m || skeleton.offsets[c].norm() < kMinBoneLength_m) continue;
    offsets[n] = skeleton.offsets[c];
    v_P[n] = G_parent.conjugate() * v;
    ++n;
  }
  if (n == 0) return Quaterniond::Identity();  // leaf or degenerate: keep the parent's rotation
  if (n >= 2) {
    Matrix3d R;
    if (rotation_fit(offsets.data(), v_P.data(), n, R)) return Quaterniond(R).normalized();
  }
  // one child (or collinear children): swing only, no twist
  return rotation_between(offsets[0], v_P[0]);
}

}  // namespace

Skeleton humanml3d_skeleton(bool zup, double scale) {
  Skeleton skeleton;
  for (int j = 0; j < kNumJoints; ++j) {
    const Vector3d offset_H = kRestDirections_H[j] * (kRestBoneLengths_m[j] * scale);
    skeleton.offsets[j] = zup ? yup_to_zup(offset_H) : offset_H;
  }
  return skeleton;
}

Skeleton skeleton_fit(const Motion& motion) {
  const int64_t T = motion.num_frames();
  if (T < 1) fail("skeleton_fit", "motion has zero frames");
  const ChildTable& table = child_table();

  // bone lengths: mean over frames of |p_j - p_parent|
  std::array<double, kNumJoints> length_m{};
  for (int64_t t = 0; t < T; ++t)
    for (int j = 1; j < kNumJoints; ++j)
      length_m[j] += (motion.joint_d(t, j) - motion.joint_d(t, kParents[j])).norm();
  for (double& l : length_m) l /= static_cast<double>(T);

  // single-child bones: HumanML3D rest directions (in W) with the fitted lengths
  Skeleton skeleton;
  skeleton.offsets[kPelvis] = Vector3d::Zero();
  for (int j = 1; j < kNumJoints; ++j)
    skeleton.offsets[j] = yup_to_zup(kRestDirections_H[j]) * length_m[j];

  // children of multi-child joints: the motion's own geometry, averaged in the joint's frame.
  // G_t aligns the rest directions with frame t, so G_t^-1 (p_c - p_j) is the child vector in a
  // frame that moves with the joint; for rigid motion it is the same vector in every frame.
  for (int j = 0; j < kNumJoints; ++j) {
    const int n = table.count[j];
    if (n < 2) continue;
    std::array<Vector3d, 3> rest_W, v_W;
    for (int k = 0; k < n; ++k) rest_W[k] = yup_to_zup(kRestDirections_H[table.child[j][k]]);
    std::array<Vector3d, 3> sum_J;  // sum over frames of the child vectors in j's frame
    sum_J.fill(Vector3d::Zero());
    int64_t used = 0;
    for (int64_t t = 0; t < T; ++t) {
      for (int k = 0; k < n; ++k)
        v_W[k] = motion.joint_d(t, table.child[j][k]) - motion.joint_d(t, j);
      Matrix3d G_t;
      if (!rotation_fit(rest_W.data(), v_W.data(), n, G_t)) continue;  // degenerate frame
      for (int k = 0; k < n; ++k) sum_J[k] += G_t.transpose() * v_W[k];
      ++used;
    }
    if (used == 0) continue;  // keep the rest directions
    for (int k = 0; k < n; ++k) {
      const int c = table.child[j][k];
      const double mean_norm = sum_J[k].norm() / static_cast<double>(used);
      if (mean_norm > kMinBoneLength_m) skeleton.offsets[c] = sum_J[k].normalized() * length_m[c];
    }
  }
  return skeleton;
}

std::array<Vector3d, kNumJoints> fk_frame(const Skeleton& skeleton, const Pose& pose) {
  std::array<Vector3d, kNumJoints> p;
  std::array<Quaterniond, kNumJoints> G;  // global rotation of every joint
  p[kPelvis] = pose.p_root;
  G[kPelvis] = pose.q_local[kPelvis].normalized();
  for (int j = 1; j < kNumJoints; ++j) {
    const int parent = kParents[j];
    p[j] = p[parent] + G[parent] * skeleton.offsets[j];
    G[j] = (G[parent] * pose.q_local[j]).normalized();
  }
  return p;
}

Pose ik_solve_frame(const Skeleton& skeleton, const std::array<Vector3d, kNumJoints>& p) {
  Pose pose;
  pose.p_root = p[kPelvis];
  std::array<Quaterniond, kNumJoints> G;  // global rotation of every joint
  for (int j = 0; j < kNumJoints; ++j) {
    const Quaterniond G_parent = j == kPelvis ? Quaterniond::Identity() : G[kParents[j]];
    pose.q_local[j] = local_rotation(skeleton, p, j, G_parent);
    G[j] = (G_parent * pose.q_local[j]).normalized();
  }
  return pose;
}

Eigen::Matrix<double, 6, 1> rotation_to_6d(const Quaterniond& q) {
  const Matrix3d R = q.normalized().toRotationMatrix();
  Eigen::Matrix<double, 6, 1> r6;
  r6 << R.col(0), R.col(1);
  return r6;
}

Quaterniond rotation_from_6d(const Eigen::Matrix<double, 6, 1>& r6) {
  // Gram-Schmidt on the two columns; degenerate input falls back to some valid frame, never NaN
  const Vector3d a = r6.head<3>();
  const Vector3d b = r6.tail<3>();
  const Vector3d c0 = a.norm() > 1e-12 ? Vector3d(a.normalized()) : Vector3d::UnitX();
  Vector3d c1 = b - c0 * c0.dot(b);
  if (c1.norm() < 1e-12) {
    // b is parallel to a (or zero): any direction perpendicular to c0
    const Vector3d e = std::abs(c0.x()) < 0.9 ? Vector3d::UnitX() : Vector3d::UnitY();
    c1 = e - c0 * c0.dot(e);
  }
  c1.normalize();
  Matrix3d R;
  R.col(0) = c0;
  R.col(1) = c1;
  R.col(2) = c0.cross(c1);
  return Quaterniond(R).normalized();
}

Quaterniond rotation_between(const Vector3d& a, const Vector3d& b) {
  const double na = a.norm();
  const double nb = b.norm();
  if (!(na > 0.0) || !(nb > 0.0)) return Quaterniond::Identity();  // no direction: no rotation
  const Vector3d u = a / na;
  const Vector3d v = b / nb;
  // angle from atan2 (accurate near 0 and near pi, unlike acos or 1 + cos); the axis is u x v
  // made exactly perpendicular to u, so that near pi a noisy cross product still gives a valid
  // half-turn axis instead of one tilted towards u
  const Vector3d c = u.cross(v);
  const double angle = std::atan2(c.norm(), u.dot(v));
  Vector3d axis = c - u * u.dot(c);
  // below 1e-12 the cross product is rounding noise (FMA contraction makes it non-zero even for
  // exactly opposite vectors) and its direction means nothing; the error of treating such a
  // pair as exactly parallel or antiparallel is under 1e-12 rad
  if (!(axis.norm() > 1e-12)) {
    if (u.dot(v) > 0.0) return Quaterniond::Identity();  // parallel
    // exactly antiparallel: half a turn about any axis perpendicular to u; take the basis axis
    // least aligned with u so that the cross product is well conditioned
    const Vector3d abs_u = u.cwiseAbs();
    Vector3d e = Vector3d::UnitX();
    if (abs_u.y() <= abs_u.x() && abs_u.y() <= abs_u.z()) e = Vector3d::UnitY();
    if (abs_u.z() < abs_u.x() && abs_u.z() < abs_u.y()) e = Vector3d::UnitZ();
    axis = u.cross(e);
  }
  return Quaterniond(Eigen::AngleAxisd(angle, axis.normalized()));
}

Motion motion_rigidify(const Motion& motion) {
  const Skeleton skeleton = skeleton_fit(motion);
  Motion rigid(motion.num_frames(), motion.fps);
  std::array<Vector3d, kNumJoints> p;
  for (int64_t t = 0; t < motion.num_frames(); ++t) {
    for (int j = 0; j < kNumJoints; ++j) p[j] = motion.joint_d(t, j);
    const std::array<Vector3d, kNumJoints> p_rigid = fk_frame(skeleton, ik_solve_frame(skeleton, p));
    for (int j = 0; j < kNumJoints; ++j) rigid.joint(t, j) = p_rigid[j].cast<float>();
  }
  return rigid;
}

}  // namespace umf
