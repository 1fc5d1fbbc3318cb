// Kinematic playback (mj_kinematics + mj_collision per frame) and the plausibility metrics of
// kinematic.h. One pass over the frames fills per-frame scores and per-person buffers sized up
// front (no heap allocation per frame); balance, skating and jitter need neighbouring frames and
// follow in a second pass per person.
#include "umf/sim/kinematic.h"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <cstdio>
#include <limits>
#include <set>
#include <unordered_map>
#include <utility>

#include "umf/motion/error.h"

namespace umf {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kMaxSupport = 32;          // 4 boxes x 8 corners
constexpr double kMinPendulum_m = 1e-3;  // XcoM pendulum length floor (a COM on the ground)

// ---- input checks ---------------------------------------------------------------------------

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%g", v);
  return buf;
}

// Checks qpos against the scene and returns T.
int64_t check_qpos(const SimScene& scene, const std::vector<std::vector<double>>& qpos, double fps,
                   const std::string& where) {
  const size_t n = scene.persons.size();
  if (qpos.size() != n)
    fail(where,
         std::to_string(qpos.size()) + " qpos sequences for " + std::to_string(n) + " persons");
  if (!std::isfinite(fps) || fps <= 0.0 || fps > kMaxFps)
    fail(where, "fps " + num(fps) + " (must be in (0, 1000])");
  const size_t per_frame = kHumanoidNq;
  for (size_t i = 0; i < n; ++i) {
    const std::string who = where + ": person " + std::to_string(i);
    if (qpos[i].size() % per_frame != 0)
      fail(who, "qpos has " + std::to_string(qpos[i].size()) + " values, not a multiple of 70");
    if (qpos[i].size() != qpos[0].size())
      fail(who, std::to_string(qpos[i].size() / per_frame) + " frames, person 0 has " +
                    std::to_string(qpos[0].size() / per_frame));
    for (size_t k = 0; k < qpos[i].size(); ++k)
      if (!std::isfinite(qpos[i][k]))
        fail(who, "frame " + std::to_string(k / per_frame) + ": qpos[" +
                      std::to_string(k % per_frame) + "] is not finite");
  }
  const int64_t frames = static_cast<int64_t>(qpos[0].size() / per_frame);
  if (frames == 0) fail(where, "no frames");
  return frames;
}

void check_reference(const Scene& reference, size_t persons, int64_t frames,
                     const std::string& where) {
  if (reference.people.size() != persons)
    fail(where, "reference has " + std::to_string(reference.people.size()) + " persons, qpos " +
                    std::to_string(persons));
  for (size_t i = 0; i < persons; ++i)
    if (reference.people[i].num_frames() != frames)
      fail(where, "reference person " + std::to_string(i) + " has " +
                      std::to_string(reference.people[i].num_frames()) + " frames, qpos " +
                      std::to_string(frames));
}

void check_options(const KinematicOptions& o, const std::string& where) {
  if (!std::isfinite(o.support_height_m) || o.support_height_m < 0.0)
    fail(where, "support_height_m must be finite and >= 0");
  if (!std::isfinite(o.gravity_m_s2) || o.gravity_m_s2 <= 0.0)
    fail(where, "gravity_m_s2 must be finite and > 0");
}

// ---- narrow phase ---------------------------------------------------------------------------

// Two geoms ordered for mjCOLLISIONFUNC (first type <= second) and its function.
struct GeomPair {
  int g1 = -1, g2 = -1;
  mjfCollision collide = nullptr;
};

GeomPair geom_pair(const mjModel& m, int a, int b) {
  if (m.geom_type[a] > m.geom_type[b]) std::swap(a, b);
  return {a, b, mjCOLLISIONFUNC[m.geom_type[a]][m.geom_type[b]]};
}

