// Joint-based plausibility metrics: foot skating, PhysDiff-style ground metrics, planted-foot
// slide, jitter, bone lengths, ground, inter-person capsule separation (formulas in metrics.h).
#include "umf/motion/metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "umf/motion/error.h"

namespace umf {

namespace {

constexpr std::array<int, 2> kFeet = {kLeftFoot, kRightFoot};
constexpr double kInf = std::numeric_limits<double>::infinity();

// horizontal distance of joint j between frames t and t+1 (metres)
double horizontal_step_m(const Motion& m, int64_t t, int j) {
  const Eigen::Vector3d d = m.joint_d(t + 1, j) - m.joint_d(t, j);
  return std::hypot(d.x(), d.y());
}

// true when joint j is below height h in frames t and t+1
bool low_in_both(const Motion& m, int64_t t, int j, double h) {
  return m.joint(t, j).z() < h && m.joint(t + 1, j).z() < h;
}

double lowest_z(const Motion& m, int64_t t) {
  double z = kInf;
  for (int j = 0; j < kNumJoints; ++j) z = std::min(z, static_cast<double>(m.joint(t, j).z()));
  return z;
}

void check_options(const MetricsOptions& o) {
  const char* where = "motion_metrics";
  if (o.smoothing_window < 1 || o.smoothing_window % 2 == 0)
    fail(where, "smoothing_window must be odd and >= 1, got " + std::to_string(o.smoothing_window));
  if (!(o.contact_height_m >= 0) || !(o.skate_speed_m_per_s >= 0) ||
      !(o.ground_tolerance_m >= 0) || !(o.planted_height_m >= 0))
    fail(where, "thresholds must be finite and >= 0");
}

// centred uniform filter of v with the given window and edge handling
std::vector<double> uniform_filter(const std::vector<double>& v, int window, SmoothingEdge edge) {
  const int64_t n = static_cast<int64_t>(v.size());
  const int64_t half = window / 2;
  std::vector<double> out(v.size(), 0.0);
  for (int64_t t = 0; t < n; ++t) {
    double sum = 0.0;
    for (int64_t k = t - half; k <= t + half; ++k) {
      if (k >= 0 && k < n)
        sum += v[k];
      else if (edge == SmoothingEdge::kClamp)
        sum += v[std::clamp<int64_t>(k, 0, n - 1)];
      // kZero: padded with zeros
    }
    out[t] = sum / window;
  }
  return out;
}

// 1. foot skating per frame pair (GMD)
std::vector<bool> skating_frames(const Motion& m, const MetricsOptions& o) {
  const int64_t T = m.num_frames();
  if (T < 2) return {};
  std::vector<bool> skating(T - 1, false);
  for (int f : kFeet) {
    // horizontal speed, then its smoothed version
    std::vector<double> v(T - 1);
    for (int64_t t = 0; t + 1 < T; ++t) v[t] = horizontal_step_m(m, t, f) * m.fps;
    const std::vector<double> v_bar = uniform_filter(v, o.smoothing_window, o.smoothing_edge);
    for (int64_t t = 0; t + 1 < T; ++t) {
      if (low_in_both(m, t, f, o.contact_height_m) && v[t] > o.skate_speed_m_per_s &&
          v_bar[t] > o.skate_speed_m_per_s)
        skating[t] = true;
    }
  }
  return skating;
}

// closest points of two segments: parameters s on [p0, p1], u on [q0, q1] (Ericson 5.1.9)
void closest_segment_params(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                            const Eigen::Vector3d& q0, const Eigen::Vector3d& q1, double& s,
                            double& u) {
  constexpr double kEps = 1e-12;
  const Eigen::Vector3d d1 = p1 - p0, d2 = q1 - q0, r = p0 - q0;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  if (a <= kEps && e <= kEps) {
    s = u = 0.0;
    return;
  }
  if (a <= kEps) {
    s = 0.0;
    u = std::clamp(f / e, 0.0, 1.0);
    return;
  }
  const double c = d1.dot(r);
  if (e <= kEps) {
    u = 0.0;
    s = std::clamp(-c / a, 0.0, 1.0);
    return;
  }
  // general case; parallel segments (denom ~ 0) start from s = 0 and fix up below
  const double b = d1.dot(d2);
  const double denom = a * e - b * b;
  s = denom > kEps * a * e ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
  u = (b * s + f) / e;
  if (u < 0.0) {
    u = 0.0;
    s = std::clamp(-c / a, 0.0, 1.0);
  } else if (u > 1.0) {
    u = 1.0;
    s = std::clamp((b - c) / a, 0.0, 1.0);
  }
}

bool excluded(CapsuleKind kind, const SeparationOptions& o) {
  return std::find(o.exclude_kinds.begin(), o.exclude_kinds.end(), kind) != o.exclude_kinds.end();
}

}  // namespace

const std::array<BodyCapsule, kNumBodyCapsules> kBodyCapsules = {{
    {"pelvis", CapsuleKind::kPelvis, kPelvis, kPelvis, 0.0942},
    {"lower_back", CapsuleKind::kTorso, kPelvis, kSpine1, 0.1002},
    {"mid_back", CapsuleKind::kTorso, kSpine1, kSpine2, 0.1002},
    {"chest", CapsuleKind::kTorso, kSpine2, kSpine3, 0.1002},
    {"upper_chest", CapsuleKind::kTorso, kSpine3, kNeck, 0.1002},
    {"head", CapsuleKind::kHead, kHead, kHead, 0.1011},
    {"left_upper_arm", CapsuleKind::kUpperArm, kLeftShoulder, kLeftElbow, 0.0517},
    {"right_upper_arm", CapsuleKind::kUpperArm, kRightShoulder, kRightElbow, 0.0517},
    {"left_forearm", CapsuleKind::kForearm, kLeftElbow, kLeftWrist, 0.0405},
    {"right_forearm", CapsuleKind::kForearm, kRightElbow, kRightWrist, 0.0405},
    {"left_thigh", CapsuleKind::kThigh, kLeftHip, kLeftKnee, 0.0615},
    {"right_thigh", CapsuleKind::kThigh, kRightHip, kRightKnee, 0.0615},
    {"left_shin", CapsuleKind::kShin, kLeftKnee, kLeftAnkle, 0.0541},
    {"right_shin", CapsuleKind::kShin, kRightKnee, kRightAnkle, 0.0541},
    {"left_foot", CapsuleKind::kFoot, kLeftAnkle, kLeftFoot, 0.04},
    {"right_foot", CapsuleKind::kFoot, kRightAnkle, kRightFoot, 0.04},
}};

std::vector<bool> foot_skating_frames(const Motion& motion, const MetricsOptions& options) {
  motion_validate(motion, "foot_skating_frames");
  check_options(options);
  return skating_frames(motion, options);
}

MotionMetrics motion_metrics(const Motion& m, const MetricsOptions& o) {
  motion_validate(m, "motion_metrics");
  check_options(o);
  const int64_t T = m.num_frames();
  MotionMetrics r;
  r.num_frames = T;
  r.fps = m.fps;

  // 1. foot skating
  const std::vector<bool> skating = skating_frames(m, o);
  r.skating_frames = std::count(skating.begin(), skating.end(), true);
  r.skating_ratio = T >= 2 ? static_cast<double>(r.skating_frames) / (T - 1) : 0.0;

  // 2. and 6. per-frame lowest joint: penetrate, float, min z, below ground
  const double tol = o.ground_tolerance_m;
  double penetrate_sum = 0.0, float_sum = 0.0;
  int64_t below = 0;
  r.min_z_m = kInf;
  for (int64_t t = 0; t < T; ++t) {
    const double low = lowest_z(m, t);
    penetrate_sum += std::max(0.0, -low - tol);
    float_sum += std::max(0.0, low - tol);
    r.min_z_m = std::min(r.min_z_m, low);
    if (low < -tol) ++below;
  }
  r.penetrate_mm = 1000.0 * penetrate_sum / T;
  r.float_mm = 1000.0 * float_sum / T;
  r.below_ground_fraction = static_cast<double>(below) / T;

  // 2. and 3. foot slides in contact (PhysDiff skate) and planted (corpus criterion)
  double skate_sum = 0.0, planted_sum = 0.0;
  for (int64_t t = 0; t + 1 < T; ++t) {
    for (int f : kFeet) {
      const double step_mm = 1000.0 * horizontal_step_m(m, t, f);
      if (low_in_both(m, t, f, o.contact_height_m)) {
        skate_sum += step_mm;
        ++r.skate_samples;
      }
      if (low_in_both(m, t, f, o.planted_height_m)) {
        planted_sum += step_mm;
        r.planted_slide_max_mm = std::max(r.planted_slide_max_mm, step_mm);
        ++r.planted_samples;
      }
    }
  }
  r.skate_mm = r.skate_samples > 0 ? skate_sum / r.skate_samples : 0.0;
  r.planted_slide_mean_mm = r.planted_samples > 0 ? planted_sum / r.planted_samples : 0.0;
  r.phys_err_mm = r.penetrate_mm + r.float_mm + r.skate_mm;

  // 4. jitter: third finite difference times fps^3
  const double fps3 = m.fps * m.fps * m.fps;
  double jerk_sum = 0.0;
  for (int64_t t = 0; t + 3 < T; ++t) {
    for (int j = 0; j < kNumJoints; ++j) {
      const Eigen::Vector3d d3 = m.joint_d(t + 3, j) - 3.0 * m.joint_d(t + 2, j) +
                                 3.0 * m.joint_d(t + 1, j) - m.joint_d(t, j);
      const double jerk = d3.norm() * fps3;
      jerk_sum += jerk;
      r.jitter_max_m_per_s3 = std::max(r.jitter_max_m_per_s3, jerk);
    }
  }
  r.jitter_mean_m_per_s3 = T >= 4 ? jerk_sum / ((T - 3) * kNumJoints) : 0.0;

  // 5. bone-length ranges
  for (int j = 1; j < kNumJoints; ++j) {
    double lo = kInf, hi = -kInf;
    for (int64_t t = 0; t < T; ++t) {
      const double len = (m.joint_d(t, j) - m.joint_d(t, kParents[j])).norm();
      lo = std::min(lo, len);
      hi = std::max(hi, len);
    }
    r.bone_length_range_m[j] = hi - lo;
    if (r.bone_length_range_m[j] > r.bone_length_range_max_m) {
      r.bone_length_range_max_m = r.bone_length_range_m[j];
      r.bone_length_range_max_joint = j;
    }
  }
  return r;
}

double segment_segment_distance(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                                const Eigen::Vector3d& q0, const Eigen::Vector3d& q1) {
  double s = 0.0, u = 0.0;
  closest_segment_params(p0, p1, q0, q1, s, u);
  return ((p0 + s * (p1 - p0)) - (q0 + u * (q1 - q0))).norm();
}

SceneSeparation scene_separation(const Scene& scene, const SeparationOptions& options) {
  scene_validate(scene, "scene_separation");
  const int N = scene.num_people();
  const int64_t T = scene.num_frames();
  SceneSeparation out;
  out.min_clearance_m = kInf;
  std::vector<bool> any_penetrating(T, false);

  // capsules that take part
  std::vector<int> used;
  for (int c = 0; c < kNumBodyCapsules; ++c)
    if (!excluded(kBodyCapsules[c].kind, options)) used.push_back(c);

  for (int a = 0; a < N; ++a) {
    for (int b = a + 1; b < N; ++b) {
      const Motion& ma = scene.people[a];
      const Motion& mb = scene.people[b];
      PairSeparation p;
      p.person_a = a;
      p.person_b = b;
      p.clearance_m.assign(T, kInf);
      p.capsule_a.assign(T, -1);
      p.capsule_b.assign(T, -1);
      p.min_clearance_m = kInf;
      int64_t penetrating = 0;
      double depth_sum = 0.0;
      for (int64_t t = 0; t < T; ++t) {
        // minimum clearance over all capsule pairs of this frame
        for (int ca : used) {
          const BodyCapsule& A = kBodyCapsules[ca];
          const Eigen::Vector3d a0 = ma.joint_d(t, A.joint_a), a1 = ma.joint_d(t, A.joint_b);
          for (int cb : used) {
            const BodyCapsule& B = kBodyCapsules[cb];
            const double clearance =
                segment_segment_distance(a0, a1, mb.joint_d(t, B.joint_a),
                                         mb.joint_d(t, B.joint_b)) -
                A.radius_m - B.radius_m;
            if (clearance < p.clearance_m[t]) {
              p.clearance_m[t] = clearance;
              p.capsule_a[t] = ca;
              p.capsule_b[t] = cb;
            }
          }
        }
        if (p.clearance_m[t] < p.min_clearance_m) {
          p.min_clearance_m = p.clearance_m[t];
          p.min_clearance_frame = t;
        }
        if (p.clearance_m[t] < 0.0) {
          ++penetrating;
          depth_sum += -p.clearance_m[t];
          any_penetrating[t] = true;
        }
      }
      p.penetrating_fraction = static_cast<double>(penetrating) / T;
      p.mean_penetration_m = penetrating > 0 ? depth_sum / penetrating : 0.0;
      out.min_clearance_m = std::min(out.min_clearance_m, p.min_clearance_m);
      out.pairs.push_back(std::move(p));
    }
  }
  out.penetrating_fraction =
      static_cast<double>(std::count(any_penetrating.begin(), any_penetrating.end(), true)) / T;
  return out;
}

}  // namespace umf
