// Tests for corpus/actions: physical validity of every in-place action over several seeds and
// character sizes (bone lengths, ground, planted feet, GMD skating, jerk, joint ranges, pelvis
// height), start and end in the standing pose, determinism, parameter JSON and captions.
//
// Metrics (p = joint positions in W, fps = 30):
//   planted slide  mean horizontal displacement per frame of the toe joints over frame pairs
//                  where the toe is within 1 cm of its lowest height in the clip (the rig's toe
//                  rests at 0.035 m when flat), mm per frame
//   skating        motion_metrics' GMD ratio (toe below 5 cm and faster than 0.5 m/s)
//   jitter         motion_metrics' mean |third difference| * fps^3, m/s^3
//
// Jitter bound: 150 m/s^3 for every action. Jumps and hops come closest (a ballistic flight
// changes the acceleration of every joint by about g at take-off and landing, and the toes'
// velocity by the take-off speed). Measured worst values are printed per action.
#include "umf/generator/corpus/actions.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <set>

#include "test_paths.h"
#include "umf/generator/corpus/captions.h"
#include "umf/generator/text/vocab.h"
#include "umf/motion/error.h"
#include "umf/motion/metrics.h"

namespace umf::corpus {
namespace {

using Eigen::Vector3d;

struct Validity {
  double bone_dev_m = 0.0;
  double min_z_m = 1e9;
  double slide_mm = 0.0;
  double skating = 0.0;
  double jitter = 0.0;
  int range_violations = 0;
  double pelvis_min_z = 1e9, pelvis_max_z = -1e9;
  double wrist_min_z = 1e9;
};

double jitter_bound(const std::string&) { return 150.0; }

Validity measure(const Character& ch, const std::vector<Pose>& poses) {
  Validity v;
  const Motion m = motion_from_poses(ch, poses, kActionFps);
  const MotionMetrics mm = motion_metrics(m);
  v.min_z_m = mm.min_z_m;
  v.skating = mm.skating_ratio;
  v.jitter = mm.jitter_mean_m_per_s3;
  const int64_t T = m.num_frames();
  for (int64_t t = 0; t < T; ++t) {
    const auto p = fk_frame(ch.skeleton, poses[t]);  // double precision (Motion stores float)
    for (int j = 1; j < kNumJoints; ++j)
      v.bone_dev_m = std::max(
          v.bone_dev_m, std::abs((p[j] - p[kParents[j]]).norm() - ch.skeleton.offsets[j].norm()));
    v.pelvis_min_z = std::min(v.pelvis_min_z, m.joint_d(t, kPelvis).z());
    v.pelvis_max_z = std::max(v.pelvis_max_z, m.joint_d(t, kPelvis).z());
    v.wrist_min_z =
        std::min({v.wrist_min_z, m.joint_d(t, kLeftWrist).z(), m.joint_d(t, kRightWrist).z()});
    if (!pose_range_violations(poses[t], 1.0).empty()) ++v.range_violations;
  }
  double sum = 0.0;
  int64_t n = 0;
  for (int f : {kLeftFoot, kRightFoot}) {
    double lowest = 1e9;
    for (int64_t t = 0; t < T; ++t) lowest = std::min(lowest, m.joint_d(t, f).z());
    for (int64_t t = 0; t + 1 < T; ++t) {
      const Vector3d a = m.joint_d(t, f), b = m.joint_d(t + 1, f);
      if (a.z() < lowest + 0.01 && b.z() < lowest + 0.01) {
        sum += (b - a).head<2>().norm();
        ++n;
      }
    }
  }
  v.slide_mm = n > 0 ? 1000.0 * sum / static_cast<double>(n) : 0.0;
  return v;
}

double pose_distance(const Character& ch, const Pose& a, const Pose& b) {
  const auto pa = fk_frame(ch.skeleton, a), pb = fk_frame(ch.skeleton, b);
  double d = 0.0;
  for (int j = 0; j < kNumJoints; ++j) d = std::max(d, (pa[j] - pb[j]).norm());
  return d;
}

TEST(CorpusActionsTest, EveryActionIsPhysicallyValid) {
  for (const ActionInfo& info : single_actions()) {
    Validity worst;
    worst.min_z_m = 1e9;
    for (uint64_t seed = 1; seed <= 16; ++seed) {
      nn::Rng rng(seed * 7919 + info.name.size());
      ActionParams params = info.sample_params(rng);
      // every limb of a sided action, extreme sizes, tempos and amplitudes
      if (info.sided) params.limb = static_cast<Limb>(seed % 3);
      if (seed == 7) {
        params.tempo = 1.3;
        params.amplitude = 1.0;
      }
      if (seed == 8) {
        params.tempo = 0.75;
        params.amplitude = 0.65;
      }
      constexpr double kSizes[4] = {kMinHeightFactor, 0.95, 1.05, kMaxHeightFactor};
      const Character ch = character_make(kSizes[seed % 4]);
      const Placement pl{Eigen::Vector2d(0.5 * seed, -1.0), 0.7 * static_cast<double>(seed)};
      const std::vector<Pose> poses = info.generate(ch, params, pl, rng);
      ASSERT_GE(poses.size(), 20u) << info.name;
      const Validity v = measure(ch, poses);
      SCOPED_TRACE(info.name + " seed " + std::to_string(seed) + " " + params_json(params).dump());
      EXPECT_LT(v.bone_dev_m, 1e-9);
      EXPECT_GE(v.min_z_m, -1e-6);
      EXPECT_LE(v.slide_mm, 2.0);
      EXPECT_LE(v.skating, 0.05);
      EXPECT_LT(v.jitter, jitter_bound(info.name));
      EXPECT_EQ(v.range_violations, 0);
      EXPECT_GT(v.pelvis_min_z, (info.name == "sit_down" ? 0.12 : 0.4) * ch.height_factor);
      EXPECT_LT(v.pelvis_max_z, 1.4 * ch.height_factor);
      if (info.name == "pick_up") {
        EXPECT_LT(v.wrist_min_z, 0.13 * ch.height_factor);
      }
      // starts in the standing pose and ends in it at the end placement
      const Pose stand = action_standing_pose(ch, pl);
      EXPECT_LT(pose_distance(ch, poses.front(), stand), 1e-9);
      const Placement end = info.end_placement(ch, params, pl);
      EXPECT_LT(pose_distance(ch, poses.back(), action_standing_pose(ch, end)), 1e-9);
      if (!info.travels) {
        EXPECT_EQ(end.p_W, pl.p_W);
        EXPECT_EQ(end.heading_rad, pl.heading_rad);
      }
      worst.bone_dev_m = std::max(worst.bone_dev_m, v.bone_dev_m);
      worst.min_z_m = std::min(worst.min_z_m, v.min_z_m);
      worst.slide_mm = std::max(worst.slide_mm, v.slide_mm);
      worst.skating = std::max(worst.skating, v.skating);
      worst.jitter = std::max(worst.jitter, v.jitter);
      worst.range_violations = std::max(worst.range_violations, v.range_violations);
    }
    std::printf("%-11s min_z %.4f slide %.3f mm skating %.3f jitter %6.1f range %d bone %.1e\n",
                info.name.c_str(), worst.min_z_m, worst.slide_mm, worst.skating, worst.jitter,
                worst.range_violations, worst.bone_dev_m);
  }
}

// the corners of the parameter ranges: slowest and fastest, smallest and largest, both variants
TEST(CorpusActionsTest, ParameterExtremesAreValid) {
  const Character ch = character_make(1.0);
  for (const ActionInfo& info : single_actions()) {
    for (int corner = 0; corner < 8; ++corner) {
      nn::Rng rng(100 + corner);
      ActionParams p = info.sample_params(rng);
      p.tempo = corner & 1 ? 1.4 : 0.7;
      p.amplitude = corner & 2 ? 1.0 : 0.5;
      p.variant = corner & 4 ? 1 : 0;
      p.hold_s = corner & 1 ? 0.0 : 3.0;
      p.repetitions = corner & 1 ? (info.name == "jump_forward" ? 2 : 6) : 1;
      if (info.name == "jump_forward") p.distance_m = corner & 2 ? 1.0 : 0.3;
      const Validity v = measure(ch, info.generate(ch, p, Placement{}, rng));
      SCOPED_TRACE(params_json(p).dump());
      EXPECT_GE(v.min_z_m, -1e-6);
      EXPECT_LE(v.slide_mm, 2.0);
      EXPECT_LE(v.skating, 0.05);
      EXPECT_LT(v.jitter, jitter_bound(info.name));
      EXPECT_EQ(v.range_violations, 0);
    }
  }
}

// the lowest and highest height of a joint over a clip
std::pair<double, double> height_range(const Character& ch, const std::vector<Pose>& poses, int j) {
  double lo = 1e9, hi = -1e9;
  for (const Pose& pose : poses) {
    const double z = fk_frame(ch.skeleton, pose)[j].z();
    lo = std::min(lo, z);
    hi = std::max(hi, z);
  }
  return {lo, hi};
}

int limb_side_of(Limb limb) { return limb == Limb::kLeft ? 0 : 1; }

std::vector<Pose> generate(const std::string& name, Limb limb, int variant, uint64_t seed,
                           const Character& ch) {
  nn::Rng rng(seed);
  ActionParams p = single_action(name).sample_params(rng);
  p.limb = limb;
  p.variant = variant;
  return action_generate(ch, p, Placement{}, rng);
}

TEST(CorpusActionsTest, ActionsDoWhatTheySay) {
  const Character ch = character_make(1.0);
  const double toe_z = ch.toe_height_m;
  // pick up: the reaching wrist comes down to about 0.1 m, the other stays high
  const auto pick = generate("pick_up", Limb::kRight, 0, 1, ch);
  EXPECT_LT(height_range(ch, pick, kRightWrist).first, 0.12);
  EXPECT_GT(height_range(ch, pick, kLeftWrist).first, 0.3);
  // jump: both feet leave the floor together; the pelvis rises above standing
  const auto jump = generate("jump", Limb::kBoth, 0, 2, ch);
  EXPECT_GT(height_range(ch, jump, kLeftFoot).second, toe_z + 0.1);
  EXPECT_GT(height_range(ch, jump, kRightFoot).second, toe_z + 0.1);
  bool both_off = false;
  for (const Pose& pose : jump) {
    const auto p = fk_frame(ch.skeleton, pose);
    both_off |= p[kLeftFoot].z() > toe_z + 0.05 && p[kRightFoot].z() > toe_z + 0.05;
  }
  EXPECT_TRUE(both_off);
  EXPECT_GT(height_range(ch, jump, kPelvis).second, jump.front().p_root.z() + 0.08);
  // kick and hop: only the named foot leaves (kick) or stays on the floor (hop, apart from flights)
  const auto kick = generate("kick", Limb::kLeft, 0, 3, ch);
  EXPECT_GT(height_range(ch, kick, kLeftFoot).second, 0.3);
  EXPECT_LT(height_range(ch, kick, kRightFoot).second, toe_z + 1e-9);
  const auto hop = generate("hop", Limb::kRight, 0, 4, ch);
  EXPECT_GT(height_range(ch, hop, kLeftFoot).second, 0.2);
  EXPECT_GT(height_range(ch, hop, kRightFoot).second, toe_z + 0.03);
  // lunge: the left foot steps forward and comes back, the right stays
  const auto lunge = generate("lunge", Limb::kLeft, 0, 5, ch);
  double ahead = 0.0;
  for (const Pose& pose : lunge)
    ahead = std::max(ahead, fk_frame(ch.skeleton, pose)[kLeftFoot].x());
  EXPECT_GT(ahead, 0.4);
  EXPECT_LT(height_range(ch, lunge, kPelvis).first, lunge.front().p_root.z() - 0.15);
  // wave and raise arms: the hand goes above the head
  for (const char* name : {"wave", "raise_arms"}) {
    const auto up = generate(name, Limb::kLeft, 0, 6, ch);
    EXPECT_GT(height_range(ch, up, kLeftWrist).second, height_range(ch, up, kHead).second) << name;
    EXPECT_LT(height_range(ch, up, kRightWrist).second, 1.0) << name;
  }
  // clap: the wrists meet in front of the body
  const auto clap = generate("clap", Limb::kBoth, 0, 7, ch);
  double closest = 1e9;
  for (const Pose& pose : clap) {
    const auto p = fk_frame(ch.skeleton, pose);
    closest = std::min(closest, (p[kLeftWrist] - p[kRightWrist]).norm());
  }
  EXPECT_LT(closest, 0.1);
  // punch: the right wrist reaches far in front of its shoulder
  const auto punch = generate("punch", Limb::kRight, 0, 8, ch);
  double reach = 0.0;
  for (const Pose& pose : punch) {
    const auto p = fk_frame(ch.skeleton, pose);
    reach = std::max(reach, p[kRightWrist].x() - p[kRightShoulder].x());
  }
  EXPECT_GT(reach, 0.35);
  // squat, crouch, sit down: the pelvis goes down
  for (const char* name : {"squat", "crouch", "sit_down"}) {
    const auto low = generate(name, Limb::kBoth, 0, 9, ch);
    EXPECT_LT(height_range(ch, low, kPelvis).first, low.front().p_root.z() - 0.2) << name;
  }
  const auto sit = generate("sit_down", Limb::kBoth, 0, 9, ch);
  EXPECT_LT(height_range(ch, sit, kPelvis).first, 0.2);
}

// Every foot on the floor is exactly where it stood (toe xy to 1e-9 m); feet flat on the floor
// keep their standing ankle too (the leg IK reached its target). Jumps and hops lift feet
// vertically only; a kick keeps the stance foot flat; a lunge keeps the rear toe.
TEST(CorpusActionsTest, StanceFeetStayExactlyPlanted) {
  for (const ActionInfo& info : single_actions()) {
    for (uint64_t seed = 1; seed <= 4; ++seed) {
      nn::Rng rng(seed);
      ActionParams params = info.sample_params(rng);
      if (info.sided) params.limb = seed % 2 == 0 ? Limb::kLeft : Limb::kRight;
      const Character ch = character_make(seed % 2 == 0 ? kMinHeightFactor : kMaxHeightFactor);
      const Placement pl{Eigen::Vector2d(-1.0, 2.0), -0.4 * static_cast<double>(seed)};
      const auto poses = info.generate(ch, params, pl, rng);
      const auto stand = fk_frame(ch.skeleton, action_standing_pose(ch, pl));
      const auto stand_end =
          fk_frame(ch.skeleton, action_standing_pose(ch, info.end_placement(ch, params, pl)));
      const int moving = limb_side_of(params.limb);
      for (size_t t = 0; t < poses.size(); ++t) {
        const auto p = fk_frame(ch.skeleton, poses[t]);
        for (int s = 0; s < 2; ++s) {
          const int toe = s == 0 ? kLeftFoot : kRightFoot,
                    ankle = s == 0 ? kLeftAnkle : kRightAnkle;
          const double toe_xy = (p[toe] - stand[toe]).head<2>().norm();
          const double ankle_d = (p[ankle] - stand[ankle]).norm();
          SCOPED_TRACE(info.name + " frame " + std::to_string(t) + " foot " + std::to_string(s));
          const bool stance = s != moving;
          if (info.name == "jump_forward") {
            // on the floor: on its start or its end spot (two jumps: or half way)
            if (p[toe].z() < ch.toe_height_m + 1e-9) {
              const double to_end = (p[toe] - stand_end[toe]).head<2>().norm();
              const Vector3d mid = 0.5 * (stand[toe] + stand_end[toe]);
              const double to_mid = (p[toe] - mid).head<2>().norm();
              EXPECT_LT(std::min({toe_xy, to_end, params.repetitions == 2 ? to_mid : 1.0}),
                        1e-9);
            }
          } else if (info.name == "spin") {
            // the pivot toe (the turning side) never moves; the other ends on its new spot
            if (s == limb_side_of(params.limb)) {
              EXPECT_LT((p[toe] - stand[toe]).norm(), 1e-9);
            }
            if (t + 1 == poses.size()) {
              EXPECT_LT((p[toe] - stand_end[toe]).norm(), 1e-9);
            }
          } else if (info.name == "jump" || info.name == "hop") {
            if (info.name == "jump" || !stance) {  // a hop's limb is its stance foot
              EXPECT_LT(toe_xy, 1e-9);
            }
          } else if (info.name == "kick") {
            if (stance) {
              EXPECT_LT(ankle_d, 1e-9);
            }
          } else if (info.name == "lunge") {
            if (stance) {
              EXPECT_LT((p[toe] - stand[toe]).norm(), 1e-9);
            }
          } else {
            EXPECT_LT(toe_xy, 1e-9);
            EXPECT_LT(ankle_d, 1e-9);
          }
        }
      }
    }
  }
}

TEST(CorpusActionsTest, SameSeedSamePoses) {
  const Character ch = character_make(1.0);
  for (const ActionInfo& info : single_actions()) {
    nn::Rng a(42), b(42);
    const ActionParams pa = info.sample_params(a), pb = info.sample_params(b);
    const auto qa = info.generate(ch, pa, Placement{}, a),
               qb = info.generate(ch, pb, Placement{}, b);
    ASSERT_EQ(qa.size(), qb.size()) << info.name;
    for (size_t t = 0; t < qa.size(); ++t) {
      ASSERT_EQ(qa[t].p_root, qb[t].p_root) << info.name;
      for (int j = 0; j < kNumJoints; ++j)
        ASSERT_EQ(qa[t].q_local[j].coeffs(), qb[t].q_local[j].coeffs()) << info.name;
    }
  }
}

TEST(CorpusActionsTest, CaptionsExpandAndNameTheSide) {
  nn::Rng rng(3);
  for (const ActionInfo& info : single_actions()) {
    for (int k = 0; k < 20; ++k) {
      const ActionParams p = info.sample_params(rng);
      const std::string pattern = info.caption(p);
      const auto all = all_expansions(pattern);
      ASSERT_FALSE(all.empty()) << pattern;
      for (const std::string& s : all) {
        EXPECT_EQ(s.find("  "), std::string::npos) << s;
        for (char ch : s) EXPECT_TRUE((ch >= 'a' && ch <= 'z') || ch == ' ') << s;  // plain words
        EXPECT_NE(s.front(), ' ') << s;
        EXPECT_NE(s.back(), ' ') << s;
        if (info.sided && p.limb == Limb::kLeft) {
          EXPECT_NE(s.find("left"), std::string::npos) << s;
        }
        if (info.sided && p.limb == Limb::kRight) {
          EXPECT_NE(s.find("right"), std::string::npos) << s;
        }
      }
      EXPECT_FALSE(expand_template(pattern, rng).empty());
    }
  }
}

TEST(CorpusActionsTest, ParamsJsonRoundTrips) {
  nn::Rng rng(5);
  for (const ActionInfo& info : single_actions()) {
    const ActionParams p = info.sample_params(rng);
    const ActionParams q = params_from_json(params_json(p));
    EXPECT_EQ(params_json(q), params_json(p));
    EXPECT_EQ(q.action, info.name);
  }
  EXPECT_THROW(single_action("moonwalk"), Error);
  ActionParams bad;
  bad.action = "squat";
  bad.tempo = 9.0;
  nn::Rng r(1);
  EXPECT_THROW(action_generate(character_make(1.0), bad, Placement{}, r), Error);
  bad.tempo = 1.0;
  bad.repetitions = 0;
  EXPECT_THROW(action_generate(character_make(1.0), bad, Placement{}, r), Error);
  EXPECT_THROW(params_from_json(nlohmann::json{{"action", "squat"}}), Error);
}

TEST(CorpusActionsTest, FeetStayWhereTheyStarted) {
  const Character ch = character_make(1.0);
  const Placement pl{Eigen::Vector2d(2.0, 1.0), 1.2};
  for (const ActionInfo& info : single_actions()) {
    nn::Rng rng(11);
    const ActionParams params = info.sample_params(rng);
    const auto poses = info.generate(ch, params, pl, rng);
    const Placement end = action_end_placement(ch, params, pl);
    for (Side side : {Side::kLeft, Side::kRight}) {
      const int j = side == Side::kLeft ? kLeftFoot : kRightFoot;
      EXPECT_LT((fk_frame(ch.skeleton, poses.front())[j] - action_standing_toe(ch, pl, side)).norm(),
                1e-9)
          << info.name;
      EXPECT_LT((fk_frame(ch.skeleton, poses.back())[j] - action_standing_toe(ch, end, side)).norm(),
                1e-9)
          << info.name;
    }
  }
}

}  // namespace
}  // namespace umf::corpus

