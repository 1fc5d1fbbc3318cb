// The InterGen 262-dim feature and the canonical frame (see features.h).
//
// T = frames, F = T - 1 feature rows, J = 22 joints. Computed in double, stored in float.
#include "umf/motion/features.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "umf/motion/error.h"
#include "umf/motion/kinematics.h"

namespace umf {
namespace {

using Eigen::Quaterniond;
using Eigen::Vector3d;
using JointPositions = std::array<Vector3d, kNumJoints>;  // (J, 3)

// All frames of a motion in C: (T) x (J, 3).
std::vector<JointPositions> canonical_positions(const Motion& motion, const CanonicalFrame& frame) {
  std::vector<JointPositions> p_C(motion.num_frames());
  for (int64_t t = 0; t < motion.num_frames(); ++t)
    for (int j = 0; j < kNumJoints; ++j)
      p_C[t][j] = canonical_from_world(frame, motion.joint_d(t, j));
  return p_C;
}

// Row t of the features from canonical positions of frames t and t+1.
void feature_row_fill(FeatureMatrix& features, int64_t t, const JointPositions& p_C,
                      const JointPositions& p_C_next, const Skeleton& rest_H) {
  // positions and per-frame velocities
  for (int j = 0; j < kNumJoints; ++j) {
    const Vector3d v_C = p_C_next[j] - p_C[j];
    for (int k = 0; k < 3; ++k) {
      features(t, kFeaturePosOffset + 3 * j + k) = static_cast<float>(p_C[j](k));
      features(t, kFeatureVelOffset + 3 * j + k) = static_cast<float>(v_C(k));
    }
  }
  // local rotations of joints 1..21 (the root's rotation is implied by the positions)
  const Pose pose = ik_solve_frame(rest_H, p_C);
  for (int j = 1; j < kNumJoints; ++j) {
    const Eigen::Matrix<double, 6, 1> r6 = rotation_to_6d(pose.q_local[j]);
    for (int k = 0; k < 6; ++k)
      features(t, kFeatureRotOffset + 6 * (j - 1) + k) = static_cast<float>(r6(k));
  }
  // foot contacts: slow (squared step per frame) and low (height at frame t, as InterGen)
  for (int i = 0; i < kFeatureContactDim; ++i) {
    const int j = kContactJoints[i];
    const bool slow = (p_C_next[j] - p_C[j]).squaredNorm() < kContactMaxSquaredStep_m2;
    const bool low = p_C[j].y() < kContactMaxHeight_m[i];
    features(t, kFeatureContactOffset + i) = slow && low ? 1.f : 0.f;
  }
}

}  // namespace

CanonicalFrame canonical_frame(const Motion& motion) {
  const int64_t T = motion.num_frames();
  if (T < 1) fail("canonical_frame", "motion has zero frames");
  CanonicalFrame frame;

  // floor: the lowest height over all frames and joints
  double floor_y = zup_to_yup(motion.joint_d(0, 0)).y();
  for (int64_t t = 0; t < T; ++t)
    for (int j = 0; j < kNumJoints; ++j)
      floor_y = std::min(floor_y, zup_to_yup(motion.joint_d(t, j)).y());
  const Vector3d root_H = zup_to_yup(motion.joint_d(0, kPelvis));
  frame.origin_H = Vector3d(root_H.x(), floor_y, root_H.z());

  // yaw: frame 0's forward, cross(up, across), onto +Z
  auto p_H = [&](int j) { return zup_to_yup(motion.joint_d(0, j)); };
  Vector3d across_H = (p_H(kRightHip) - p_H(kLeftHip)) + (p_H(kRightShoulder) - p_H(kLeftShoulder));
  across_H.y() = 0.0;
  if (across_H.norm() < 1e-9) return frame;  // no facing to speak of: keep the yaw at identity
  const Vector3d forward_H = Vector3d::UnitY().cross(across_H).normalized();
  // a yaw by -atan2(f.x, f.z) takes (sin a, 0, cos a) to (0, 0, 1); explicit so that a person
  // facing -Z turns about Y and not about some other axis perpendicular to the two
  const double yaw = -std::atan2(forward_H.x(), forward_H.z());
  frame.q_CH = Quaterniond(Eigen::AngleAxisd(yaw, Vector3d::UnitY()));
  return frame;
}

Vector3d canonical_from_world(const CanonicalFrame& frame, const Vector3d& p_W) {
  return frame.q_CH * (zup_to_yup(p_W) - frame.origin_H);
}

Vector3d world_from_canonical(const CanonicalFrame& frame, const Vector3d& p_C) {
  return yup_to_zup(frame.q_CH.conjugate() * p_C + frame.origin_H);
}

Vector3d canonical_direction_from_world(const CanonicalFrame& frame, const Vector3d& v_W) {
  return frame.q_CH * zup_to_yup(v_W);
}

FeatureMatrix features_from_motion(const Motion& motion, const CanonicalFrame& frame) {
  const int64_t T = motion.num_frames();
  if (T < 2)
    fail("features_from_motion", "motion has " + std::to_string(T) + " frames, needs at least 2");
  const std::vector<JointPositions> p_C = canonical_positions(motion, frame);  // (T, J, 3)
  const Skeleton rest_H = humanml3d_skeleton(false);
  FeatureMatrix features(T - 1, kFeatureDim);  // (F, 262)
  for (int64_t t = 0; t + 1 < T; ++t) feature_row_fill(features, t, p_C[t], p_C[t + 1], rest_H);
  return features;
}

std::vector<FeatureMatrix> scene_features(const Scene& scene, CanonicalFrame* frame) {
  if (scene.people.empty()) fail("scene_features", "scene has no people");
  const CanonicalFrame first = canonical_frame(scene.people.front());
  if (frame) *frame = first;
  std::vector<FeatureMatrix> features;
  features.reserve(scene.people.size());
  for (const Motion& person : scene.people) features.push_back(features_from_motion(person, first));
  return features;
}

std::array<Vector3d, kNumJoints> feature_positions(const FeatureMatrix& features, int64_t row) {
  JointPositions p_C;
  for (int j = 0; j < kNumJoints; ++j)
    p_C[j] = features.row(row).segment<3>(kFeaturePosOffset + 3 * j).transpose().cast<double>();
  return p_C;
}

Motion motion_from_features(const FeatureMatrix& features, const CanonicalFrame& frame,
                            double fps) {
  const int64_t F = features.rows();
  if (F < 1) fail("motion_from_features", "no feature rows");
  if (!(fps > 0.0) || !(fps <= kMaxFps))
    fail("motion_from_features",
         "fps " + std::to_string(fps) + " is outside (0, " + std::to_string(kMaxFps) + "]");
  Motion motion(F + 1, fps);
  for (int64_t t = 0; t < F; ++t) {
    const JointPositions p_C = feature_positions(features, t);
    for (int j = 0; j < kNumJoints; ++j)
      motion.joint(t, j) = world_from_canonical(frame, p_C[j]).cast<float>();
  }
  // the last frame exists only as the last row's position plus its velocity
  const JointPositions p_C_last = feature_positions(features, F - 1);
  for (int j = 0; j < kNumJoints; ++j) {
    const Vector3d v_C =
        features.row(F - 1).segment<3>(kFeatureVelOffset + 3 * j).transpose().cast<double>();
    motion.joint(F, j) = world_from_canonical(frame, p_C_last[j] + v_C).cast<float>();
  }
  return motion;
}

Motion motion_mirror(const Motion& motion) {
  Motion mirrored(motion.num_frames(), motion.fps);
  for (int64_t t = 0; t < motion.num_frames(); ++t)
    for (int j = 0; j < kNumJoints; ++j) {
      Eigen::Vector3f p_W = motion.joint(t, kMirror[j]);
      p_W.y() = -p_W.y();  // W's lateral axis
      mirrored.joint(t, j) = p_W;
    }
  return mirrored;
}

}  // namespace umf
