// Inverse kinematics onto the umf humanoid (ik.h): analytic guess, then damped least squares on
// the 22 sites with MuJoCo's site Jacobians.
#include "umf/retarget/ik.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <numbers>

#include "umf/motion/error.h"
#include "umf/motion/kinematics.h"
#include "umf/retarget/hinges.h"
#include "umf/retarget/mujoco_load.h"

namespace umf {
namespace {

using Eigen::Quaterniond;
using Eigen::Vector3d;
using Positions = std::array<Vector3d, kNumJoints>;

constexpr int kNq = kHumanoidNq, kNv = kHumanoidNv;
using VecQ = Eigen::Matrix<double, kNq, 1>;
using VecV = Eigen::Matrix<double, kNv, 1>;
using MatV = Eigen::Matrix<double, kNv, kNv>;

double wrap_angle(double a) { return std::remainder(a, 2.0 * std::numbers::pi); }

int joint_index(std::string_view name) {
  for (int j = 0; j < kNumJoints; ++j)
    if (kJointNames[j] == name) return j;
  return -1;
}

// The limbs whose upper joint's twist is set from the limb plane.
struct Limb {
  int upper, mid, end;  // hip, knee, ankle / shoulder, elbow, wrist
  double flex_sign;     // +1: flexion is +y of the mid joint (knees), -1 (elbows)
};

std::array<Limb, 4> limbs() {
  auto j = joint_index;
  return {{{j("left_hip"), j("left_knee"), j("left_ankle"), 1.0},
           {j("right_hip"), j("right_knee"), j("right_ankle"), 1.0},
           {j("left_shoulder"), j("left_elbow"), j("left_wrist"), -1.0},
           {j("right_shoulder"), j("right_elbow"), j("right_wrist"), -1.0}}};
}

// The solver's per-person state: model, data, site ids, weights.
struct Solver {
  MjModelPtr model;
  MjDataPtr data;
  const Skeleton* skeleton = nullptr;
  RetargetOptions options;
  std::array<int, kNumJoints> site;                    // site id of umf joint j
  std::array<std::vector<int>, kNumJoints> site_dofs;  // dofs that move site j (ascending)
  VecV prefer_zero = VecV::Zero();                     // per dof weight of q^2 (hinges only)
  std::array<Limb, 4> limb = limbs();
  std::array<double, 4> tau_prev{};  // previous frame's twist of each limb's upper joint
  std::vector<double> jac = std::vector<double>(3 * kNv);

