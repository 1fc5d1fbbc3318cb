// Foot contact clean-up: hovers landed, contacts held, swings lifted (foot_lock.h).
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

// 0 at x <= 0 rising smoothly to 1 at x >= 1.
double smoothstep01(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3.0 - 2.0 * x);
}

// The corrections that hold a toe base at its interval's spot: the mean of its horizontal
// positions over the interval, at rest_toe_height_m when hold_height (d[k] for frame
// i.first + k).
std::vector<Eigen::Vector3d> hold_offsets(const Motion& m, int toe, const Interval& i,
                                          const FootLockOptions& o) {
  Eigen::Vector3d target = Eigen::Vector3d::Zero();
  for (int64_t t = i.first; t <= i.last; ++t) target += m.joint_d(t, toe);
  target /= static_cast<double>(i.last - i.first + 1);
  std::vector<Eigen::Vector3d> d;
  for (int64_t t = i.first; t <= i.last; ++t) {
    d.push_back(target - m.joint_d(t, toe));
    d.back().z() = o.hold_height ? o.rest_toe_height_m - m.joint(t, toe).z() : 0.0;
  }
  return d;
}

// A foot further than this from its goal has not reached it.
constexpr double kShortfall_m = 0.001;
// Frames a swing takes to lift the toe base to its clearance (and to set it down).
constexpr int kLiftFrames = 2;
// A toe base moving more than this per frame (0.3 m/s) swings; a slower one shuffles.
constexpr double kSwingStep_m = 0.01;

// One foot's corrections d[t] (applied to its ankle and toe base) and the weights of the fades
// (the strongest interval wins where two overlap); heights and re-timing as foot_lock.h says.
class FootPath {
 public:
  FootPath(const Motion& m, int toe, const FootLockOptions& o)
      : m_(m),
        toe_(toe),
        o_(o),
        d_(m.num_frames(), Eigen::Vector3d::Zero()),
        weight_(m.num_frames(), 0.0) {}

  const std::vector<Eigen::Vector3d>& offsets() const { return d_; }

  void hold(const Interval& i) {
    const std::vector<Eigen::Vector3d> d = hold_offsets(m_, toe_, i, o_);
    for (int64_t t = i.first; t <= i.last; ++t) {
      d_[t] = d[t - i.first];
      weight_[t] = 1.0;
    }
  }

  // Outside the held intervals a toe base that moves faster than a planted one is lifted to the
  // swing clearance (a foot sweeping along the floor would scrape it).
  void clear_moving(const std::vector<bool>& held) {
    const int64_t T = m_.num_frames();
    for (int64_t t = 0; t < T; ++t) {
      if (held[t]) continue;
      const int64_t a = t + 1 < T ? t : t - 1;
      if (a < 0) continue;
      const Eigen::Vector3d p0 = toe(a) + d_[a], p1 = toe(a + 1) + d_[a + 1];
      if ((p1 - p0).head<2>().norm() * m_.fps < o_.max_speed_mps) continue;
      d_[t].z() = std::max(d_[t].z(), o_.swing_clearance_m - toe(t).z());
    }
  }

  // Fades the corrections at the interval's ends out over blend_frames on each side.
  void fade_around(const Interval& i) {
    const int64_t T = m_.num_frames();
    const Eigen::Vector3d before = d_[i.first], after = d_[i.last];
    for (int k = 1; k <= o_.blend_frames; ++k) {
      const double w = fade(static_cast<double>(k) / (o_.blend_frames + 1));
      const std::array<std::pair<int64_t, Eigen::Vector3d>, 2> sides = {
          {{i.first - k, before}, {i.last + k, after}}};
      for (const auto& [t, edge] : sides) {
        if (t < 0 || t >= T || w <= weight_[t]) continue;
        d_[t] = w * edge;
        weight_[t] = w;
      }
    }
  }

