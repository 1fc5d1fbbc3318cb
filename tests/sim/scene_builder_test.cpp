// Tests for scene_builder.cpp: 1, 2 and 6 humanoids load into one model with the documented
// sizes, names and index tables; sites sit on each person's joints at rest and under qpos from
// retarget_scene; persons touch each other and the ground but never themselves; both scene files
// load; bad input throws naming it.
#include "umf/sim/scene_builder.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "errors.h"
#include "test_paths.h"
#include "umf/motion/importers.h"
#include "umf/motion/kinematics.h"
#include "umf/retarget/ik.h"

namespace umf {
namespace {

std::filesystem::path template_dir() { return test::source_dir() / "models" / "humanoid"; }
std::filesystem::path flat_xml() { return test::source_dir() / "scenes" / "flat.xml"; }
std::filesystem::path step_xml() { return test::source_dir() / "scenes" / "step.xml"; }

std::string prefix(int i) {  // "p<i>_" (appending: GCC 12 warns falsely on "p" + to_string)
  std::string p = "p";
  p += std::to_string(i);
  p += '_';
  return p;
}

// n rest-skeleton humanoids of different statures, person i with prefix "p<i>_".
std::vector<Humanoid> humanoids(int n) {
  std::vector<Humanoid> out;
  for (int i = 0; i < n; ++i) {
    HumanoidOptions o;
    o.height_m = 1.55 + 0.06 * i;
    o.prefix = prefix(i);
    out.push_back(humanoid_build(humanml3d_skeleton(true), o, template_dir()));
  }
  return out;
}

struct Contacts {
  int between_persons = 0;  // geoms of two different persons
  int self = 0;             // two geoms of one person
  int with_scene = 0;       // a person's geom and a scene geom
};

// mj_kinematics + mj_collision at the data's qpos, contacts sorted by whose geoms touch.
Contacts collide(const SimScene& s, mjData& d) {
  mj_kinematics(s.model.get(), &d);
  mj_collision(s.model.get(), &d);
  for (int w = 0; w < mjNWARNING; ++w) EXPECT_EQ(d.warning[w].number, 0) << "MuJoCo warning " << w;
  Contacts c;
  for (int k = 0; k < d.ncon; ++k) {
    const int a = sim_person_of_geom(s, d.contact[k].geom1);
    const int b = sim_person_of_geom(s, d.contact[k].geom2);
    if (a >= 0 && b >= 0) (a == b ? c.self : c.between_persons)++;
    else if (a >= 0 || b >= 0) c.with_scene++;
  }
  return c;
}

TEST(SimSceneTest, OneTwoAndSixPersonsLoadWithTheDocumentedSizesAndTables) {
  for (const int n : {1, 2, 6}) {
    SCOPED_TRACE(n);
    const std::vector<Humanoid> hs = humanoids(n);
    const SimScene s = build_sim_scene(hs, flat_xml());
    const mjModel& m = *s.model;
    EXPECT_EQ(m.nq, kHumanoidNq * n);
    EXPECT_EQ(m.nv, kHumanoidNv * n);
    EXPECT_EQ(m.nu, kNumHinges * n);
    EXPECT_EQ(m.nbody, 1 + kNumJoints * n);  // the scene's bodies: the world only
    EXPECT_EQ(m.nconmax, SimSceneOptions{}.contacts_per_person * n + 100);
    EXPECT_EQ(m.njmax, 4 * m.nconmax + kNumHinges * n);
    ASSERT_EQ(static_cast<int>(s.persons.size()), n);
    ASSERT_EQ(static_cast<int>(s.body_person.size()), m.nbody);
    for (int i = 0; i < n; ++i) {
      const SimPerson& p = s.persons[i];
      EXPECT_EQ(p.prefix, prefix(i));
      EXPECT_EQ(p.qpos_adr, kHumanoidNq * i);
      EXPECT_EQ(p.dof_adr, kHumanoidNv * i);
      EXPECT_EQ(m.jnt_type[p.root_joint], mjJNT_FREE);
      EXPECT_EQ(p.root_body, p.body_id[kPelvis]);
      for (int j = 0; j < kNumJoints; ++j) {
        const std::string name = p.prefix + std::string(kJointNames[j]);
        EXPECT_EQ(mj_id(m, mjOBJ_SITE, name), p.site_id[j]) << name;
        EXPECT_GE(p.site_id[j], 0) << name;
        EXPECT_EQ(m.site_bodyid[p.site_id[j]], p.body_id[j]) << name;
        EXPECT_EQ(s.body_person[p.body_id[j]], i);
      }
      for (int h = 0; h < kNumHinges; ++h) {
        const int a = p.actuator_id[h];
        EXPECT_EQ(a, kNumHinges * i + h);
        EXPECT_EQ(m.jnt_qposadr[m.actuator_trnid[2 * a]], p.qpos_adr + kFreeJointQpos + h);
      }
      ASSERT_GT(p.geom_num, 0);
      for (int g = p.geom_adr; g < p.geom_adr + p.geom_num; ++g) {
        EXPECT_EQ(sim_person_of_geom(s, g), i);
        EXPECT_EQ(m.geom_contype[g], 1 << (i + 1));
        EXPECT_EQ(m.geom_conaffinity[g], 0x7fffffff & ~(1 << (i + 1)));
      }
    }
    EXPECT_EQ(sim_person_of_geom(s, mj_id(m, mjOBJ_GEOM, "ground")), -1);
    EXPECT_EQ(m.nexclude, 0);  // the contype bits do the humanoids' <exclude> pairs' work
  }
}

TEST(SimSceneTest, RestPoseSitesSitOnEachPersonsJointsAtItsPlacement) {
  const std::vector<Humanoid> hs = humanoids(3);
  SimSceneOptions o;
  o.p_W_root = {{0.0, 0.0}, {2.0, -1.0}, {-1.5, 3.0}};
  const SimScene s = build_sim_scene(hs, flat_xml(), o);
  MjDataPtr d(mj_makeData(s.model.get()));
  mj_kinematics(s.model.get(), d.get());
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < kNumJoints; ++j) {
      const Eigen::Vector3d want = hs[i].p_rest_W[j] + Eigen::Vector3d(o.p_W_root[i].x(),
                                                                       o.p_W_root[i].y(), 0.0);
      const Eigen::Map<const Eigen::Vector3d> got(d->site_xpos + 3 * s.persons[i].site_id[j]);
      EXPECT_LT((got - want).norm(), 1e-9) << i << " " << kJointNames[j];
    }
  // the default row: along Y, 1 m apart, centred
  const SimScene row = build_sim_scene(hs, flat_xml());
  for (int i = 0; i < 3; ++i) {
    const double* q = row.model->qpos0 + row.persons[i].qpos_adr;
    EXPECT_DOUBLE_EQ(q[0], 0.0);
    EXPECT_DOUBLE_EQ(q[1], 1.0 - i);
    EXPECT_DOUBLE_EQ(q[2], hs[i].pelvis_height_m);
  }
}

TEST(SimSceneTest, RetargetedQposPutsEverySiteWhereThePersonsJointsAre) {
  if (!std::filesystem::exists(test::kCmuBvh)) GTEST_SKIP() << test::kCmuBvh << " missing";
  // two people: CMU 01_01 (first 40 frames) and the same walk 1.5 m to the side, later
  const Scene cmu = import_bvh(test::kCmuBvh, BvhImportOptions{});
  Scene scene;
  scene.people.push_back(motion_crop(cmu.people[0], 0, 40));
  scene.people.push_back(motion_crop(cmu.people[0], 60, 40));
  for (size_t k = 1; k < scene.people[1].p_W.size(); k += 3) scene.people[1].p_W[k] += 1.5f;
  const std::vector<RetargetResult> r = retarget_scene(scene, RetargetOptions{}, template_dir());
  const SimScene s = build_sim_scene({r[0].humanoid, r[1].humanoid}, flat_xml());
  MjDataPtr d(mj_makeData(s.model.get()));
  double worst_m = 0.0;
  for (int64_t t = 0; t < scene.num_frames(); ++t) {
    for (int i = 0; i < 2; ++i)
      std::copy_n(r[i].qpos.data() + t * kHumanoidNq, kHumanoidNq,
                  d->qpos + s.persons[i].qpos_adr);
    mj_kinematics(s.model.get(), d.get());
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < kNumJoints; ++j) {
        const Eigen::Map<const Eigen::Vector3d> p_site(d->site_xpos + 3 * s.persons[i].site_id[j]);
        const double e = (p_site - scene.people[i].joint_d(t, j)).norm();
        // the same error as on the person's own humanoid, and small
        EXPECT_NEAR(e, r[i].error_m[t * kNumJoints + j], 1e-6) << i << " " << t << " " << j;
        worst_m = std::max(worst_m, e);
      }
  }
  EXPECT_LT(worst_m, 0.005);
}

