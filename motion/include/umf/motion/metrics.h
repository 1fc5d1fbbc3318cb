// Joint-based plausibility metrics of motions and scenes.
//
// Legend: T = frames, J = 22 joints, p[t][j] = joint position in the world frame W (Z-up, metres,
// ground at z = 0), fps = frames per second, h = z (height above the ground), xy = horizontal
// part. Feet = left_foot (10) and right_foot (11), the toe-base joints. Every mean below is 0
// when it has no samples (never NaN).
//
// 1. Foot-skating ratio (GMD / OmniControl / MotionLCM), for t = 0 .. T-2 and each foot f:
//      v[t]       = |xy(p[t+1][f]) - xy(p[t][f])| * fps                      (m/s)
//      v_bar[t]   = (1/5) sum_{k=-2..2} v[t+k]   (centred 5-frame uniform filter)
//      contact[t] = h(p[t][f]) < 0.05 m and h(p[t+1][f]) < 0.05 m
//      skate[t]   = contact[t] and v[t] > 0.5 m/s and v_bar[t] > 0.5 m/s,  for either foot
//      ratio      = (number of t with skate[t]) / (T - 1);  0 when T < 2.
//    Edges of the filter: kClamp (default) repeats the first / last speed (scipy mode
//    'nearest'); kZero pads with zeros and still divides by 5 (scipy mode 'constant', what the
//    GMD code runs), which lowers v_bar in the first and last two frames.
//    GMD hard-codes fps = 20 (HumanML3D); here the motion's own fps is used.
// 2. PhysDiff-style joint-only metrics (CLoSD), tolerance tol = 5 mm, lowest[t] = min_j h(p[t][j]):
//      penetrate_mm = 1000 * mean_{t=0..T-1} max(0, -lowest[t] - tol)   depth beyond the tolerance
//      float_mm     = 1000 * mean_{t=0..T-1} max(0,  lowest[t] - tol)   height beyond the tolerance
//      skate_mm     = 1000 * mean over (t, f) in contact[t] of |xy(p[t+1][f]) - xy(p[t][f])|
//                     (feet 10, 11; contact as in 1, 0.05 m in both frames; mm per frame)
//      phys_err_mm  = penetrate_mm + float_mm + skate_mm
//    Every frame enters the penetrate and float means (a frame within +-tol adds 0); skate is
//    averaged over the in-contact (frame pair, foot) samples only.
// 3. Planted-foot slide (the corpus criterion), feet 10, 11, planted height 0.01 m:
//      planted[t][f] = h(p[t][f]) < 0.01 m and h(p[t+1][f]) < 0.01 m
//      slide         = 1000 * |xy(p[t+1][f]) - xy(p[t][f])|                  (mm per frame)
//      mean and max of slide over the planted samples.
// 4. Jitter, for t = 0 .. T-4 and every joint j:
//      jerk[t][j] = |p[t+3] - 3 p[t+2] + 3 p[t+1] - p[t]| * fps^3            (m/s^3)
//      jitter_mean = mean over t and j, jitter_max = max; both 0 when T < 4.
// 5. Bone-length constancy, bones = (kParents[j], j) for j = 1 .. 21:
//      range[j] = max_t |p[t][j] - p[t][parent]| - min_t |...|               (m)
//      bone_length_range_max_m = max_j range[j].
// 6. Ground: min_z_m = min over t and j of h(p[t][j]); below_ground_fraction = fraction of the
//    T frames with lowest[t] < -tol.
// 7. Inter-person separation (scene_separation): every person is the capsules of
//    kBodyCapsules (a segment between two joints and a radius; a sphere has a = b). The
//    clearance of two capsules is the closest distance of their segments minus both radii
//    (negative = penetration, its depth is -clearance). Per pair of persons and frame: the
//    minimum clearance over all capsule pairs not excluded, and which pair gave it.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

#include "umf/motion/motion.h"
#include "umf/motion/skeleton.h"

namespace umf {

// Edge handling of the 5-frame speed filter of the foot-skating ratio (see 1 above).
enum class SmoothingEdge {
  kClamp,  // repeat the first / last value (scipy 'nearest')
  kZero,   // pad with zeros, divide by the full window (scipy 'constant', the GMD code)
};

struct MetricsOptions {
  double contact_height_m = 0.05;        // foot contact height (GMD, PhysDiff skate)
  double skate_speed_m_per_s = 0.5;      // GMD speed threshold for v and v_bar
  int smoothing_window = 5;              // GMD uniform filter size (odd, >= 1)
  SmoothingEdge smoothing_edge = SmoothingEdge::kClamp;
  double ground_tolerance_m = 0.005;     // CLoSD tolerance for penetrate / float / below ground
  double planted_height_m = 0.01;        // planted-foot height (corpus criterion)
};

// Metrics 1-6 of one person; see the formulas at the top of this file.
struct MotionMetrics {
  int64_t num_frames = 0;                     // T
  double fps = 0.0;                           // frames per second

