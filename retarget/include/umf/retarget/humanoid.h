// The umf MuJoCo humanoid: an MJCF model built for one umf skeleton.
//
// Body tree: one body per SMPL joint (22, named after the joint, kJointNames; MuJoCo numbers
// them depth first: humanoid_body_order() in hinges.h), the
// pelvis with a free joint ("root"), every other joint with three hinges (hinges.h: names,
// order, limits). Each body carries the geometry of the bone(s) below it (retarget/README.md has
// the table): spheres for the pelvis and head, capsules for the trunk and limbs with the radii
// of the SMPL humanoid (metrics.h kBodyCapsules), boxes for the hands, feet and toes, all
// scaled with the skeleton. A site at each joint carries the joint's name. One position actuator
// per hinge (named like the hinge; ctrl = target angle, rad), gains and densities from the
// template folder (models/humanoid: humanoid.json, defaults.xml, assets.xml).
//
// Frames and units: world frame W (Z-up, X forward, Y left), metres, radians, kg. Every body
// frame is aligned with W at the rest pose qpos0 (all hinges 0, root quaternion identity), where
// the joints are exactly at the skeleton's rest positions (fk with identity rotations) lifted by
// pelvis_height_m, so that the lowest point of the geometry (the soles) touches z = 0.
//
// Names: every name (bodies, joints, geoms, sites, actuators, materials, the default class) is
// "<prefix><name>", so humanoids with different prefixes ("p0_", "p1_", ...) can share one model
// (compose them from Humanoid::parts; MuJoCo 2.2.2 has no <attach>).
#pragma once

#include <Eigen/Core>
#include <array>
#include <filesystem>
#include <optional>
#include <string>

#include "umf/motion/kinematics.h"
#include "umf/motion/motion.h"
#include "umf/motion/skeleton.h"

namespace umf {

inline constexpr double kMinHeight_m = 0.5;  // accepted statures
inline constexpr double kMaxHeight_m = 2.5;
inline constexpr double kMinBone_m = 0.001;  // shortest accepted bone (every bone but the root)

struct HumanoidOptions {
  double height_m = 0.0;  // stature to scale to (see Humanoid::stature_m), metres; 0: keep the
                          // skeleton's size. Must lie in [0.5, 2.5] m either way.
  std::string prefix;     // prefixed to every name; letters, digits, '_' (at most 32)
  bool floor = false;     // add a ground plane at z = 0 and a light (a standalone scene); they are
                          // named "floor" and "light" (no prefix: they belong to the scene)
  std::string model_name = "umf_humanoid";  // <mujoco model="...">
  // Foot shape (see FootShape; estimate_foot_shape measures it on a motion). Unset: the typical
  // shape of the HumanML3D and CMU data, scaled with the skeleton.
  std::optional<double> foot_pitch_rad;  // the ankle -> toe bone's slope below horizontal at rest
  std::optional<double> toe_height_m;    // toe joint above the sole at rest, metres
};

// How the motion's feet stand: skeleton offsets give the ankle -> toe joint bone's length but not
// how it slopes when the foot is flat, and the data's floor convention (HumanML3D puts the lowest
// foot joint on it) fixes how far the sole lies below the toe joint. The humanoid's rest pose turns
// that bone down by foot_pitch_rad and puts the common sole toe_height_m below the lower toe joint,
// so that a flat foot of the data is a flat foot of the humanoid standing on z = 0 (not a sole
// 5-8 cm under the floor, as a level bone with a sole below the ankle gave).
struct FootShape {
  double foot_pitch_rad = 0.0;
  double toe_height_m = 0.0;
  int64_t planted_frames = 0;  // frames (both feet counted) the estimate came from; 0: defaults
};

// The typical shape at scale 1 (HumanML3D rest size): estimate_foot_shape gives 0.262 rad /
// 8.1 mm on the HumanML3D fixture and 0.305 rad / 24.1 mm on the CMU clip (whose importer puts
// the lowest joint of the whole clip, not the planted toe, on the floor).
inline constexpr double kDefaultFootPitch_rad = 0.28;
inline constexpr double kDefaultToeHeight_m = 0.01;

// Measures the foot shape of a motion on its flat-foot frames: a foot is flat where its toe joint
// and its ankle both lie within 1 cm of their lowest heights in the clip and the toe moves
// slower than 0.3 m/s; pitch = median asin((ankle z - toe z) / bone length), toe height = median
// toe z (clamped to [0, 0.04] m; pitch to [0, 0.8] rad). Without planted frames (e.g. a single
// frame) planted_frames is 0 and the options should stay unset (the scaled defaults).
FootShape estimate_foot_shape(const Motion& motion);

// The MJCF pieces of one humanoid, for composing scenes of several (each piece goes inside the
// element named; the complete document is Humanoid::mjcf).
struct HumanoidXml {
  std::string defaults;   // <default class="<prefix>humanoid"> ... (inside <default>)
  std::string assets;     // materials (inside <asset>)
  std::string body;       // the pelvis body and everything below it (inside <worldbody>)
  std::string contact;    // <exclude> pairs of own bodies that touch at rest (inside <contact>)
  std::string actuators;  // 63 <position> actuators (inside <actuator>)
};

struct Humanoid {
  Skeleton skeleton;             // the skeleton the model was built for, after scaling (W, metres)
  double scale = 1.0;            // geometry scale: 1 for the HumanML3D rest skeleton at scale 1
  double stature_m = 0.0;        // sole to the top of the head with the head bone turned upright:
                                 // neck height at rest + |head bone| + head radius, metres
  double pelvis_height_m = 0.0;  // pelvis z at qpos0 (root_z of qpos0), metres
  std::array<Eigen::Vector3d, kNumJoints> p_rest_W;  // joint (site) positions at qpos0, metres
  HumanoidXml parts;
  std::string mjcf;  // the complete MJCF document (compiler angle="radian")
};

// Builds the humanoid of a skeleton (offsets in W, e.g. skeleton_fit(motion) or
// humanml3d_skeleton(true)). With options.height_m > 0 the skeleton is scaled uniformly so that
// stature_m equals it. Reads humanoid.json, defaults.xml and assets.xml from template_dir.
// Throws Error naming the input for: a height outside [0.5, 2.5] m (given, or of the skeleton
// itself when none is given), a bone shorter than 1 mm, non-finite offsets, a bad prefix, and a
// missing or malformed template.
Humanoid humanoid_build(const Skeleton& skeleton, const HumanoidOptions& options,
                        const std::filesystem::path& template_dir);

// humanoid_build(...).mjcf.
std::string humanoid_mjcf(const Skeleton& skeleton, const HumanoidOptions& options,
                          const std::filesystem::path& template_dir);

}  // namespace umf
