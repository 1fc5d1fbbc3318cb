// Tests for corpus/locomotion: physical validity of every locomotion kind over several seeds
// (bone lengths, ground, planted-foot slide, GMD-style skating, jerk, joint ranges), the requested
// speed and direction, curved-path heading, determinism, and a comparison with a real CMU clip.
//
// Metrics as computed here (fps = frames per second, p = joint positions in W):
//   planted slide   mean horizontal displacement per frame of the toe joints (left_foot,
//                   right_foot) over frame pairs where the joint is within 1 cm of its lowest
//                   height in the clip in both frames (the clip's own contact height: 0.035 m
//                   for the rig's toes, about 0 for a grounded capture), metres per frame
//   skating ratio   GMD: toe joints 10/11, frame pairs with height < 5 cm in both frames and
//                   horizontal speed > 0.5 m/s, also > 0.5 m/s after 5-frame smoothing; the
//                   fraction of all (foot, frame pair) samples
//   jerk            mean over frames and joints of |third difference| * fps^3, m/s^3
#include "umf/generator/corpus/locomotion.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>

#include "test_paths.h"
#include "umf/generator/corpus/actions.h"
#include "umf/generator/corpus/validity.h"
#include "umf/motion/error.h"
#include "umf/motion/importers.h"

namespace umf::corpus {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

// Mean jerk bounds, m/s^3 (see Metrics). Measured (seeds 1..3, worst): walk 171 (220 before the
// walking step grew to 0.66 m at 1.35 m/s, the stance leg to 0.97 of its length and the swing
// window to 0.93 of the swing), jog 371, run 430 (679 before the running step grew to 1.25 m
// at 3.7 m/s with a 0.28 duty factor and the footsteps 5 cm further forward), backward 128,
// sideways 94, turn in place 34, idle 0; the real CMU 01_01 clip (mostly slow playground moves, not a walk): 166. The swing
// leg dominates (knees, ankles and toes: a 0.4 s swing over a metre with quintic profiles);
// jerk grows with the cube of the gait frequency.
double jerk_bound(Gait gait) { return gait == Gait::kWalk ? 200.0 : gait == Gait::kJog ? 450.0 : 800.0; }

struct Metrics {
  double bone_dev_m = 0;       // max |bone length - skeleton's|
  double lowest_z_m = 0;       // lowest joint over the clip
  double slide_mm = 0;         // planted slide, mm per frame
  int64_t planted_pairs = 0;   // frame pairs counted in slide_mm
  double skating = 0;          // skating ratio
  double jerk = 0;             // mean jerk, m/s^3
};

Metrics measure(const Motion& m, const Skeleton* skeleton) {
  Metrics out;
  const int64_t T = m.num_frames();
  const double fps = m.fps;
  out.lowest_z_m = motion_lowest_z(m);
  if (skeleton != nullptr) {
    for (int64_t t = 0; t < T; ++t)
      for (int j = 1; j < kNumJoints; ++j)
        out.bone_dev_m = std::max(out.bone_dev_m, std::abs((m.joint_d(t, j) - m.joint_d(t, kParents[j])).norm() -
                                                           skeleton->offsets[j].norm()));
  }
  double slide_sum = 0.0;
  int64_t skate = 0, samples = 0;
  for (int j : {kLeftFoot, kRightFoot}) {
    double floor_z = std::numeric_limits<double>::infinity();
    for (int64_t t = 0; t < T; ++t) floor_z = std::min(floor_z, m.joint_d(t, j).z());
    std::vector<double> speed(T > 1 ? T - 1 : 0);
    for (int64_t t = 0; t + 1 < T; ++t)
      speed[t] = (m.joint_d(t + 1, j) - m.joint_d(t, j)).head<2>().norm() * fps;
    for (int64_t t = 0; t + 1 < T; ++t) {
      const double z0 = m.joint_d(t, j).z(), z1 = m.joint_d(t + 1, j).z();
      if (z0 - floor_z < 0.01 && z1 - floor_z < 0.01) {
        slide_sum += speed[t] / fps;
        ++out.planted_pairs;
      }
      double smooth = 0.0;
      int n = 0;
      for (int64_t u = std::max<int64_t>(0, t - 2); u <= std::min<int64_t>(T - 2, t + 2); ++u)
        smooth += speed[u], ++n;
      smooth /= n;
      if (z0 < 0.05 && z1 < 0.05 && speed[t] > 0.5 && smooth > 0.5) ++skate;
      ++samples;
    }
  }
  out.slide_mm = out.planted_pairs > 0 ? 1000.0 * slide_sum / out.planted_pairs : 0.0;
  out.skating = samples > 0 ? static_cast<double>(skate) / samples : 0.0;
  double jerk_sum = 0.0;
  int64_t jerk_n = 0;
  for (int64_t t = 0; t + 3 < T; ++t)
    for (int j = 0; j < kNumJoints; ++j) {
      const Vector3d d3 = m.joint_d(t + 3, j) - 3.0 * m.joint_d(t + 2, j) +
                          3.0 * m.joint_d(t + 1, j) - m.joint_d(t, j);
      jerk_sum += d3.norm() * fps * fps * fps;
      ++jerk_n;
    }
  out.jerk = jerk_n > 0 ? jerk_sum / jerk_n : 0.0;
  return out;
}

// facing direction (yaw) of frame t from hips and shoulders
double facing_yaw(const Motion& m, int64_t t) {
  const Vector3d across = (m.joint_d(t, kRightHip) - m.joint_d(t, kLeftHip)) +
                          (m.joint_d(t, kRightShoulder) - m.joint_d(t, kLeftShoulder));
  const Vector3d forward = Vector3d::UnitZ().cross(across);
  return std::atan2(forward.y(), forward.x());
}

struct Case {
  const char* name;
  LocomotionKind kind;
  Gait gait;
};

const Case kCases[] = {
    {"walk", LocomotionKind::kStraight, Gait::kWalk},
    {"jog", LocomotionKind::kStraight, Gait::kJog},
    {"run", LocomotionKind::kStraight, Gait::kRun},
    {"curved walk", LocomotionKind::kCurved, Gait::kWalk},
    {"curved run", LocomotionKind::kCurved, Gait::kRun},
    {"backward", LocomotionKind::kBackward, Gait::kWalk},
    {"sideways", LocomotionKind::kSideways, Gait::kWalk},
    {"turn in place", LocomotionKind::kTurnInPlace, Gait::kWalk},
    {"idle", LocomotionKind::kIdle, Gait::kWalk},
};

constexpr uint64_t kSeeds[] = {1, 2, 3};

LocomotionParams sample(const Case& c, uint64_t seed, nn::Rng& rng) {
  rng.reseed(seed);
  LocomotionParams p = locomotion_sample_params(c.kind, c.gait, rng);
  p.duration_s = std::min(p.duration_s, 6.0);  // keeps the test fast
  return p;
}

TEST(CorpusLocomotionTest, EveryKindIsPhysicallyValid) {
  std::printf("%-14s %9s %9s %9s %8s %9s %8s %6s\n", "kind", "bone_m", "lowest_m", "slide_mm",
              "skating", "jerk", "speed%", "clamp");
  for (const Case& c : kCases) {
    Metrics worst;
    worst.lowest_z_m = 1e9;
    double worst_speed_err = 0.0;
    int clamped = 0;
    for (uint64_t seed : kSeeds) {
      nn::Rng rng(0);
      const LocomotionParams p = sample(c, seed, rng);
      const LocomotionResult r = locomotion_generate(p, rng);
      const Motion& m = r.motion;
      SCOPED_TRACE(std::string(c.name) + " seed " + std::to_string(seed));
      ASSERT_EQ(m.num_frames(), std::llround(p.duration_s * 30.0) + 1);
      const Metrics k = measure(m, &r.character.skeleton);
      EXPECT_LE(k.bone_dev_m, 1e-4);
      EXPECT_GE(k.lowest_z_m, 0.0);
      EXPECT_LE(k.slide_mm, 2.0);
      EXPECT_LE(k.skating, 0.05);
      EXPECT_LE(k.jerk, jerk_bound(c.gait));
      EXPECT_EQ(r.ik_clamped, 0);
      clamped += r.ik_clamped;
      for (size_t t = 0; t < r.poses.size(); ++t) {
        const std::vector<int> v = pose_range_violations(r.poses[t]);
        EXPECT_TRUE(v.empty()) << "frame " << t << " joint " << (v.empty() ? -1 : v[0]);
        if (!v.empty()) break;
      }
      // speed and direction of travel (pelvis ground displacement)
      const int64_t T = m.num_frames();
      const Vector2d d = (m.joint_d(T - 1, kPelvis) - m.joint_d(0, kPelvis)).head<2>();
      const double dur = m.duration_s();
      const Vector2d facing(std::cos(p.heading_rad), std::sin(p.heading_rad));
      const Vector2d left(-facing.y(), facing.x());
      double speed_err = 0.0;
      switch (c.kind) {
        case LocomotionKind::kStraight:
          speed_err = d.dot(facing) / dur / p.speed_mps - 1.0;
          EXPECT_NEAR(d.dot(left), 0.0, 0.06);
          break;
        case LocomotionKind::kBackward:
          EXPECT_LT(d.dot(facing), 0.0);
          speed_err = -d.dot(facing) / dur / p.speed_mps - 1.0;
          EXPECT_NEAR(d.dot(left), 0.0, 0.06);
          break;
        case LocomotionKind::kSideways:
          speed_err = (p.move_left ? 1.0 : -1.0) * d.dot(left) / dur / p.speed_mps - 1.0;
          EXPECT_NEAR(d.dot(facing), 0.0, 0.05);
          break;
        case LocomotionKind::kCurved: {
          // the chord of the circle, and the heading turned by speed / radius
          // the pelvis stays on the circle and goes round it at speed / radius
          const double turn = p.speed_mps / p.turn_radius_m * dur;
          const double sign = p.turn_left ? 1.0 : -1.0;
          const Vector2d centre = p.start_xy + sign * p.turn_radius_m * left;
          double around = 0.0;
          for (int64_t t = 0; t < T; ++t) {
            const Vector2d r = m.joint_d(t, kPelvis).head<2>() - centre;
            EXPECT_NEAR(r.norm(), p.turn_radius_m, 0.06);
            if (t == 0) continue;
            const Vector2d r0 = m.joint_d(t - 1, kPelvis).head<2>() - centre;
            around += std::atan2(r0.x() * r.y() - r0.y() * r.x(), r0.dot(r));
          }
          speed_err = sign * around / turn - 1.0;
          double turned = 0.0;
          for (int64_t t = 1; t < T; ++t)
            turned += std::remainder(facing_yaw(m, t) - facing_yaw(m, t - 1), 2.0 * 3.14159265358979);
          EXPECT_NEAR(turned, (p.turn_left ? 1.0 : -1.0) * turn, 0.15);
          break;
        }
        case LocomotionKind::kTurnInPlace: {
          EXPECT_LT(d.norm(), 0.08);
          double turned = 0.0;
          for (int64_t t = 1; t < T; ++t)
            turned += std::remainder(facing_yaw(m, t) - facing_yaw(m, t - 1), 2.0 * 3.14159265358979);
          EXPECT_NEAR(turned, (p.turn_left ? 1.0 : -1.0) * p.turn_rate_rps * dur, 0.15);
          break;
        }
        case LocomotionKind::kIdle:
          EXPECT_LT(d.norm(), 0.06);
          break;
      }
      EXPECT_LE(std::abs(speed_err), 0.10);
      worst.bone_dev_m = std::max(worst.bone_dev_m, k.bone_dev_m);
      worst.lowest_z_m = std::min(worst.lowest_z_m, k.lowest_z_m);
      worst.slide_mm = std::max(worst.slide_mm, k.slide_mm);
      worst.skating = std::max(worst.skating, k.skating);
      worst.jerk = std::max(worst.jerk, k.jerk);
      worst_speed_err = std::max(worst_speed_err, std::abs(speed_err));
    }
    std::printf("%-14s %9.2e %9.4f %9.3f %8.4f %9.1f %8.2f %6d\n", c.name, worst.bone_dev_m,
                worst.lowest_z_m, worst.slide_mm, worst.skating, worst.jerk,
                100.0 * worst_speed_err, clamped);
  }
}

TEST(CorpusLocomotionTest, ToesStayLowInStanceAndEarlySwing) {
  nn::Rng rng(4);
  LocomotionParams p;
  p.duration_s = 4.0;
  const LocomotionResult r = locomotion_generate(p, rng);
  const Motion& m = r.motion;
  double max_toe = 0.0, max_ankle = 0.0;
  for (int64_t t = 0; t < m.num_frames(); ++t) {
    max_toe = std::max(max_toe, m.joint_d(t, kLeftFoot).z());
    max_ankle = std::max(max_ankle, m.joint_d(t, kLeftAnkle).z());
  }
  // walking clearance: the toe rises by 5..12 cm at most, the ankle stays below 30 cm
  EXPECT_GT(max_toe - kToeHeight_m, 0.05);
  EXPECT_LT(max_toe - kToeHeight_m, 0.12);
  EXPECT_LT(max_ankle, 0.30);
}

TEST(CorpusLocomotionTest, RunHasAFlightPhaseAndWalkHasDoubleSupport) {
  for (Gait gait : {Gait::kWalk, Gait::kRun}) {
    nn::Rng rng(9);
    LocomotionParams p;
    p.gait = gait;
    p.duration_s = 3.0;
    const Motion m = locomotion_generate(p, rng).motion;
    int flight = 0, double_support = 0;
    for (int64_t t = 0; t < m.num_frames(); ++t) {
      const bool l = m.joint_d(t, kLeftFoot).z() < kToeHeight_m + 0.005;
      const bool r = m.joint_d(t, kRightFoot).z() < kToeHeight_m + 0.005;
      flight += !l && !r;
      double_support += l && r;
    }
    if (gait == Gait::kRun) {
      EXPECT_GT(flight, 5);
      EXPECT_EQ(double_support, 0);
    } else {
      EXPECT_EQ(flight, 0);
      EXPECT_GT(double_support, 5);
    }
  }
}

TEST(CorpusLocomotionTest, ArmsSwingOppositeToLegs) {
  nn::Rng rng(2);
  LocomotionParams p;
  p.duration_s = 4.0;
  const Motion m = locomotion_generate(p, rng).motion;
  // correlation of (left wrist - right wrist) and (left ankle - right ankle) along the facing
  double sum = 0.0, norm_a = 0.0, norm_b = 0.0;
  for (int64_t t = 0; t < m.num_frames(); ++t) {
    const double a = m.joint_d(t, kLeftWrist).x() - m.joint_d(t, kRightWrist).x();
    const double b = m.joint_d(t, kLeftAnkle).x() - m.joint_d(t, kRightAnkle).x();
    sum += a * b, norm_a += a * a, norm_b += b * b;
  }
  EXPECT_LT(sum / std::sqrt(norm_a * norm_b), -0.5);
}

TEST(CorpusLocomotionTest, TorsoLeansWithSpeed) {
  double lean_walk = 0.0, lean_run = 0.0;
  for (Gait gait : {Gait::kWalk, Gait::kRun}) {
    nn::Rng rng(1);
    LocomotionParams p;
    p.gait = gait;
    p.duration_s = 2.0;
    const Motion m = locomotion_generate(p, rng).motion;
    double lean = 0.0;
    for (int64_t t = 0; t < m.num_frames(); ++t) {
      const Vector3d d = m.joint_d(t, kNeck) - m.joint_d(t, kPelvis);
      lean += std::atan2(d.x(), d.z());
    }
    (gait == Gait::kWalk ? lean_walk : lean_run) = lean / m.num_frames();
  }
  EXPECT_GT(lean_run, lean_walk + 0.05);
}

TEST(CorpusLocomotionTest, SameSeedSameBitsDifferentSeedDifferentMotion) {
  const auto make = [](uint64_t seed) {
    nn::Rng rng(seed);
    const LocomotionParams p = locomotion_sample_params(LocomotionKind::kCurved, Gait::kJog, rng);
    return locomotion_generate(p, rng).motion;
  };
  const Motion a = make(17), b = make(17), c = make(18);
  ASSERT_EQ(a.p_W.size(), b.p_W.size());
  EXPECT_EQ(std::memcmp(a.p_W.data(), b.p_W.data(), a.p_W.size() * sizeof(float)), 0);
  EXPECT_TRUE(a.p_W.size() != c.p_W.size() ||
              std::memcmp(a.p_W.data(), c.p_W.data(), a.p_W.size() * sizeof(float)) != 0);
}

TEST(CorpusLocomotionTest, RejectsBadParams) {
  LocomotionParams p;
  p.duration_s = 0.0;
  EXPECT_THROW(locomotion_synthesize(p, GaitStyle{}), Error);
  p = LocomotionParams{};
  p.height_factor = 2.0;
  EXPECT_THROW(locomotion_synthesize(p, GaitStyle{}), Error);
  p = LocomotionParams{};
  p.kind = LocomotionKind::kCurved;
  p.turn_radius_m = 0.2;
  EXPECT_THROW(locomotion_synthesize(p, GaitStyle{}), Error);
}

// max joint distance between two poses, metres
double pose_distance(const Character& ch, const Pose& a, const Pose& b) {
  const auto pa = fk_frame(ch.skeleton, a), pb = fk_frame(ch.skeleton, b);
  double d = 0.0;
  for (int j = 0; j < kNumJoints; ++j) d = std::max(d, (pa[j] - pb[j]).norm());
  return d;
}

// Starting from and stopping in the standing pose of actions.h: every kind, start only, end
// only and both; the first / last pose is action_standing_pose (1e-9 m), the last 0.25 s hold
// still, and the clip stays physically valid with the walking jerk bounds.
TEST(CorpusLocomotionTest, StartsAndEndsInTheStandingPose) {
  std::printf("%-14s %5s %9s %9s %8s %9s %6s %8s\n", "kind", "mode", "lowest_m", "slide_mm",
              "skating", "jerk", "clamp", "dist_m");
  for (const Case& c : kCases) {
    for (int mode = 1; mode <= 3; ++mode) {
      Metrics worst;
      worst.lowest_z_m = 1e9;
      double dist = 0.0;
      int clamped = 0;
      for (uint64_t seed : kSeeds) {
        nn::Rng rng(0);
        LocomotionParams p = sample(c, seed + 10 * mode, rng);
        p.start_standing = mode & 1;
        p.end_standing = mode & 2;
        p.duration_s = std::max(p.duration_s, 3.0);
        const LocomotionResult r = locomotion_generate(p, rng);
        SCOPED_TRACE(std::string(c.name) + " mode " + std::to_string(mode) + " seed " +
                     std::to_string(seed));
        const Metrics k = measure(r.motion, &r.character.skeleton);
        EXPECT_LE(k.bone_dev_m, 1e-4);
        EXPECT_GE(k.lowest_z_m, 0.0);
        EXPECT_LE(k.slide_mm, 2.0);
        EXPECT_LE(k.skating, 0.05);
        EXPECT_LE(k.jerk, jerk_bound(c.gait));
        EXPECT_EQ(r.ik_clamped, 0);
        for (size_t t = 0; t < r.poses.size(); ++t) {
          const std::vector<int> v = pose_range_violations(r.poses[t]);
          EXPECT_TRUE(v.empty()) << "frame " << t << " joint " << (v.empty() ? -1 : v[0]);
          if (!v.empty()) break;
        }
        EXPECT_LT(pose_distance(r.character, r.poses.front(),
                                action_standing_pose(r.character, r.start_placement)),
                  p.start_standing ? 1e-9 : 1e9);
        EXPECT_NEAR(r.start_placement.p_W.x(), p.start_xy.x(), 1e-12);
        EXPECT_NEAR(r.start_placement.heading_rad, p.heading_rad, 1e-12);
        if (p.end_standing) {
          const Pose stand = action_standing_pose(r.character, r.end_placement);
          EXPECT_LT(pose_distance(r.character, r.poses.back(), stand), 1e-9);
          // holds still over the last 0.25 s
          const size_t T = r.poses.size();
          EXPECT_LT(pose_distance(r.character, r.poses[T - 8], stand), 1e-9);
        }
        worst.lowest_z_m = std::min(worst.lowest_z_m, k.lowest_z_m);
        worst.slide_mm = std::max(worst.slide_mm, k.slide_mm);
        worst.skating = std::max(worst.skating, k.skating);
        worst.jerk = std::max(worst.jerk, k.jerk);
        clamped += r.ik_clamped;
        dist = std::max(dist, r.distance_m);
      }
      std::printf("%-14s %5s %9.4f %9.3f %8.4f %9.1f %6d %8.2f\n", c.name,
                  mode == 1 ? "start" : mode == 2 ? "end" : "both", worst.lowest_z_m,
                  worst.slide_mm, worst.skating, worst.jerk, clamped, dist);
    }
  }
}

// A standing action and a walk that starts and ends standing chain without a seam: the join
// frames have no velocity or acceleration jump (jerk across the joins stays in the walk's range).
TEST(CorpusLocomotionTest, ChainsWithStandingActions) {
  nn::Rng rng(5);
  const Character ch = character_make(1.0);
  ActionParams wave;
  wave.action = "wave";
  wave.repetitions = 2;
  const Placement start{Vector2d(1.0, -0.5), 0.4};
  std::vector<Pose> poses = action_generate(ch, wave, start, rng);
  LocomotionParams p;
  p.start_xy = start.p_W;
  p.heading_rad = start.heading_rad;
  p.start_standing = p.end_standing = true;
  p.duration_s = 4.0;
  const LocomotionResult walk = locomotion_generate(p, rng);
  EXPECT_LT(pose_distance(ch, poses.back(), walk.poses.front()), 1e-9);
  poses.insert(poses.end(), walk.poses.begin() + 1, walk.poses.end());
  const std::vector<Pose> squat = action_generate(ch, [] {
    ActionParams q;
    q.action = "squat";
    return q;
  }(), walk.end_placement, rng);
  EXPECT_LT(pose_distance(ch, poses.back(), squat.front()), 1e-9);
  poses.insert(poses.end(), squat.begin() + 1, squat.end());
  const Motion m = motion_from_poses(ch, poses, 30.0);
  const Metrics k = measure(m, &ch.skeleton);
  EXPECT_LE(k.jerk, jerk_bound(Gait::kWalk));
  EXPECT_LE(k.skating, 0.05);
  EXPECT_LE(k.slide_mm, 2.0);
  // the walk went somewhere: about speed * (duration - ramps and settling)
  EXPECT_GT((walk.end_placement.p_W - start.p_W).norm(), 2.0);
}

// distance_m: the path covers exactly the distance and stops there.
TEST(CorpusLocomotionTest, DistanceModeStopsAtTheDistance) {
  for (const Case& c : kCases) {
    if (c.kind == LocomotionKind::kTurnInPlace || c.kind == LocomotionKind::kIdle) continue;
    for (double distance : {0.6, 2.5, 7.0}) {
      nn::Rng rng(3);
      LocomotionParams p = locomotion_sample_params(c.kind, c.gait, rng);
      p.start_standing = p.end_standing = true;
      p.distance_m = distance;
      const LocomotionResult r = locomotion_generate(p, rng);
      SCOPED_TRACE(std::string(c.name) + " " + std::to_string(distance));
      EXPECT_NEAR(r.distance_m, distance, 1e-6);
      EXPECT_LE(r.speed_mps, p.speed_mps + 1e-9);
      if (c.kind != LocomotionKind::kCurved) {
        EXPECT_NEAR((r.end_placement.p_W - p.start_xy).norm(), distance, 1e-6);
      }
      const Metrics k = measure(r.motion, &r.character.skeleton);
      EXPECT_LE(k.skating, 0.05);
      EXPECT_LE(k.slide_mm, 2.0);
      EXPECT_LE(k.jerk, jerk_bound(c.gait));
      EXPECT_EQ(r.ik_clamped, 0);
      EXPECT_LT(pose_distance(r.character, r.poses.back(),
                              action_standing_pose(r.character, r.end_placement)),
                1e-9);
    }
  }
}

// Reference figures of real motion (printed next to ours; the CMU clip must meet the jerk bound
// with a wide margin for the bound to mean anything).
TEST(CorpusLocomotionTest, CmuReferenceFigures) {
  if (!std::filesystem::exists(test::kCmuBvh)) GTEST_SKIP() << "no CMU clip";
  const Scene scene = import_bvh(test::kCmuBvh, {});
  const Metrics k = measure(scene.people[0], nullptr);
  std::printf("CMU 01_01: slide %.3f mm/frame (%lld pairs), skating %.4f, jerk %.1f m/s^3\n",
              k.slide_mm, static_cast<long long>(k.planted_pairs), k.skating, k.jerk);
  EXPECT_GT(k.jerk, 0.0);
}

// Regression (the seed-1 corpus blow-up): short standing-to-standing segments of tall
// characters, where each foot steps once from its start spot to its end spot, had no footstep
// to fit the pelvis height to (it stayed at 1e9 m). The exact segments of clips 2423, 4069 and
// 5935 under many styles, and a sweep of short segments at the height extremes: each one is a
// whole motion (or throws Error, never a broken one).
TEST(CorpusLocomotionTest, ShortStandingSegmentsOfTallCharactersAreWhole) {
  struct Segment {
    LocomotionKind kind;
    double height_factor, speed_mps, duration_s;
  };
  const Segment kCorpusSegments[] = {
      {LocomotionKind::kBackward, 1.1364033222198486, 0.8461310505867005, 2.682011842727661},
      {LocomotionKind::kSideways, 1.1352990865707397, 0.4949411153793335, 2.566666666666667},
      {LocomotionKind::kStraight, 1.145346999168396, 1.2021809667348862, 2.517082929611206},
      {LocomotionKind::kSideways, 1.145346999168396, 0.5538151264190674, 3.8834714889526367}};
  int made = 0, thrown = 0, clamped = 0;
  const auto check = [&](const LocomotionParams& p, uint64_t style_seed) {
    nn::Rng rng(style_seed);
    LocomotionResult r;
    try {
      r = locomotion_generate(p, rng);
    } catch (const Error&) {
      ++thrown;
      return;
    }
    ++made;
    Scene scene;
    scene.people.push_back(r.motion);
    const ClipValidity v = clip_validity(scene);
    EXPECT_TRUE(v.valid()) << (v.valid() ? "" : v.problems[0]);
    clamped += r.ik_clamped > 0;  // a stance IK a hair short (the clip is valid): counted
    const double standing_z = action_standing_pose(r.character, r.start_placement).p_root.z();
    for (const Pose& pose : r.poses) {
      ASSERT_TRUE(pose.p_root.allFinite());
      ASSERT_LT(pose.p_root.z(), standing_z + 0.05);
    }
  };
  for (const Segment& seg : kCorpusSegments)
    for (uint64_t style_seed = 0; style_seed < 20; ++style_seed) {
      LocomotionParams p;
      p.kind = seg.kind;
      p.height_factor = seg.height_factor;
      p.speed_mps = seg.speed_mps;
      p.duration_s = seg.duration_s;
      p.start_standing = p.end_standing = true;
      SCOPED_TRACE("corpus segment, style " + std::to_string(style_seed));
      check(p, style_seed);
    }
  EXPECT_EQ(thrown, 0);  // these segments are long enough to start and stop
  for (LocomotionKind kind : {LocomotionKind::kStraight, LocomotionKind::kCurved,
                              LocomotionKind::kBackward, LocomotionKind::kSideways,
                              LocomotionKind::kTurnInPlace})
    for (double hf : {kMinHeightFactor, 1.0, 1.12, kMaxHeightFactor})
      for (double duration : {2.5, 2.7, 3.0})
        for (uint64_t style_seed = 0; style_seed < 4; ++style_seed) {
          LocomotionParams p;
          p.kind = kind;
          p.height_factor = hf;
          p.duration_s = duration;
          p.start_standing = p.end_standing = true;
          SCOPED_TRACE("kind " + std::to_string(static_cast<int>(kind)) + " hf " +
                       std::to_string(hf) + " " + std::to_string(duration) + " s");
          check(p, style_seed);
        }
  std::printf("short standing segments: %d made (%d with a clamped stance IK), %d thrown\n", made,
              clamped, thrown);
}

// Regression (walk_side_by_side skating 0.056..0.067, small characters up to 0.075): the swing
// toe was still low (below the GMD 5 cm) while it moved fast just after lift-off and just
// before landing. Walks at the height extremes over the whole sampled speed range and many
// styles skate far less than the 0.05 limit now.
TEST(CorpusLocomotionTest, WalksDoNotSkateAtAnyHeight) {
  double worst = 0.0, worst_jerk = 0.0;
  for (double hf : {kMinHeightFactor, 0.88, 0.92, 1.0, kMaxHeightFactor})
    for (double speed : {0.9, 1.0, 1.12, 1.35, 1.55})
      for (uint64_t seed = 0; seed < 12; ++seed) {
        nn::Rng rng(seed);
        LocomotionParams p = locomotion_sample_params(LocomotionKind::kStraight, Gait::kWalk, rng);
        p.height_factor = hf;
        p.speed_mps = speed;
        p.duration_s = 2.0 + 0.5 * static_cast<double>(seed % 6);
        const LocomotionResult r = locomotion_generate(p, rng);
        const Metrics k = measure(r.motion, &r.character.skeleton);
        EXPECT_LE(k.skating, 0.03) << "hf " << hf << " speed " << speed << " seed " << seed;
        worst = std::max(worst, k.skating);
        if (hf >= 0.88 && hf <= 1.12 && speed <= 1.55) worst_jerk = std::max(worst_jerk, k.jerk);
      }
  EXPECT_LE(worst_jerk, 230.0);
  std::printf("walks: worst skating %.4f, worst jerk %.1f m/s^3\n", worst, worst_jerk);
}

// Regression (run jerk just above the 700 m/s^3 corpus limit, clip 104 at 707.6): runs at every
// sampled speed (0.85..1.15 of 3.7 m/s) and height stay clearly under it, with their joints in
// range and a flight phase.
TEST(CorpusLocomotionTest, RunJerkStaysClearlyUnderTheCorpusLimit) {
  double worst = 0.0;
  for (LocomotionKind kind : {LocomotionKind::kStraight, LocomotionKind::kCurved})
    for (double hf : {kMinHeightFactor, 0.88, 1.0, kMaxHeightFactor})
      for (double speed_scale : {0.85, 1.0, 1.15})
        for (uint64_t seed = 0; seed < 6; ++seed) {
          nn::Rng rng(seed + 100);
          LocomotionParams p = locomotion_sample_params(kind, Gait::kRun, rng);
          p.height_factor = hf;
          p.speed_mps = speed_scale * locomotion_default_speed(kind, Gait::kRun);
          p.duration_s = std::min(p.duration_s, 6.0);
          const LocomotionResult r = locomotion_generate(p, rng);
          SCOPED_TRACE("hf " + std::to_string(hf) + " speed " + std::to_string(p.speed_mps));
          const Metrics k = measure(r.motion, &r.character.skeleton);
          EXPECT_LE(k.jerk, 600.0);
          EXPECT_LE(k.skating, 0.05);
          EXPECT_EQ(r.ik_clamped, 0);
          for (size_t t = 0; t < r.poses.size(); ++t) {
            const std::vector<int> v = pose_range_violations(r.poses[t]);
            EXPECT_TRUE(v.empty()) << "frame " << t << " joint " << (v.empty() ? -1 : v[0]);
            if (!v.empty()) break;
          }
          worst = std::max(worst, k.jerk);
        }
  std::printf("runs: worst jerk %.1f m/s^3\n", worst);
}

}  // namespace
}  // namespace umf::corpus
