// N humanoids and a scene file -> one MuJoCo model (MJCF text, compiled through the VFS).
#include "umf/sim/scene_builder.h"

#include <cassert>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "umf/motion/error.h"

namespace umf {
namespace {

const char* kWhere = "sim scene";

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.17g", v);
  return buf;
}

std::string read_scene_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in || std::filesystem::is_directory(path)) fail(path.string(), "cannot open scene file");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// "p<i>_" (built by appending: GCC 12 warns falsely (-Wrestrict) on "p" + std::to_string(i))
std::string person_prefix(int i) {
  std::string p = "p";
  p += std::to_string(i);
  p += '_';
  return p;
}

// The prefix of a humanoid, from its default class "<prefix>humanoid".
std::string humanoid_prefix(const Humanoid& h) {
  const std::string key = "<default class=\"";
  const size_t a = h.parts.defaults.find(key);
  const size_t b = a == std::string::npos ? a : h.parts.defaults.find("humanoid\"", a);
  if (b == std::string::npos) return "?";
  return h.parts.defaults.substr(a + key.size(), b - a - key.size());
}

// Sets attribute `name` of the first <`element` ...> in xml to value (adds it when missing).
void set_attribute(std::string& xml, const std::string& element, const std::string& name,
                   const std::string& value) {
  const size_t begin = xml.find("<" + element + " ");
  if (begin == std::string::npos) fail(kWhere, "humanoid piece lacks a <" + element + "> element");
  const size_t end = xml.find('>', begin);
  const size_t at = xml.find(" " + name + "=\"", begin);
  if (at != std::string::npos && at < end) {
    const size_t v = at + name.size() + 3;
    xml.replace(v, xml.find('"', v) - v, value);
  } else {
    xml.insert(begin + element.size() + 1, name + "=\"" + value + "\" ");
  }
}

// Humanoid person i's pieces with its collision bits and rest placement.
HumanoidXml person_parts(const Humanoid& h, int i, const Eigen::Vector2d& p_W_root,
                         bool self_collision) {
  HumanoidXml x = h.parts;
  if (!self_collision) {
    const unsigned bit = 1u << (i + 1);
    set_attribute(x.defaults, "geom", "contype", std::to_string(bit));
    set_attribute(x.defaults, "geom", "conaffinity", std::to_string(0x7fffffffu & ~bit));
    x.contact.clear();  // the bits already drop every self-contact
  }
  set_attribute(x.body, "body", "pos",
                num(p_W_root.x()) + " " + num(p_W_root.y()) + " " + num(h.pelvis_height_m));
  return x;
}

int require_id(const mjModel& m, mjtObj type, const std::string& name) {
  const int id = mj_id(m, type, name);
  if (id < 0) fail(kWhere, "compiled model lacks '" + name + "'");
  return id;
}

}  // namespace