  // Hinge h is qpos 7 + h, dof 6 + h; its limits.
  double lo(int h) const { return model->jnt_range[2 * (h + 1)]; }
  double hi(int h) const { return model->jnt_range[2 * (h + 1) + 1]; }
};

void solver_init(Solver& s) {
  const mjModel& m = *s.model;
  for (int j = 0; j < kNumJoints; ++j) {
    s.site[j] = mj_id(m, mjOBJ_SITE, s.options.prefix + std::string(kJointNames[j]));
    const int body = m.site_bodyid[s.site[j]];
    std::vector<int> dofs;
    for (int dof = m.body_dofadr[body] + m.body_dofnum[body] - 1; dof >= 0;
         dof = m.dof_parentid[dof])
      dofs.push_back(dof);
    std::reverse(dofs.begin(), dofs.end());
    s.site_dofs[j] = std::move(dofs);
  }
  // hinges that positions cannot decide (twists of bones whose child lies on the axis, leaves)
  // or that knees and elbows barely use: pulled toward 0
  const auto& hinges = humanoid_hinges();
  for (int h = 0; h < kNumHinges; ++h) {
    const std::string_view name = kJointNames[hinges[h].joint];
    const int axis = hinges[h].axis;
    const bool knee = name.ends_with("knee"), elbow = name.ends_with("elbow");
    const bool leaf = name.ends_with("wrist") || name == "head" || name.ends_with("foot");
    const bool z_twist =
        (name.starts_with("spine") && name != "spine3") || name.ends_with("collar");
    const bool x_twist = name.ends_with("ankle") || name == "neck";
    if (((knee || elbow) && axis != 1) || leaf || (z_twist && axis == 2) || (x_twist && axis == 0))
      s.prefer_zero[kFreeJointQvel + h] = s.options.prefer_zero;
  }
}

// Analytic guess: ik_solve_frame with the hip / shoulder twists set from the limb planes.
VecQ analytic_guess(Solver& s, const Positions& p, bool have_prev) {
  const Skeleton& sk = *s.skeleton;
  Pose pose = ik_solve_frame(sk, p);
  std::array<Quaterniond, kNumJoints> G;
  for (int j = 0; j < kNumJoints; ++j)
    G[j] = kParents[j] < 0 ? pose.q_local[j] : G[kParents[j]] * pose.q_local[j];
  for (int l = 0; l < 4; ++l) {
    const Limb& lb = s.limb[l];
    const Vector3d d = (p[lb.mid] - p[lb.upper]).normalized();
    const Vector3d e = (p[lb.end] - p[lb.mid]).normalized();
    const Vector3d n = d.cross(e);
    const double bend = n.norm();
    double tau = 0.0;
    if (bend > 1e-6) {
      // twist about d that turns the mid joint's y axis (in the upper frame) onto the plane normal
      Vector3d y = G[lb.upper] * Vector3d::UnitY();
      y -= y.dot(d) * d;
      const Vector3d y_des = lb.flex_sign * n / bend;
      double tau_plane = std::atan2(y.cross(y_des).dot(d), y.dot(y_des));
      if (have_prev && std::abs(wrap_angle(tau_plane - s.tau_prev[l])) > 2.0)
        tau_plane = wrap_angle(tau_plane + std::numbers::pi);  // hyperextended: the other side
      const double w = std::clamp((bend - 0.1) / 0.15, 0.0, 1.0);
      const double tau0 = have_prev ? s.tau_prev[l] : 0.0;
      tau = tau0 + w * wrap_angle(tau_plane - tau0);
    } else if (have_prev) {
      tau = s.tau_prev[l];
    }
    s.tau_prev[l] = tau;
    // new upper global, then the mid joint's swing from it, keeping the end joint's global
    const Quaterniond G_upper = Quaterniond(Eigen::AngleAxisd(tau, d)) * G[lb.upper];
    const int parent = kParents[lb.upper];
    pose.q_local[lb.upper] = (G[parent].inverse() * G_upper).normalized();
    const Vector3d off = sk.offsets[lb.end];
    const Quaterniond q_mid = rotation_between(off, G_upper.inverse() * (p[lb.end] - p[lb.mid]));
    const Quaterniond G_mid = G_upper * q_mid;
    pose.q_local[lb.mid] = q_mid.normalized();
    pose.q_local[lb.end] = (G_mid.inverse() * G[lb.mid] * pose.q_local[lb.end]).normalized();
  }
  VecQ q;
  q.head<3>() = p[0];
  const Quaterniond r = pose.q_local[0].normalized();
  q.segment<4>(3) << r.w(), r.x(), r.y(), r.z();
  const auto& hinges = humanoid_hinges();
  for (int h = 0; h < kNumHinges; h += 3) {
    const int j = hinges[h].joint;
    const Vector3d a = hinge_angles(j, pose.q_local[j]);
    for (int k = 0; k < 3; ++k) q[kFreeJointQpos + h + k] = a[hinges[h + k].axis];
  }
  return q;
}

// Site positions and errors for q (runs mj_kinematics); returns the max error.
double site_errors(Solver& s, const VecQ& q, const Positions& p, double* err) {
  mjData& d = *s.data;
  std::copy(q.data(), q.data() + kNq, d.qpos);
  mj_kinematics(s.model.get(), &d);
  double worst = 0.0;
  for (int j = 0; j < kNumJoints; ++j) {
    err[j] = (Eigen::Map<const Vector3d>(d.site_xpos + 3 * s.site[j]) - p[j]).norm();
    worst = std::max(worst, err[j]);
  }
  return worst;
}

void clamp_hinges(const Solver& s, VecQ& q) {
  for (int h = 0; h < kNumHinges; ++h)
    q[kFreeJointQpos + h] = std::clamp(q[kFreeJointQpos + h], s.lo(h), s.hi(h));
}

// Damped least squares from q (in place): `iterations` Gauss-Newton steps.
void dls_solve(Solver& s, VecQ& q, const Positions& p, const VecQ* q_prev, int iterations) {
  const mjModel* m = s.model.get();
  mjData& d = *s.data;
  const RetargetOptions& o = s.options;
  MatV H;
  VecV g;
  Eigen::LDLT<MatV> ldlt(kNv);
  for (int it = 0; it < iterations; ++it) {
    std::copy(q.data(), q.data() + kNq, d.qpos);
    mj_kinematics(m, &d);
    mj_comPos(m, &d);
    H.setZero();
    g.setZero();
    for (int j = 0; j < kNumJoints; ++j) {
      mj_jacSite(m, &d, s.jac.data(), nullptr, s.site[j]);
      const Vector3d r = p[j] - Eigen::Map<const Vector3d>(d.site_xpos + 3 * s.site[j]);
      const std::vector<int>& dofs = s.site_dofs[j];
      const double* J = s.jac.data();  // 3 x nv, row-major
      for (size_t a = 0; a < dofs.size(); ++a) {
        const int ia = dofs[a];
        const double ja0 = J[ia], ja1 = J[kNv + ia], ja2 = J[2 * kNv + ia];
        g[ia] += ja0 * r[0] + ja1 * r[1] + ja2 * r[2];
        for (size_t b = a; b < dofs.size(); ++b) {
          const int ib = dofs[b];
          H(ib, ia) += ja0 * J[ib] + ja1 * J[kNv + ib] + ja2 * J[2 * kNv + ib];
        }
      }
    }
    // regularisers: damping on every dof, smoothness toward the previous frame, zero preference
    for (int v = 0; v < kNv; ++v) H(v, v) += o.damping;
    for (int h = 0; h < kNumHinges; ++h) {
      const int v = kFreeJointQvel + h, qi = kFreeJointQpos + h;
      const double wz = s.prefer_zero[v], ws = q_prev ? o.smooth : 0.0;
      H(v, v) += wz + ws;
      g[v] -= wz * q[qi] + (q_prev ? ws * (q[qi] - (*q_prev)[qi]) : 0.0);
    }
    ldlt.compute(H);  // only the lower triangle is read
    const VecV dv = ldlt.solve(g);
    mj_integratePos(m, q.data(), dv.data(), 1.0);
    clamp_hinges(s, q);
  }
}

}  // namespace

std::vector<Eigen::Vector3d> retarget_fk(const mjModel& model, const double* qpos) {
  MjDataPtr data(mj_makeData(&model));
  std::copy(qpos, qpos + model.nq, data->qpos);
  mj_kinematics(&model, data.get());
  std::vector<Vector3d> p(kNumJoints);
  const auto& order = humanoid_body_order();
  for (int i = 0; i < kNumJoints; ++i)
    p[order[i]] = Eigen::Map<const Vector3d>(data->site_xpos + 3 * i);
  return p;
}

HumanoidRecipe retarget_recipe(const Motion& motion) {
  HumanoidRecipe recipe;
  recipe.skeleton = skeleton_fit(motion);
  const FootShape feet = estimate_foot_shape(motion);
  if (feet.planted_frames > 0) {
    recipe.foot_pitch_rad = feet.foot_pitch_rad;
    recipe.toe_height_m = feet.toe_height_m;
  }
  return recipe;
}

Humanoid humanoid_from_recipe(const HumanoidRecipe& recipe, const std::string& prefix,
                              const std::filesystem::path& template_dir, const std::string& where) {
  HumanoidOptions ho;
  ho.prefix = prefix;
  ho.model_name = "umf_humanoid_" + (prefix.empty() ? std::string("0") : prefix);
  ho.foot_pitch_rad = recipe.foot_pitch_rad;
  ho.toe_height_m = recipe.toe_height_m;
  try {
    return humanoid_build(recipe.skeleton, ho, template_dir);
  } catch (const Error& e) {
    fail(where, e.what());
  }
}

Humanoid retarget_humanoid(const Motion& motion, const std::string& prefix,
                           const std::filesystem::path& template_dir, const std::string& where) {
  return humanoid_from_recipe(retarget_recipe(motion), prefix, template_dir, where);
}

nlohmann::json recipe_json(const HumanoidRecipe& recipe) {
  nlohmann::json offsets = nlohmann::json::array();
  for (const Eigen::Vector3d& o : recipe.skeleton.offsets) offsets.push_back({o.x(), o.y(), o.z()});
  nlohmann::json j = {{"offsets", std::move(offsets)}};
  j["foot_pitch_rad"] = recipe.foot_pitch_rad ? nlohmann::json(*recipe.foot_pitch_rad) : nullptr;
  j["toe_height_m"] = recipe.toe_height_m ? nlohmann::json(*recipe.toe_height_m) : nullptr;
  return j;
}

HumanoidRecipe recipe_from_json(const nlohmann::json& j, const std::string& where) {
  HumanoidRecipe recipe;
  const auto offsets = j.is_object() ? j.find("offsets") : j.end();
  if (!j.is_object() || offsets == j.end() || !offsets->is_array() ||
      offsets->size() != static_cast<size_t>(kNumJoints))
    fail(where, "humanoid recipe needs \"offsets\": 22 [x, y, z] triples");
  for (int k = 0; k < kNumJoints; ++k) {
    const nlohmann::json& o = (*offsets)[k];
    if (!o.is_array() || o.size() != 3 || !o[0].is_number() || !o[1].is_number() ||
        !o[2].is_number())
      fail(where, "humanoid recipe offset " + std::to_string(k) + " is not [x, y, z]");
    recipe.skeleton.offsets[k] = {o[0].get<double>(), o[1].get<double>(), o[2].get<double>()};
  }
  for (const char* key : {"foot_pitch_rad", "toe_height_m"}) {
    const auto v = j.find(key);
    if (v == j.end() || v->is_null()) continue;
    if (!v->is_number()) fail(where, std::string("humanoid recipe ") + key + " is not a number");
    (std::string_view(key) == "foot_pitch_rad" ? recipe.foot_pitch_rad : recipe.toe_height_m) =
        v->get<double>();
  }
  return recipe;
}

RetargetResult retarget_motion(const Motion& motion, const RetargetOptions& options,
                               const std::filesystem::path& template_dir,
                               const std::string& where) {
  motion_validate(motion, where);
  const int64_t T = motion.num_frames();
  RetargetResult res;
  res.recipe = retarget_recipe(motion);
  res.humanoid = humanoid_from_recipe(res.recipe, options.prefix, template_dir, where);
  res.num_frames = T;
  res.fps = motion.fps;
  res.qpos_names = humanoid_qpos_names(options.prefix);
  res.qvel_names = humanoid_qvel_names(options.prefix);

  Solver s;
  s.options = options;
  s.skeleton = &res.humanoid.skeleton;
  s.model = mj_load_xml_text(res.humanoid.mjcf, where);
  s.data.reset(mj_makeData(s.model.get()));
  solver_init(s);

  res.qpos.resize(T * kNq);
  res.qvel.assign(T * kNv, 0.0);
  res.error_m.resize(T * kNumJoints);
  // per hinge: frames spent at a limit with a large error, the first such frame, the worst error
  std::vector<int64_t> limit_frames(kNumHinges, 0), limit_first(kNumHinges, -1);
  std::vector<double> limit_worst(kNumHinges, 0.0);
  VecQ q_prev, q;
  std::array<double, kNumJoints> err, err_alt;
  double sum = 0.0;
  for (int64_t t = 0; t < T; ++t) {
    Positions p;
    for (int j = 0; j < kNumJoints; ++j) p[j] = motion.joint_d(t, j);
    const VecQ guess = analytic_guess(s, p, t > 0);
    double worst;
    if (t == 0) {
      q = guess;
      clamp_hinges(s, q);
      dls_solve(s, q, p, nullptr, options.first_iterations);
      worst = site_errors(s, q, p, err.data());
    } else {
      q = q_prev;
      q.head<7>() = guess.head<7>();  // root from the pelvis and its children
      if (q.segment<4>(3).dot(q_prev.segment<4>(3)) < 0.0) q.segment<4>(3) *= -1.0;  // same sign
      dls_solve(s, q, p, &q_prev, options.iterations);
      worst = site_errors(s, q, p, err.data());
      if (worst > options.fallback_error_m) {
        // solve again from the analytic guess, hinges unwrapped next to the previous frame
        VecQ q2 = guess;
        if (q2.segment<4>(3).dot(q_prev.segment<4>(3)) < 0.0) q2.segment<4>(3) *= -1.0;
        for (int h = 0; h < kNumHinges; ++h) {
          const int i = kFreeJointQpos + h;
          q2[i] = q_prev[i] + wrap_angle(q2[i] - q_prev[i]);
        }
        clamp_hinges(s, q2);
        dls_solve(s, q2, p, &q_prev, options.first_iterations);
        const double worst2 = site_errors(s, q2, p, err_alt.data());
        if (worst2 < worst) {
          q = q2;
          worst = worst2;
          err = err_alt;
        }
      }
    }
    if (worst > options.warn_error_m) {
      for (int h = 0; h < kNumHinges; ++h) {
        const double a = q[kFreeJointQpos + h];
        if (a <= s.lo(h) + 1e-9 || a >= s.hi(h) - 1e-9) {
          if (limit_first[h] < 0) limit_first[h] = t;
          ++limit_frames[h];
          limit_worst[h] = std::max(limit_worst[h], worst);
        }
      }
    }
    std::copy(q.data(), q.data() + kNq, res.qpos.data() + t * kNq);
    for (int j = 0; j < kNumJoints; ++j) {
      res.error_m[t * kNumJoints + j] = err[j];
      sum += err[j];
      res.max_error_m = std::max(res.max_error_m, err[j]);
    }
    q_prev = q;
  }
  res.mean_error_m = sum / static_cast<double>(T * kNumJoints);
  const auto& hinges = humanoid_hinges();
  for (int h = 0; h < kNumHinges; ++h)
    if (limit_frames[h] > 0)
      res.warnings.push_back(where + ": frame " + std::to_string(limit_first[h]) + ": " +
                             hinge_name(hinges[h]) + " at its limit with error " +
                             std::to_string(static_cast<int>(std::lround(1e3 * limit_worst[h]))) +
                             " mm (" + std::to_string(limit_frames[h]) + " frame(s))");

  // velocities: forward differences over one frame step, the last frame repeats the one before
  for (int64_t t = 0; t + 1 < T; ++t) {
    double* v = res.qvel.data() + t * kNv;
    mj_differentiatePos(s.model.get(), v, 1.0 / motion.fps, res.qpos.data() + t * kNq,
                        res.qpos.data() + (t + 1) * kNq);
  }
  if (T >= 2)
    std::copy(res.qvel.data() + (T - 2) * kNv, res.qvel.data() + (T - 1) * kNv,
              res.qvel.data() + (T - 1) * kNv);
  return res;
}

std::vector<RetargetResult> retarget_scene(const Scene& scene, const RetargetOptions& options,
                                           const std::filesystem::path& template_dir,
                                           const std::string& where) {
  scene_validate(scene, where);
  std::vector<RetargetResult> out;
  for (int i = 0; i < scene.num_people(); ++i) {
    RetargetOptions o = options;
    o.prefix = std::string("p").append(std::to_string(i)).append("_");
    out.push_back(
        retarget_motion(scene.people[i], o, template_dir, where + " person " + std::to_string(i)));
  }
  return out;
}

}  // namespace umf