  // The frames between the clip's edge and its first (or last) held interval, where no swing
  // reaches: a foot that swings there while low (the decoded leg could not hold it) lifts off
  // after the interval, or comes down before it, over the swing's L = 2 frames (the first on
  // the interval's spot, as a swing's). `from` is the interval's edge frame, `step` -1 (toward
  // the clip's start) or +1 (toward its end).
  void edge_swing(int64_t from, int step) {
    const int64_t T = m_.num_frames();
    int64_t moving_until = from;  // the farthest frame from `from` that moves low
    for (int64_t t = from + step; t >= 0 && t < T; t += step) {
      const int64_t a = std::min(t, t - step), b = std::max(t, t - step);
      const Eigen::Vector3d p0 = toe(a) + d_[a], p1 = toe(b) + d_[b];
      if ((p1 - p0).head<2>().norm() > kSwingStep_m &&
          std::min(p0.z(), p1.z()) < o_.rest_toe_height_m + o_.max_height_m)
        moving_until = t;
    }
    const double clearance = o_.swing_clearance_m - o_.rest_toe_height_m;
    const Eigen::Vector3d spot = toe(from) + d_[from];
    for (int64_t t = from + step; t != moving_until + step; t += step) {
      const double rise = std::min(1.0, static_cast<double>(std::abs(t - from)) / kLiftFrames);
      if (rise < 1.0) d_[t].head<2>() = (spot - toe(t)).head<2>();  // lifting on the spot
      d_[t].z() = std::max(d_[t].z(), o_.rest_toe_height_m + clearance * rise - toe(t).z());
    }
  }

  // The swing between two held intervals, the last frame b of one and the first a of the next:
  // lift, travel clear of the floor, set down.
  void swing(int64_t b, int64_t a) {
    const int64_t n = a - b - 1;
    if (n < 1) return;
    const int lift = n >= 5 ? kLiftFrames : 1;
    const double span = static_cast<double>(a - b);
    const Eigen::Vector3d d_b = d_[b], d_a = d_[a];
    const auto correction = [&](double tau) { return d_b + (tau - b) / span * (d_a - d_b); };
    const double clearance = o_.swing_clearance_m - o_.rest_toe_height_m;
    for (int64_t t = b + 1; t < a; ++t) {
      const double x = static_cast<double>(t - b - lift) / static_cast<double>(n + 1 - 2 * lift);
      const double tau = b + span * smoothstep01(x);
      const Eigen::Vector3d p = toe_at(tau) + correction(tau);
      const double rise = std::min(1.0, static_cast<double>(std::min(t - b, a - t)) / lift);
      const double lowest = o_.rest_toe_height_m + clearance * rise;
      const double z = std::max(toe(t).z() + correction(static_cast<double>(t)).z(), lowest);
      d_[t] = Eigen::Vector3d(p.x(), p.y(), z) - toe(t);
      weight_[t] = 1.0;
    }
  }

 private:
  Eigen::Vector3d toe(int64_t t) const { return m_.joint_d(t, toe_); }
  // the decoded toe base at a fractional frame (linear between frames)
  Eigen::Vector3d toe_at(double tau) const {
    const int64_t last = m_.num_frames() - 1;
    const int64_t t0 = std::clamp<int64_t>(static_cast<int64_t>(std::floor(tau)), 0, last);
    const int64_t t1 = std::min(t0 + 1, last);
    const double f = tau - static_cast<double>(t0);
    return (1.0 - f) * toe(t0) + f * toe(t1);
  }

  const Motion& m_;
  int toe_;
  const FootLockOptions& o_;
  std::vector<Eigen::Vector3d> d_;
  std::vector<double> weight_;
};

// The part of the shift d of a leg's ankle that keeps the ankle within `longest` of the hip (and
// out of the knee's fold): all of it when it can, else as much of the horizontal part as it can
// (bisection from a part of 0, which is in reach or where nothing moves) and then the height:
// the foot keeps its spot, then its height, where it can.
Eigen::Vector3d reachable_shift(const Motion& m, int64_t t, const Leg& leg,
                                const Eigen::Vector3d& d, double longest) {
  const Eigen::Vector3d p_hip = m.joint_d(t, leg.hip), p_knee = m.joint_d(t, leg.knee);
  const Eigen::Vector3d p_ankle = m.joint_d(t, leg.ankle);
  const double shortest = std::abs((p_knee - p_hip).norm() - (p_ankle - p_knee).norm()) + 1e-6;
  const auto in_reach = [&](const Eigen::Vector3d& shift) {
    const double r = (p_ankle + shift - p_hip).norm();
    return r <= longest && r >= shortest;
  };
  if (!in_reach(Eigen::Vector3d::Zero())) return Eigen::Vector3d::Zero();
  const auto largest_part = [&](const Eigen::Vector3d& base, const Eigen::Vector3d& part) {
    if (in_reach(base + part)) return 1.0;
    double in = 0.0, out = 1.0;
    for (int k = 0; k < 40; ++k) {
      const double mid = 0.5 * (in + out);
      (in_reach(base + mid * part) ? in : out) = mid;
    }
    return in;
  };
  if (in_reach(d)) return d;
  // out of reach: the horizontal part first (at the decoded height), or the height first (a
  // lifted ankle can reach further), whichever keeps more of the horizontal part
  const Eigen::Vector3d vertical(0.0, 0.0, d.z()), across(d.x(), d.y(), 0.0);
  const double slide = largest_part(Eigen::Vector3d::Zero(), across);
  const Eigen::Vector3d slid = slide * across;
  const Eigen::Vector3d lift = largest_part(Eigen::Vector3d::Zero(), vertical) * vertical;
  const double slide_lifted = largest_part(lift, across);
  if (slide_lifted > slide) return lift + slide_lifted * across;
  return slid + largest_part(slid, vertical) * vertical;
}

