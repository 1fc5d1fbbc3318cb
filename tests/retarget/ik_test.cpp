// Tests for ik.cpp (RetargetTest) and the `umf retarget` command (RetargetCliTest): FK of the
// retargeted qpos reproduces the input joints (mean <= 5 mm, max <= 25 mm) on HumanML3D 000000,
// CMU 01_01 and procedural corpus clips; every hinge within its limits; no frame-to-frame jump;
// qvel consistent with qpos differences; bad input named; scenes of several persons; CLI round trip.
#include "umf/retarget/ik.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>

#include "cli_run.h"
#include "test_paths.h"
#include "umf/motion/error.h"
#include "umf/motion/importers.h"
#include "umf/motion/scene_io.h"
#include "umf/retarget/hinges.h"
#include "umf/retarget/mujoco_load.h"
#ifdef UMF_TEST_HAVE_GENERATOR
#include "umf/generator/corpus/build.h"
#endif

namespace umf {
namespace {

std::filesystem::path template_dir() { return test::source_dir() / "models" / "humanoid"; }

// Checks a result against the targets; returns the largest hinge step per frame.
void expect_good(const Motion& motion, const RetargetResult& r, const std::string& what) {
  SCOPED_TRACE(what);
  const int64_t T = motion.num_frames();
  ASSERT_EQ(r.num_frames, T);
  ASSERT_EQ(r.qpos.size(), static_cast<size_t>(T * kHumanoidNq));
  ASSERT_EQ(r.qvel.size(), static_cast<size_t>(T * kHumanoidNv));
  const MjModelPtr m = mj_load_xml_text(r.humanoid.mjcf, what);
  ASSERT_EQ(m->nq, kHumanoidNq);
  // FK of qpos against the input joints, independently of the solver's own error figures
  double sum = 0.0, worst = 0.0;
  for (int64_t t = 0; t < T; ++t) {
    const std::vector<Eigen::Vector3d> p = retarget_fk(*m, r.qpos.data() + t * kHumanoidNq);
    for (int j = 0; j < kNumJoints; ++j) {
      const double e = (p[j] - motion.joint_d(t, j)).norm();
      EXPECT_NEAR(e, r.error_m[t * kNumJoints + j], 1e-9);
      sum += e;
      worst = std::max(worst, e);
    }
  }
  const double mean = sum / (T * kNumJoints);
  EXPECT_LE(mean, 0.005);
  EXPECT_LE(worst, 0.025);
  EXPECT_NEAR(mean, r.mean_error_m, 1e-9);
  // limits
  for (int64_t t = 0; t < T; ++t)
    for (int h = 0; h < kNumHinges; ++h) {
      const double a = r.qpos[t * kHumanoidNq + kFreeJointQpos + h];
      ASSERT_GE(a, m->jnt_range[2 * (h + 1)] - 1e-12) << "frame " << t << " hinge " << h;
      ASSERT_LE(a, m->jnt_range[2 * (h + 1) + 1] + 1e-12) << "frame " << t << " hinge " << h;
    }
  // no flips: a hinge step above 0.5 rad only where the joints themselves move fast
  double step = 0.0;
  for (int64_t t = 1; t < T; ++t) {
    double move = 0.0;
    for (int j = 0; j < kNumJoints; ++j)
      move = std::max(move, (motion.joint_d(t, j) - motion.joint_d(t - 1, j)).norm());
    for (int h = 0; h < kNumHinges; ++h) {
      const int i = kFreeJointQpos + h;
      const double d = std::abs(r.qpos[t * kHumanoidNq + i] - r.qpos[(t - 1) * kHumanoidNq + i]);
      step = std::max(step, d);
      if (move < 0.1) {
        EXPECT_LT(d, 0.5) << "frame " << t << " hinge " << h << " move " << move;
      }
    }
  }
  // velocities: integrating qvel over one step gives the next frame's qpos
  std::vector<double> q(kHumanoidNq);
  for (int64_t t = 0; t + 1 < T; t += std::max<int64_t>(1, T / 20)) {
    std::copy_n(r.qpos.data() + t * kHumanoidNq, kHumanoidNq, q.data());
    mj_integratePos(m.get(), q.data(), r.qvel.data() + t * kHumanoidNv, 1.0 / motion.fps);
    for (int i = 0; i < kHumanoidNq; ++i)
      ASSERT_NEAR(q[i], r.qpos[(t + 1) * kHumanoidNq + i], 1e-6) << "frame " << t << " qpos " << i;
  }
  if (T >= 2) {
    for (int v = 0; v < kHumanoidNv; ++v)
      EXPECT_EQ(r.qvel[(T - 1) * kHumanoidNv + v], r.qvel[(T - 2) * kHumanoidNv + v]);
  }
  std::printf("[ %s ] %lld frames: mean %.2f mm, max %.2f mm, max hinge step %.3f rad, %zu warning(s)\n",
              what.c_str(), static_cast<long long>(T), 1e3 * mean, 1e3 * worst, step,
              r.warnings.size());
}

TEST(RetargetTest, CmuClipWithinTargets) {
  const Scene scene = import_bvh(test::kCmuBvh, BvhImportOptions{});
  const RetargetResult r = retarget_motion(scene.people[0], {}, template_dir(), "cmu");
  expect_good(scene.people[0], r, "CMU 01_01");
}

TEST(RetargetTest, HumanMl3dClipWithinTargets) {
  UMF_REQUIRE_SHARED_DATA();
  const Scene scene =
      import_humanml3d(test::shared_data_dir() / "humanml3d" / "000000_new_joints.npy", {});
  const RetargetResult r = retarget_motion(scene.people[0], {}, template_dir(), "humanml3d");
  expect_good(scene.people[0], r, "HumanML3D 000000");
}

#ifdef UMF_TEST_HAVE_GENERATOR
TEST(RetargetTest, ProceduralClipsWithinTargets) {
  for (int i = 0; i < 6; ++i) {
    const Scene scene = corpus::corpus_generate_clip(1, i).scene;
    const std::vector<RetargetResult> rs = retarget_scene(scene, {}, template_dir());
    ASSERT_EQ(rs.size(), static_cast<size_t>(scene.num_people()));
    for (int k = 0; k < scene.num_people(); ++k) {
      EXPECT_EQ(rs[k].qpos_names[0], std::string("p").append(std::to_string(k)).append("_root_x"));
      expect_good(scene.people[k], rs[k],
                  "corpus clip " + std::to_string(i) + " person " + std::to_string(k));
    }
  }
}
#endif

TEST(RetargetTest, NamesAndOneFrame) {
  const Scene scene = import_bvh(test::kCmuBvh, BvhImportOptions{});
  Motion one(1, 30.0);
  for (int j = 0; j < kNumJoints; ++j) one.joint(0, j) = scene.people[0].joint(100, j);
  RetargetOptions o;
  o.prefix = "p3_";
  const RetargetResult r = retarget_motion(one, o, template_dir());
  EXPECT_EQ(r.qpos_names, humanoid_qpos_names("p3_"));
  EXPECT_EQ(r.qvel_names, humanoid_qvel_names("p3_"));
  for (double v : r.qvel) EXPECT_EQ(v, 0.0);
  EXPECT_LE(r.max_error_m, 0.025);
}

std::string error_of(const Motion& m) {
  try {
    retarget_motion(m, {}, template_dir(), "clip.npz");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(RetargetTest, BadInputIsNamed) {
  const Scene scene = import_bvh(test::kCmuBvh, BvhImportOptions{});
  Motion ok = scene.people[0];
  ok.p_W.resize(40 * kNumJoints * 3);
  EXPECT_EQ(error_of(Motion(0, 30.0)).rfind("clip.npz", 0), 0u);
  Motion nan = ok;
  nan.p_W[100] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(error_of(nan).rfind("clip.npz", 0), 0u);
  Motion zero = ok;  // the left knee on the left hip in every frame
  for (int64_t t = 0; t < zero.num_frames(); ++t) zero.joint(t, 4) = zero.joint(t, 1);
  EXPECT_EQ(error_of(zero).rfind("clip.npz", 0), 0u);
  Motion huge = ok;  // 20 m tall
  for (float& v : huge.p_W) v *= 12.0f;
  EXPECT_EQ(error_of(huge).rfind("clip.npz", 0), 0u);
}

TEST(RetargetTest, MotionBeyondLimitsWarnsInsteadOfFailing) {
  const Scene scene = import_bvh(test::kCmuBvh, BvhImportOptions{});
  Motion m = scene.people[0];
  m.p_W.resize(30 * kNumJoints * 3);
  // fold the left shin forward through the thigh (a knee bent the wrong way)
  for (int64_t t = 10; t < 20; ++t) {
    const Eigen::Vector3f knee = m.joint(t, 4), hip = m.joint(t, 1);
    const Eigen::Vector3f shin = m.joint(t, 7) - knee, thigh = (knee - hip).normalized();
    const Eigen::Vector3f fwd(1.f, 0.f, 0.f);
    const Eigen::Vector3f delta = (knee + shin.norm() * (0.3f * thigh + fwd).normalized()) -
                                  m.joint(t, 7);
    for (int j : {7, 10}) m.joint(t, j) += delta;
  }
  const RetargetResult r = retarget_motion(m, {}, template_dir(), "bent.npz");
  ASSERT_FALSE(r.warnings.empty());
  for (const std::string& w : r.warnings) std::printf("[ warning ] %s\n", w.c_str());
  EXPECT_NE(r.warnings[0].find("bent.npz: frame 1"), std::string::npos) << r.warnings[0];
  EXPECT_NE(r.warnings[0].find("left_knee"), std::string::npos) << r.warnings[0];
}

TEST(RetargetCliTest, RoundTrip) {
  if (!std::filesystem::exists(test::cli_path())) GTEST_SKIP() << "umf binary not built";
  const std::filesystem::path dir = test::scratch_dir();
  Scene scene = import_bvh(test::kCmuBvh, BvhImportOptions{});
  Motion second = scene.people[0];
  for (int64_t t = 0; t < second.num_frames(); ++t)
    for (int j = 0; j < kNumJoints; ++j) second.joint(t, j).y() += 1.0f;
  scene.people.push_back(second);
  for (Motion& m : scene.people) m.p_W.resize(60 * kNumJoints * 3);
  scene_write(dir / "in.npz", scene);
  const test::RunResult run =
      test::run_umf("retarget " + (dir / "in.npz").string() + " --out " +
                        (dir / "out.npz").string(), dir);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_NE(run.out.find("mean"), std::string::npos) << run.out;
  const Scene out = scene_read(dir / "out.npz");
  ASSERT_EQ(out.num_people(), 2);
  EXPECT_EQ(out.people[1].p_W, scene.people[1].p_W);
  ASSERT_TRUE(out.extra_arrays.count("qpos"));
  EXPECT_EQ(out.extra_arrays.at("qpos").shape, (std::vector<int64_t>{2, 60, kHumanoidNq}));
  EXPECT_EQ(out.extra_arrays.at("qvel").shape, (std::vector<int64_t>{2, 60, kHumanoidNv}));
  EXPECT_EQ(out.extra_arrays.at("retarget_error_m").shape, (std::vector<int64_t>{2, 60, 22}));
  ASSERT_EQ(out.extra_meta.at("humanoids").size(), 2u);
  EXPECT_EQ(out.extra_meta.at("qpos_names").size(), static_cast<size_t>(kHumanoidNq));
  EXPECT_EQ(out.extra_meta.at("qvel_names").size(), static_cast<size_t>(kHumanoidNv));
  // person 1's humanoid reproduces its joints from the stored (float32) qpos
  const MjModelPtr m =
      mj_load_xml_text(out.extra_meta.at("humanoids")[1].get<std::string>(), "p1");
  const std::vector<double>& q = out.extra_arrays.at("qpos").data;
  const std::vector<Eigen::Vector3d> p = retarget_fk(*m, q.data() + (60 + 30) * kHumanoidNq);
  for (int j = 0; j < kNumJoints; ++j)
    EXPECT_LT((p[j] - scene.people[1].joint_d(30, j)).norm(), 0.03);
  // bad input: exit 1, nothing written
  const test::RunResult bad = test::run_umf(
      "retarget " + (dir / "missing.npz").string() + " --out " + (dir / "x.npz").string(), dir);
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_FALSE(std::filesystem::exists(dir / "x.npz"));
}

}  // namespace
}  // namespace umf
