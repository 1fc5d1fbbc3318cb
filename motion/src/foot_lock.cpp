// Foot locking over the decoded contact intervals (foot_lock.h).
#include "umf/motion/foot_lock.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "umf/motion/error.h"

namespace umf {
namespace {

struct Leg {
  int hip, knee, ankle, toe;
};
constexpr std::array<Leg, 2> kLegs = {{{kLeftHip, kLeftKnee, kLeftAnkle, kLeftFoot},
                                       {kRightHip, kRightKnee, kRightAnkle, kRightFoot}}};
constexpr std::array<int, 2> kToeContactColumns = {kFeatureContactOffset + 1,
                                                   kFeatureContactOffset + 3};

struct Interval {
  int64_t first, last;  // inclusive frames
};

// The contact intervals of one foot: gaps shorter than min_frames closed, then intervals
// shorter than min_frames dropped.
std::vector<Interval> contact_intervals(const std::vector<bool>& contact, int min_frames) {
  std::vector<Interval> merged;
  const int64_t T = static_cast<int64_t>(contact.size());
  for (int64_t t = 0; t < T; ++t) {
    if (!contact[t]) continue;
    const bool short_gap = !merged.empty() && t - merged.back().last - 1 < min_frames;
    if (short_gap)
      merged.back().last = t;  // consecutive, or the foot never really left
    else
      merged.push_back({t, t});
  }
  std::vector<Interval> kept;
  for (const Interval& i : merged)
    if (i.last - i.first + 1 >= min_frames) kept.push_back(i);
  return kept;
}

// 1 at s = 0 falling smoothly to 0 at s = 1.
double fade(double s) { return 1.0 - s * s * (3.0 - 2.0 * s); }

// Horizontal corrections d[t] (T x 2) of one foot's toe base, and their weights (the
// strongest interval wins where two fades overlap).
std::vector<Eigen::Vector2d> foot_offsets(const Motion& m, int toe,
                                          const std::vector<Interval>& intervals, int blend) {
  const int64_t T = m.num_frames();
  std::vector<Eigen::Vector2d> d(T, Eigen::Vector2d::Zero());
  std::vector<double> weight(T, 0.0);
  const auto xy = [&](int64_t t) -> Eigen::Vector2d { return m.joint_d(t, toe).head<2>(); };
  for (const Interval& i : intervals) {
    Eigen::Vector2d target = Eigen::Vector2d::Zero();
    for (int64_t t = i.first; t <= i.last; ++t) target += xy(t);
    target /= static_cast<double>(i.last - i.first + 1);
    for (int64_t t = i.first; t <= i.last; ++t) {
      d[t] = target - xy(t);
      weight[t] = 1.0;
    }
    const Eigen::Vector2d before = target - xy(i.first), after = target - xy(i.last);
    for (int k = 1; k <= blend; ++k) {
      const double w = fade(static_cast<double>(k) / (blend + 1));
      const std::array<std::pair<int64_t, Eigen::Vector2d>, 2> sides = {
          {{i.first - k, before}, {i.last + k, after}}};
      for (const auto& [t, edge] : sides) {
        if (t < 0 || t >= T || w <= weight[t]) continue;
        d[t] = w * edge;
        weight[t] = w;
      }
    }
  }
  return d;
}

// Moves the foot by d and puts the knee back between the hip and the moved ankle (two-bone IK,
// bone lengths of this frame kept, bending in the plane of the original knee).
void move_foot(Motion& m, int64_t t, const Leg& leg, const Eigen::Vector2d& d) {
  const Eigen::Vector3d p_hip = m.joint_d(t, leg.hip), p_knee = m.joint_d(t, leg.knee);
  const Eigen::Vector3d p_ankle = m.joint_d(t, leg.ankle), p_toe = m.joint_d(t, leg.toe);
  const double thigh = (p_knee - p_hip).norm(), shin = (p_ankle - p_knee).norm();
  const double longest = thigh + shin - 1e-6, shortest = std::abs(thigh - shin) + 1e-6;
  if (thigh < 1e-9 || shin < 1e-9) return;  // degenerate leg: leave the frame
  // the largest part s of the shift that keeps the ankle within the leg's reach at its height
  // (lifting the foot instead would make it float); bisection from s = 0, which is in reach
  const Eigen::Vector3d full(d.x(), d.y(), 0.0);
  const auto reach_at = [&](double s) { return (p_ankle + s * full - p_hip).norm(); };
  double s = 1.0;
  if (reach_at(1.0) > longest || reach_at(1.0) < shortest) {
    if (reach_at(0.0) > longest || reach_at(0.0) < shortest) return;  // already out of reach
    double in = 0.0, out = 1.0;
    for (int k = 0; k < 40; ++k) {
      const double mid = 0.5 * (in + out);
      const double r = reach_at(mid);
      (r <= longest && r >= shortest ? in : out) = mid;
    }
    s = in;
  }
  const Eigen::Vector3d shift = s * full, ankle_goal = p_ankle + shift;
  const Eigen::Vector3d hip_to_goal = ankle_goal - p_hip;
  const double reach = hip_to_goal.norm();
  const Eigen::Vector3d axis = hip_to_goal / reach;
  Eigen::Vector3d bend = (p_knee - p_hip) - (p_knee - p_hip).dot(axis) * axis;
  if (bend.norm() < 1e-9) bend = Eigen::Vector3d::UnitX() - axis.x() * axis;  // straight leg
  bend.normalize();
  // law of cosines: the knee's distance along the axis, and off it
  const double along = (thigh * thigh - shin * shin + reach * reach) / (2.0 * reach);
  const double off = std::sqrt(std::max(0.0, thigh * thigh - along * along));
  const Eigen::Vector3d knee_new = p_hip + along * axis + off * bend;
  m.joint(t, leg.knee) = knee_new.cast<float>();
  m.joint(t, leg.ankle) = ankle_goal.cast<float>();
  m.joint(t, leg.toe) = (p_toe + shift).cast<float>();
}

}  // namespace

FootContacts contacts_from_features(const FeatureMatrix& features) {
  const int64_t rows = features.rows();
  FootContacts contact;
  for (int f = 0; f < 2; ++f) {
    contact[f].resize(static_cast<size_t>(rows + 1));
    for (int64_t t = 0; t <= rows; ++t)
      contact[f][t] = rows > 0 && features(std::min(t, rows - 1), kToeContactColumns[f]) > 0.5f;
  }
  return contact;
}

namespace {

// The label where the toe base is also low and slow at frame t.
std::vector<bool> gated_contacts(const Motion& m, const std::vector<bool>& label, int toe,
                                 const FootLockOptions& o) {
  const int64_t T = m.num_frames();
  std::vector<bool> gated(label.size(), false);
  for (int64_t t = 0; t < T; ++t) {
    if (!label[t]) continue;
    const int64_t a = t + 1 < T ? t : t - 1;
    const double speed = a >= 0 ? (m.joint_d(a + 1, toe) - m.joint_d(a, toe)).norm() * m.fps : 0.0;
    gated[t] = m.joint(t, toe).z() < o.max_height_m && speed < o.max_speed_mps;
  }
  return gated;
}

}  // namespace

void lock_feet(Motion& motion, const FootContacts& contact, const FootLockOptions& options) {
  const int64_t T = motion.num_frames();
  for (int f = 0; f < 2; ++f)
    if (static_cast<int64_t>(contact[f].size()) != T)
      fail("lock_feet", "the contact labels cover " + std::to_string(contact[f].size()) +
                            " frames, the motion has " + std::to_string(T));
  if (options.min_frames < 1 || options.blend_frames < 0 || !(options.max_height_m > 0) ||
      !(options.max_speed_mps > 0))
    fail("lock_feet", "min_frames must be >= 1, blend_frames >= 0 and the limits > 0");
  for (int f = 0; f < 2; ++f) {
    const Leg& leg = kLegs[f];
    const std::vector<bool> gated = gated_contacts(motion, contact[f], leg.toe, options);
    const std::vector<Eigen::Vector2d> d = foot_offsets(
        motion, leg.toe, contact_intervals(gated, options.min_frames), options.blend_frames);
    for (int64_t t = 0; t < T; ++t)
      if (d[t].squaredNorm() > 0.0) move_foot(motion, t, leg, d[t]);
  }
}

}  // namespace umf
