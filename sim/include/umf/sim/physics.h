// Physics playback: N humanoids tracking their retargeted trajectories in one MuJoCo scene, and
// how much outside help that takes.
//
// Dimensions: N = persons, T = frames of the reference at fps, nq = 70 / nv = 69 / nu = 63 per
// person (hinges.h), 22 = sites. Units: metres, radians, seconds, newtons; world frame W (Z-up,
// ground at z = 0).
//
// Pure PD tracking of a floating-base humanoid falls within seconds even for perfect motion, so
// the controller asks what help the motion needs:
//
//  1. Reference (once per frame, before simulating). qpos_ref[t] as given; qvel_ref and qacc_ref
//     by central differences (mj_differentiatePos over t - 1 .. t + 1; one-sided at the ends).
//     Feedforward: inverse dynamics of the reference with constraints off (mj_inverse: the force
//     that moves the body along the reference if it hung in the air), whose six root components
//     w (the wrench that would hold the pelvis) are handed to the ground: the reference's support
//     points (corners of the foot and toe boxes below support_height_m) get the forces f of
//     least norm with J_root^T f = w (3 x k stacked point forces; points pulling up are dropped
//     and the rest solved again), and the hinge feedforward is
//         tau_ff = qfrc_inverse_hinges - J_hinges^T f.
//     A motion in the air has no support points: its feedforward cannot hold it up.
//  2. Control at every simulation step (reference interpolated between frames: positions and
//     angles linearly, the root quaternion by normalised lerp):
//         hinges: position actuators ctrl = q_ref (kp per joint group, models/humanoid), joint
//                 damping kd (implicit in MuJoCo's Euler integrator, so stiff gains stay stable
//                 at dt = 1/450 s) and qfrc_applied = tau_ff (whose passive part already adds
//                 kd * qdot_ref, so the damping acts on qdot - qdot_ref);
//         root (assisted only): the residual wrench, a PD on the pelvis pose
//                 F_W = kp m e_free + kd m (v_ref - v),
//                 e_free = (p_ref - p) shortened by residual_free_m (0 within it),
//                 tau = kp_rot m log(q^-1 q_ref) + kd_rot m (w_ref - w)   (pelvis frame),
//                 m = the person's mass, applied as qfrc_applied on the free joint.
//     Its size is the measure: real motion needs little (contacts carry the weight, friction
//     pushes), floating motion about one body weight (the PD sags 10 mm + g / kp = 43 mm and
//     holds the rest), sliding or penetrating motion large horizontal or upward help. The free
//     radius (1 cm, about how well a captured clip's floor and our soles agree) keeps the
//     residual from paying for the drift that foot-height noise of the data causes.
//     Ground alignment (align_to_ground, as PHC places its references): a retargeted clip
//     whose feet stand a little under the floor (the data's floor convention against the
//     humanoid's soles) would be pushed up by the ground and held down by the residual. Each
//     person's reference is lifted by the depth of its typical stance: minus the median, over
//     the frames whose lowest foot-box corner lies below support_height_m, of that corner's z
//     (only upwards: a clip in the air stays in the air). The kinematic scores report the
//     penetration of the clip as given.
//  3. Failure (PHC): the mean distance of the 22 sites to the reference's exceeds
//     fail_distance_m. Unassisted runs go on after it (the output shows the fall).
//
// Simulation: MuJoCo's Euler integrator, dt = 1 / (fps * n) with n = round(1 / (fps *
// timestep_s)) steps per frame (1/450 s at 30 fps), so that frames fall on steps.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "umf/sim/scene_builder.h"

namespace umf {

struct PhysicsOptions {
  double timestep_s = 1.0 / 450.0;       // requested step, seconds (adjusted to divide a frame)
  bool assisted = true;                  // residual wrench on every pelvis
  double residual_kp_per_kg = 300.0;     // N/m per kg of body mass
  double residual_kd_per_kg = 35.0;      // N s/m per kg
  double residual_rot_kp_per_kg = 60.0;  // N m/rad per kg
  double residual_rot_kd_per_kg = 6.0;   // N m s/rad per kg
  double residual_free_m = 0.01;         // pelvis drift the residual lets go (see below), metres
  double support_height_m = 0.03;        // reference foot-box corners below this carry the weight
  double fail_distance_m = 0.5;          // mean site distance to the reference that is a failure
  bool align_to_ground = true;           // lift a reference whose standing feet sink (see below)
  double residual_window_s = 0.2;        // the residual's figures average it over this window
};

struct PersonPhysicsScore {
  double mass_kg = 0.0;
  double ground_lift_m = 0.0;              // how far the reference was lifted (align_to_ground)
  double residual_force_ratio = 0.0;       // mean |F_residual| / (m g) over all steps
  double residual_force_peak_ratio = 0.0;  // max over frames of the frame's mean |F| / (m g)
  double residual_up_ratio = 0.0;          // mean max(0, F_z) / (m g): holding up
  double residual_down_ratio = 0.0;        // mean max(0, -F_z) / (m g): pressing down
  double residual_horizontal_ratio = 0.0;  // mean |F_xy| / (m g): pushing along the ground
  double residual_torque_mean_nm = 0.0;    // mean |tau_residual|, N m
  double residual_torque_peak_nm = 0.0;    // max over frames of the frame's mean, N m
  double mpjpe_mm = 0.0;              // mean site distance to the reference's sites over the frames
                                      // before failure (all frames on success), mm
  double mpjpe_max_mm = 0.0;          // max over those frames of the frame's mean, mm
  bool success = true;                // never failed
  double survival_s = 0.0;            // time of the first failure (the clip's duration on success)
  double contact_force_peak_n = 0.0;  // peak normal force from other persons, N
  std::vector<double> residual_force_n;  // (T) frame-mean |F_residual|, N
  std::vector<double> tracking_error_m;  // (T) mean site distance at each frame, m
};

struct PhysicsResult {
  int64_t num_frames = 0;  // T
  double fps = 0.0;
  double timestep_s = 0.0;  // the step used
  int steps_per_frame = 0;
  bool assisted = true;
  std::vector<PersonPhysicsScore> persons;
  double interperson_force_peak_n = 0.0;    // peak summed normal force of any person pair, N
  std::vector<double> interperson_force_n;  // (T) frame max of the summed pair forces, N
  std::vector<std::vector<double>> qpos;    // N x (T * 70): the simulated trajectory at the frames
  std::vector<std::vector<double>> qvel;    // N x (T * 69)
  double wall_s = 0.0;                      // time spent simulating (steps only), seconds
};

// Simulates every person of `scene` tracking qpos_ref[i] (T * 70 per person, retarget layout) at
// fps. Throws Error("<where>: ...") for a wrong number of persons, lengths that are not T * 70
// or differ, T < 2, non-finite values, bad options, and a simulation that turns unstable.
PhysicsResult simulate_tracking(const SimScene& scene,
                                const std::vector<std::vector<double>>& qpos_ref, double fps,
                                const PhysicsOptions& options = {},
                                const std::string& where = "scene");

}  // namespace umf
