// Physics playback: reference preparation (velocities, feedforward with the weight handed to the
// feet), then the tracking loop (PD on hinges, residual PD on pelvises) and its measurements.
// The method is described in physics.h.
#include "umf/sim/physics.h"

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "umf/motion/error.h"
#include "umf/retarget/hinges.h"

namespace umf {
namespace {

using Eigen::Vector3d;

constexpr int kRootDofs = 6;  // free joint: 3 translational (W) + 3 rotational (pelvis frame)
constexpr int kRootQpos = 7;  // position + quaternion (w, x, y, z)

// The reference of the whole scene, frame by frame: qpos (T, nq), qvel (T, nv), feedforward
// generalised forces (T, nv; zero on root dofs), and site positions (T, N, 22, 3).
struct Reference {
  int64_t T = 0;
  int N = 0, nq = 0, nv = 0;
  std::vector<double> qpos, qvel, ff, sites;
  std::vector<double> lift_m;  // (N) ground alignment
  const double* q(int64_t t) const { return qpos.data() + t * nq; }
  const double* v(int64_t t) const { return qvel.data() + t * nv; }
  const double* f(int64_t t) const { return ff.data() + t * nv; }
  const double* site(int64_t t, int person, int j) const {
    return sites.data() + ((t * N + person) * kNumJoints + j) * 3;
  }
};

struct SupportPoint {
  Vector3d p_W;
  int body = -1;
};

void check_inputs(const SimScene& scene, const std::vector<std::vector<double>>& qpos_ref,
                  double fps, const PhysicsOptions& o, const std::string& where) {
  const size_t N = scene.persons.size();
  if (qpos_ref.size() != N)
    fail(where,
         std::to_string(qpos_ref.size()) + " trajectories for " + std::to_string(N) + " persons");
  if (!(fps > 0.0) || !std::isfinite(fps)) fail(where, "frame rate must be positive");
  if (!(o.timestep_s > 0.0) || o.timestep_s > 0.05 || !std::isfinite(o.timestep_s))
    fail(where, "physics timestep must lie in (0, 0.05] s");
  if (!(o.fail_distance_m > 0.0)) fail(where, "failure distance must be positive");
  if (!(o.residual_window_s >= 0.0) || !(o.support_height_m >= 0.0) || !(o.residual_free_m >= 0.0))
    fail(where, "residual window, free radius and support height must not be negative");
  if (!(o.residual_kp_per_kg >= 0.0 && o.residual_kd_per_kg >= 0.0 &&
        o.residual_rot_kp_per_kg >= 0.0 && o.residual_rot_kd_per_kg >= 0.0))
    fail(where, "residual gains must not be negative");
  for (size_t i = 0; i < N; ++i) {
    const std::vector<double>& q = qpos_ref[i];
    if (q.size() % kHumanoidNq != 0 || q.size() != qpos_ref[0].size())
      fail(where, "person " + std::to_string(i) + ": qpos holds " + std::to_string(q.size()) +
                      " values, expected T * 70 with the same T for every person");
    for (double x : q)
      if (!std::isfinite(x)) fail(where, "person " + std::to_string(i) + ": non-finite qpos");
  }
  if (qpos_ref[0].size() / kHumanoidNq < 2) fail(where, "physics needs at least 2 frames");
}

// Whole-scene qpos per frame from the per-person trajectories.
std::vector<double> assemble_qpos(const SimScene& scene, const mjModel& m,
                                  const std::vector<std::vector<double>>& qpos_ref, int64_t T) {
  std::vector<double> q(T * m.nq);
  for (int64_t t = 0; t < T; ++t) {
    std::copy_n(m.qpos0, m.nq, q.data() + t * m.nq);  // scene joints (none today) at rest
    for (size_t i = 0; i < scene.persons.size(); ++i)
      std::copy_n(qpos_ref[i].data() + t * kHumanoidNq, kHumanoidNq,
                  q.data() + t * m.nq + scene.persons[i].qpos_adr);
  }
  return q;
}

// qvel[t] by central differences over t - 1 .. t + 1 (one-sided at the ends), qacc[t] by the
// difference of the forward and backward velocities.
void reference_derivatives(const mjModel& m, const Reference& ref, double fps,
                           std::vector<double>& qvel, std::vector<double>& qacc) {
  const int nv = m.nv;
  const int64_t T = ref.T;
  std::vector<double> fwd((T - 1) * nv);  // fwd[t] = (q[t+1] - q[t]) * fps
  for (int64_t t = 0; t + 1 < T; ++t)
    mj_differentiatePos(&m, fwd.data() + t * nv, 1.0 / fps, ref.q(t), ref.q(t + 1));
  qvel.assign(T * nv, 0.0);
  qacc.assign(T * nv, 0.0);
  for (int64_t t = 0; t < T; ++t) {
    const double* before = fwd.data() + std::max<int64_t>(t - 1, 0) * nv;
    const double* after = fwd.data() + std::min<int64_t>(t, T - 2) * nv;
    for (int k = 0; k < nv; ++k) {
      qvel[t * nv + k] = t == 0 ? after[k] : t == T - 1 ? before[k] : 0.5 * (before[k] + after[k]);
      qacc[t * nv + k] = (t == 0 || t == T - 1) ? 0.0 : (after[k] - before[k]) * fps;
    }
  }
}

// Corners of the person's sole boxes (SimPerson::sole_geoms) that lie below `height_m`.
void support_points(const mjModel& m, const mjData& d, const std::vector<int>& sole_geoms,
                    double height_m, std::vector<SupportPoint>& out) {
  out.clear();
  for (int g : sole_geoms)
    for (const Vector3d& p_W : box_corners_W(m, d, g))
      if (p_W.z() < height_m) out.push_back({p_W, m.geom_bodyid[g]});
}

// Point forces of least norm (3 per support point, W) whose wrench on the root dofs equals
// `w_root`; points whose force would pull (f_z < 0) are dropped and the rest solved again.
// Writes the hinge feedforward ff_hinges = qfrc_hinges - J_hinges^T f.
void hand_weight_to_feet(const mjModel& m, const mjData& d, const SimPerson& person,
                         const std::vector<SupportPoint>& points, const double* qfrc_inverse,
                         std::vector<double>& jac, double* ff) {
  const int nv = m.nv, a = person.dof_adr;
  for (int k = 0; k < kNumHinges; ++k) ff[a + kRootDofs + k] = qfrc_inverse[a + kRootDofs + k];
  const int n = static_cast<int>(points.size());
  if (n == 0) return;
  jac.resize(3 * static_cast<size_t>(nv) * n);
  for (int j = 0; j < n; ++j)
    mj_jac(&m, &d, jac.data() + 3 * nv * j, nullptr, points[j].p_W.data(), points[j].body);
  // A(r, 3 j + c) = J_j(c, a + r): the root wrench of point forces
  Eigen::Matrix<double, kRootDofs, Eigen::Dynamic> A(kRootDofs, 3 * n);
  for (int j = 0; j < n; ++j)
    for (int c = 0; c < 3; ++c)
      for (int r = 0; r < kRootDofs; ++r) A(r, 3 * j + c) = jac[(3 * j + c) * nv + a + r];
  const Eigen::Map<const Eigen::Matrix<double, kRootDofs, 1>> w(qfrc_inverse + a);
  std::vector<bool> active(n, true);
  Eigen::VectorXd f = Eigen::VectorXd::Zero(3 * n);
  for (int pass = 0; pass < 6; ++pass) {
    Eigen::MatrixXd Aa = A;
    for (int j = 0; j < n; ++j)
      if (!active[j]) Aa.middleCols(3 * j, 3).setZero();
    Eigen::Matrix<double, kRootDofs, kRootDofs> AAt = Aa * Aa.transpose();
    const double lambda = 1e-9 * AAt.trace() + 1e-12;
    AAt.diagonal().array() += lambda;
    f = Aa.transpose() * AAt.ldlt().solve(w);
    bool dropped = false;
    for (int j = 0; j < n; ++j)
      if (active[j] && f(3 * j + 2) < 0.0) active[j] = false, dropped = true;
    if (!dropped) break;
  }
  for (int j = 0; j < n; ++j) {
    if (!active[j]) continue;
    for (int c = 0; c < 3; ++c) {
      const double* row = jac.data() + (3 * j + c) * nv + a + kRootDofs;
      for (int k = 0; k < kNumHinges; ++k) ff[a + kRootDofs + k] -= row[k] * f(3 * j + c);
    }
  }
}

void copy_sites(const mjData& d, const SimScene& scene, double* out) {
  for (const SimPerson& p : scene.persons)
    for (int j = 0; j < kNumJoints; ++j, out += 3)
      std::copy_n(d.site_xpos + 3 * p.site_id[j], 3, out);
}

// Lowest corner of the person's sole boxes in d's pose (after kinematics).
double lowest_sole_z(const mjModel& m, const mjData& d, const SimPerson& person) {
  double z = std::numeric_limits<double>::infinity();
  for (int g : person.sole_geoms)
    for (const Vector3d& p_W : box_corners_W(m, d, g)) z = std::min(z, p_W.z());
  return z;
}

// The lift of each person's reference that puts its typical stance on the ground (physics.h).
std::vector<double> ground_lifts(const SimScene& scene, const mjModel& m, const Reference& ref,
                                 const PhysicsOptions& o) {
  MjDataPtr d(mj_makeData(&m));
  std::vector<std::vector<double>> stance(scene.persons.size());
  for (int64_t t = 0; t < ref.T; ++t) {
    std::copy_n(ref.q(t), m.nq, d->qpos);
    mj_kinematics(&m, d.get());
    for (size_t i = 0; i < scene.persons.size(); ++i) {
      const double z = lowest_sole_z(m, *d, scene.persons[i]);
      if (z < o.support_height_m) stance[i].push_back(z);
    }
  }
  std::vector<double> lift(scene.persons.size(), 0.0);
  for (size_t i = 0; i < lift.size(); ++i) {
    std::vector<double>& z = stance[i];
    if (z.empty()) continue;
    std::nth_element(z.begin(), z.begin() + z.size() / 2, z.end());
    lift[i] = std::max(0.0, -z[z.size() / 2]);
  }
  return lift;
}

// Reference velocities, feedforward and sites of every frame.
Reference prepare_reference(const SimScene& scene, const mjModel& m,
                            const std::vector<std::vector<double>>& qpos_ref, double fps,
                            const PhysicsOptions& o) {
  Reference ref;
  ref.T = static_cast<int64_t>(qpos_ref[0].size() / kHumanoidNq);
  ref.N = static_cast<int>(scene.persons.size());
  ref.nq = m.nq;
  ref.nv = m.nv;
  ref.qpos = assemble_qpos(scene, m, qpos_ref, ref.T);
  ref.lift_m.assign(ref.N, 0.0);
  if (o.align_to_ground) {
    ref.lift_m = ground_lifts(scene, m, ref, o);
    for (int64_t t = 0; t < ref.T; ++t)
      for (int i = 0; i < ref.N; ++i)
        ref.qpos[t * ref.nq + scene.persons[i].qpos_adr + 2] += ref.lift_m[i];
  }
  std::vector<double> qacc;
  reference_derivatives(m, ref, fps, ref.qvel, qacc);

  // inverse dynamics as if hanging: no contacts, no limits
  MjModelPtr m_free(mj_copyModel(nullptr, &m));
  m_free->opt.disableflags |= mjDSBL_CONSTRAINT;
  MjDataPtr d(mj_makeData(m_free.get()));
  const int N = static_cast<int>(scene.persons.size());
  ref.ff.assign(ref.T * m.nv, 0.0);
  ref.sites.assign(ref.T * N * kNumJoints * 3, 0.0);
  std::vector<SupportPoint> points;
  std::vector<double> jac;
  for (int64_t t = 0; t < ref.T; ++t) {
    std::copy_n(ref.q(t), m.nq, d->qpos);
    std::copy_n(ref.v(t), m.nv, d->qvel);
    std::copy_n(qacc.data() + t * m.nv, m.nv, d->qacc);
    mj_inverse(m_free.get(), d.get());
    copy_sites(*d, scene, ref.sites.data() + t * N * kNumJoints * 3);
    for (int i = 0; i < N; ++i) {
      support_points(m, *d, scene.persons[i].sole_geoms, o.support_height_m, points);
      hand_weight_to_feet(m, *d, scene.persons[i], points, d->qfrc_inverse, jac,
                          ref.ff.data() + t * m.nv);
    }
  }
  return ref;
}

struct PersonGains {
  double mass_kg = 0.0, kp = 0.0, kd = 0.0, kp_rot = 0.0, kd_rot = 0.0;
  double free_m = 0.0;  // residual_free_m
};

PersonGains person_gains(const SimPerson& person, const PhysicsOptions& o) {
  PersonGains g;
  g.mass_kg = person.mass_kg;
  g.kp = o.residual_kp_per_kg * g.mass_kg;
  g.kd = o.residual_kd_per_kg * g.mass_kg;
  g.kp_rot = o.residual_rot_kp_per_kg * g.mass_kg;
  g.kd_rot = o.residual_rot_kd_per_kg * g.mass_kg;
  g.free_m = o.residual_free_m;
  return g;
}

// The reference at frame f + alpha (alpha in [0, 1)): qpos, qvel and feedforward linearly
// interpolated, each root quaternion by normalised lerp along the shorter arc.
void interpolate_reference(const SimScene& scene, const Reference& ref, int64_t f, double alpha,
                           double* q, double* v, double* ff) {
  const int64_t g = std::min<int64_t>(f + 1, ref.T - 1);
  const double* qa = ref.q(f);
  const double* qb = ref.q(g);
  for (int k = 0; k < ref.nq; ++k) q[k] = qa[k] + alpha * (qb[k] - qa[k]);
  for (const SimPerson& p : scene.persons) {
    const double* a = qa + p.qpos_adr + 3;
    const double* b = qb + p.qpos_adr + 3;
    const double sign = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3] < 0.0 ? -1.0 : 1.0;
    double* out = q + p.qpos_adr + 3;
    for (int c = 0; c < 4; ++c) out[c] = a[c] + alpha * (sign * b[c] - a[c]);
    mju_normalize4(out);
  }
  const double* va = ref.v(f);
  const double* vb = ref.v(g);
  const double* fa = ref.f(f);
  const double* fb = ref.f(g);
  for (int k = 0; k < ref.nv; ++k) {
    v[k] = va[k] + alpha * (vb[k] - va[k]);
    ff[k] = fa[k] + alpha * (fb[k] - fa[k]);
  }
}

// The residual wrench on a pelvis: force in W (N), torque in the pelvis frame (N m). Writes the
// explicit part (stiffness and kd * v_ref) to applied_*, returns the whole wrench (with the
// implicit damping -kd * v, see set_root_damping) in F_W / tau_P.
void residual_wrench(const mjData& d, const SimPerson& p, const PersonGains& k, const double* q_ref,
                     const double* v_ref, double* applied_F_W, double* applied_tau_P, double* F_W,
                     double* tau_P) {
  const double* q = d.qpos + p.qpos_adr;
  const double* v = d.qvel + p.dof_adr;
  const double* qr = q_ref + p.qpos_adr;
  const double* vr = v_ref + p.dof_adr;
  double rot_err_P[3];
  mju_subQuat(rot_err_P, qr + 3, q + 3);  // q * quat(err) = q_ref: the error in the pelvis frame
  // the position error beyond the free radius (physics.h): drift within it costs nothing
  Vector3d e_W(qr[0] - q[0], qr[1] - q[1], qr[2] - q[2]);
  const double e = e_W.norm();
  e_W *= e > k.free_m ? 1.0 - k.free_m / e : 0.0;
  for (int c = 0; c < 3; ++c) {
    applied_F_W[c] = k.kp * e_W[c] + k.kd * vr[c];
    applied_tau_P[c] = k.kp_rot * rot_err_P[c] + k.kd_rot * vr[3 + c];
    F_W[c] = applied_F_W[c] - k.kd * v[c];
    tau_P[c] = applied_tau_P[c] - k.kd_rot * v[3 + c];
  }
}

// The residual's damping acts through the root dofs' joint damping, which MuJoCo's Euler
// integrator applies implicitly: explicit damping of the whole body's weight on the pelvis alone
// (its light inertia is all a root dof feels at high frequency, the hinges being springs) is
// unstable at dt = 1/450 s. residual_wrench then adds only kd * v_ref explicitly.
void set_root_damping(mjModel& m, const SimScene& scene, const std::vector<PersonGains>& gains) {
  for (size_t i = 0; i < scene.persons.size(); ++i)
    for (int c = 0; c < 3; ++c) {
      m.dof_damping[scene.persons[i].dof_adr + c] = gains[i].kd;
      m.dof_damping[scene.persons[i].dof_adr + 3 + c] = gains[i].kd_rot;
    }
}

// Mean distance of each person's 22 sites to the reference's (mjData after mj_kinematics).
double tracking_error_m(const mjData& d, const SimPerson& p, const Reference& ref, int64_t t,
                        int person) {
  double sum = 0.0;
  for (int j = 0; j < kNumJoints; ++j) {
    const double* a = d.site_xpos + 3 * p.site_id[j];
    const double* b = ref.site(t, person, j);
    sum += std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                     (a[2] - b[2]) * (a[2] - b[2]));
  }
  return sum / kNumJoints;
}

