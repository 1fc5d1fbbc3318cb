// An example controller: the streamed people's own MuJoCo humanoids, driven by PD tracking of the
// streamed qpos / qvel, and how far they stay from the stream.
//
// Dimensions: N = persons, 22 = joints / sites, 63 = hinges; per person nq = 70, nv = 69
// (retarget/hinges.h). Units: metres, radians, seconds, newtons; world frame W (Z-up, X forward,
// Y left), ground at z = 0.
//
// The model: each person's humanoid rebuilt from the header's humanoid_recipes (exactly the
// model the qpos were solved on), all N in one scene (sim/scene_builder.h, person i prefixed
// "p<i>_"). Per frame the tracker
//   1. measures the simulated state against the frame (the state reached when the frame
//      arrives, i.e. after tracking every earlier frame): hinge angles, pelvis position, and the
//      sites against the streamed joint positions;
//   2. simulates 1 / fps seconds (n substeps of about timestep_s) toward the frame's reference,
//      extrapolated along its velocity, q_ref(s) = q_frame (+) qvel_frame * s (the streamed qvel
//      is the forward difference to the next frame, so this reaches the next frame's qpos at
//      s = 1 / fps without waiting for it):
//        hinges: tau = kp (q_ref - q) + kd (qdot_ref - qdot), through the model's position
//                actuators (ctrl = q_ref, kp per joint group) and joint damping kd, which
//                MuJoCo's Euler integrator applies implicitly (stiff damping on light links such
//                as hands is unstable when applied explicitly at 1/450 s), plus kd qdot_ref as
//                an applied force. Gains are the template's (tuned for a 1.75 m, about 72 kg
//                humanoid) scaled by the person's mass / 72 kg, so a small person is not
//                overdriven.
//        pelvis: the harness, a PD wrench toward the streamed root pose,
//                F_W = kp m e + kd m (v_ref - v),  e = (p_ref - p) shortened by harness_free_m,
//                tau_P = kp_rot m log(q^-1 q_ref) + kd_rot m (w_ref - w)   (pelvis frame),
//                m = the person's mass (damping again implicit, as physics.cpp does it).
// A free-floating humanoid with hinge PD alone falls over within a second or two: nothing
// balances it (no feedforward, no contact planning). The harness is the help it gets; its
// force, as a fraction of body weight, is reported so a user sees how much help the motion
// needed (about 0 when the feet carry the weight, about 1 when the harness holds the person up).
//
// Deterministic: the same header and frames give the same numbers, bit for bit.
#pragma once

#include <mujoco/mujoco.h>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "umf/bridge/protocol.h"
#include "umf/sim/scene_builder.h"

namespace umf::example {

struct PdTrackerOptions {
  std::filesystem::path scene_file;     // MJCF arena, e.g. scenes/flat.xml
  std::filesystem::path template_dir;   // the humanoid templates, models/humanoid
  double timestep_s = 1.0 / 450.0;      // requested step, seconds (adjusted to divide a frame)
  double reference_mass_kg = 72.0;      // the mass the template's hinge gains are tuned for
  bool harness = true;                  // the PD wrench on every pelvis
  double harness_kp_per_kg = 300.0;     // N/m per kg of body mass
  double harness_kd_per_kg = 35.0;      // N s/m per kg
  double harness_rot_kp_per_kg = 60.0;  // N m/rad per kg
  double harness_rot_kd_per_kg = 6.0;   // N m s/rad per kg
  double harness_free_m = 0.01;  // pelvis drift the harness lets go, metres: about how well the
                                 // data's floor and the humanoid's soles agree
};

// One person's figures for one frame (measured when the frame arrived, before stepping on).
struct PersonTracking {
  double hinge_error_rad = 0.0;      // mean |q - q_ref| over the 63 hinges, rad
  double root_error_m = 0.0;         // |p_W_pelvis - p_W_pelvis_ref|, m
  double site_error_m = 0.0;         // mean |p_W_site - p_W_joint| over the 22 streamed joints, m
  double harness_force_ratio = 0.0;  // |mean harness force over the frame's substeps| / (m g)
  double harness_torque_nm = 0.0;    // |mean harness torque over the substeps|, N m
};

struct TrackingStep {
  uint64_t frame_index = 0;
  double sim_time_s = 0.0;   // simulated time at the measurement (0 at the first frame), s
  bool initialised = false;  // true: the state was set to this frame's reference (first frame)
  std::vector<PersonTracking> persons;  // N
};

class PdTracker {
 public:
  // Builds the humanoids and the scene. Throws umf::Error("scene '<id>': ...") when the header
  // has no qpos (not retargeted), no or malformed humanoid_recipes, sizes other than 70 / 69,
  // qpos_names in another order, or a bad fps; and for a missing scene file or templates.
  PdTracker(const bridge::SceneHeader& header, const PdTrackerOptions& options);

  // Measures the state against `frame`, then simulates 1 / fps seconds toward it. The first frame
  // (and the first after reset()) sets the state to the frame's reference. Throws umf::Error for
  // a frame that does not fit the header (people, nq, nv, no qpos) and when the simulation turns
  // unstable.
  TrackingStep step(const bridge::DecodedFrame& frame);

  // The next frame re-initialises the state (after a seek, a loop or a replay).
  void reset() { initialised_ = false; }

  int num_people() const { return static_cast<int>(scene_.persons.size()); }
  double mass_kg(int person) const { return scene_.persons[person].mass_kg; }
  int steps_per_frame() const { return steps_per_frame_; }
  double timestep_s() const { return model_->opt.timestep; }
  const mjModel& model() const { return *model_; }
  const mjData& data() const { return *data_; }

 private:
  void set_reference(const bridge::DecodedFrame& frame);
  void scale_hinge_gains();
  void set_root_damping();
  void measure(const bridge::DecodedFrame& frame, TrackingStep& out);
  void simulate_frame(TrackingStep& out);
  void apply_controls(double s_since_frame, std::vector<double>& harness_sum);

  std::string where_;
  PdTrackerOptions options_;
  SimScene scene_;  // model_ aliases scene_.model (tuned: step, integrator, gains)
  mjModel* model_ = nullptr;
  MjDataPtr data_;
  int steps_per_frame_ = 1;
  double fps_ = 0.0;
  bool initialised_ = false;
  double sim_time_s_ = 0.0;
  std::vector<double> q_frame_;  // (nq) the frame's qpos, every person
  std::vector<double> v_frame_;  // (nv) the frame's qvel
  std::vector<double> q_ref_;    // (nq) the reference at the current substep
};

}  // namespace umf::example