// Thigh plus shin at frame t (metres).
double leg_length(const Motion& m, int64_t t, const Leg& leg) {
  return (m.joint_d(t, leg.knee) - m.joint_d(t, leg.hip)).norm() +
         (m.joint_d(t, leg.ankle) - m.joint_d(t, leg.knee)).norm();
}

// The horizontal direction the body faces at frame t (W's X, Y; from the hips: left x up).
Eigen::Vector3d body_forward(const Motion& m, int64_t t) {
  Eigen::Vector3d left = m.joint_d(t, kLeftHip) - m.joint_d(t, kRightHip);
  left.z() = 0.0;
  const Eigen::Vector3d forward = left.cross(Eigen::Vector3d::UnitZ());
  return forward.norm() > 1e-9 ? forward.normalized() : Eigen::Vector3d::UnitX();
}

// Moves the foot by (the reachable part of) d and puts the knee back between the hip and the
// moved ankle (two-bone IK, bone lengths of this frame kept, bending in the plane of the
// original knee off the decoded leg's line).
void move_foot(Motion& m, int64_t t, const Leg& leg, const Eigen::Vector3d& d) {
  const Eigen::Vector3d p_hip = m.joint_d(t, leg.hip), p_knee = m.joint_d(t, leg.knee);
  const Eigen::Vector3d p_ankle = m.joint_d(t, leg.ankle), p_toe = m.joint_d(t, leg.toe);
  const double thigh = (p_knee - p_hip).norm(), shin = (p_ankle - p_knee).norm();
  if (thigh < 1e-9 || shin < 1e-9) return;  // degenerate leg: leave the frame
  const Eigen::Vector3d shift = reachable_shift(m, t, leg, d, thigh + shin - 1e-6);
  if (shift.squaredNorm() == 0.0) return;
  const Eigen::Vector3d ankle_goal = p_ankle + shift;
  const Eigen::Vector3d hip_to_goal = ankle_goal - p_hip;
  const double reach = hip_to_goal.norm();
  const Eigen::Vector3d axis = hip_to_goal / reach;
  // the knee bends the way it did off the decoded leg's line: off the moved leg's line it could
  // fold backwards when the ankle moves past it (a swing re-timed ahead)
  const Eigen::Vector3d decoded_axis = (p_ankle - p_hip).normalized();
  Eigen::Vector3d bend = (p_knee - p_hip) - (p_knee - p_hip).dot(decoded_axis) * decoded_axis;
  if (bend.norm() < 1e-6) bend = body_forward(m, t);  // a straight leg: forward
  bend -= bend.dot(axis) * axis;
  if (bend.norm() < 1e-9) bend = Eigen::Vector3d::UnitX() - axis.x() * axis;
  bend.normalize();
  // law of cosines: the knee's distance along the axis, and off it
  const double along = (thigh * thigh - shin * shin + reach * reach) / (2.0 * reach);
  const double off = std::sqrt(std::max(0.0, thigh * thigh - along * along));
  const Eigen::Vector3d knee_new = p_hip + along * axis + off * bend;
  m.joint(t, leg.knee) = knee_new.cast<float>();
  m.joint(t, leg.ankle) = ankle_goal.cast<float>();
  m.joint(t, leg.toe) = (p_toe + shift).cast<float>();
}