// Summed normal forces of the contacts between persons a != b (N x N, symmetric).
void interperson_forces(const mjModel& m, const mjData& d, const SimScene& scene,
                        std::vector<double>& pair_n) {
  const int N = static_cast<int>(scene.persons.size());
  std::fill(pair_n.begin(), pair_n.end(), 0.0);
  for (int c = 0; c < d.ncon; ++c) {
    const int a = sim_person_of_geom(scene, d.contact[c].geom1);
    const int b = sim_person_of_geom(scene, d.contact[c].geom2);
    if (a < 0 || b < 0 || a == b) continue;
    double force[6];
    mj_contactForce(&m, &d, c, force);
    pair_n[a * N + b] += force[0];
    pair_n[b * N + a] += force[0];
  }
}

// Per-frame bookkeeping of one person.
struct PersonTally {
  std::vector<Vector3d> frame_F_W;  // (T) mean residual force over the frame's steps, N
  std::vector<double> frame_tau;    // (T) mean |residual torque| over the frame's steps, N m
  double mpjpe_sum = 0.0;
  int64_t mpjpe_frames = 0;
};

void record_frame(const mjModel& m, mjData& d, const SimScene& scene, const Reference& ref,
                  int64_t t, double fps, const PhysicsOptions& o, PhysicsResult& res,
                  std::vector<PersonTally>& tally) {
  mj_kinematics(&m, &d);
  for (size_t i = 0; i < scene.persons.size(); ++i) {
    const SimPerson& p = scene.persons[i];
    std::copy_n(d.qpos + p.qpos_adr, kHumanoidNq, res.qpos[i].data() + t * kHumanoidNq);
    std::copy_n(d.qvel + p.dof_adr, kHumanoidNv, res.qvel[i].data() + t * kHumanoidNv);
    PersonPhysicsScore& s = res.persons[i];
    const double err = tracking_error_m(d, p, ref, t, static_cast<int>(i));
    s.tracking_error_m[t] = err;
    if (s.success && err > o.fail_distance_m) {
      s.success = false;
      s.survival_s = t / fps;
    }
    if (s.success) {
      tally[i].mpjpe_sum += err;
      ++tally[i].mpjpe_frames;
      s.mpjpe_max_mm = std::max(s.mpjpe_max_mm, 1e3 * err);
    }
  }
}

