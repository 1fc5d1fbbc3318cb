// Kinematic playback of N retargeted humanoids in one SimScene and the plausibility metrics of
// what it shows: ground penetration and floating of the body geometry, foot skating, jitter,
// balance, self-penetration, inter-person penetration and the retargeting error.
//
// Dimensions: N = persons, T = frames, 22 = joints / sites, 70 = qpos per person (root x y z,
// quaternion w x y z, 63 hinges: the layout of retarget_motion's qpos).
//
// Per frame t every person's qpos[t] goes into d->qpos at its qpos_adr and the whole scene runs
// mj_kinematics + mj_collision once (no mj_forward: nothing here needs velocities, forces or the
// mass matrix). Metrics per person i and frame t:
//   lowest_z   = min over i's geoms of the geom's lowest point (sphere z - r; capsule: the lower
//                end point minus r; box: z - sum_k |R(2, k)| size_k; other types: z - rbound)
//   penetration_mm = 1000 mean_t max(0, -lowest_z), float_mm = 1000 mean_t max(0, lowest_z)
//                (no tolerance, unlike the joint-only metrics of metrics.h)
//   skating, jitter: motion_metrics / foot_skating_frames (metrics.h) on the 22 site positions
//   support    = the corners of the foot and toe boxes (bodies left/right_ankle, left/right_foot)
//                lower than support_height_m; airborne = no such corner
//   com        = sum_b m_b xipos_b / sum_b m_b over i's bodies; v_com by central differences over
//                frames (one-sided at the ends); XcoM = com_xy + v_xy / sqrt(g / l), l = com_z
//   xcom_margin = signed distance of XcoM to the convex hull of the support corners (+ inside);
//                a degenerate hull (a point or a segment) has margin -distance and counts as
//                outside only beyond kDegenerateSupportTolerance_m
//   self_depth = deepest penetration (-dist of MuJoCo's narrow phase) between two geoms of i on
//                bodies that are neither the same, parent and child, an <exclude> pair of the
//                model, nor closer than kRestContactMargin_m at the rest pose qpos0 (the rule by
//                which the humanoid writes its exclude pairs; SimScene drops those pairs for its
//                collision bits, so they are found again here)
//   retarget_error = mean over the 22 joints of |site - reference joint|
// Scene: the contacts of mj_collision between geoms of two different persons with dist < 0
// (depth = -dist), per frame the deepest, and the body pairs involved.
//
// Units: metres, seconds, kilograms, m/s^3 (jitter); fields ending in _mm are millimetres.
// World frame W: Z-up, ground at z = 0.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "umf/motion/metrics.h"
#include "umf/motion/motion.h"
#include "umf/sim/scene_builder.h"

namespace umf {

inline constexpr double kRestContactMargin_m = 0.01;           // own bodies this close at rest
                                                               // never count as self-penetrating
inline constexpr double kDegenerateSupportTolerance_m = 0.01;  // point / segment support: outside
                                                               // beyond this distance

struct KinematicOptions {
  MetricsOptions metrics;          // skating thresholds (contact 0.05 m, 0.5 m/s, 5-frame filter)
  double support_height_m = 0.03;  // foot / toe box corners below this height are support points
  double gravity_m_s2 = 9.81;      // g of the XcoM's pendulum frequency sqrt(g / l)
};

// One person, one frame t.
struct PersonFrameScore {
  double lowest_z_m = 0;         // lowest point of the person's geometry (all its geoms), m
  bool skating = false;          // frame pair (t, t+1) skates (GMD definition); false at t = T-1
  bool airborne = false;         // no support point
  bool balance_outside = false;  // supported and XcoM outside the support polygon
  double xcom_margin_m = 0;      // signed distance XcoM to support polygon: + inside, - outside
                                 // (0 when airborne), m
  double self_depth_m = 0;       // deepest self-penetration of non-adjacent bodies (0: none), m
  double retarget_error_m = 0;   // mean |site - reference joint| over 22 joints (0 without
                                 // reference), m
};

struct PersonKinematicScore {
  double mass_kg = 0;                                 // sum of the person's body masses
  double penetration_mm = 0, penetration_max_mm = 0;  // mean over frames of max(0, -lowest_z), max
  double float_mm = 0, float_max_mm = 0;              // mean over frames of max(0, lowest_z), max
  double skate_ratio = 0;             // GMD ratio (motion_metrics on the 22 site positions)
  double skate_mm = 0;                // PhysDiff skate, mm per frame (the same)
  double jitter = 0, jitter_max = 0;  // m/s^3 (motion_metrics on the sites)
  double balance_outside_ratio = 0;   // frames with XcoM outside the support / supported frames
  int64_t supported_frames = 0;       // frames not airborne
  double self_penetration_ratio = 0;  // frames with self_depth > 0 / T
  double self_max_depth_mm = 0;       // max over frames of self_depth
  bool has_reference = false;
  double retarget_error_mm = 0, retarget_error_max_mm = 0;  // mean / max over frames and joints
  std::vector<PersonFrameScore> frames;                     // (T)
};

// A body pair of two persons that penetrated (names without the "p<i>_" prefix).
struct InterpersonPair {
  int person_a = 0, person_b = 0;  // person_a < person_b
  std::string body_a, body_b;      // body of person_a, of person_b
  int64_t frames = 0;              // frames in which this pair had a contact with dist < 0
  double max_depth_m = 0;          // deepest such contact, m
};

struct SceneKinematicScore {
  double interperson_contact_ratio = 0;  // frames with a contact between persons (dist < 0) / T
  double interperson_max_depth_mm = 0;   // max over frames of the deepest such contact
  double interperson_mean_depth_mm = 0;  // mean over colliding frames of the frame's deepest
  std::vector<double> depth_m;           // (T) deepest inter-person contact per frame (0: none)
  std::vector<InterpersonPair> pairs;    // pairs that penetrated, most frames first
  int64_t contact_overflow_frames = 0;   // frames that filled MuJoCo's contact buffer (nconmax):
                                         // some contacts, so maybe the deepest, are missing
};

struct KinematicScore {
  int64_t num_frames = 0;  // T
  double fps = 0;
  std::vector<PersonKinematicScore> persons;  // (N)
  SceneKinematicScore scene;
};

// Plays qpos on the scene and scores it. qpos[i]: person i's (T * 70) qpos; reference: the scene
// whose joints were retargeted (nullptr: no retarget error). Throws Error("<where>: ...") for: a
// number of qpos sequences other than the scene's persons, a length that is not a multiple of 70,
// different T per person, T == 0, fps not finite and > 0, non-finite qpos, a reference with
// another number of persons or frames, bad options.
KinematicScore score_kinematic(const SimScene& scene, const std::vector<std::vector<double>>& qpos,
                               double fps, const Scene* reference,
                               const KinematicOptions& options = {},
                               const std::string& where = "scene");

// The 22 site positions (umf joint order) of every person over the T frames, as a Scene of N
// Motions at fps (for skating / jitter, and for writing simulated trajectories). The same input
// checks as score_kinematic.
Scene sites_as_scene(const SimScene& scene, const std::vector<std::vector<double>>& qpos,
                     double fps, const std::string& where = "scene");

}  // namespace umf
