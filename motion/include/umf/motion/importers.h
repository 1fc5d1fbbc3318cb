// Importers of real motion data into Scenes (world frame W: Z-up, X forward, Y left, metres).
//
// - HumanML3D `new_joints/*.npy`: (T, 22, 3), float32 or float64, 20 fps, frame H (Y-up, facing
//   +Z), already on the floor; converted point by point with yup_to_zup and nothing else, so the
//   joints equal the source up to the axis change. Captions from `texts/*.txt`, one per line:
//   `caption#word/POS word/POS ...#start#end` (start = end = 0: the whole clip; else seconds).
// - InterHuman raw person files `motions/<id>.npy` (see interhuman_raw_to_world): (T, 492),
//   62 x 3 joint positions then 51 x 6 rotations, 30 fps, Z-up (facing varies by clip); the
//   first 22 joints are the SMPL body. One or two files (persons) form one scene, grounded
//   together (one shift for the scene, so their relative placement is kept).
// - BVH files (parsing and joint maps in bvh.h) into a one-person scene with provenance.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "umf/motion/bvh.h"
#include "umf/motion/motion.h"

namespace umf {

inline constexpr double kHumanMl3dFps = 20.0;
inline constexpr double kInterHumanFps = 30.0;
inline constexpr int kInterHumanColumns = 492;  // 62 x 3 positions + 51 x 6 rotations
inline constexpr int kInterHumanJoints = 62;

struct Caption {
  std::string text;    // the caption itself
  double start_s = 0;  // the span it describes; 0 and 0 mean the whole clip
  double end_s = 0;
};

// Parses a HumanML3D texts file (one caption per non-empty line); `name` labels errors.
std::vector<Caption> humanml3d_parse_captions(std::string_view text, const std::string& name);

// Reads a HumanML3D new_joints file (and optionally its captions) into a one-person scene.
Scene import_humanml3d(const std::filesystem::path& joints_path,
                       const std::optional<std::filesystem::path>& texts_path);

// A raw InterHuman point (x, y, z) in the world frame W. InterGen turns the raw Z-up data to
// Y-up with (x, y, z) -> (x, z, -y); H -> W then gives (-y, x, z): a rotation about Z.
Eigen::Vector3d interhuman_raw_to_world(const Eigen::Vector3d& p_raw);

// Reads one or two InterHuman person files into one scene; captions one per line if given.
Scene import_interhuman(const std::vector<std::filesystem::path>& person_paths,
                        const std::optional<std::filesystem::path>& texts_path);

// Reads a BVH file onto the 22 SMPL joints (bvh_import) into a one-person scene.
Scene import_bvh(const std::filesystem::path& path, const BvhImportOptions& options);

// Shifts every person of a scene by one vertical offset so that the lowest joint over all
// persons and frames is at z = 0. Returns the shift applied (metres, added to z).
double scene_ground(Scene& scene);

}  // namespace umf