// The residual's figures from the per-frame mean forces, averaged over a centred window of W
// frames (physics.h: help is what persists, not the PD's zero-mean corrections of noise).
void residual_scores(const PersonTally& tally, int64_t T, int W, double weight_n,
                     PersonPhysicsScore& s) {
  const int64_t steps_frames = T - 1;  // frame T - 1 starts no step
  double force = 0.0, up = 0.0, down = 0.0, horizontal = 0.0, torque = 0.0;
  for (int64_t t = 0; t < steps_frames; ++t) {
    const int64_t a = std::max<int64_t>(0, t - W / 2);
    const int64_t b = std::min<int64_t>(steps_frames - 1, t + W / 2);
    Vector3d F_W = Vector3d::Zero();
    for (int64_t k = a; k <= b; ++k) F_W += tally.frame_F_W[k];
    F_W /= static_cast<double>(b - a + 1);
    s.residual_force_n[t] = F_W.norm();
    force += F_W.norm();
    up += std::max(0.0, F_W.z());
    down += std::max(0.0, -F_W.z());
    horizontal += std::hypot(F_W.x(), F_W.y());
    torque += tally.frame_tau[t];
    s.residual_force_peak_ratio = std::max(s.residual_force_peak_ratio, F_W.norm() / weight_n);
    s.residual_torque_peak_nm = std::max(s.residual_torque_peak_nm, tally.frame_tau[t]);
  }
  s.residual_force_n[T - 1] = s.residual_force_n[T - 2];
  const double frames = static_cast<double>(steps_frames);
  s.residual_force_ratio = force / frames / weight_n;
  s.residual_up_ratio = up / frames / weight_n;
  s.residual_down_ratio = down / frames / weight_n;
  s.residual_horizontal_ratio = horizontal / frames / weight_n;
  s.residual_torque_mean_nm = torque / frames;
}