TEST(SimSceneTest, PersonsTouchEachOtherAndTheGroundButNeverThemselves) {
  const std::vector<Humanoid> hs = humanoids(2);
  SimSceneOptions o;
  o.p_W_root = {{0.0, 0.0}, {0.0, 0.25}};  // overlapping: arms and shoulders interpenetrate
  {
    const SimScene s = build_sim_scene(hs, flat_xml(), o);
    MjDataPtr d(mj_makeData(s.model.get()));
    const Contacts c = collide(s, *d);
    EXPECT_GT(c.between_persons, 0);
    EXPECT_EQ(c.self, 0);
  }
  o.p_W_root = {{0.0, 0.0}, {0.0, 1.0}};  // 1 m apart
  const SimScene s = build_sim_scene(hs, flat_xml(), o);
  MjDataPtr d(mj_makeData(s.model.get()));
  for (int i = 0; i < 2; ++i) d->qpos[s.persons[i].qpos_adr + 2] -= 0.002;  // soles 2 mm into the ground
  const Contacts c = collide(s, *d);
  EXPECT_EQ(c.between_persons, 0);
  EXPECT_EQ(c.self, 0);
  EXPECT_GE(c.with_scene, 8);  // heel and toe boxes of four feet on the ground

  // six in the default row, and a deep crouch that folds a person onto itself
  const std::vector<Humanoid> six = humanoids(6);
  const SimScene row = build_sim_scene(six, flat_xml());
  MjDataPtr dr(mj_makeData(row.model.get()));
  const SimPerson& p = row.persons[0];
  for (int h = 0; h < kNumHinges; ++h) {  // hips flexed, knees bent fully, arms forward
    const Hinge& hinge = humanoid_hinges()[h];
    double& q = dr->qpos[p.qpos_adr + kFreeJointQpos + h];
    if (hinge.axis == 1 && (hinge.joint == kLeftHip || hinge.joint == kRightHip)) q = -2.4;
    if (hinge.axis == 1 && (hinge.joint == kLeftKnee || hinge.joint == kRightKnee)) q = 2.8;
    if (hinge.axis == 1 && (hinge.joint == kLeftShoulder || hinge.joint == kRightShoulder)) q = -1.4;
  }
  const Contacts cr = collide(row, *dr);
  EXPECT_EQ(cr.between_persons, 0);
  EXPECT_EQ(cr.self, 0);

  // with self-collision kept, the folded person touches itself and the rest pose does not
  SimSceneOptions keep;
  keep.self_collision = true;
  const SimScene ks = build_sim_scene(six, flat_xml(), keep);
  EXPECT_GT(ks.model->nexclude, 0);  // the humanoids' own pairs touching at rest
  MjDataPtr dk(mj_makeData(ks.model.get()));
  EXPECT_EQ(collide(ks, *dk).self, 0);
  std::copy_n(dr->qpos, ks.model->nq, dk->qpos);
  EXPECT_GT(collide(ks, *dk).self, 0);
}

