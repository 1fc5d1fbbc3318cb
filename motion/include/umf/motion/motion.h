// Motion and Scene: the types that every module passes along.
//
// A Motion is one person's joint positions over time in the world frame W (Z-up, X forward,
// Y left, metres, ground at z = 0). A Scene is N people of equal length and frame rate, with the
// texts that describe it and where it came from.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "umf/motion/npy.h"
#include "umf/motion/skeleton.h"

namespace umf {

// Sanity limits: anything beyond them is rejected as bad input.
inline constexpr int kMaxPeople = 64;
inline constexpr int64_t kMaxFrames = 1'000'000;  // over 9 hours at 30 fps
inline constexpr double kMaxFps = 1000.0;

struct Motion {
  double fps = 30.0;           // frames per second
  std::vector<float> p_W;      // (T, 22, 3) joint positions in the world frame, metres

  Motion() = default;
  Motion(int64_t num_frames, double fps_hz) : fps(fps_hz), p_W(num_frames * kNumJoints * 3, 0.f) {}

  int64_t num_frames() const { return static_cast<int64_t>(p_W.size()) / (kNumJoints * 3); }
  double duration_s() const { return num_frames() > 0 ? (num_frames() - 1) / fps : 0.0; }

  // Position of joint j at frame t (a view into p_W).
  Eigen::Map<Eigen::Vector3f> joint(int64_t t, int j) {
    return Eigen::Map<Eigen::Vector3f>(&p_W[(t * kNumJoints + j) * 3]);
  }
  Eigen::Map<const Eigen::Vector3f> joint(int64_t t, int j) const {
    return Eigen::Map<const Eigen::Vector3f>(&p_W[(t * kNumJoints + j) * 3]);
  }
  Eigen::Vector3d joint_d(int64_t t, int j) const { return joint(t, j).cast<double>(); }
};

// Checks a motion: at least one frame, at most kMaxFrames, fps in (0, kMaxFps], finite values.
// Throws Error("<where>: ...") otherwise.
void motion_validate(const Motion& motion, const std::string& where);

struct Scene {
  std::vector<Motion> people;         // N persons, equal frame count and fps
  std::vector<std::string> texts;     // captions / prompts describing the scene (may be empty)
  std::optional<uint64_t> seed;       // the generator's seed, when generated
  std::string model;                  // the model that generated it ("" for imported motion)
  nlohmann::json source = nlohmann::json::object();  // provenance: {"kind": "bvh", "path": ...}

  // Further keys of meta.json and further .npz members written by later stages (retargeting adds
  // qpos, qvel, ...). Kept as read and written back, so a stage never loses what an earlier added.
  nlohmann::json extra_meta = nlohmann::json::object();
  std::map<std::string, NpyArray> extra_arrays;

  int num_people() const { return static_cast<int>(people.size()); }
  int64_t num_frames() const { return people.empty() ? 0 : people.front().num_frames(); }
  double fps() const { return people.empty() ? 0.0 : people.front().fps; }
};

// Checks a scene: 1..kMaxPeople persons, each valid, all of equal length and fps.
void scene_validate(const Scene& scene, const std::string& where);

// The motion at another frame rate, by linear interpolation of joint positions at times k / fps
// for k = 0 .. floor(duration * fps) (a whole-number ratio keeps the source frames exactly).
Motion motion_resample(const Motion& motion, double fps);

// Frames [start, start + count) of a motion.
Motion motion_crop(const Motion& motion, int64_t start, int64_t count);

// Lowest z over all joints and frames (metres); +inf for an empty motion.
float motion_lowest_z(const Motion& motion);

// Adds dz to every joint's z (metres).
void motion_shift_z(Motion& motion, float dz);

// Height of a person in metres: the 90th percentile over frames of the head joint's height above the lowest
// foot joint (ankles and toe bases) of that frame.
double motion_height_m(const Motion& motion);

}  // namespace umf