  // 1. foot skating (GMD)
  double skating_ratio = 0.0;                 // skating frames / (T - 1), in [0, 1]
  int64_t skating_frames = 0;                 // frame pairs (t, t+1) that skate

  // 2. PhysDiff-style, joint only (CLoSD)
  double penetrate_mm = 0.0;                  // mean depth beyond tolerance, mm
  double float_mm = 0.0;                      // mean height beyond tolerance, mm
  double skate_mm = 0.0;                      // mean in-contact foot slide, mm per frame
  int64_t skate_samples = 0;                  // in-contact (frame pair, foot) samples
  double phys_err_mm = 0.0;                   // penetrate + float + skate

  // 3. planted-foot slide
  double planted_slide_mean_mm = 0.0;         // mean slide of planted feet, mm per frame
  double planted_slide_max_mm = 0.0;          // max slide of planted feet, mm per frame
  int64_t planted_samples = 0;                // planted (frame pair, foot) samples

  // 4. jitter
  double jitter_mean_m_per_s3 = 0.0;          // mean jerk magnitude, m/s^3
  double jitter_max_m_per_s3 = 0.0;           // max jerk magnitude, m/s^3

  // 5. bone-length constancy
  std::array<double, kNumJoints> bone_length_range_m{};  // (J,) range of bone (parent, j), m; 0 at 0
  double bone_length_range_max_m = 0.0;       // max over bones, m
  int bone_length_range_max_joint = 0;        // child joint of that bone (0 when no bone varies)

  // 6. ground
  double min_z_m = 0.0;                       // lowest joint over all frames, m
  double below_ground_fraction = 0.0;         // frames whose lowest joint is below -tolerance
};

// Computes metrics 1-6. Throws Error when the motion is invalid (motion_validate: no frames,
// bad fps, non-finite values) or the options are (window even or < 1, negative thresholds).
MotionMetrics motion_metrics(const Motion& motion, const MetricsOptions& options = {});

// Per frame pair t = 0 .. T-2: whether it skates (definition 1); empty when T < 2.
std::vector<bool> foot_skating_frames(const Motion& motion, const MetricsOptions& options = {});

// ---- inter-person separation ------------------------------------------------------------

// Body parts a capsule belongs to; exclusions name these.
enum class CapsuleKind { kPelvis, kTorso, kHead, kUpperArm, kForearm, kThigh, kShin, kFoot };

struct BodyCapsule {
  const char* name;   // "left_thigh", ...
  CapsuleKind kind;
  int joint_a;        // segment from joint_a to joint_b (equal for a sphere)
  int joint_b;
  double radius_m;    // metres
};

// The capsules of one person, radii of the SMPL humanoid (PHC / SMPLSim): pelvis sphere 0.0942
// at the pelvis, torso capsules 0.1002 along pelvis-spine1-spine2-spine3-neck, head sphere
// 0.1011 at the head joint, upper arms 0.0517, forearms 0.0405, thighs 0.0615, shins 0.0541,
// feet (ankle - toe base) 0.04 (the humanoid's feet are boxes; 0.04 m is this project's choice,
// about half the box height).
inline constexpr int kNumBodyCapsules = 16;
extern const std::array<BodyCapsule, kNumBodyCapsules> kBodyCapsules;

// Closest distance between segments [p0, p1] and [q0, q1] (metres); either may have zero length.
// Robust for parallel segments.
double segment_segment_distance(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                                const Eigen::Vector3d& q0, const Eigen::Vector3d& q1);

struct SeparationOptions {
  std::vector<CapsuleKind> exclude_kinds;  // capsule pairs with either capsule of these kinds are skipped
};

// Separation of one pair of persons (a < b) over the frames.
struct PairSeparation {
  int person_a = 0;
  int person_b = 0;
  std::vector<double> clearance_m;   // (T,) minimum clearance per frame, m; +inf when all excluded
  std::vector<int> capsule_a;        // (T,) index into kBodyCapsules on person a, -1 when none
  std::vector<int> capsule_b;        // (T,) index into kBodyCapsules on person b, -1 when none
  double min_clearance_m = 0.0;      // minimum over frames, m
  int64_t min_clearance_frame = 0;   // frame of that minimum
  double penetrating_fraction = 0.0; // frames with clearance < 0, over T
  double mean_penetration_m = 0.0;   // mean -clearance over penetrating frames (0 when none)
};

struct SceneSeparation {
  std::vector<PairSeparation> pairs;  // every pair (a, b), a < b, in order (0,1), (0,2), ...
  double min_clearance_m = 0.0;       // minimum over pairs and frames; +inf with one person
  double penetrating_fraction = 0.0;  // frames where any pair has clearance < 0, over T
};

// Capsule clearances between every pair of persons. Throws Error when the scene is invalid
// (scene_validate).
SceneSeparation scene_separation(const Scene& scene, const SeparationOptions& options = {});

}  // namespace umf