// Smallest signed distance of the pair's contacts closer than margin (+inf: none). The bounding
// spheres skip the narrow phase of pairs that cannot be that close.
double pair_distance(const mjModel& m, const mjData& d, const GeomPair& p, double margin,
                     mjContact* buf) {
  if (!p.collide) return kInf;
  const Eigen::Map<const Vector3d> a(d.geom_xpos + 3 * p.g1), b(d.geom_xpos + 3 * p.g2);
  const double reach = m.geom_rbound[p.g1] + m.geom_rbound[p.g2] + margin;
  if ((a - b).squaredNorm() >= reach * reach) return kInf;
  const int n = p.collide(&m, &d, buf, p.g1, p.g2, margin);
  double dist = kInf;
  for (int k = 0; k < n; ++k) dist = std::min(dist, buf[k].dist);
  return dist;
}

// ---- per-person tables fixed by the model ---------------------------------------------------

struct PersonTables {
  std::vector<GeomPair> self_pairs;  // geom pairs that may self-penetrate
};

bool adjacent(const mjModel& m, int b1, int b2) {
  return b1 == b2 || m.body_parentid[b1] == b2 || m.body_parentid[b2] == b1;
}

bool model_excludes(const mjModel& m, int b1, int b2) {
  const int signature = (std::min(b1, b2) << 16) + std::max(b1, b2);
  for (int k = 0; k < m.nexclude; ++k)
    if (m.exclude_signature[k] == signature) return true;
  return false;
}

// Body pairs (lower id first) of a person with geoms closer than kRestContactMargin_m at the
// rest pose held in `rest`: the pairs the humanoid would exclude.
std::set<std::pair<int, int>> rest_contacts(const mjModel& m, const mjData& rest,
                                            const SimPerson& p, mjContact* buf) {
  std::set<std::pair<int, int>> out;
  for (int a = p.geom_adr; a < p.geom_adr + p.geom_num; ++a)
    for (int b = a + 1; b < p.geom_adr + p.geom_num; ++b) {
      const int ba = m.geom_bodyid[a], bb = m.geom_bodyid[b];
      if (adjacent(m, ba, bb)) continue;
      if (pair_distance(m, rest, geom_pair(m, a, b), kRestContactMargin_m, buf) <
          kRestContactMargin_m)
        out.emplace(std::min(ba, bb), std::max(ba, bb));
    }
  return out;
}

std::vector<GeomPair> self_pairs(const mjModel& m, const mjData& rest, const SimPerson& p,
                                 mjContact* buf) {
  const std::set<std::pair<int, int>> touching = rest_contacts(m, rest, p, buf);
  std::vector<GeomPair> out;
  for (int a = p.geom_adr; a < p.geom_adr + p.geom_num; ++a)
    for (int b = a + 1; b < p.geom_adr + p.geom_num; ++b) {
      const int ba = m.geom_bodyid[a], bb = m.geom_bodyid[b];
      if (adjacent(m, ba, bb) || model_excludes(m, ba, bb)) continue;
      if (touching.count({std::min(ba, bb), std::max(ba, bb)})) continue;
      out.push_back(geom_pair(m, a, b));
    }
  return out;
}

PersonTables person_tables(const mjModel& m, const mjData& rest, const SimPerson& p,
                           mjContact* buf) {
  PersonTables t;
  assert(p.sole_geoms.size() * 8 <= kMaxSupport);
  t.self_pairs = self_pairs(m, rest, p, buf);
  return t;
}

// ---- per-frame geometry ---------------------------------------------------------------------

// Lowest z of a geom in W, analytic for spheres, capsules and boxes.
double geom_lowest_z(const mjModel& m, const mjData& d, int g) {
  const double z = d.geom_xpos[3 * g + 2];
  const double* R = d.geom_xmat + 9 * g;  // row-major: row 2 = z of the local axes
  const double* s = m.geom_size + 3 * g;
  switch (m.geom_type[g]) {
    case mjGEOM_SPHERE:
      return z - s[0];
    case mjGEOM_CAPSULE:  // half length s[1] along the local z axis, radius s[0]
      return z - std::abs(R[8]) * s[1] - s[0];
    case mjGEOM_BOX:
      return z - std::abs(R[6]) * s[0] - std::abs(R[7]) * s[1] - std::abs(R[8]) * s[2];
    default:
      return z - m.geom_rbound[g];
  }
}