void finish_scores(const mjModel& m, int64_t T, double fps, const PhysicsOptions& o,
                   const std::vector<PersonTally>& tally, PhysicsResult& res) {
  const double g = -m.opt.gravity[2];
  const int W = std::max(1, static_cast<int>(std::lround(o.residual_window_s * fps)) | 1);
  for (size_t i = 0; i < res.persons.size(); ++i) {
    PersonPhysicsScore& s = res.persons[i];
    residual_scores(tally[i], T, W, s.mass_kg * g, s);
    if (s.success) s.survival_s = (T - 1) / fps;
    s.mpjpe_mm = tally[i].mpjpe_frames ? 1e3 * tally[i].mpjpe_sum / tally[i].mpjpe_frames : 0.0;
  }
  for (int64_t t = 0; t < T; ++t)
    res.interperson_force_peak_n =
        std::max(res.interperson_force_peak_n, res.interperson_force_n[t]);
}

PhysicsResult empty_result(const SimScene& scene, const mjModel& m, int64_t T, double fps, int n,
                           const PhysicsOptions& o) {
  PhysicsResult res;
  res.num_frames = T;
  res.fps = fps;
  res.timestep_s = m.opt.timestep;
  res.steps_per_frame = n;
  res.assisted = o.assisted;
  const size_t N = scene.persons.size();
  res.persons.resize(N);
  res.qpos.assign(N, std::vector<double>(T * kHumanoidNq));
  res.qvel.assign(N, std::vector<double>(T * kHumanoidNv));
  res.interperson_force_n.assign(T, 0.0);
  for (PersonPhysicsScore& s : res.persons) {
    s.residual_force_n.assign(T, 0.0);
    s.tracking_error_m.assign(T, 0.0);
  }
  return res;
}

}  // namespace