SimScene build_sim_scene(const std::vector<Humanoid>& persons,
                         const std::filesystem::path& scene_file, const SimSceneOptions& options) {
  const int n = static_cast<int>(persons.size());
  if (n == 0) fail(kWhere, "no persons (at least 1)");
  if (n > kMaxSimPersons)
    fail(kWhere, std::to_string(n) + " persons (at most " + std::to_string(kMaxSimPersons) + ")");
  for (int i = 0; i < n; ++i) {
    const std::string expected = person_prefix(i), got = humanoid_prefix(persons[i]);
    if (got != expected)
      fail(kWhere, "person " + std::to_string(i) + ": humanoid has prefix '" + got +
                       "', expected '" + expected + "'");
  }
  if (!options.p_W_root.empty() && static_cast<int>(options.p_W_root.size()) != n)
    fail(kWhere, std::to_string(options.p_W_root.size()) + " placements for " + std::to_string(n) +
                     " persons");

  // the scene file's document, checked
  const std::string where = scene_file.string();
  std::string xml = read_scene_file(scene_file);
  const size_t close = xml.rfind("</mujoco>");
  if (close == std::string::npos) fail(where, "not an MJCF document (no </mujoco>)");
  if (xml.find("angle=\"radian\"") == std::string::npos)
    fail(where, "needs <compiler angle=\"radian\"> (the humanoids' angles are radians)");

  // every person's pieces in one more section of each kind, before </mujoco>
  std::string defaults, assets, bodies, contact, actuators;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d p = options.p_W_root.empty()
                                  ? Eigen::Vector2d(0.0, (0.5 * (n - 1) - i) * options.spacing_m)
                                  : options.p_W_root[i];
    const HumanoidXml x = person_parts(persons[i], i, p, options.self_collision);
    defaults += x.defaults;
    assets += x.assets;
    bodies += x.body;
    contact += x.contact;
    actuators += x.actuators;
  }
  std::string added = "<!-- umf sim scene: " + std::to_string(n) + " humanoid(s) -->\n";
  // MuJoCo 2.2.2 preallocates the contacts (default 100) and constraint rows (pyramidal
  // condim 3: 4 rows per contact, plus joint limits)
  const int ncon = options.contacts_per_person * n + 100;
  added += "<size nconmax=\"" + std::to_string(ncon) + "\" njmax=\"" +
           std::to_string(4 * ncon + kNumHinges * n) + "\"/>\n";
  added += "<default>\n" + defaults + "</default>\n<asset>\n" + assets + "</asset>\n";
  added += "<worldbody>\n" + bodies + "</worldbody>\n";
  if (!contact.empty()) added += "<contact>\n" + contact + "</contact>\n";
  added += "<actuator>\n" + actuators + "</actuator>\n";
  xml.insert(close, added);

  SimScene s;
  s.model = mj_load_xml_text(xml, where);
  s.mjcf = std::move(xml);
  const mjModel& m = *s.model;

  // per-person index tables
  s.body_person.assign(m.nbody, -1);
  for (int i = 0; i < n; ++i) {
    SimPerson p;
    p.prefix = person_prefix(i);
    p.root_joint = require_id(m, mjOBJ_JOINT, p.prefix + "root");
    p.qpos_adr = m.jnt_qposadr[p.root_joint];
    p.dof_adr = m.jnt_dofadr[p.root_joint];
    p.root_body = require_id(m, mjOBJ_BODY, p.prefix + "pelvis");
    for (int j = 0; j < kNumJoints; ++j) {
      p.body_id[j] = require_id(m, mjOBJ_BODY, p.prefix + std::string(kJointNames[j]));
      p.site_id[j] = require_id(m, mjOBJ_SITE, p.prefix + std::string(kJointNames[j]));
    }
    for (int h = 0; h < kNumHinges; ++h)
      p.actuator_id[h] = require_id(m, mjOBJ_ACTUATOR, hinge_name(humanoid_hinges()[h], p.prefix));
    s.persons.push_back(p);
  }
  for (int b = 0; b < m.nbody; ++b)
    for (int i = 0; i < n; ++i)
      if (m.body_rootid[b] == s.persons[i].root_body) s.body_person[b] = i;
  for (int g = 0; g < m.ngeom; ++g) {
    const int i = s.body_person[m.geom_bodyid[g]];
    if (i < 0) continue;
    SimPerson& p = s.persons[i];
    if (p.geom_num == 0) p.geom_adr = g;
    assert(g == p.geom_adr + p.geom_num);  // MuJoCo numbers geoms body by body, depth first
    ++p.geom_num;
  }
  for (SimPerson& p : s.persons) {
    for (int j : {kLeftAnkle, kRightAnkle, kLeftFoot, kRightFoot})
      for (int g = p.geom_adr; g < p.geom_adr + p.geom_num; ++g)
        if (m.geom_bodyid[g] == p.body_id[j] && m.geom_type[g] == mjGEOM_BOX)
          p.sole_geoms.push_back(g);
    for (int b : p.body_id) p.mass_kg += m.body_mass[b];
  }
  return s;
}

std::array<Eigen::Vector3d, 8> box_corners_W(const mjModel& m, const mjData& d, int g) {
  const Eigen::Map<const Eigen::Vector3d> p_WG(d.geom_xpos + 3 * g);
  const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> R_WG(d.geom_xmat + 9 * g);
  const Eigen::Map<const Eigen::Vector3d> half(m.geom_size + 3 * g);
  std::array<Eigen::Vector3d, 8> corners;
  for (int c = 0; c < 8; ++c)
    corners[c] =
        p_WG + R_WG * Eigen::Vector3d(c & 1 ? half.x() : -half.x(), c & 2 ? half.y() : -half.y(),
                                      c & 4 ? half.z() : -half.z());
  return corners;
}

int sim_person_of_geom(const SimScene& scene, int geom) {
  return scene.body_person[scene.model->geom_bodyid[geom]];
}

}  // namespace umf