TEST(SimSceneTest, BothSceneFilesLoadWithGroundLightsAndCameras) {
  for (const auto& file : {flat_xml(), step_xml()}) {
    SCOPED_TRACE(file.string());
    const SimScene s = build_sim_scene(humanoids(2), file);
    const mjModel& m = *s.model;
    const int ground = mj_id(m, mjOBJ_GEOM, "ground");
    ASSERT_GE(ground, 0);
    EXPECT_EQ(m.geom_type[ground], mjGEOM_PLANE);
    EXPECT_DOUBLE_EQ(m.geom_pos[3 * ground + 2], 0.0);
    EXPECT_GE(mj_id(m, mjOBJ_CAMERA, "overview"), 0);
    EXPECT_EQ(m.cam_mode[mj_id(m, mjOBJ_CAMERA, "track")], mjCAMLIGHT_TRACKCOM);
    EXPECT_GE(m.nlight, 1);
    EXPECT_DOUBLE_EQ(m.opt.gravity[2], -9.81);
  }
  const SimScene s = build_sim_scene(humanoids(1), step_xml());
  const int step = mj_id(*s.model, mjOBJ_GEOM, "step");
  ASSERT_GE(step, 0);
  EXPECT_NEAR(s.model->geom_pos[3 * step + 2] + s.model->geom_size[3 * step + 2], 0.1, 1e-12);
  EXPECT_GE(mj_id(*s.model, mjOBJ_GEOM, "ramp"), 0);
}