namespace umf::corpus {
namespace {

// The travelling actions move the placement as they say: jump_forward by repetitions x
// distance_m along the heading, spin by a full or half turn about the pivot toe.
TEST(CorpusActionsTest, TravellingActionsEndWhereTheySay) {
  const Character ch = character_make(1.0);
  const Placement pl{Eigen::Vector2d(0.5, -1.0), 0.3};
  for (int reps = 1; reps <= 2; ++reps) {
    ActionParams p;
    p.action = "jump_forward";
    p.distance_m = 0.8;
    p.repetitions = reps;
    const Placement end = action_end_placement(ch, p, pl);
    EXPECT_NEAR((end.p_W - pl.p_W).norm(), 0.8 * reps, 1e-12);
    EXPECT_NEAR(end.heading_rad, pl.heading_rad, 1e-12);
    nn::Rng rng(1);
    const auto poses = action_generate(ch, p, pl, rng);
    // both feet in the air together, and the pelvis goes up
    bool flight = false;
    for (const Pose& pose : poses) {
      const auto q = fk_frame(ch.skeleton, pose);
      flight |= q[kLeftFoot].z() > ch.toe_height_m + 0.05 && q[kRightFoot].z() > ch.toe_height_m + 0.05;
    }
    EXPECT_TRUE(flight);
  }
  for (int variant = 0; variant <= 1; ++variant)
    for (Limb limb : {Limb::kLeft, Limb::kRight}) {
      ActionParams p;
      p.action = "spin";
      p.variant = variant;
      p.limb = limb;
      const Placement end = action_end_placement(ch, p, pl);
      const double turn = (limb == Limb::kLeft ? 1.0 : -1.0) * (variant == 0 ? 2.0 : 1.0) * 3.14159265358979;
      EXPECT_NEAR(end.heading_rad - pl.heading_rad, turn, 1e-9);
      // the pivot toe is where it was
      const Side pivot = limb == Limb::kLeft ? Side::kLeft : Side::kRight;
      EXPECT_LT((action_standing_toe(ch, end, pivot) - action_standing_toe(ch, pl, pivot)).norm(), 1e-9);
      // a full turn: the facing went once around (summed frame to frame)
      nn::Rng rng(2);
      const auto poses = action_generate(ch, p, pl, rng);
      double turned = 0.0;
      const auto yaw = [&](const Pose& pose) {
        const auto q = fk_frame(ch.skeleton, pose);
        const Vector3d across = q[kRightHip] - q[kLeftHip];
        return std::atan2(across.x(), -across.y());
      };
      for (size_t t = 1; t < poses.size(); ++t)
        turned += std::remainder(yaw(poses[t]) - yaw(poses[t - 1]), 2.0 * 3.14159265358979);
      EXPECT_NEAR(turned, turn, 0.05);
    }
}

// Every word any action template can produce is in the bundled vocabulary (every limb, variant,
// repetition count and the parameters the templates look at).
TEST(CorpusActionsTest, EveryCaptionWordIsKnown) {
  const text::Vocab vocab = text::Vocab::load(test::bundled_vocab_path());
  std::set<std::string> checked;
  for (const ActionInfo& info : single_actions())
    for (int limb = 0; limb < 3; ++limb)
      for (int variant = 0; variant <= 1; ++variant)
        for (int reps = 1; reps <= 6; ++reps)
          for (double x : {0.5, 0.75, 1.0}) {
            ActionParams p;
            p.action = info.name;
            p.limb = static_cast<Limb>(limb);
            p.variant = variant;
            p.repetitions = reps;
            p.amplitude = x;
            p.tempo = 0.7 + 0.7 * (x - 0.5) / 0.5;
            p.distance_m = x;
            for (const std::string& s : all_expansions(info.caption(p)))
              if (checked.insert(s).second) {
                EXPECT_TRUE(vocab.encode(s).unknown.empty()) << s;
              }
          }
  EXPECT_GT(checked.size(), 100u);
}

// One arm goes out to the side, not "to the sides" (a caption bug once).
TEST(CorpusActionsTest, RaiseArmsCaptionCountsTheArms) {
  ActionParams p;
  p.action = "raise_arms";
  p.variant = 1;
  p.limb = Limb::kLeft;
  for (const std::string& s : all_expansions(action_caption(p)))
    EXPECT_EQ(s.find("sides"), std::string::npos) << s;
  p.limb = Limb::kBoth;
  for (const std::string& s : all_expansions(action_caption(p)))
    EXPECT_TRUE(s.find("sides") != std::string::npos || s.find("sideways") != std::string::npos)
        << s;
}

}  // namespace
}  // namespace umf::corpus