// Whether the leg, stretched straight, leaves the foot short of its horizontal goal at frame t:
// a swinging foot that cannot reach the next spot yet is still in the air, so it stays at the
// swing clearance instead of coming down (and sliding along the floor to the spot).
bool falls_short(const Motion& m, int64_t t, const Leg& leg, const Eigen::Vector3d& d) {
  return (reachable_shift(m, t, leg, d, leg_length(m, t, leg) - 1e-6) - d).head<2>().norm() >
         kShortfall_m;
}

// The label (every frame without use_labels) where the toe base is also low and slow at frame t
// (slow: below max_speed_mps, or below pelvis_speed_fraction of the pelvis' horizontal speed
// when that is more).
std::vector<bool> gated_contacts(const Motion& m, const std::vector<bool>& label, int toe,
                                 const FootLockOptions& o) {
  const int64_t T = m.num_frames();
  std::vector<bool> gated(label.size(), false);
  const auto speed = [&](int64_t t, int j, bool horizontal) {
    const int64_t a = t + 1 < T ? t : t - 1;
    if (a < 0) return 0.0;
    Eigen::Vector3d v = (m.joint_d(a + 1, j) - m.joint_d(a, j)) * m.fps;
    if (horizontal) v.z() = 0.0;
    return v.norm();
  };
  for (int64_t t = 0; t < T; ++t) {
    if (o.use_labels && !label[t]) continue;
    const double limit =
        std::max(o.max_speed_mps, o.pelvis_speed_fraction * speed(t, kPelvis, true));
    gated[t] =
        m.joint(t, toe).z() < o.rest_toe_height_m + o.max_height_m && speed(t, toe, false) < limit;
  }
  return gated;
}

// Whether the leg takes the foot to its spot (d's horizontal part; reachable_shift) at frame t with
// the knee a little bent (kReachFraction of thigh + shin), or no straighter than it was decoded.
constexpr double kReachFraction = 0.99;

bool reaches(const Motion& m, int64_t t, const Leg& leg, const Eigen::Vector3d& d) {
  const double longest = std::max(kReachFraction * leg_length(m, t, leg),
                                  (m.joint_d(t, leg.ankle) - m.joint_d(t, leg.hip)).norm() + 1e-9);
  return (reachable_shift(m, t, leg, d, longest) - d).head<2>().norm() < 1e-6;
}

// Whether the leg reaches the interval's spot in every frame of it.
bool holdable(const Motion& m, const Leg& leg, const Interval& i, const FootLockOptions& o) {
  const std::vector<Eigen::Vector3d> d = hold_offsets(m, leg.toe, i, o);
  for (int64_t t = i.first; t <= i.last; ++t)
    if (!reaches(m, t, leg, d[t - i.first])) return false;
  return true;
}

// The interval cut into stretches whose spot the leg reaches in every frame, kSwingFrames apart
// (a decoded foot that slid further than a leg can stretch takes steps instead: in each gap it
// lifts, moves on and is set down). Stretches shorter than min_frames are dropped.
constexpr int64_t kSwingFrames = 3;

std::vector<Interval> holdable_parts(const Motion& m, const Leg& leg, const Interval& i,
                                     const FootLockOptions& o) {
  std::vector<Interval> parts;
  int64_t first = i.first;
  while (first + o.min_frames - 1 <= i.last) {
    Interval part{first, first + o.min_frames - 1};
    if (!holdable(m, leg, part, o)) {
      ++first;  // not even the shortest stretch from here: try from the next frame
      continue;
    }
    while (part.last < i.last && holdable(m, leg, {part.first, part.last + 1}, o)) ++part.last;
    parts.push_back(part);
    first = part.last + 1 + kSwingFrames;
  }
  return parts;
}

// The lowest joint's height in every frame (metres).
std::vector<double> lowest_joint_z(const Motion& m) {
  std::vector<double> lowest(static_cast<size_t>(m.num_frames()));
  for (int64_t t = 0; t < m.num_frames(); ++t) {
    lowest[t] = m.joint_d(t, 0).z();
    for (int j = 1; j < kNumJoints; ++j) lowest[t] = std::min(lowest[t], m.joint_d(t, j).z());
  }
  return lowest;
}

