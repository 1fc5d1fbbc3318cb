// Tests for kinematic.cpp: known answers of the kinematic scores on held rest poses (ground
// penetration and floating, skating, inter-person contact, self-penetration, balance), the
// retargeting error on HumanML3D 000000 and the CMU clip, and bad input named.
#include "umf/sim/kinematic.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <numbers>

#include "errors.h"
#include "fixtures.h"
#include "test_paths.h"
#include "umf/motion/importers.h"
#include "umf/motion/kinematics.h"
#include "umf/retarget/ik.h"

namespace umf {
namespace {

std::filesystem::path template_dir() { return test::source_dir() / "models" / "humanoid"; }
std::filesystem::path flat_xml() { return test::source_dir() / "scenes" / "flat.xml"; }

constexpr double kFps = 30.0;
constexpr int64_t kTwoSeconds = 60;

std::string prefix(int i) {  // "p<i>_" (appending: GCC 12 warns falsely on "p" + to_string)
  std::string p = "p";
  p += std::to_string(i);
  p += '_';
  return p;
}

// The HumanML3D rest skeleton's humanoid, 1.75 m tall, for person i.
Humanoid rest_humanoid(int i) {
  HumanoidOptions o;
  o.height_m = 1.75;
  o.prefix = prefix(i);
  return humanoid_build(humanml3d_skeleton(true), o, template_dir());
}

// A scene of n rest humanoids at the default placement (a row along Y, 1 m apart).
SimScene rest_scene(int n, const SimSceneOptions& options = {}) {
  std::vector<Humanoid> hs;
  for (int i = 0; i < n; ++i) hs.push_back(rest_humanoid(i));
  return build_sim_scene(hs, flat_xml(), options);
}

// Person i's rest pose qpos0 held for `frames` frames (a standing clip).
std::vector<double> standing(const SimScene& s, int i, int64_t frames = kTwoSeconds) {
  const double* q0 = s.model->qpos0 + s.persons[i].qpos_adr;
  std::vector<double> q;
  for (int64_t t = 0; t < frames; ++t) q.insert(q.end(), q0, q0 + kHumanoidNq);
  return q;
}

std::vector<std::vector<double>> standing_all(const SimScene& s, int64_t frames = kTwoSeconds) {
  std::vector<std::vector<double>> q;
  for (int i = 0; i < static_cast<int>(s.persons.size()); ++i) q.push_back(standing(s, i, frames));
  return q;
}

// Adds a + b_per_s t (t = frame / kFps, seconds) to qpos entry k of every frame.
void add_ramp(std::vector<double>& q, int k, double a, double b_per_s = 0.0) {
  for (size_t t = 0; t * kHumanoidNq < q.size(); ++t)
    q[t * kHumanoidNq + k] += a + b_per_s * t / kFps;
}

// Sets hinge (joint, axis) to angle_rad in every frame.
void set_hinge(std::vector<double>& q, int joint, int axis, double angle_rad) {
  for (int h = 0; h < kNumHinges; ++h) {
    const Hinge& hinge = humanoid_hinges()[h];
    if (hinge.joint != joint || hinge.axis != axis) continue;
    for (size_t t = 0; t * kHumanoidNq < q.size(); ++t)
      q[t * kHumanoidNq + kFreeJointQpos + h] = angle_rad;
  }
}

// The height of the humanoid's lowest foot site at rest, where its soles are on z = 0: how far
// its soles lie below its lowest foot joint.
double sole_depth_m(const Humanoid& h) {
  return std::min({h.p_rest_W[kLeftAnkle].z(), h.p_rest_W[kRightAnkle].z(),
                   h.p_rest_W[kLeftFoot].z(), h.p_rest_W[kRightFoot].z()});
}

TEST(KinematicTest, StandingClipLoweredOrRaisedReportsPenetrationOrFloat) {
  const SimScene s = rest_scene(1);
  const auto score = [&](double dz_m) {
    std::vector<double> q = standing(s, 0);
    add_ramp(q, 2, dz_m);  // root z
    return score_kinematic(s, {q}, kFps, nullptr).persons[0];
  };
  const PersonKinematicScore still = score(0.0);
  EXPECT_LT(still.penetration_mm, 2.0);
  EXPECT_LT(still.float_mm, 2.0);
  EXPECT_NEAR(still.mass_kg, 71.8, 0.5);  // retarget/README.md: 71.8 kg at 1.75 m
  ASSERT_EQ(still.frames.size(), static_cast<size_t>(kTwoSeconds));
  EXPECT_NEAR(still.frames[0].lowest_z_m, 0.0, 1e-9);  // the soles on z = 0 (humanoid.h)

  const PersonKinematicScore low = score(-0.03);
  EXPECT_NEAR(low.penetration_mm, 30.0, 2.0);
  EXPECT_NEAR(low.penetration_max_mm, 30.0, 2.0);
  EXPECT_LT(low.float_mm, 2.0);

  const PersonKinematicScore high = score(0.05);
  EXPECT_NEAR(high.float_mm, 50.0, 2.0);
  EXPECT_NEAR(high.float_max_mm, 50.0, 2.0);
  EXPECT_EQ(high.penetration_mm, 0.0);
}

TEST(KinematicTest, PlantedFeetDraggedAt1MetrePerSecondSkateAndStillOnesDoNot) {
  const SimScene s = rest_scene(1);
  // feet on the ground as motion data has them (foot joints, i.e. sites, at the ground), so
  // that GMD's 5 cm contact height holds for the sites
  std::vector<double> still = standing(s, 0);
  add_ramp(still, 2, -sole_depth_m(rest_humanoid(0)));
  std::vector<double> dragged = still;
  add_ramp(dragged, 0, 0.0, 1.0);  // root x at 1 m/s, no steps

  const PersonKinematicScore a = score_kinematic(s, {still}, kFps, nullptr).persons[0];
  EXPECT_EQ(a.skate_ratio, 0.0);
  EXPECT_EQ(a.skate_mm, 0.0);
  const PersonKinematicScore b = score_kinematic(s, {dragged}, kFps, nullptr).persons[0];
  EXPECT_GT(b.skate_ratio, 0.9);
  EXPECT_NEAR(b.skate_mm, 1000.0 / kFps, 1e-3);  // 1 m/s = 33.3 mm per frame
  for (int64_t t = 0; t + 1 < kTwoSeconds; ++t) EXPECT_TRUE(b.frames[t].skating) << t;
  EXPECT_FALSE(b.frames.back().skating);  // no pair (T-1, T)
  // constant velocity: no jerk, up to the float rounding of the sites (~1e-7 m x 30^3 / s^3)
  EXPECT_LT(b.jitter, 0.05);
}

TEST(KinematicTest, OverlappingPersonsPenetrateEachOtherAndPersonsApartDoNot) {
  const SimScene s = rest_scene(2);  // default placement: a row along Y 1 m apart
  std::vector<std::vector<double>> q = standing_all(s);
  const SceneKinematicScore apart = score_kinematic(s, q, kFps, nullptr).scene;
  EXPECT_EQ(apart.interperson_contact_ratio, 0.0);
  EXPECT_EQ(apart.interperson_max_depth_mm, 0.0);
  EXPECT_EQ(apart.interperson_mean_depth_mm, 0.0);
  EXPECT_TRUE(apart.pairs.empty());
  EXPECT_EQ(apart.contact_overflow_frames, 0);
  ASSERT_EQ(apart.depth_m.size(), static_cast<size_t>(kTwoSeconds));

  // person 1 onto person 0's root xy, in a scene whose contact buffer holds all their contacts
  add_ramp(q[1], 1, q[0][1] - q[1][1]);
  SimSceneOptions roomy;
  roomy.contacts_per_person = 150;
  const SceneKinematicScore same = score_kinematic(rest_scene(2, roomy), q, kFps, nullptr).scene;
  EXPECT_EQ(same.contact_overflow_frames, 0);
  EXPECT_EQ(same.interperson_contact_ratio, 1.0);
  EXPECT_GT(same.interperson_max_depth_mm, 50.0);  // two bodies in one place
  EXPECT_NEAR(same.interperson_mean_depth_mm, same.interperson_max_depth_mm, 1e-9);  // held pose
  for (const double d : same.depth_m) EXPECT_GT(d, 0.0);
  ASSERT_FALSE(same.pairs.empty());
  EXPECT_EQ(same.pairs[0].frames, kTwoSeconds);
  for (size_t k = 0; k < same.pairs.size(); ++k) {
    const InterpersonPair& p = same.pairs[k];
    EXPECT_EQ(p.person_a, 0);
    EXPECT_EQ(p.person_b, 1);
    EXPECT_GT(p.max_depth_m, 0.0);
    EXPECT_LE(p.max_depth_m, 1e-3 * same.interperson_max_depth_mm + 1e-12);
    EXPECT_NE(std::find(kJointNames.begin(), kJointNames.end(), p.body_a), kJointNames.end())
        << p.body_a;  // unprefixed body names
    EXPECT_NE(std::find(kJointNames.begin(), kJointNames.end(), p.body_b), kJointNames.end())
        << p.body_b;
    if (k > 0) {
      EXPECT_GE(same.pairs[k - 1].frames, p.frames);
    }
  }
  // the same bodies of both persons coincide, e.g. pelvis with pelvis
  EXPECT_TRUE(std::any_of(same.pairs.begin(), same.pairs.end(), [](const InterpersonPair& p) {
    return p.body_a == "pelvis" && p.body_b == "pelvis";
  }));

  // three persons in one place fill the contact buffer (60 per person + 100; MuJoCo warns once)
  const SimScene three = rest_scene(3);
  std::vector<std::vector<double>> q3 = standing_all(three, 2);
  for (int i = 1; i < 3; ++i) add_ramp(q3[i], 1, q3[0][1] - q3[i][1]);
  const SceneKinematicScore full = score_kinematic(three, q3, kFps, nullptr).scene;
  EXPECT_EQ(full.contact_overflow_frames, 2);
  EXPECT_EQ(full.interperson_contact_ratio, 1.0);
}

TEST(KinematicTest, RestPoseHasNoSelfPenetrationAndAnArmAcrossTheBodyHas) {
  for (const bool self_collision : {false, true}) {
    SCOPED_TRACE(self_collision);
    SimSceneOptions o;
    o.self_collision = self_collision;
    const SimScene s = rest_scene(2, o);
    const KinematicScore rest = score_kinematic(s, standing_all(s, 5), kFps, nullptr);
    for (const PersonKinematicScore& p : rest.persons) {
      EXPECT_EQ(p.self_penetration_ratio, 0.0);
      EXPECT_EQ(p.self_max_depth_mm, 0.0);
    }
    // person 0's left arm swung across its body (shoulder adduction, x), elbow bent (y): the
    // forearm and hand pass through the chest and the right arm (bodies apart at rest)
    std::vector<std::vector<double>> q = standing_all(s, 5);
    set_hinge(q[0], kLeftShoulder, 0, -1.3);
    set_hinge(q[0], kLeftElbow, 1, -1.2);
    const KinematicScore folded = score_kinematic(s, q, kFps, nullptr);
    EXPECT_EQ(folded.persons[0].self_penetration_ratio, 1.0);
    EXPECT_GT(folded.persons[0].self_max_depth_mm, 10.0);
    EXPECT_EQ(folded.persons[1].self_penetration_ratio, 0.0);
    if (!self_collision) continue;
    // MuJoCo's own self-contacts of the self-colliding scene see the same deepest penetration
    MjDataPtr d(mj_makeData(s.model.get()));
    std::copy_n(q[0].data(), kHumanoidNq, d->qpos);
    mj_kinematics(s.model.get(), d.get());
    mj_collision(s.model.get(), d.get());
    double deepest_m = 0.0;
    for (int k = 0; k < d->ncon; ++k) {
      const mjContact& c = d->contact[k];
      if (sim_person_of_geom(s, c.geom1) == 0 && sim_person_of_geom(s, c.geom2) == 0)
        deepest_m = std::max(deepest_m, -c.dist);
    }
    EXPECT_NEAR(folded.persons[0].frames[0].self_depth_m, deepest_m, 1e-9);
  }
}

TEST(KinematicTest, StandingIsBalancedLeaningIsNotAndAirborneHasNoSupport) {
  const SimScene s = rest_scene(1);
  const PersonKinematicScore stand = score_kinematic(s, {standing(s, 0)}, kFps, nullptr).persons[0];
  EXPECT_EQ(stand.supported_frames, kTwoSeconds);
  EXPECT_EQ(stand.balance_outside_ratio, 0.0);
  EXPECT_GT(stand.frames[0].xcom_margin_m, 0.03);  // humanoid.h: the rest COM 5 cm inside the feet

  // the whole body pitched 20 deg forward about the ankles: the COM ~0.3 m ahead of them, beyond
  // the toes, which dig into the ground while the heels lift
  const Humanoid h = rest_humanoid(0);
  const Eigen::Vector3d p_ankles_W = 0.5 * (h.p_rest_W[kLeftAnkle] + h.p_rest_W[kRightAnkle]);
  const Eigen::Quaterniond q_lean(
      Eigen::AngleAxisd(20.0 * std::numbers::pi / 180.0, Eigen::Vector3d::UnitY()));
  const Eigen::Vector3d p_root_W = p_ankles_W + q_lean * (h.p_rest_W[kPelvis] - p_ankles_W);
  std::vector<double> lean = standing(s, 0);
  for (size_t t = 0; t * kHumanoidNq < lean.size(); ++t) {
    double* q = lean.data() + t * kHumanoidNq;
    for (int k = 0; k < 3; ++k) q[k] = p_root_W[k];
    q[3] = q_lean.w(), q[4] = q_lean.x(), q[5] = q_lean.y(), q[6] = q_lean.z();
  }
  const PersonKinematicScore leaning = score_kinematic(s, {lean}, kFps, nullptr).persons[0];
  EXPECT_EQ(leaning.supported_frames, kTwoSeconds);
  EXPECT_EQ(leaning.balance_outside_ratio, 1.0);
  EXPECT_LT(leaning.frames[0].xcom_margin_m, -0.05);

  std::vector<double> up = standing(s, 0);
  add_ramp(up, 2, 0.3);
  const PersonKinematicScore air = score_kinematic(s, {up}, kFps, nullptr).persons[0];
  EXPECT_EQ(air.supported_frames, 0);
  EXPECT_EQ(air.balance_outside_ratio, 0.0);
  for (const PersonFrameScore& f : air.frames) {
    EXPECT_TRUE(f.airborne);
    EXPECT_EQ(f.xcom_margin_m, 0.0);
  }

  // walking in place at 1 m/s without steps: the XcoM runs ahead of the feet
  std::vector<double> slide = standing(s, 0);
  add_ramp(slide, 0, 0.0, 1.0);
  const PersonKinematicScore moving = score_kinematic(s, {slide}, kFps, nullptr).persons[0];
  EXPECT_EQ(moving.balance_outside_ratio, 1.0);  // v / sqrt(g / l) ~ 0.3 m at l ~ 0.95 m
}

TEST(KinematicTest, RetargetErrorEqualsTheRetargetersOnHumanMl3d) {
  UMF_REQUIRE_SHARED_DATA();
  Scene scene;
  scene.people.push_back(test::humanml3d_fixture_W());
  const std::vector<RetargetResult> r = retarget_scene(scene, RetargetOptions{}, template_dir());
  const SimScene s = build_sim_scene({r[0].humanoid}, flat_xml());
  const KinematicScore k = score_kinematic(s, {r[0].qpos}, scene.fps(), &scene, {}, "000000");
  ASSERT_EQ(k.num_frames, scene.num_frames());
  EXPECT_EQ(k.fps, scene.fps());
  const PersonKinematicScore& p = k.persons[0];
  EXPECT_TRUE(p.has_reference);
  EXPECT_NEAR(p.retarget_error_mm, 1000.0 * r[0].mean_error_m, 1e-3);
  EXPECT_NEAR(p.retarget_error_max_mm, 1000.0 * r[0].max_error_m, 1e-3);
  for (int64_t t = 0; t < k.num_frames; ++t) {
    double mean_m = 0.0;
    for (int j = 0; j < kNumJoints; ++j) mean_m += r[0].error_m[t * kNumJoints + j] / kNumJoints;
    EXPECT_NEAR(p.frames[t].retarget_error_m, mean_m, 1e-6) << t;
  }
  // the sites are the playback of the clip: skating and jitter as on the joints themselves
  const Scene sites = sites_as_scene(s, {r[0].qpos}, scene.fps());
  const MotionMetrics on_sites = motion_metrics(sites.people[0]);
  EXPECT_EQ(p.skate_ratio, on_sites.skating_ratio);
  EXPECT_EQ(p.jitter, on_sites.jitter_mean_m_per_s3);
  const MotionMetrics on_joints = motion_metrics(scene.people[0]);
  EXPECT_NEAR(p.skate_ratio, on_joints.skating_ratio, 0.05);
  // without a reference: no error
  const PersonKinematicScore none =
      score_kinematic(s, {r[0].qpos}, scene.fps(), nullptr).persons[0];
  EXPECT_FALSE(none.has_reference);
  EXPECT_EQ(none.retarget_error_mm, 0.0);
}

// The height of a clip's planted toe joints: the median over frames of the lower toe joint's
// height, over the frames where it lies within 1 cm of its lowest.
double planted_toe_height_m(const Motion& m) {
  std::vector<double> z(m.num_frames());
  for (int64_t t = 0; t < m.num_frames(); ++t)
    z[t] = std::min(m.joint_d(t, kLeftFoot).z(), m.joint_d(t, kRightFoot).z());
  const double lowest = *std::min_element(z.begin(), z.end());
  std::erase_if(z, [&](double h) { return h > lowest + 0.01; });
  std::nth_element(z.begin(), z.begin() + z.size() / 2, z.end());
  return z[z.size() / 2];
}

TEST(KinematicTest, CmuClipStandsOnItsSolesWithoutSkating) {
  if (!std::filesystem::exists(test::kCmuBvh)) GTEST_SKIP() << test::kCmuBvh << " missing";
  const Scene cmu = import_bvh(test::kCmuBvh, BvhImportOptions{});
  const std::vector<RetargetResult> r = retarget_scene(cmu, RetargetOptions{}, template_dir());
  const SimScene s = build_sim_scene({r[0].humanoid}, flat_xml());
  const PersonKinematicScore as_is = score_kinematic(s, {r[0].qpos}, cmu.fps(), &cmu).persons[0];
  EXPECT_LT(as_is.skate_ratio, 0.1);
  EXPECT_LT(as_is.retarget_error_mm, 1.0);
  EXPECT_LT(as_is.self_penetration_ratio, 0.05);
  // Where the soles are depends on the humanoid's feet: they lie sole_depth_m below the lowest
  // foot site at rest, while the data's planted toe joints are planted_toe_height_m above its
  // floor. Lifted by the difference, the soles meet the floor where the feet are planted.
  const double lift_m = sole_depth_m(r[0].humanoid) - planted_toe_height_m(cmu.people[0]);
  std::vector<double> q = r[0].qpos;
  add_ramp(q, 2, lift_m);
  const PersonKinematicScore grounded = score_kinematic(s, {q}, cmu.fps(), nullptr).persons[0];
  EXPECT_LT(grounded.penetration_mm, 10.0) << "lift " << lift_m << " m";
  std::vector<double> lowest_m;
  for (const PersonFrameScore& f : grounded.frames) lowest_m.push_back(f.lowest_z_m);
  std::nth_element(lowest_m.begin(), lowest_m.begin() + lowest_m.size() / 2, lowest_m.end());
  EXPECT_LT(std::abs(lowest_m[lowest_m.size() / 2]), 0.01);  // the median frame on the floor
  // 01_01 ("playground: forward jumps") spends about a tenth of its frames in the air: its float
  // is that of the jumps, and more than 10 mm on average
  EXPECT_GT(grounded.float_max_mm, 100.0);
}

TEST(KinematicTest, BadInputThrowsNamingIt) {
  const SimScene s = rest_scene(2);
  const std::vector<std::vector<double>> good = standing_all(s, 3);
  const auto error = [&](const std::vector<std::vector<double>>& q, double fps = kFps,
                         const Scene* reference = nullptr) {
    return test::error_of([&] { score_kinematic(s, q, fps, reference, {}, "clip.npz"); });
  };
  EXPECT_EQ(error({good[0]}), "clip.npz: 1 qpos sequences for 2 persons");
  std::vector<std::vector<double>> q = good;
  q[1].push_back(0.0);
  EXPECT_EQ(error(q), "clip.npz: person 1: qpos has 211 values, not a multiple of 70");
  q = good;
  q[1].resize(2 * kHumanoidNq);
  EXPECT_EQ(error(q), "clip.npz: person 1: 2 frames, person 0 has 3");
  EXPECT_EQ(error({{}, {}}), "clip.npz: no frames");
  q = good;
  q[0][kHumanoidNq + 9] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(error(q), "clip.npz: person 0: frame 1: qpos[9] is not finite");
  q[0][kHumanoidNq + 9] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(error(q), "clip.npz: person 0: frame 1: qpos[9] is not finite");
  EXPECT_EQ(error(good, 0.0), "clip.npz: fps 0 (must be in (0, 1000])");
  EXPECT_EQ(error(good, std::nan("")), "clip.npz: fps nan (must be in (0, 1000])");

  Scene one;
  one.people.push_back(Motion(3, kFps));
  EXPECT_EQ(error(good, kFps, &one), "clip.npz: reference has 1 persons, qpos 2");
  Scene short_two = one;
  short_two.people.push_back(Motion(2, kFps));
  EXPECT_EQ(error(good, kFps, &short_two), "clip.npz: reference person 1 has 2 frames, qpos 3");

  KinematicOptions o;
  o.metrics.smoothing_window = 4;
  EXPECT_EQ(test::error_of([&] { score_kinematic(s, good, kFps, nullptr, o, "clip.npz"); }),
            "clip.npz: motion_metrics: smoothing_window must be odd and >= 1, got 4");
  o = {};
  o.gravity_m_s2 = 0.0;
  EXPECT_EQ(test::error_of([&] { score_kinematic(s, good, kFps, nullptr, o, "clip.npz"); }),
            "clip.npz: gravity_m_s2 must be finite and > 0");
  EXPECT_EQ(test::error_of([&] { sites_as_scene(s, {good[0]}, kFps, "clip.npz"); }),
            "clip.npz: 1 qpos sequences for 2 persons");
  EXPECT_EQ(test::error_of([&] { sites_as_scene(s, {good[0]}, kFps); }),
            "scene: 1 qpos sequences for 2 persons");
}

}  // namespace
}  // namespace umf
