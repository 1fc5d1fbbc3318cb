// Tests for humanoid.cpp (HumanoidTest) and the `umf humanoid` command (HumanoidCliTest): the
// MJCF compiles in MuJoCo with the documented sizes and names, sites sit on the skeleton's rest
// joints with the soles on the ground, mass about 70 kg at 1.75 m scaling with stature^3, every
// hinge limited, MuJoCo's hinge composition equal to hinge_rotation, standing for 2 s under the
// position actuators holding qpos0, several prefixed humanoids in one model, and bad input.
#include "umf/retarget/humanoid.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "cli_run.h"
#include "errors.h"
#include "fixtures.h"
#include "test_paths.h"
#include "umf/motion/importers.h"
#include "umf/motion/kinematics.h"
#include "umf/retarget/hinges.h"
#include "umf/retarget/ik.h"
#include "umf/retarget/mujoco_load.h"

namespace umf {
namespace {

using Eigen::Quaterniond;
using Eigen::Vector3d;

std::filesystem::path template_dir() { return test::source_dir() / "models" / "humanoid"; }

Humanoid build(double height_m, const std::string& prefix = "", bool floor = false,
               const Skeleton& skeleton = humanml3d_skeleton(true)) {
  HumanoidOptions o;
  o.height_m = height_m;
  o.prefix = prefix;
  o.floor = floor;
  return humanoid_build(skeleton, o, template_dir());
}

MjModelPtr load(const Humanoid& h) { return mj_load_xml_text(h.mjcf, "humanoid"); }

double total_mass(const mjModel& m) {
  double mass = 0.0;
  for (int b = 0; b < m.nbody; ++b) mass += m.body_mass[b];
  return mass;
}

// Lowest z of a geom in the current data (spheres, capsules, boxes).
double geom_lowest_z(const mjModel& m, const mjData& d, int g) {
  const double* size = m.geom_size + 3 * g;
  const double* R = d.geom_xmat + 9 * g;  // row-major
  const double z = d.geom_xpos[3 * g + 2];
  switch (m.geom_type[g]) {
    case mjGEOM_SPHERE:
      return z - size[0];
    case mjGEOM_CAPSULE:
      return z - std::abs(R[8]) * size[1] - size[0];
    case mjGEOM_BOX:
      return z - std::abs(R[6]) * size[0] - std::abs(R[7]) * size[1] - std::abs(R[8]) * size[2];
    default:
      return 1e9;  // the floor plane
  }
}

double lowest_humanoid_z(const mjModel& m, const mjData& d) {
  double low = 1e9;
  for (int g = 0; g < m.ngeom; ++g)
    if (m.geom_bodyid[g] != 0) low = std::min(low, geom_lowest_z(m, d, g));
  return low;
}

TEST(HumanoidTest, LoadsWithDocumentedSizes) {
  const Humanoid h = build(1.75);
  const MjModelPtr m = load(h);
  EXPECT_EQ(m->nq, 7 + 3 * 21);
  EXPECT_EQ(m->nv, 6 + 3 * 21);
  EXPECT_EQ(m->nu, 63);
  EXPECT_EQ(m->nbody, 1 + 22);
  EXPECT_EQ(m->nsite, 22);
  EXPECT_NEAR(h.stature_m, 1.75, 1e-9);
}

TEST(HumanoidTest, SitesBodiesJointsAndActuatorsCarryTheDocumentedNames) {
  for (const std::string prefix : {"", "p0_", "p13_"}) {
    const MjModelPtr m = load(build(1.75, prefix));
    const auto& order = humanoid_body_order();
    for (int i = 0; i < kNumJoints; ++i) {
      const std::string name = prefix + std::string(kJointNames[order[i]]);
      EXPECT_EQ(mj_id(*m, mjOBJ_SITE, name), i) << name;  // sites in body order
      EXPECT_EQ(mj_id(*m, mjOBJ_BODY, name), i + 1) << name;
    }
    const auto qpos = humanoid_qpos_names(prefix);
    const auto qvel = humanoid_qvel_names(prefix);
    const int root = mj_id(*m, mjOBJ_JOINT, prefix + "root");
    ASSERT_EQ(root, 0);
    EXPECT_EQ(m->jnt_type[root], mjJNT_FREE);
    const auto& hinges = humanoid_hinges();
    for (int i = 0; i < kNumHinges; ++i) {
      const int jnt = mj_id(*m, mjOBJ_JOINT, qpos[7 + i]);
      ASSERT_GE(jnt, 0) << qpos[7 + i];
      EXPECT_EQ(m->jnt_qposadr[jnt], 7 + i);
      EXPECT_EQ(m->jnt_dofadr[jnt], 6 + i);
      EXPECT_EQ(qvel[6 + i], qpos[7 + i]);
      EXPECT_EQ(m->jnt_type[jnt], mjJNT_HINGE);
      EXPECT_EQ(std::string(mj_id2name(m.get(), mjOBJ_BODY, m->jnt_bodyid[jnt])),
                prefix + std::string(kJointNames[hinges[i].joint]));
      const int act = mj_id(*m, mjOBJ_ACTUATOR, hinge_name(hinges[i], prefix));
      EXPECT_EQ(act, i);
      EXPECT_EQ(m->actuator_trnid[2 * act], jnt);
    }
    // every name of the model carries the prefix
    for (mjtObj type :
         {mjOBJ_BODY, mjOBJ_JOINT, mjOBJ_GEOM, mjOBJ_SITE, mjOBJ_ACTUATOR, mjOBJ_MATERIAL}) {
      int count = 0;
      switch (type) {
        case mjOBJ_BODY:
          count = m->nbody;
          break;
        case mjOBJ_JOINT:
          count = m->njnt;
          break;
        case mjOBJ_GEOM:
          count = m->ngeom;
          break;
        case mjOBJ_SITE:
          count = m->nsite;
          break;
        case mjOBJ_ACTUATOR:
          count = m->nu;
          break;
        default:
          count = m->nmat;
          break;
      }
      for (int i = type == mjOBJ_BODY ? 1 : 0; i < count; ++i) {
        const char* name = mj_id2name(m.get(), type, i);
        ASSERT_NE(name, nullptr);
        EXPECT_TRUE(std::string(name).starts_with(prefix)) << name;
      }
    }
  }
}

TEST(HumanoidTest, RestPoseSitesOnSkeletonJointsSolesOnTheGround) {
  for (double height : {0.0, 1.75}) {
    const Skeleton skeleton = humanml3d_skeleton(true);
    const Humanoid h = build(height);
    const MjModelPtr m = load(h);
    MjDataPtr d(mj_makeData(m.get()));
    mj_kinematics(m.get(), d.get());
    Pose rest;
    for (auto& q : rest.q_local) q.setIdentity();
    const auto p = fk_frame(h.skeleton, rest);
    const double k = height > 0 ? h.stature_m / build(0.0).stature_m : 1.0;
    for (int j = 0; j < kNumJoints; ++j) {
      const Vector3d site(d->site_xpos + 3 * mj_id(*m, mjOBJ_SITE, std::string(kJointNames[j])));
      EXPECT_LT((site - (p[j] + Vector3d(0, 0, h.pelvis_height_m))).norm(), 1e-6) << j;
      EXPECT_LT((site - h.p_rest_W[j]).norm(), 1e-9) << j;
      // the built skeleton is the given one scaled by the stature ratio, its toe bones turned
      // down by the default foot pitch (FootShape)
      if (j == kLeftFoot || j == kRightFoot) {
        const Vector3d o = h.skeleton.offsets[j];
        EXPECT_NEAR(o.norm(), skeleton.offsets[j].norm() * k, 1e-9) << j;
        EXPECT_NEAR(std::asin(-o.z() / o.norm()), kDefaultFootPitch_rad, 1e-9) << j;
      } else {
        EXPECT_LT((h.skeleton.offsets[j] - skeleton.offsets[j] * k).norm(), 1e-9) << j;
      }
    }
    EXPECT_DOUBLE_EQ(d->qpos[2], h.pelvis_height_m);
    // both soles (the foot boxes) touch z = 0; nothing is lower
    for (const char* foot : {"left_foot", "right_foot"})
      EXPECT_NEAR(geom_lowest_z(*m, *d, mj_id(*m, mjOBJ_GEOM, foot)), 0.0, 1e-9) << foot;
    EXPECT_NEAR(lowest_humanoid_z(*m, *d), 0.0, 1e-9);
  }
}

TEST(HumanoidTest, MassAbout70KgAt175AndScalesWithStatureCubed) {
  const double m175 = total_mass(*load(build(1.75)));
  EXPECT_GT(m175, 60.0);
  EXPECT_LT(m175, 80.0);
  const double m150 = total_mass(*load(build(1.5)));
  const double m200 = total_mass(*load(build(2.0)));
  EXPECT_NEAR(m150 / m175, std::pow(1.5 / 1.75, 3), 1e-6);
  EXPECT_NEAR(m200 / m175, std::pow(2.0 / 1.75, 3), 1e-6);
}

TEST(HumanoidTest, EveryHingeLimitedAroundZeroWithActuatorsOverTheSameRange) {
  const MjModelPtr m = load(build(1.75));
  for (int j = 1; j < m->njnt; ++j) {
    EXPECT_TRUE(m->jnt_limited[j]) << mj_id2name(m.get(), mjOBJ_JOINT, j);
    EXPECT_LT(m->jnt_range[2 * j], 0.0);
    EXPECT_GT(m->jnt_range[2 * j + 1], 0.0);
  }
  const auto& hinges = humanoid_hinges();
  for (int a = 0; a < m->nu; ++a) {
    EXPECT_TRUE(m->actuator_ctrllimited[a]);
    EXPECT_DOUBLE_EQ(m->actuator_ctrlrange[2 * a], hinges[a].lo_rad);
    EXPECT_DOUBLE_EQ(m->actuator_ctrlrange[2 * a + 1], hinges[a].hi_rad);
    EXPECT_TRUE(m->actuator_forcelimited[a]);
    EXPECT_GT(m->actuator_gainprm[a * mjNGAIN], 0.0);  // kp
  }
}

TEST(HumanoidTest, MuJoCoComposesHingesAsHingeRotation) {
  const MjModelPtr m = load(build(1.75));
  MjDataPtr d(mj_makeData(m.get()));
  const auto& hinges = humanoid_hinges();
  for (int j = 1; j < kNumJoints; ++j) {
    mj_resetData(m.get(), d.get());
    const Vector3d angles(0.3, -0.4, 0.5);
    for (int i = 0; i < kNumHinges; ++i)
      if (hinges[i].joint == j) d->qpos[7 + i] = angles[hinges[i].axis];
    mj_kinematics(m.get(), d.get());
    const int body = mj_id(*m, mjOBJ_BODY, std::string(kJointNames[j]));
    const int parent = m->body_parentid[body];
    const double* qb = d->xquat + 4 * body;
    const double* qp = d->xquat + 4 * parent;
    const Quaterniond q_local = Quaterniond(qp[0], qp[1], qp[2], qp[3]).conjugate() *
                                Quaterniond(qb[0], qb[1], qb[2], qb[3]);
    EXPECT_LT(q_local.angularDistance(hinge_rotation(j, angles)), 1e-9) << kJointNames[j];
  }
}

TEST(HumanoidTest, NoSelfContactAtRest) {
  const MjModelPtr m = load(build(1.75, "", /*floor=*/true));
  MjDataPtr d(mj_makeData(m.get()));
  mj_forward(m.get(), d.get());
  for (int c = 0; c < d->ncon; ++c) {
    const int b1 = m->geom_bodyid[d->contact[c].geom1], b2 = m->geom_bodyid[d->contact[c].geom2];
    EXPECT_TRUE(b1 == 0 || b2 == 0) << mj_id2name(m.get(), mjOBJ_GEOM, d->contact[c].geom1) << " - "
                                    << mj_id2name(m.get(), mjOBJ_GEOM, d->contact[c].geom2);
  }
}

// Holds qpos0 with the position actuators (ctrl = 0) for 2 s on a floor; returns the pelvis
// height at the end over its start.
void expect_stands(const Humanoid& h, const std::string& what) {
  const MjModelPtr m = load(h);
  MjDataPtr d(mj_makeData(m.get()));
  const double z0 = d->qpos[2];
  const int steps = static_cast<int>(std::lround(2.0 / m->opt.timestep));
  double min_z = z0;
  for (int i = 0; i < steps; ++i) {
    mj_step(m.get(), d.get());
    min_z = std::min(min_z, d->qpos[2]);
  }
  for (int i = 0; i < m->nq; ++i) ASSERT_TRUE(std::isfinite(d->qpos[i])) << what;
  EXPECT_EQ(d->warning[mjWARN_BADQACC].number, 0) << what;
  EXPECT_GT(min_z, 0.97 * z0) << what;  // upright all the time, not just at the end
  EXPECT_LT(std::hypot(d->qpos[0], d->qpos[1]), 0.1) << what;  // did not walk off or topple
  const Quaterniond q(d->qpos[3], d->qpos[4], d->qpos[5], d->qpos[6]);
  EXPECT_LT(q.angularDistance(Quaterniond::Identity()), 0.1) << what;  // pelvis tilt < 6 deg
  mj_kinematics(m.get(), d.get());
  EXPECT_NEAR(lowest_humanoid_z(*m, *d), 0.0, 0.01) << what;  // feet on the ground
}

TEST(HumanoidTest, StandsForTwoSecondsHoldingTheRestPose) {
  expect_stands(build(1.75, "", true), "1.75 m");
  expect_stands(build(1.5, "", true), "1.5 m");
  expect_stands(build(1.9, "", true), "1.9 m");
}

TEST(HumanoidTest, FittedSkeletonsOfRealMotionLoadAndStand) {
  if (std::filesystem::exists(test::kCmuBvh)) {
    const Scene scene = import_bvh(test::kCmuBvh, BvhImportOptions{});
    expect_stands(build(0.0, "", true, skeleton_fit(scene.people[0])), "CMU 01_01");
  }
  if (!test::shared_data_dir().empty()) {
    const Scene scene =
        import_humanml3d(test::shared_data_dir() / "humanml3d" / "000000_new_joints.npy", {});
    expect_stands(build(0.0, "", true, skeleton_fit(scene.people[0])), "HumanML3D 000000");
  }
}

TEST(HumanoidTest, PrefixedPartsComposeIntoOneScene) {
  const Humanoid a = build(1.75, "p0_"), b = build(1.6, "p1_");
  auto shifted = [](std::string body, double y) {  // move the second person 1 m to the side
    const std::string key = "pos=\"0 0 ";
    body.replace(body.find(key), key.size(), "pos=\"0 " + std::to_string(y) + " ");
    return body;
  };
  const std::string xml = "<mujoco><compiler angle=\"radian\"/><default>" + a.parts.defaults +
                          b.parts.defaults + "</default><asset>" + a.parts.assets + b.parts.assets +
                          "</asset><worldbody><geom name=\"floor\" "
                          "type=\"plane\" size=\"10 10 0.1\"/>" +
                          a.parts.body + shifted(b.parts.body, 1.0) + "</worldbody><contact>" +
                          a.parts.contact + b.parts.contact + "</contact><actuator>" +
                          a.parts.actuators + b.parts.actuators + "</actuator></mujoco>";
  const MjModelPtr m = mj_load_xml_text(xml, "two humanoids");
  EXPECT_EQ(m->nq, 2 * kHumanoidNq);
  EXPECT_EQ(m->nu, 2 * kNumHinges);
  EXPECT_GE(mj_id(*m, mjOBJ_SITE, "p1_left_wrist"), 0);
}

TEST(HumanoidTest, BadInputThrowsNamingIt) {
  const Skeleton ok = humanml3d_skeleton(true);
  auto message = [&](double height, const Skeleton& s, const std::string& prefix = "",
                     const std::filesystem::path& dir = template_dir()) {
    HumanoidOptions o;
    o.height_m = height;
    o.prefix = prefix;
    return test::error_of([&] { humanoid_build(s, o, dir); });
  };
  EXPECT_EQ(message(20.0, ok), "humanoid: height 20 m outside [0.5, 2.5] m");
  EXPECT_NE(message(0.3, ok).find("height 0.3 m outside"), std::string::npos);
  EXPECT_NE(message(-1.0, ok).find("height -1 m outside"), std::string::npos);
  EXPECT_NE(message(std::nan(""), ok).find("height nan m outside"), std::string::npos);
  Skeleton zero = ok;
  zero.offsets[kLeftKnee].setZero();
  EXPECT_EQ(message(1.75, zero),
            "humanoid: bone left_hip -> left_knee has length 0 m (at least 0.001 m)");
  Skeleton nan = ok;
  nan.offsets[kHead].x() = std::nan("");
  EXPECT_EQ(message(1.75, nan), "humanoid: skeleton offset of head is not finite");
  EXPECT_NE(message(0.0, humanml3d_skeleton(true, 100.0)).find("skeleton stature"),
            std::string::npos);  // centimetres passed as metres
  EXPECT_NE(message(1.75, ok, "p 0").find("prefix 'p 0'"), std::string::npos);
  EXPECT_NE(message(1.75, ok, "", "/nonexistent").find("/nonexistent/humanoid.json: cannot open"),
            std::string::npos);
  for (const std::string& m : {message(20.0, ok), message(1.75, zero)})
    EXPECT_EQ(m.find('\n'), std::string::npos);
}

TEST(HumanoidCliTest, WritesAHumanoidThatLoadsAndRejectsAbsurdHeights) {
  if (!std::filesystem::exists(test::cli_path())) GTEST_SKIP() << "umf binary not built";
  const auto dir = test::scratch_dir();
  const auto out = dir / "h.xml";
  const auto ok = test::run_umf("humanoid --height 1.75 --prefix p0_ --out " + out.string(), dir);
  ASSERT_EQ(ok.exit_code, 0) << ok.err;
  const MjModelPtr m = mj_load_xml_text(test::slurp(out), out.string());
  EXPECT_EQ(m->nu, 63);
  EXPECT_GE(mj_id(*m, mjOBJ_SITE, "p0_pelvis"), 0);

  const auto bad_out = dir / "bad.xml";
  const auto bad = test::run_umf("humanoid --height 20 --out " + bad_out.string(), dir);
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_EQ(bad.err, "umf: error: humanoid: height 20 m outside [0.5, 2.5] m\n");
  EXPECT_FALSE(std::filesystem::exists(bad_out));
}

// Bug fixed: a level toe bone with the sole 6.5 cm under the ankle put the soles of retargeted
// captured clips 5-8 cm under the floor. The foot shape is now measured on the clip.
TEST(HumanoidTest, FootShapeMeasuredOnTheClipPutsCapturedFeetOnTheFloor) {
  UMF_REQUIRE_SHARED_DATA();
  const Motion h3d = test::humanml3d_fixture_W();
  const FootShape shape = estimate_foot_shape(h3d);
  EXPECT_GT(shape.planted_frames, 50);
  EXPECT_NEAR(shape.foot_pitch_rad, 0.26, 0.03);
  EXPECT_NEAR(shape.toe_height_m, 0.008, 0.004);
  for (const Motion& m : {h3d, import_bvh(test::kCmuBvh, BvhImportOptions{}).people[0]}) {
    const RetargetResult r = retarget_motion(m, {}, template_dir());
    const MjModelPtr model = load(r.humanoid);
    MjDataPtr d(mj_makeData(model.get()));
    std::vector<double> lowest;
    for (int64_t t = 0; t < r.num_frames; ++t) {
      std::copy_n(r.qpos.data() + t * kHumanoidNq, kHumanoidNq, d->qpos);
      mj_kinematics(model.get(), d.get());
      lowest.push_back(lowest_humanoid_z(*model, *d));
    }
    std::sort(lowest.begin(), lowest.end());
    // the typical frame stands within 2 cm of the floor (was 5.5-8 cm under it)
    EXPECT_NEAR(lowest[lowest.size() / 2], 0.0, 0.02);
  }
}

TEST(HumanoidTest, FootShapeOptions) {
  Motion still(1, 30.0);
  EXPECT_EQ(estimate_foot_shape(still).planted_frames, 0);  // one frame: nothing to measure
  HumanoidOptions o;
  o.foot_pitch_rad = 0.3;
  o.toe_height_m = 0.02;
  const Humanoid h = humanoid_build(humanml3d_skeleton(true), o, template_dir());
  // the sole lies toe_height_m under the lower toe joint at rest
  const double toe_z = std::min(h.p_rest_W[kLeftFoot].z(), h.p_rest_W[kRightFoot].z());
  EXPECT_NEAR(toe_z, 0.02, 1e-9);
  const Vector3d toe = h.skeleton.offsets[kLeftFoot];
  EXPECT_NEAR(std::asin(-toe.z() / toe.norm()), 0.3, 1e-9);
  o.foot_pitch_rad = 1.0;
  EXPECT_EQ(test::error_of([&] { humanoid_build(humanml3d_skeleton(true), o, template_dir()); }),
            "humanoid: foot pitch 1 rad outside [-0.8, 0.8]");
  o.foot_pitch_rad = 0.3;
  o.toe_height_m = 0.2;
  EXPECT_EQ(test::error_of([&] { humanoid_build(humanml3d_skeleton(true), o, template_dir()); }),
            "humanoid: toe height 0.2 m outside [0, 0.1]");
}

}  // namespace
}  // namespace umf