PhysicsResult simulate_tracking(const SimScene& scene,
                                const std::vector<std::vector<double>>& qpos_ref, double fps,
                                const PhysicsOptions& options, const std::string& where) {
  check_inputs(scene, qpos_ref, fps, options, where);
  MjModelPtr m(mj_copyModel(nullptr, scene.model.get()));
  const int n = std::max(1, static_cast<int>(std::lround(1.0 / (fps * options.timestep_s))));
  m->opt.timestep = 1.0 / (fps * n);
  m->opt.integrator = mjINT_EULER;
  const Reference ref = prepare_reference(scene, *m, qpos_ref, fps, options);
  const int64_t T = ref.T;
  const int N = ref.N;

  std::vector<PersonGains> gains;
  for (int i = 0; i < N; ++i) gains.push_back(person_gains(scene.persons[i], options));
  if (options.assisted) set_root_damping(*m, scene, gains);
  PhysicsResult res = empty_result(scene, *m, T, fps, n, options);
  for (int i = 0; i < N; ++i) {
    res.persons[i].mass_kg = gains[i].mass_kg;
    res.persons[i].ground_lift_m = ref.lift_m[i];
  }

  MjDataPtr d(mj_makeData(m.get()));
  std::copy_n(ref.q(0), m->nq, d->qpos);
  std::copy_n(ref.v(0), m->nv, d->qvel);
  std::vector<double> q(m->nq), v(m->nv), ff(m->nv), pair_n(N * N);
  std::vector<PersonTally> tally(N);
  for (PersonTally& k : tally) {
    k.frame_F_W.assign(T, Vector3d::Zero());
    k.frame_tau.assign(T, 0.0);
  }
  const int bad_before = d->warning[mjWARN_BADQACC].number;
  const auto start = std::chrono::steady_clock::now();
  for (int64_t t = 0; t < T; ++t) {
    record_frame(*m, *d, scene, ref, t, fps, options, res, tally);
    if (t == T - 1) break;
    double frame_pair_max = 0.0;
    for (int s = 0; s < n; ++s) {
      interpolate_reference(scene, ref, t, static_cast<double>(s) / n, q.data(), v.data(),
                            ff.data());
      for (int i = 0; i < N; ++i) {
        const SimPerson& p = scene.persons[i];
        for (int k = 0; k < kNumHinges; ++k) {
          d->ctrl[p.actuator_id[k]] = q[p.qpos_adr + kRootQpos + k];
          d->qfrc_applied[p.dof_adr + kRootDofs + k] = ff[p.dof_adr + kRootDofs + k];
        }
        double* root = d->qfrc_applied + p.dof_adr;
        std::fill_n(root, kRootDofs, 0.0);
        if (!options.assisted) continue;
        double w[kRootDofs];
        residual_wrench(*d, p, gains[i], q.data(), v.data(), root, root + 3, w, w + 3);
        tally[i].frame_F_W[t] += Vector3d(w[0], w[1], w[2]) / n;
        tally[i].frame_tau[t] += std::sqrt(w[3] * w[3] + w[4] * w[4] + w[5] * w[5]) / n;
      }
      mj_step(m.get(), d.get());
      if (d->warning[mjWARN_BADQACC].number != bad_before)
        fail(where, "the physics simulation became unstable at t = " +
                        std::to_string((t + static_cast<double>(s) / n) / fps) + " s");
      if (N > 1) {
        interperson_forces(*m, *d, scene, pair_n);
        for (int a = 0; a < N; ++a) {
          double from_others = 0.0;
          for (int b = 0; b < N; ++b) {
            from_others += pair_n[a * N + b];
            frame_pair_max = std::max(frame_pair_max, pair_n[a * N + b]);
          }
          res.persons[a].contact_force_peak_n =
              std::max(res.persons[a].contact_force_peak_n, from_others);
        }
      }
    }
    res.interperson_force_n[t] = frame_pair_max;
  }
  res.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  finish_scores(*m, T, fps, options, tally, res);
  return res;
}

}  // namespace umf