TEST(SimSceneTest, BadInputThrowsNamingIt) {
  const std::vector<Humanoid> two = humanoids(2);
  EXPECT_EQ(test::error_of([] { build_sim_scene({}, flat_xml()); }),
            "sim scene: no persons (at least 1)");
  EXPECT_EQ(test::error_of([] { build_sim_scene({}, "/nonexistent/arena.xml"); }),
            "sim scene: no persons (at least 1)");
  EXPECT_EQ(test::error_of([&] { build_sim_scene(two, "/nonexistent/arena.xml"); }),
            "/nonexistent/arena.xml: cannot open scene file");
  EXPECT_EQ(test::error_of([&] { build_sim_scene({two[1]}, flat_xml()); }),
            "sim scene: person 0: humanoid has prefix 'p1_', expected 'p0_'");
  SimSceneOptions o;
  o.p_W_root = {{0.0, 0.0}};
  EXPECT_EQ(test::error_of([&] { build_sim_scene(two, flat_xml(), o); }),
            "sim scene: 1 placements for 2 persons");
  const std::vector<Humanoid> many(kMaxSimPersons + 1, two[0]);
  EXPECT_EQ(test::error_of([&] { build_sim_scene(many, flat_xml()); }),
            "sim scene: 31 persons (at most 30)");

  const std::filesystem::path dir = test::scratch_dir();
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << text;
    return dir / name;
  };
  const auto degrees = write("degrees.xml", "<mujoco><worldbody/></mujoco>");
  EXPECT_EQ(test::error_of([&] { build_sim_scene(two, degrees); }),
            degrees.string() + ": needs <compiler angle=\"radian\"> (the humanoids' angles are "
                               "radians)");
  const auto junk = write("junk.xml", "not xml");
  EXPECT_EQ(test::error_of([&] { build_sim_scene(two, junk); }),
            junk.string() + ": not an MJCF document (no </mujoco>)");
  const auto bad = write("bad.xml", "<mujoco><compiler angle=\"radian\"/><worldbody><geom "
                                    "type=\"nonsense\"/></worldbody></mujoco>");
  const std::string m = test::error_of([&] { build_sim_scene(two, bad); });
  EXPECT_EQ(m.rfind(bad.string() + ": MuJoCo: ", 0), 0u) << m;
}

}  // namespace
}  // namespace umf
