// PD tracking of streamed frames on the people's own humanoids (pd_tracker.h has the method).
#include "pd_tracker.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

#include "umf/bridge/client.h"
#include "umf/motion/error.h"
#include "umf/retarget/hinges.h"
#include "umf/retarget/ik.h"

namespace umf::example {
namespace {

using Eigen::Vector3d;

constexpr int kRootQpos = 7;  // free joint: position (W) + quaternion (w, x, y, z)
constexpr int kRootDofs = 6;  // 3 translational (W) + 3 rotational (pelvis frame)

// What a tracker needs from a header; anything else is a scene it cannot drive.
void check_header(const bridge::SceneHeader& h, const std::string& where) {
  if (h.nq == 0 || h.nv == 0)
    fail(where, "not retargeted: its header has no qpos (run `umf retarget` on the file)");
  if (h.nq != kHumanoidNq || h.nv != kHumanoidNv)
    fail(where, "expected nq " + std::to_string(kHumanoidNq) + " and nv " +
                    std::to_string(kHumanoidNv) + " (umf's humanoid), got " + std::to_string(h.nq) +
                    " and " + std::to_string(h.nv));
  if (!h.humanoid_recipes.is_array() ||
      h.humanoid_recipes.size() != static_cast<size_t>(h.num_people))
    fail(where, "no humanoid_recipes for its " + std::to_string(h.num_people) +
                    " person(s) in the header (retarget it again with `umf retarget`)");
  if (!h.qpos_names.empty() && h.qpos_names != humanoid_qpos_names())
    fail(where, "qpos_names are not umf's humanoid order (retarget/hinges.h)");
  if (!h.qvel_names.empty() && h.qvel_names != humanoid_qvel_names())
    fail(where, "qvel_names are not umf's humanoid order (retarget/hinges.h)");
  if (!(h.fps > 0.0) || !std::isfinite(h.fps)) fail(where, "frame rate must be positive");
}

// Person i's humanoid, built exactly as the qpos were solved on (its recipe, prefix "p<i>_").
std::vector<Humanoid> humanoids_of(const bridge::SceneHeader& h,
                                   const std::filesystem::path& template_dir,
                                   const std::string& where) {
  std::vector<Humanoid> humanoids;
  for (int i = 0; i < h.num_people; ++i) {
    const std::string who = where + ": humanoid_recipes[" + std::to_string(i) + "]";
    const HumanoidRecipe recipe = recipe_from_json(h.humanoid_recipes[i], who);
    std::string prefix = "p";  // (built in steps: GCC 12 warns falsely on "p" + s + "_")
    prefix += std::to_string(i);
    prefix += '_';
    humanoids.push_back(humanoid_from_recipe(recipe, prefix, template_dir, who));
  }
  return humanoids;
}

void check_frame(const bridge::DecodedFrame& f, int N, const std::string& where) {
  const bridge::FrameHeader& h = f.header;
  const std::string at = where + ": frame " + std::to_string(h.frame_index);
  if (!h.has_qpos()) fail(at, "carries no qpos (the scene is not retargeted)");
  if (h.num_people != static_cast<uint32_t>(N) || h.nq != kHumanoidNq || h.nv != kHumanoidNv)
    fail(at, std::to_string(h.num_people) + " people, nq " + std::to_string(h.nq) + ", nv " +
                 std::to_string(h.nv) + "; the tracker has " + std::to_string(N) +
                 " people, nq 70, nv 69");
  if (f.qpos.size() != static_cast<size_t>(N) * kHumanoidNq ||
      f.qvel.size() != static_cast<size_t>(N) * kHumanoidNv ||
      f.joints.size() != static_cast<size_t>(N) * kNumJoints * 3)
    fail(at, "payload sizes do not match its header");
}

}  // namespace

PdTracker::PdTracker(const bridge::SceneHeader& header, const PdTrackerOptions& options)
    : where_("scene '" + header.scene + "'"), options_(options) {
  check_header(header, where_);
  if (!(options.timestep_s > 0.0) || options.timestep_s > 0.05)
    fail(where_, "physics timestep must lie in (0, 0.05] s");
  scene_ = build_sim_scene(humanoids_of(header, options.template_dir, where_), options.scene_file);
  model_ = scene_.model.get();
  fps_ = header.fps;
  // a whole number of steps per frame, so that every frame starts on a step
  steps_per_frame_ = std::max(1, static_cast<int>(std::lround(1.0 / (fps_ * options.timestep_s))));
  model_->opt.timestep = 1.0 / (fps_ * steps_per_frame_);
  model_->opt.integrator = mjINT_EULER;  // implicit joint damping (see pd_tracker.h)
  scale_hinge_gains();
  set_root_damping();
  data_.reset(mj_makeData(model_));
  q_frame_.assign(model_->nq, 0.0);
  v_frame_.assign(model_->nv, 0.0);
  q_ref_.assign(model_->nq, 0.0);
}

// Hinge kp (position actuators), torque limits and kd (joint damping) times mass / 72 kg.
void PdTracker::scale_hinge_gains() {
  for (const SimPerson& p : scene_.persons) {
    const double s = p.mass_kg / options_.reference_mass_kg;
    for (int k = 0; k < kNumHinges; ++k) {
      const int a = p.actuator_id[k];
      model_->actuator_gainprm[a * mjNGAIN + 0] *= s;  // force = kp ctrl - kp q
      model_->actuator_biasprm[a * mjNBIAS + 1] *= s;
      model_->actuator_forcerange[2 * a + 0] *= s;
      model_->actuator_forcerange[2 * a + 1] *= s;
      model_->dof_damping[p.dof_adr + kRootDofs + k] *= s;
    }
  }
}

// The harness's damping as the root dofs' joint damping, applied implicitly by the integrator:
// explicit damping of a whole body weight on the light pelvis alone is unstable at 1/450 s.
void PdTracker::set_root_damping() {
  for (const SimPerson& p : scene_.persons)
    for (int c = 0; c < 3; ++c) {
      const double m = options_.harness ? p.mass_kg : 0.0;
      model_->dof_damping[p.dof_adr + c] = options_.harness_kd_per_kg * m;
      model_->dof_damping[p.dof_adr + 3 + c] = options_.harness_rot_kd_per_kg * m;
    }
}

TrackingStep PdTracker::step(const bridge::DecodedFrame& frame) {
  check_frame(frame, num_people(), where_);
  set_reference(frame);
  TrackingStep out;
  out.frame_index = frame.header.frame_index;
  out.persons.resize(num_people());
  if (!initialised_) {
    // start on the reference: position and velocity of the first frame
    mj_resetData(model_, data_.get());
    std::copy(q_frame_.begin(), q_frame_.end(), data_->qpos);
    std::copy(v_frame_.begin(), v_frame_.end(), data_->qvel);
    mj_forward(model_, data_.get());
    sim_time_s_ = 0.0;
    initialised_ = true;
    out.initialised = true;
  }
  out.sim_time_s = sim_time_s_;
  measure(frame, out);
  simulate_frame(out);
  return out;
}

// The whole model's qpos / qvel from the frame's per-person values (root quaternions
// renormalised: float32 on the wire).
void PdTracker::set_reference(const bridge::DecodedFrame& frame) {
  std::copy_n(model_->qpos0, model_->nq, q_frame_.data());  // scene joints (none today) at rest
  std::fill(v_frame_.begin(), v_frame_.end(), 0.0);
  for (int i = 0; i < num_people(); ++i) {
    const SimPerson& p = scene_.persons[i];
    std::copy_n(bridge::frame_qpos(frame, i), kHumanoidNq, q_frame_.data() + p.qpos_adr);
    std::copy_n(bridge::frame_qvel(frame, i), kHumanoidNv, v_frame_.data() + p.dof_adr);
    mju_normalize4(q_frame_.data() + p.qpos_adr + 3);
  }
}

// Errors of the state against the frame (pd_tracker.h, PersonTracking).
void PdTracker::measure(const bridge::DecodedFrame& frame, TrackingStep& out) {
  mj_kinematics(model_, data_.get());  // site positions of the current qpos
  for (int i = 0; i < num_people(); ++i) {
    const SimPerson& p = scene_.persons[i];
    const double* q = data_->qpos + p.qpos_adr;
    const double* q_ref = q_frame_.data() + p.qpos_adr;
    PersonTracking& r = out.persons[i];
    double hinge_sum = 0.0;
    for (int k = kRootQpos; k < kHumanoidNq; ++k) hinge_sum += std::abs(q[k] - q_ref[k]);
    r.hinge_error_rad = hinge_sum / kNumHinges;
    r.root_error_m = (Vector3d(q[0], q[1], q[2]) - Vector3d(q_ref[0], q_ref[1], q_ref[2])).norm();
    double site_sum = 0.0;
    for (int j = 0; j < kNumJoints; ++j) {
      const Eigen::Map<const Vector3d> p_W_site(data_->site_xpos + 3 * p.site_id[j]);
      site_sum += (p_W_site - bridge::frame_joint(frame, i, j).cast<double>()).norm();
    }
    r.site_error_m = site_sum / kNumJoints;
  }
}

// n substeps toward the extrapolated reference; the harness figures average over them.
void PdTracker::simulate_frame(TrackingStep& out) {
  const int N = num_people();
  std::vector<double> harness_sum(N * kRootDofs, 0.0);  // (N, 6) summed wrench: F_W, tau_P
  const int bad_before = data_->warning[mjWARN_BADQACC].number;
  for (int s = 0; s < steps_per_frame_; ++s) {
    apply_controls(s * model_->opt.timestep, harness_sum);
    mj_step(model_, data_.get());
    if (data_->warning[mjWARN_BADQACC].number != bad_before)
      fail(where_, "the simulation became unstable at frame " + std::to_string(out.frame_index));
  }
  sim_time_s_ += steps_per_frame_ * model_->opt.timestep;
  const double g = -model_->opt.gravity[2];
  for (int i = 0; i < N; ++i) {
    const Eigen::Map<const Vector3d> F_W(harness_sum.data() + i * kRootDofs);
    const Eigen::Map<const Vector3d> tau_P(harness_sum.data() + i * kRootDofs + 3);
    out.persons[i].harness_force_ratio =
        F_W.norm() / steps_per_frame_ / (scene_.persons[i].mass_kg * g);
    out.persons[i].harness_torque_nm = tau_P.norm() / steps_per_frame_;
  }
}

// Controls for the substep starting s_since_frame seconds after the frame: hinge targets and
// damping feedforward, the harness wrench (explicit part applied; the whole wrench, with the
// implicit damping -kd v, added to harness_sum).
void PdTracker::apply_controls(double s_since_frame, std::vector<double>& harness_sum) {
  std::copy(q_frame_.begin(), q_frame_.end(), q_ref_.begin());
  mj_integratePos(model_, q_ref_.data(), v_frame_.data(), s_since_frame);
  for (int i = 0; i < num_people(); ++i) {
    const SimPerson& p = scene_.persons[i];
    for (int k = 0; k < kNumHinges; ++k) {
      const int dof = p.dof_adr + kRootDofs + k;
      data_->ctrl[p.actuator_id[k]] = q_ref_[p.qpos_adr + kRootQpos + k];
      // joint damping acts on qdot; this makes it act on qdot - qdot_ref
      data_->qfrc_applied[dof] = model_->dof_damping[dof] * v_frame_[dof];
    }
    double* root = data_->qfrc_applied + p.dof_adr;
    std::fill_n(root, kRootDofs, 0.0);
    if (!options_.harness) continue;
    const double m = p.mass_kg;
    const double* q = data_->qpos + p.qpos_adr;
    const double* v = data_->qvel + p.dof_adr;
    const double* qr = q_ref_.data() + p.qpos_adr;
    const double* vr = v_frame_.data() + p.dof_adr;
    // position error beyond the free radius: drift within it costs nothing
    Vector3d e_W(qr[0] - q[0], qr[1] - q[1], qr[2] - q[2]);
    const double e = e_W.norm();
    e_W *= e > options_.harness_free_m ? 1.0 - options_.harness_free_m / e : 0.0;
    double rot_err_P[3];
    mju_subQuat(rot_err_P, qr + 3, q + 3);  // q * quat(err) = q_ref: error in the pelvis frame
    double* sum = harness_sum.data() + i * kRootDofs;
    for (int c = 0; c < 3; ++c) {
      root[c] = options_.harness_kp_per_kg * m * e_W[c] + options_.harness_kd_per_kg * m * vr[c];
      root[3 + c] = options_.harness_rot_kp_per_kg * m * rot_err_P[c] +
                    options_.harness_rot_kd_per_kg * m * vr[3 + c];
      sum[c] += root[c] - model_->dof_damping[p.dof_adr + c] * v[c];
      sum[3 + c] += root[3 + c] - model_->dof_damping[p.dof_adr + 3 + c] * v[3 + c];
    }
  }
}

}  // namespace umf::example
