// Tests for physics.cpp (known answers of issue 6): a standing pose is held unassisted for 5 s;
// the HumanML3D fixture and the CMU clip are tracked (assisted) within 30 mm with a mean residual
// below a quarter of body weight, while the same clips raised 50 mm need most of a body weight;
// unassisted tracking of a person in the air fails; results are deterministic; persons pressed
// together push each other; bad input throws naming it.
#include "umf/sim/physics.h"

#include <gtest/gtest.h>

#include <cmath>

#include "errors.h"
#include "fixtures.h"
#include "test_paths.h"
#include "umf/motion/importers.h"
#include "umf/motion/kinematics.h"
#include "umf/retarget/hinges.h"
#include "umf/retarget/ik.h"

namespace umf {
namespace {

std::filesystem::path template_dir() { return test::source_dir() / "models" / "humanoid"; }
std::filesystem::path flat_xml() { return test::source_dir() / "scenes" / "flat.xml"; }

struct Retargeted {
  SimScene scene;
  std::vector<std::vector<double>> qpos;
  double fps = 0.0;
};

Retargeted retargeted(const Scene& scene) {
  Retargeted r;
  std::vector<Humanoid> humanoids;
  for (RetargetResult& res : retarget_scene(scene, RetargetOptions{}, template_dir())) {
    humanoids.push_back(std::move(res.humanoid));
    r.qpos.push_back(std::move(res.qpos));
  }
  r.scene = build_sim_scene(humanoids, flat_xml());
  r.fps = scene.fps();
  return r;
}

Scene one_person(Motion m) {
  Scene s;
  s.people.push_back(std::move(m));
  return s;
}

// T frames of one person standing still at rest (qpos0 of its humanoid).
Retargeted standing(int64_t T, double fps) {
  HumanoidOptions o;
  o.prefix = "p0_";
  Retargeted r;
  r.scene =
      build_sim_scene({humanoid_build(humanml3d_skeleton(true), o, template_dir())}, flat_xml());
  const mjModel& m = *r.scene.model;
  r.qpos.assign(1, std::vector<double>(T * kHumanoidNq));
  for (int64_t t = 0; t < T; ++t)
    std::copy_n(m.qpos0, kHumanoidNq, r.qpos[0].data() + t * kHumanoidNq);
  r.fps = fps;
  return r;
}

void shift_root_z(Retargeted& r, double dz) {
  for (std::vector<double>& q : r.qpos)
    for (size_t t = 0; t < q.size() / kHumanoidNq; ++t) q[t * kHumanoidNq + 2] += dz;
}

void print(const char* what, const PhysicsResult& res) {
  const PersonPhysicsScore& s = res.persons[0];
  std::printf("%s: residual up %.3f down %.3f horizontal %.3f, lift %.1f mm\n", what,
              s.residual_up_ratio, s.residual_down_ratio, s.residual_horizontal_ratio,
              1e3 * s.ground_lift_m);
  std::printf(
      "%s: residual %.3f (peak %.3f) body weights, torque %.1f N m, mpjpe %.1f mm "
      "(max %.1f), success %d, survival %.2f s, %.3f s wall for %.2f s\n",
      what, s.residual_force_ratio, s.residual_force_peak_ratio, s.residual_torque_mean_nm,
      s.mpjpe_mm, s.mpjpe_max_mm, s.success, s.survival_s, res.wall_s,
      (res.num_frames - 1) / res.fps);
}

TEST(PhysicsTest, StandingHeldUnassistedFiveSeconds) {
  const Retargeted r = standing(151, 30.0);
  PhysicsOptions o;
  o.assisted = false;
  const PhysicsResult res = simulate_tracking(r.scene, r.qpos, r.fps, o);
  print("standing, unassisted", res);
  EXPECT_TRUE(res.persons[0].success);
  EXPECT_NEAR(res.persons[0].survival_s, 5.0, 1e-9);
  EXPECT_LT(res.persons[0].mpjpe_max_mm, 30.0);
  EXPECT_EQ(res.persons[0].residual_force_ratio, 0.0);  // no residual without assistance
  EXPECT_EQ(res.steps_per_frame, 15);
  EXPECT_NEAR(res.timestep_s, 1.0 / 450.0, 1e-15);
}

TEST(PhysicsTest, StandingAssistedNeedsLittleHelpAndRaisedNeedsABodyWeight) {
  Retargeted r = standing(61, 30.0);
  const PhysicsResult on_ground = simulate_tracking(r.scene, r.qpos, r.fps);
  print("standing, assisted", on_ground);
  EXPECT_LT(on_ground.persons[0].residual_force_ratio, 0.1);
  EXPECT_LT(on_ground.persons[0].mpjpe_mm, 10.0);
  shift_root_z(r, 0.05);
  const PhysicsResult raised = simulate_tracking(r.scene, r.qpos, r.fps);
  print("standing raised 50 mm, assisted", raised);
  EXPECT_GT(raised.persons[0].residual_force_ratio, 0.8);
  EXPECT_LT(raised.persons[0].residual_force_ratio, 1.2);
}

// A captured clip is tracked (assisted) within 30 mm with a mean residual below a quarter of
// body weight; raised 50 mm it needs most of a body weight, holding it up.
void expect_tracked_and_raised_needs_help(Retargeted r, const std::string& name) {
  const PhysicsResult res = simulate_tracking(r.scene, r.qpos, r.fps);
  print((name + ", assisted").c_str(), res);
  EXPECT_LT(res.persons[0].mpjpe_mm, 30.0) << name;
  EXPECT_LT(res.persons[0].residual_force_ratio, 0.25) << name;
  EXPECT_TRUE(res.persons[0].success) << name;
  shift_root_z(r, 0.05);
  const PhysicsResult raised = simulate_tracking(r.scene, r.qpos, r.fps);
  print((name + " raised 50 mm, assisted").c_str(), raised);
  EXPECT_GT(raised.persons[0].residual_force_ratio, 0.6) << name;
  EXPECT_GT(raised.persons[0].residual_force_ratio, 2.5 * res.persons[0].residual_force_ratio)
      << name;
  EXPECT_GT(raised.persons[0].residual_up_ratio, 0.6) << name;
}

TEST(PhysicsTest, HumanMl3dFixtureTrackedWithLittleHelp) {
  UMF_REQUIRE_SHARED_DATA();
  expect_tracked_and_raised_needs_help(retargeted(one_person(test::humanml3d_fixture_W())),
                                       "HumanML3D 000000");
}

// The whole CMU clip (forward jumps, 23 s).
TEST(PhysicsTest, CmuClipTrackedWithLittleHelp) {
  expect_tracked_and_raised_needs_help(retargeted(import_bvh(test::kCmuBvh, BvhImportOptions{})),
                                       "CMU 01_01");
}

TEST(PhysicsTest, PersonInTheAirFallsUnassisted) {
  Retargeted r = standing(61, 30.0);
  shift_root_z(r, 0.6);
  PhysicsOptions o;
  o.assisted = false;
  const PhysicsResult res = simulate_tracking(r.scene, r.qpos, r.fps, o);
  print("standing raised 0.6 m, unassisted", res);
  EXPECT_FALSE(res.persons[0].success);
  EXPECT_GT(res.persons[0].survival_s, 0.1);  // free fall of 0.5 m takes 0.32 s
  EXPECT_LT(res.persons[0].survival_s, 0.6);
}

TEST(PhysicsTest, DeterministicAndWritesTheSimulatedTrajectory) {
  const Retargeted r = standing(31, 30.0);
  const PhysicsResult a = simulate_tracking(r.scene, r.qpos, r.fps);
  const PhysicsResult b = simulate_tracking(r.scene, r.qpos, r.fps);
  EXPECT_EQ(a.qpos, b.qpos);
  EXPECT_EQ(a.qvel, b.qvel);
  EXPECT_EQ(a.persons[0].residual_force_ratio, b.persons[0].residual_force_ratio);
  ASSERT_EQ(a.qpos.size(), 1u);
  ASSERT_EQ(a.qpos[0].size(), 31u * kHumanoidNq);
  for (int k = 0; k < kHumanoidNq; ++k) EXPECT_NEAR(a.qpos[0][k], r.qpos[0][k], 1e-12) << k;
  // later frames: close to the reference, not equal to it (simulated)
  double moved = 0.0;
  for (int k = 0; k < kHumanoidNq; ++k)
    moved += std::abs(a.qpos[0][30 * kHumanoidNq + k] - r.qpos[0][k]);
  EXPECT_GT(moved, 0.0);
  EXPECT_LT(moved, 0.5);
}

TEST(PhysicsTest, ContactForcesBetweenPersons) {
  HumanoidOptions o0, o1;
  o0.prefix = "p0_";
  o1.prefix = "p1_";
  const Skeleton sk = humanml3d_skeleton(true);
  const SimScene scene = build_sim_scene(
      {humanoid_build(sk, o0, template_dir()), humanoid_build(sk, o1, template_dir())}, flat_xml());
  const mjModel& m = *scene.model;
  auto pair_at = [&](double dy_m) {
    std::vector<std::vector<double>> q(2, std::vector<double>(31 * kHumanoidNq));
    for (int i = 0; i < 2; ++i)
      for (int t = 0; t < 31; ++t) {
        std::copy_n(m.qpos0 + scene.persons[i].qpos_adr, kHumanoidNq,
                    q[i].data() + t * kHumanoidNq);
        q[i][t * kHumanoidNq + 1] = (i == 0 ? 0.5 : -0.5) * dy_m;
      }
    return simulate_tracking(scene, q, 30.0);
  };
  const PhysicsResult apart = pair_at(1.0);
  EXPECT_EQ(apart.interperson_force_peak_n, 0.0);
  const PhysicsResult pressed = pair_at(0.25);  // shoulders and arms overlap
  std::printf("two persons 0.25 m apart: peak contact force %.0f N\n",
              pressed.interperson_force_peak_n);
  EXPECT_GT(pressed.interperson_force_peak_n, 10.0);
  EXPECT_GT(pressed.persons[0].contact_force_peak_n, 10.0);
  EXPECT_GT(pressed.persons[1].contact_force_peak_n, 10.0);
}

TEST(PhysicsTest, BadInputThrowsNamingIt) {
  const Retargeted r = standing(10, 30.0);
  EXPECT_EQ(test::error_of([&] { simulate_tracking(r.scene, {}, 30.0, {}, "x.npz"); }),
            "x.npz: 0 trajectories for 1 persons");
  std::vector<std::vector<double>> short_q = {std::vector<double>(69)};
  EXPECT_NE(test::error_of([&] {
              simulate_tracking(r.scene, short_q, 30.0, {}, "x.npz");
            }).find("x.npz: person 0: qpos holds 69 values"),
            std::string::npos);
  std::vector<std::vector<double>> one = {
      std::vector<double>(r.qpos[0].begin(), r.qpos[0].begin() + 70)};
  EXPECT_EQ(test::error_of([&] { simulate_tracking(r.scene, one, 30.0, {}, "x.npz"); }),
            "x.npz: physics needs at least 2 frames");
  std::vector<std::vector<double>> nan = r.qpos;
  nan[0][75] = std::nan("");
  EXPECT_EQ(test::error_of([&] { simulate_tracking(r.scene, nan, 30.0, {}, "x.npz"); }),
            "x.npz: person 0: non-finite qpos");
  EXPECT_EQ(test::error_of([&] { simulate_tracking(r.scene, r.qpos, 0.0, {}, "x.npz"); }),
            "x.npz: frame rate must be positive");
  PhysicsOptions o;
  o.timestep_s = 0.0;
  EXPECT_EQ(test::error_of([&] { simulate_tracking(r.scene, r.qpos, 30.0, o, "x.npz"); }),
            "x.npz: physics timestep must lie in (0, 0.05] s");
}

}  // namespace
}  // namespace umf