// Lowers every joint of frame t by the mean of gap over the frames within `half` of t (the
// clip's ends repeated), never by more than frame t's lowest joint stands above the rest height
// plus kept[t] (a jump's flight, kept_flights): nothing goes under the floor.
void lower_by_spread_gap(Motion& m, const std::vector<double>& lowest,
                         const std::vector<double>& gap, int64_t half, double rest_m,
                         const std::vector<double>& kept) {
  const int64_t T = m.num_frames();
  for (int64_t t = 0; t < T; ++t) {
    double sum = 0.0;
    for (int64_t k = t - half; k <= t + half; ++k) sum += gap[std::clamp<int64_t>(k, 0, T - 1)];
    const double drop = std::min(sum / static_cast<double>(2 * half + 1),
                                 std::max(0.0, lowest[t] - rest_m - kept[t]));
    for (int j = 0; j < kNumJoints; ++j) m.joint(t, j).z() -= static_cast<float>(drop);
  }
}

// A spell off the floor (the lowest joint more than kAirborne_m above rest_toe_height_m) is a
// flight only if the body rose enough for it: a fall from the pelvis' rise h over the spell
// takes 2 sqrt(2 h / g), and a spell longer than that plus kFlightSlackFrames is a hover. A
// hover's frames are lowered until their lowest joint is at the rest height, the drop spread
// over kFlightSlackFrames each side (never below the floor).
constexpr double kAirborne_m = 0.01;
constexpr int64_t kFlightSlackFrames = 2;
constexpr double kGravity_mps2 = 9.81;

// The spells off the floor: [first, last] frames whose lowest joint is more than kAirborne_m
// above the rest height, and the pelvis' rise over each from the lower of its take-off and
// landing frames (the frames on the floor either side; the spell's ends at the clip's).
struct Spell {
  int64_t first, last;
  double rise_m;
};
std::vector<Spell> airborne_spells(const Motion& m, const std::vector<double>& lowest,
                                   double rest_m) {
  const int64_t T = m.num_frames();
  const auto airborne = [&](int64_t t) { return lowest[t] > rest_m + kAirborne_m; };
  std::vector<Spell> spells;
  for (int64_t first = 0; first < T; ++first) {
    if (!airborne(first)) continue;
    int64_t last = first;
    while (last + 1 < T && airborne(last + 1)) ++last;
    const int64_t before = std::max<int64_t>(0, first - 1), after = std::min(T - 1, last + 1);
    double top = m.joint_d(first, kPelvis).z();
    for (int64_t t = first; t <= last; ++t) top = std::max(top, m.joint_d(t, kPelvis).z());
    spells.push_back({first, last,
                      std::max(0.0, top - std::min(m.joint_d(before, kPelvis).z(),
                                                   m.joint_d(after, kPelvis).z()))});
    first = last;
  }
  return spells;
}

// A decoder's jump can come out slowed down: the body pushes off from a crouch (the pelvis
// rises kJumpRise_m or more) and then floats for longer than any fall takes, which the landings
// below would bring down whole. What stays is the flight a throw up to the spell's highest
// clearance c makes: about the frame of that apex, for |dt| < sqrt(2 c / g), the lowest joint
// keeps c - g dt^2 / 2 above the rest height (kept[t]; 0 elsewhere, and never more than the
// frame had). A spell whose apex is under kJumpClearance_m, or whose pelvis barely rose (a
// float, a standing person's drift), keeps nothing: at 5 cm a decoded squat's stand-up, off
// the floor by 5-6 cm, kept a 3-frame hop (1 seed of 6); the bundled model's jumps clear 9-18.
constexpr double kJumpRise_m = 0.10;
constexpr double kJumpClearance_m = 0.08;
constexpr double kApexBand_m = 0.005;
// lowest: lowest_joint_z(m).
std::vector<double> kept_flights(const Motion& m, const std::vector<double>& lowest,
                                 const FootLockOptions& o) {
  std::vector<double> kept(lowest.size(), 0.0);
  for (const Spell& s : airborne_spells(m, lowest, o.rest_toe_height_m)) {
    double top = lowest[s.first];
    for (int64_t t = s.first; t <= s.last; ++t) top = std::max(top, lowest[t]);
    // the apex: the middle of the frames within kApexBand_m of the top (a decoded plateau)
    int64_t from = s.last, to = s.first;
    for (int64_t t = s.first; t <= s.last; ++t)
      if (lowest[t] >= top - kApexBand_m) from = std::min(from, t), to = std::max(to, t);
    const double apex = 0.5 * static_cast<double>(from + to);
    const double c = top - o.rest_toe_height_m;
    // the push-off: the pelvis' rise over the spell (Spell::rise_m), or to the apex from its
    // lowest in the spell before it (a decoded crouch can itself stand off the floor)
    double crouch = m.joint_d(std::max<int64_t>(0, s.first - 1), kPelvis).z();
    for (int64_t t = s.first; t <= from; ++t) crouch = std::min(crouch, m.joint_d(t, kPelvis).z());
    double peak = crouch;
    for (int64_t t = from; t <= to; ++t) peak = std::max(peak, m.joint_d(t, kPelvis).z());
    if (c < kJumpClearance_m || std::max(peak - crouch, s.rise_m) < kJumpRise_m) continue;
    for (int64_t t = s.first; t <= s.last; ++t) {
      const double dt = (t - apex) / m.fps;
      kept[t] = std::clamp(c - 0.5 * kGravity_mps2 * dt * dt, 0.0, lowest[t] - o.rest_toe_height_m);
    }
  }
  return kept;
}