double person_lowest_z(const mjModel& m, const mjData& d, const SimPerson& p) {
  double z = kInf;
  for (int g = p.geom_adr; g < p.geom_adr + p.geom_num; ++g)
    z = std::min(z, geom_lowest_z(m, d, g));
  return z;
}

Vector3d person_com_W(const mjModel& m, const mjData& d, const SimPerson& p, double mass_kg) {
  Vector3d sum = Vector3d::Zero();
  for (const int b : p.body_id) sum += m.body_mass[b] * Eigen::Map<const Vector3d>(d.xipos + 3 * b);
  return mass_kg > 0 ? Vector3d(sum / mass_kg) : sum;
}

double self_depth_m(const mjModel& m, const mjData& d, const std::vector<GeomPair>& pairs,
                    mjContact* buf) {
  double depth = 0.0;
  for (const GeomPair& p : pairs) depth = std::max(depth, -pair_distance(m, d, p, 0.0, buf));
  return depth;
}

// ---- support polygon ------------------------------------------------------------------------

// Convex hull (counter-clockwise, no collinear vertices) of a person-frame's support points.
struct Support {
  std::array<Vector2d, kMaxSupport> p_W;
  int n = 0;
};

double cross(const Vector2d& o, const Vector2d& a, const Vector2d& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

// Andrew's monotone chain, in place: pts[0..n) becomes the hull.
void convex_hull(Support& s) {
  std::array<Vector2d, kMaxSupport>& p = s.p_W;
  std::sort(p.begin(), p.begin() + s.n, [](const Vector2d& a, const Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  if (s.n < 3) {
    if (s.n == 2 && p[0] == p[1]) s.n = 1;
    return;
  }
  std::array<Vector2d, 2 * kMaxSupport> h;
  int k = 0;
  for (int i = 0; i < s.n; ++i) {  // lower chain
    while (k >= 2 && cross(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  for (int i = s.n - 2, lower = k + 1; i >= 0; --i) {  // upper chain
    while (k >= lower && cross(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  s.n = std::max(1, k - 1);  // the last point repeats the first
  std::copy_n(h.begin(), s.n, p.begin());
}

// The hull of the support boxes' corners below height_m.
void support_hull(const mjModel& m, const mjData& d, const std::vector<int>& boxes, double height_m,
                  Support& s) {
  s.n = 0;
  for (const int g : boxes)
    for (const Vector3d& p : box_corners_W(m, d, g))
      if (p.z() < height_m) s.p_W[s.n++] = p.head<2>();
  convex_hull(s);
}

double segment_distance(const Vector2d& p, const Vector2d& a, const Vector2d& b) {
  const Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double u = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (p - (a + u * ab)).norm();
}

// Signed distance of p to the hull (+ inside); `outside` as kinematic.h defines it.
double support_margin(const Support& s, const Vector2d& p, bool& outside) {
  if (s.n <= 2) {  // a point or a segment: no inside
    const double dist = segment_distance(p, s.p_W[0], s.p_W[s.n - 1]);
    outside = dist > kDegenerateSupportTolerance_m;
    return -dist;
  }
  bool inside = true;
  double dist = kInf;
  for (int i = 0; i < s.n; ++i) {
    const Vector2d& a = s.p_W[i];
    const Vector2d& b = s.p_W[(i + 1) % s.n];
    inside = inside && cross(a, b, p) >= 0;
    dist = std::min(dist, segment_distance(p, a, b));
  }
  outside = !inside;
  return inside ? dist : -dist;
}

// ---- the playback loop ----------------------------------------------------------------------

void load_frame(const SimScene& scene, const std::vector<std::vector<double>>& qpos, int64_t t,
                mjData& d) {
  for (size_t i = 0; i < scene.persons.size(); ++i)
    std::copy_n(qpos[i].data() + t * kHumanoidNq, kHumanoidNq, d.qpos + scene.persons[i].qpos_adr);
}

// Copies the person's sites into frame t of its motion; returns the mean distance to the
// reference's joints (0 without one) and raises max_error_m.
double store_sites(const mjData& d, const SimPerson& p, int64_t t, Motion& sites,
                   const Motion* reference, double& max_error_m) {
  double sum = 0.0;
  for (int j = 0; j < kNumJoints; ++j) {
    const Eigen::Map<const Vector3d> p_site(d.site_xpos + 3 * p.site_id[j]);
    sites.joint(t, j) = p_site.cast<float>();
    if (!reference) continue;
    const double e = (p_site - reference->joint_d(t, j)).norm();
    sum += e;
    max_error_m = std::max(max_error_m, e);
  }
  return sum / kNumJoints;
}

Scene empty_sites(size_t persons, int64_t frames, double fps) {
  Scene s;
  s.people.assign(persons, Motion(frames, fps));
  s.source = {{"kind", "sim_sites"}};
  return s;
}

// Per-person state of the pass over the frames.
struct PersonRun {
  PersonTables tables;
  std::vector<Vector3d> com_W;   // (T)
  std::vector<Support> support;  // (T)
  double retarget_max_m = 0;
};

// Inter-person contacts of one frame into the scene score; pairs indexed by body pair.
struct PairIndex {
  std::unordered_map<int64_t, size_t> index;  // body_a * nbody + body_b -> scene.pairs
  std::vector<int64_t> last_frame;            // per pair: the last frame counted
};

std::string unprefixed_body(const SimScene& scene, int body) {
  const char* name = mj_id2name(scene.model.get(), mjOBJ_BODY, body);
  const std::string s = name ? name : "";
  const std::string& prefix = scene.persons[scene.body_person[body]].prefix;
  return s.rfind(prefix, 0) == 0 ? s.substr(prefix.size()) : s;
}

void count_pair(const SimScene& scene, int ba, int bb, double depth, int64_t t,
                SceneKinematicScore& out, PairIndex& idx) {
  if (scene.body_person[ba] > scene.body_person[bb]) std::swap(ba, bb);
  const int64_t key = static_cast<int64_t>(ba) * scene.model->nbody + bb;
  auto [it, added] = idx.index.try_emplace(key, out.pairs.size());
  if (added) {
    out.pairs.push_back({scene.body_person[ba], scene.body_person[bb], unprefixed_body(scene, ba),
                         unprefixed_body(scene, bb), 0, 0.0});
    idx.last_frame.push_back(-1);
  }
  InterpersonPair& p = out.pairs[it->second];
  if (idx.last_frame[it->second] != t) ++p.frames;
  idx.last_frame[it->second] = t;
  p.max_depth_m = std::max(p.max_depth_m, depth);
}

double interperson_frame(const SimScene& scene, const mjData& d, int64_t t,
                         SceneKinematicScore& out, PairIndex& idx) {
  const mjModel& m = *scene.model;
  double deepest = 0.0;
  for (int k = 0; k < d.ncon; ++k) {
    const mjContact& c = d.contact[k];
    const int a = sim_person_of_geom(scene, c.geom1), b = sim_person_of_geom(scene, c.geom2);
    if (a < 0 || b < 0 || a == b || c.dist >= 0) continue;
    deepest = std::max(deepest, -c.dist);
    count_pair(scene, m.geom_bodyid[c.geom1], m.geom_bodyid[c.geom2], -c.dist, t, out, idx);
  }
  return deepest;
}

void person_frame(const mjModel& m, const mjData& d, const SimPerson& p, int64_t t,
                  const KinematicOptions& o, PersonRun& run, PersonFrameScore& f, Motion& sites,
                  const Motion* reference, mjContact* buf) {
  f.lowest_z_m = person_lowest_z(m, d, p);
  run.com_W[t] = person_com_W(m, d, p, p.mass_kg);
  support_hull(m, d, p.sole_geoms, o.support_height_m, run.support[t]);
  f.self_depth_m = self_depth_m(m, d, run.tables.self_pairs, buf);
  f.retarget_error_m = store_sites(d, p, t, sites, reference, run.retarget_max_m);
}

// ---- per-person summaries -------------------------------------------------------------------

void score_balance(const PersonRun& run, double fps, double g, PersonKinematicScore& s) {
  const int64_t frames = static_cast<int64_t>(s.frames.size());
  int64_t outside = 0;
  for (int64_t t = 0; t < frames; ++t) {
    PersonFrameScore& f = s.frames[t];
    const Support& sup = run.support[t];
    f.airborne = sup.n == 0;
    if (f.airborne) continue;
    const int64_t t0 = std::max<int64_t>(t - 1, 0), t1 = std::min(t + 1, frames - 1);
    const Vector3d v_W =
        t1 > t0 ? Vector3d((run.com_W[t1] - run.com_W[t0]) * fps / (t1 - t0)) : Vector3d::Zero();
    const double l = std::max(run.com_W[t].z(), kMinPendulum_m);
    const Vector2d xcom = run.com_W[t].head<2>() + v_W.head<2>() / std::sqrt(g / l);
    f.xcom_margin_m = support_margin(sup, xcom, f.balance_outside);
    ++s.supported_frames;
    outside += f.balance_outside;
  }
  s.balance_outside_ratio =
      s.supported_frames > 0 ? static_cast<double>(outside) / s.supported_frames : 0.0;
}

void score_ground_and_self(PersonKinematicScore& s) {
  double pen = 0, flt = 0, self = 0, err = 0;
  for (const PersonFrameScore& f : s.frames) {
    pen += std::max(0.0, -f.lowest_z_m);
    flt += std::max(0.0, f.lowest_z_m);
    s.penetration_max_mm = std::max(s.penetration_max_mm, -1000.0 * f.lowest_z_m);
    s.float_max_mm = std::max(s.float_max_mm, 1000.0 * f.lowest_z_m);
    self += f.self_depth_m > 0;
    s.self_max_depth_mm = std::max(s.self_max_depth_mm, 1000.0 * f.self_depth_m);
    err += f.retarget_error_m;
  }
  const double frames = static_cast<double>(s.frames.size());
  s.penetration_mm = 1000.0 * pen / frames;
  s.float_mm = 1000.0 * flt / frames;
  s.self_penetration_ratio = self / frames;
  s.retarget_error_mm = s.has_reference ? 1000.0 * err / frames : 0.0;
}

// Skating and jitter of the sites; motion_metrics' option errors get the input's name.
void score_motion(const Motion& sites, const MetricsOptions& o, const std::string& where,
                  PersonKinematicScore& s) {
  MotionMetrics mm;
  try {
    mm = motion_metrics(sites, o);
  } catch (const Error& e) {
    fail(where, e.what());
  }
  s.skate_ratio = mm.skating_ratio;
  s.skate_mm = mm.skate_mm;
  s.jitter = mm.jitter_mean_m_per_s3;
  s.jitter_max = mm.jitter_max_m_per_s3;
  const std::vector<bool> skating = foot_skating_frames(sites, o);
  for (size_t t = 0; t < skating.size(); ++t) s.frames[t].skating = skating[t];
}

void finish_scene(SceneKinematicScore& s) {
  int64_t colliding = 0;
  double sum = 0, deepest = 0;
  for (const double depth : s.depth_m) {
    colliding += depth > 0;
    sum += depth;
    deepest = std::max(deepest, depth);
  }
  s.interperson_contact_ratio = static_cast<double>(colliding) / s.depth_m.size();
  s.interperson_max_depth_mm = 1000.0 * deepest;
  s.interperson_mean_depth_mm = colliding > 0 ? 1000.0 * sum / colliding : 0.0;
  std::stable_sort(s.pairs.begin(), s.pairs.end(),
                   [](const InterpersonPair& a, const InterpersonPair& b) {
                     if (a.frames != b.frames) return a.frames > b.frames;
                     return a.max_depth_m > b.max_depth_m;
                   });
}

// A copy of the model for playback, without constraint rows: kinematics and collision never
// use them, and MuJoCo 2.2.2's mj_makeData spends time proportional to the scene's njmax on them
// (0.45 s for 8 persons, longer than scoring a 20 s clip). Scene geoms (the ground) collide with
// nothing in the copy: the ground metrics are analytic and only person-person contacts are read.
MjModelPtr playback_model(const SimScene& scene) {
  MjModelPtr copy(mj_copyModel(nullptr, scene.model.get()));
  copy->njmax = 0;
  for (int g = 0; g < copy->ngeom; ++g)
    if (sim_person_of_geom(scene, g) < 0) copy->geom_contype[g] = copy->geom_conaffinity[g] = 0;
  return copy;
}

// Tables of every person, from the rest pose qpos0 (d holds it after mj_makeData).
std::vector<PersonRun> person_runs(const SimScene& scene, const mjModel& m, mjData& d,
                                   int64_t frames, mjContact* buf) {
  mj_kinematics(&m, &d);
  std::vector<PersonRun> runs(scene.persons.size());
  for (size_t i = 0; i < runs.size(); ++i) {
    runs[i].tables = person_tables(m, d, scene.persons[i], buf);
    runs[i].com_W.resize(frames);
    runs[i].support.resize(frames);
  }
  return runs;
}

}  // namespace

KinematicScore score_kinematic(const SimScene& scene, const std::vector<std::vector<double>>& qpos,
                               double fps, const Scene* reference, const KinematicOptions& options,
                               const std::string& where) {
  const int64_t frames = check_qpos(scene, qpos, fps, where);
  const size_t n = scene.persons.size();
  if (reference) check_reference(*reference, n, frames, where);
  check_options(options, where);
  const MjModelPtr model = playback_model(scene);
  const mjModel& m = *model;
  MjDataPtr d(mj_makeData(&m));
  std::vector<mjContact> buf(mjMAXCONPAIR);
  std::vector<PersonRun> runs = person_runs(scene, m, *d, frames, buf.data());

  KinematicScore out;
  out.num_frames = frames;
  out.fps = fps;
  out.persons.resize(n);
  for (size_t i = 0; i < n; ++i) {
    out.persons[i].frames.resize(frames);
    out.persons[i].mass_kg = scene.persons[i].mass_kg;
    out.persons[i].has_reference = reference != nullptr;
  }
  out.scene.depth_m.assign(frames, 0.0);
  Scene sites = empty_sites(n, frames, fps);
  PairIndex pairs;
  for (int64_t t = 0; t < frames; ++t) {
    load_frame(scene, qpos, t, *d);
    mj_kinematics(&m, d.get());
    const int overflows = d->warning[mjWARN_CONTACTFULL].number;
    mj_collision(&m, d.get());
    out.scene.contact_overflow_frames += d->warning[mjWARN_CONTACTFULL].number > overflows;
    for (size_t i = 0; i < n; ++i)
      person_frame(m, *d, scene.persons[i], t, options, runs[i], out.persons[i].frames[t],
                   sites.people[i], reference ? &reference->people[i] : nullptr, buf.data());
    out.scene.depth_m[t] = interperson_frame(scene, *d, t, out.scene, pairs);
  }
  for (size_t i = 0; i < n; ++i) {
    PersonKinematicScore& s = out.persons[i];
    score_balance(runs[i], fps, options.gravity_m_s2, s);
    score_ground_and_self(s);
    s.retarget_error_max_mm = 1000.0 * runs[i].retarget_max_m;
    score_motion(sites.people[i], options.metrics, where, s);
  }
  finish_scene(out.scene);
  return out;
}

Scene sites_as_scene(const SimScene& scene, const std::vector<std::vector<double>>& qpos,
                     double fps, const std::string& where) {
  const int64_t frames = check_qpos(scene, qpos, fps, where);
  const MjModelPtr model = playback_model(scene);
  MjDataPtr d(mj_makeData(model.get()));
  Scene sites = empty_sites(scene.persons.size(), frames, fps);
  double unused_max_m = 0.0;
  for (int64_t t = 0; t < frames; ++t) {
    load_frame(scene, qpos, t, *d);
    mj_kinematics(model.get(), d.get());
    for (size_t i = 0; i < scene.persons.size(); ++i)
      store_sites(*d, scene.persons[i], t, sites.people[i], nullptr, unused_max_m);
  }
  return sites;
}

}  // namespace umf
