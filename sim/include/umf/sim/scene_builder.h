// N umf humanoids in one MuJoCo model: a scene file (scenes/*.xml: ground, lights, cameras)
// plus one humanoid per person, person i with the name prefix "p<i>_".
//
// Dimensions: N = persons, 22 = joints / sites, 63 = hinges / actuators; per person nq 70,
// nv 69, nu 63 (hinges.h), so the model has nq = 70 N, nv = 69 N, nu = 63 N.
//
// MuJoCo 2.2.2 has no <attach>: the builder writes the MJCF text (the scene file's document with,
// before its closing </mujoco>, one more <default>, <asset>, <worldbody>, <contact> and
// <actuator> section holding every person's pieces, Humanoid::parts) and compiles it through
// MuJoCo's virtual file system (mj_load_xml_text).
//
// Collision filtering (contype / conaffinity bits; MuJoCo makes a contact between geoms a and b
// when (contype_a & conaffinity_b) || (contype_b & conaffinity_a)):
//   person i:     contype = 1 << (i + 1), conaffinity = 0x7fffffff & ~(1 << (i + 1))
//   scene geoms:  MuJoCo's default contype = conaffinity = 1 (bit 0)
// so person i touches the ground and scene objects (bit 0 in its conaffinity) and every other
// person (person j's contype bit is in i's conaffinity), but never itself (its only contype bit
// is missing from its own conaffinity). Bits rather than <exclude> pairs: exclude pairs only
// name body pairs chosen in advance (the humanoid's own pairs touching at rest), while generated
// motion puts a hand into its own thigh in poses nobody listed; bits drop every self-contact in
// the broad phase at no cost, for up to kMaxSimPersons persons. With
// SimSceneOptions::self_collision the humanoids keep their own bits (contype = conaffinity = 1)
// and their <exclude> pairs: self-contacts other than those pairs then stay on.
//
// Placement: the free joint's qpos is the pelvis position and orientation in W, whatever the
// body's pos, so any person's qpos from retarget_scene can be copied into the model as it is.
// The model's qpos0 (rest pose) puts person i upright at SimSceneOptions::p_W_root[i] (x, y;
// z = the humanoid's pelvis_height_m, soles on z = 0), by default in a row along Y spaced by
// spacing_m and centred on the origin: y_i = ((N - 1) / 2 - i) * spacing_m.
//
// Units: metres, radians; world frame W (Z-up, X forward, Y left), ground at z = 0.
#pragma once

#include <Eigen/Core>
#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "umf/retarget/hinges.h"
#include "umf/retarget/humanoid.h"
#include "umf/retarget/mujoco_load.h"

namespace umf {

inline constexpr int kMaxSimPersons = 30;  // contype bits 1..30 (bit 0 is the scene's)

struct SimSceneOptions {
  double spacing_m = 1.0;                 // default rest placement: row along Y, metres
  std::vector<Eigen::Vector2d> p_W_root;  // N pelvis (x, y) positions at qpos0, metres; empty:
                                          // the row above
  bool self_collision = false;            // keep each person's self-contacts (see above)
  int contacts_per_person = 60;           // contact buffer: <size nconmax = this * N + 100>,
                                          // njmax = 4 nconmax + 63 N (2.2.2 preallocates them)
};

// Where one person lives in the model (all ids and addresses are MuJoCo's).
struct SimPerson {
  std::string prefix;   // "p<i>_"
  int root_joint = -1;  // id of the free joint "<prefix>root"
  int qpos_adr = -1;    // first of its 70 qpos (root x y z, qw qx qy qz, 63 hinges)
  int dof_adr = -1;     // first of its 69 dofs (qvel, qacc, qfrc_*)
  int root_body = -1;   // id of "<prefix>pelvis"
  std::array<int, kNumJoints> body_id{};      // body of each joint, umf joint order
  std::array<int, kNumJoints> site_id{};      // site of each joint, umf joint order
  std::array<int, kNumHinges> actuator_id{};  // actuator of each hinge, hinge (qpos) order
  int geom_adr = -1;                          // its geoms are geom_adr .. geom_adr + geom_num - 1
  int geom_num = 0;
  std::vector<int> sole_geoms;  // its box geoms of the ankle (foot) and foot (toes) bodies:
                                // what stands on the ground (support, balance, ground lift)
  double mass_kg = 0.0;         // sum of its bodies' masses
};

// The 8 corners of box geom g in the world frame (mjData after kinematics), metres.
std::array<Eigen::Vector3d, 8> box_corners_W(const mjModel& m, const mjData& d, int g);

struct SimScene {
  MjModelPtr model;                // the compiled model (owning)
  std::string mjcf;                // the MJCF text it was compiled from
  std::vector<SimPerson> persons;  // N
  std::vector<int> body_person;    // (nbody) person index of each body, -1 for the scene's
};

// Builds the scene of N = persons.size() humanoids (person i built with prefix "p<i>_", e.g. by
// retarget_scene or humanoid_build) in the arena of scene_file (an MJCF document: self-contained,
// builtin textures only, <compiler angle="radian">, no humanoid). Throws Error naming the input
// for: zero persons or more than kMaxSimPersons, a person whose prefix is not "p<i>_", a wrong
// number of placements, a missing or unreadable scene file, a scene file without
// angle="radian", and MuJoCo's own compile errors.
SimScene build_sim_scene(const std::vector<Humanoid>& persons,
                         const std::filesystem::path& scene_file,
                         const SimSceneOptions& options = {});

// The person a geom belongs to (-1: the scene's).
int sim_person_of_geom(const SimScene& scene, int geom);

}  // namespace umf