void land_unballistic_flights(Motion& m, const FootLockOptions& o,
                              const std::vector<double>& kept) {
  const std::vector<double> lowest = lowest_joint_z(m);
  std::vector<double> gap(lowest.size(), 0.0);
  for (const Spell& s : airborne_spells(m, lowest, o.rest_toe_height_m)) {
    const double fall_s = 2.0 * std::sqrt(2.0 * s.rise_m / kGravity_mps2);
    if ((s.last - s.first + 1) / m.fps > fall_s + kFlightSlackFrames / m.fps)
      for (int64_t t = s.first; t <= s.last; ++t) gap[t] = lowest[t] - o.rest_toe_height_m;
  }
  lower_by_spread_gap(m, lowest, gap, kFlightSlackFrames, o.rest_toe_height_m, kept);
}

// The body brought down where no joint came near the floor for longer than a flight: d[t] =
// the lowest joint's height above rest_toe_height_m, lowest over the frames within half of
// max_flight_s of t, spread by a running mean over the same frames; every joint of frame t is
// lowered by it. A jump's flight shorter than max_flight_s keeps its height. lowest:
// lowest_joint_z(m).
void land_long_flights(Motion& m, const std::vector<double>& lowest, const FootLockOptions& o,
                       const std::vector<double>& kept) {
  const int64_t T = m.num_frames();
  const int64_t half = std::max<int64_t>(1, std::llround(0.5 * o.max_flight_s * m.fps));
  std::vector<double> gap(T, 0.0);
  for (int64_t t = 0; t < T; ++t) {
    double low = lowest[t];
    for (int64_t k = std::max<int64_t>(0, t - half); k <= std::min(T - 1, t + half); ++k)
      low = std::min(low, lowest[k]);
    gap[t] = std::max(0.0, low - o.rest_toe_height_m);
  }
  lower_by_spread_gap(m, lowest, gap, half, o.rest_toe_height_m, kept);
}

// While both feet are in contact the body cannot travel: a decoded person gliding along the
// floor (pelvis and both toe bases stepping the same way, as a standing person drifting) is
// moved back, from that frame on, by the part of the step all three share: per axis, the
// smallest of the three where all step the same way, when neither toe moves as fast as a swing
// (kSwingStep_m). A foot that swings (a slow walk's swing counts as low and slow), feet sliding
// while the pelvis goes the other way (a decoded squat's), or a pelvis moving over still feet are
// left to the holds.
Eigen::Vector2d shared_step(const Motion& m, int64_t t) {
  const auto step = [&](int j) {
    return Eigen::Vector2d((m.joint_d(t, j) - m.joint_d(t - 1, j)).head<2>());
  };
  const std::array<Eigen::Vector2d, 3> steps = {step(kPelvis), step(kLeftFoot), step(kRightFoot)};
  if (steps[1].norm() > kSwingStep_m || steps[2].norm() > kSwingStep_m)
    return Eigen::Vector2d::Zero();  // a foot swings: the body travels on its steps
  Eigen::Vector2d shared = Eigen::Vector2d::Zero();
  for (int k = 0; k < 2; ++k) {
    const bool forward = steps[0][k] > 0 && steps[1][k] > 0 && steps[2][k] > 0;
    const bool back = steps[0][k] < 0 && steps[1][k] < 0 && steps[2][k] < 0;
    if (!forward && !back) continue;
    const double smallest =
        std::min({std::abs(steps[0][k]), std::abs(steps[1][k]), std::abs(steps[2][k])});
    shared[k] = forward ? smallest : -smallest;
  }
  return shared;
}

