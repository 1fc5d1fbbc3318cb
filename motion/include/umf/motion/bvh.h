// BVH (Biovision Hierarchy) motion capture files: parser, forward kinematics, import onto the
// SMPL-22 skeleton, and export from it.
//
// Format:
//   HIERARCHY
//   ROOT <name> { OFFSET x y z  CHANNELS n <ch>...  JOINT <name> { ... }  End Site { OFFSET x y z } }
//   MOTION
//   Frames: F
//   Frame Time: dt            (seconds)
//   F lines of values, one per channel of every joint, in hierarchy order.
// Channels: Xposition Yposition Zposition Xrotation Yrotation Zrotation, any subset in any order.
// Rotations are in degrees and compose in the listed order ("Zrotation Yrotation Xrotation" means
// R = Rz * Ry * Rx). Position channels add to the joint's OFFSET. Forward kinematics, with G_j the
// global rotation of joint j:  G_j = G_parent(j) * R_j,  p_j = p_parent(j) + G_parent(j) * t_j,
// where t_j = OFFSET_j + position channels of j. So a joint's rotation moves its children.
//
// Frames: files are read in their own units and axes ("file frame"). Import converts to the world
// frame W of motion.h: the supported skeletons are all in frame H of skeleton.h (Y-up, the person
// faces +Z in the rest pose, +X is the person's left), so W = yup_to_zup(H) * scale_m_per_unit.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "umf/motion/motion.h"

namespace umf {

inline constexpr int kMaxBvhJoints = 1000;  // joints and end sites together

enum class BvhChannel { kXposition, kYposition, kZposition, kXrotation, kYrotation, kZrotation };

struct BvhJoint {
  std::string name;                 // as in the file; an end site is "<parent name>/End"
  int parent = -1;                  // index into BvhClip::joints, -1 for the root
  bool end_site = false;            // an End Site: OFFSET only, no channels, no children
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  // from the parent, parent frame, file units
  std::vector<BvhChannel> channels;  // in file order
  int first_channel = 0;            // column of channels[0] in a frame's values
};

struct BvhClip {
  std::string name;                 // labels error messages (usually the path)
  std::vector<BvhJoint> joints;     // file order: every parent precedes its children
  int num_channels = 0;             // C = values per frame
  int64_t num_frames = 0;           // F
  double frame_time_s = 0.0;        // "Frame Time:" as written
  std::vector<double> values;       // (F, C) channel values; rotations in degrees

  const double* frame(int64_t f) const { return values.data() + f * num_channels; }
};

// Parses BVH text; errors are umf::Error("<name>: line N: <problem>").
BvhClip bvh_parse(std::string_view text, const std::string& name);

// Reads and parses a file (messages name the path).
BvhClip bvh_read(const std::filesystem::path& path);

// Index of a joint (or end site, "<parent>/End") by name, or nothing.
std::optional<int> bvh_find_joint(const BvhClip& clip, std::string_view name);

// Frame rate in Hz: 1 / frame_time_s, snapped to the nearest whole number when within 10 ppm of
// it, because most tools write Frame Time with few digits (CMU: ".0083333" for 120 Hz).
double bvh_frame_rate_hz(const BvhClip& clip);

// Position of every joint and end site at frame f (clip.joints order), file units and frame.
std::vector<Eigen::Vector3d> bvh_fk_frame(const BvhClip& clip, int64_t f);

// ---- import onto SMPL-22 (bvh_import.cpp) ----

struct BvhImportOptions {
  double fps = 30.0;                       // target frame rate, Hz
  std::optional<double> scale_m_per_unit;  // metres per file unit; default: the profile's
  bool ground = true;                      // shift so that the lowest joint over the clip is z = 0
};

struct BvhImportResult {
  Motion motion;                 // SMPL-22 joint positions in W, metres, at options.fps
  std::string profile;           // detected skeleton: "cmu", "mocap21" or "smpl22"
  double scale_m_per_unit = 1;   // the scale used
  double source_fps = 0;         // the file's frame rate (bvh_frame_rate_hz)
  bool dropped_reference_frame = false;  // frame 0 was a rest pose, not motion (see below)
};

// True when frame 0 is a reference pose rather than motion, as in the cgspeed conversions of the
// CMU database (assimp's 01_01.bvh): every rotation of frame 0 is a whole number of degrees
// (mostly 0, with the arms at +-17 or so), while frame 1 is not. The importer drops such a frame;
// kept, it makes the first step of the clip a 15 cm jump of both feet.
bool bvh_has_reference_frame(const BvhClip& clip);

// The name of the skeleton profile the clip matches. Throws Error naming, for every known profile,
// the joints the clip lacks, when none matches.
std::string bvh_detect_profile(const BvhClip& clip);

// Maps the clip onto SMPL-22 joints, resamples to options.fps by linear interpolation at times
// k / fps, k = 0 .. floor(duration * fps), converts H -> W and scales to metres, and grounds.
BvhImportResult bvh_import(const BvhClip& clip, const BvhImportOptions& options = {});
Motion bvh_to_motion(const BvhClip& clip, const BvhImportOptions& options = {});

// ---- export from SMPL-22 (bvh_export.cpp) ----

// A BVH of the motion on the SMPL-22 skeleton (joint names kJointNames, frame H, metres):
// offsets from skeleton_fit, rotations from ik_solve_frame as ZYX Euler angles, frame time 1/fps.
// Importing it back (profile "smpl22", ground = false, same fps) reproduces the joint positions
// of rigid motion (such as HumanML3D's) to well under a millimetre.
std::string bvh_from_motion(const Motion& motion);

// Writes bvh_from_motion(motion) atomically.
void bvh_write(const std::filesystem::path& path, const Motion& motion);

// ZYX Euler angles of a rotation, degrees, as BVH's "Zrotation Yrotation Xrotation" channels
// read them: R = Rz(z) * Ry(y) * Rx(x), returned as (z, y, x), y in [-90, 90]. At gimbal lock
// (y = +-90) z is 0 and x carries the remaining turn.
Eigen::Vector3d bvh_euler_zyx_deg(const Eigen::Quaterniond& q);

}  // namespace umf