void anchor_double_support(Motion& m, const std::array<std::vector<bool>, 2>& contact) {
  // the offsets from the decoded steps first, then the shifts (a shifted frame's step is not one)
  std::vector<Eigen::Vector2d> offset(static_cast<size_t>(m.num_frames()), Eigen::Vector2d::Zero());
  for (int64_t t = 1; t < m.num_frames(); ++t) {
    const bool both = contact[0][t - 1] && contact[0][t] && contact[1][t - 1] && contact[1][t];
    offset[t] = offset[t - 1] - (both ? shared_step(m, t) : Eigen::Vector2d::Zero());
  }
  for (int64_t t = 1; t < m.num_frames(); ++t)
    for (int j = 0; j < kNumJoints; ++j) {
      m.joint(t, j).x() += static_cast<float>(offset[t].x());
      m.joint(t, j).y() += static_cast<float>(offset[t].y());
    }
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

void lock_feet(Motion& motion, const FootContacts& contact, const FootLockOptions& options) {
  const int64_t T = motion.num_frames();
  for (int f = 0; f < 2; ++f)
    if (static_cast<int64_t>(contact[f].size()) != T)
      fail("lock_feet", "the contact labels cover " + std::to_string(contact[f].size()) +
                            " frames, the motion has " + std::to_string(T));
  if (options.min_frames < 1 || options.blend_frames < 0 || !(options.max_height_m > 0) ||
      !(options.max_speed_mps > 0) || !(options.pelvis_speed_fraction >= 0) ||
      !(options.max_flight_s >= 0) || !std::isfinite(options.max_flight_s))
    fail("lock_feet",
         "min_frames must be >= 1, blend_frames >= 0, the limits > 0 and "
         "pelvis_speed_fraction, max_flight_s finite and >= 0");
  if (!(options.rest_toe_height_m >= 0) || !std::isfinite(options.swing_clearance_m) ||
      !(options.swing_clearance_m == 0 || options.swing_clearance_m > options.rest_toe_height_m))
    fail("lock_feet", "rest_toe_height_m must be >= 0 and swing_clearance_m 0 or above it");
  if (options.max_flight_s > 0) {
    // both from the motion as it came: the landings below move it
    const std::vector<double> lowest = lowest_joint_z(motion);
    const std::vector<double> kept = kept_flights(motion, lowest, options);
    land_long_flights(motion, lowest, options, kept);
    land_unballistic_flights(motion, options, kept);
  }
  if (options.anchor_double_support) {
    std::array<std::vector<bool>, 2> gated;
    for (int f = 0; f < 2; ++f)
      gated[f] = gated_contacts(motion, contact[f], kLegs[f].toe, options);
    anchor_double_support(motion, gated);
  }
  for (int f = 0; f < 2; ++f) {
    const Leg& leg = kLegs[f];
    std::vector<Interval> intervals;
    for (const Interval& i : contact_intervals(gated_contacts(motion, contact[f], leg.toe, options),
                                               options.min_frames))
      if (!options.hold_height) {
        intervals.push_back(i);
      } else {
        for (const Interval& part : holdable_parts(motion, leg, i, options))
          intervals.push_back(part);
      }
    FootPath path(motion, leg.toe, options);
    std::vector<bool> held(static_cast<size_t>(T), false);
    for (const Interval& i : intervals) {
      path.hold(i);
      for (int64_t t = i.first; t <= i.last; ++t) held[t] = true;
    }
    for (const Interval& i : intervals) path.fade_around(i);
    if (options.swing_clearance_m > 0) {
      for (size_t k = 1; k < intervals.size(); ++k)
        path.swing(intervals[k - 1].last, intervals[k].first);
      if (!intervals.empty()) {
        path.edge_swing(intervals.front().first, -1);
        path.edge_swing(intervals.back().last, +1);
      }
      path.clear_moving(held);
    }
    std::vector<Eigen::Vector3d> d = path.offsets();
    for (int64_t t = 0; t < T; ++t) {
      if (d[t].squaredNorm() == 0.0) continue;
      if (options.swing_clearance_m > 0 && !held[t] && falls_short(motion, t, leg, d[t]))
        d[t].z() = std::max(d[t].z(), options.swing_clearance_m - motion.joint(t, leg.toe).z());
      move_foot(motion, t, leg, d[t]);
    }
  }
}

}  // namespace umf
