// Motion and Scene checks and summaries.
#include "umf/motion/motion.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <sstream>

#include "umf/motion/error.h"

namespace umf {

void motion_validate(const Motion& motion, const std::string& where) {
  if (!(motion.fps > 0.0) || !(motion.fps <= kMaxFps) || !std::isfinite(motion.fps)) {
    std::ostringstream s;
    s << "fps " << motion.fps << " is outside (0, " << kMaxFps << "]";
    fail(where, s.str());
  }
  if (motion.p_W.size() % (kNumJoints * 3) != 0)
    fail(where, "joint data is not a whole number of 22 x 3 frames");
  const int64_t frames = motion.num_frames();
  if (frames < 1) fail(where, "motion has zero frames");
  if (frames > kMaxFrames)
    fail(where, "motion has " + std::to_string(frames) + " frames, more than the limit of " +
                    std::to_string(kMaxFrames));
  for (size_t i = 0; i < motion.p_W.size(); ++i) {
    if (!std::isfinite(motion.p_W[i])) {
      const int64_t t = static_cast<int64_t>(i) / (kNumJoints * 3);
      const int j = static_cast<int>((i / 3) % kNumJoints);
      fail(where, "non-finite joint position at frame " + std::to_string(t) + ", joint " +
                      std::string(kJointNames[j]));
    }
  }
}

void scene_validate(const Scene& scene, const std::string& where) {
  const int n = scene.num_people();
  if (n < 1) fail(where, "scene has no people");
  if (n > kMaxPeople)
    fail(where, "scene has " + std::to_string(n) + " people, more than the limit of " +
                    std::to_string(kMaxPeople));
  for (int i = 0; i < n; ++i) {
    motion_validate(scene.people[i], where + ": person " + std::to_string(i));
    if (scene.people[i].num_frames() != scene.people[0].num_frames())
      fail(where, "person " + std::to_string(i) + " has " +
                      std::to_string(scene.people[i].num_frames()) + " frames, person 0 has " +
                      std::to_string(scene.people[0].num_frames()));
    if (scene.people[i].fps != scene.people[0].fps)
      fail(where, "person " + std::to_string(i) + " has a different fps from person 0");
  }
}

Motion motion_resample(const Motion& motion, double fps) {
  if (fps == motion.fps) return motion;
  const int64_t frames = motion.num_frames();
  const double last = std::floor(motion.duration_s() * fps + 1e-9);
  Motion out(static_cast<int64_t>(last) + 1, fps);
  for (int64_t k = 0; k < out.num_frames(); ++k) {
    const double u = static_cast<double>(k) * motion.fps / fps;  // source frame, fractional
    const int64_t i = std::min<int64_t>(static_cast<int64_t>(std::floor(u)), frames - 1);
    const int64_t i1 = std::min<int64_t>(i + 1, frames - 1);
    const float w = static_cast<float>(std::clamp(u - static_cast<double>(i), 0.0, 1.0));
    for (int j = 0; j < kNumJoints; ++j)
      out.joint(k, j) = (1.f - w) * motion.joint(i, j) + w * motion.joint(i1, j);
  }
  return out;
}

Motion motion_crop(const Motion& motion, int64_t start, int64_t count) {
  assert(start >= 0 && count >= 0 && start + count <= motion.num_frames());
  Motion out(count, motion.fps);
  const size_t floats_per_frame = kNumJoints * 3;
  std::copy(motion.p_W.begin() + start * floats_per_frame,
            motion.p_W.begin() + (start + count) * floats_per_frame, out.p_W.begin());
  return out;
}

float motion_lowest_z(const Motion& motion) {
  float lowest = std::numeric_limits<float>::infinity();
  for (size_t i = 2; i < motion.p_W.size(); i += 3) lowest = std::min(lowest, motion.p_W[i]);
  return lowest;
}

void motion_shift_z(Motion& motion, float dz) {
  for (size_t i = 2; i < motion.p_W.size(); i += 3) motion.p_W[i] += dz;
}

double motion_height_m(const Motion& motion) {
  const int64_t frames = motion.num_frames();
  if (frames == 0) return 0.0;
  std::vector<double> heights(frames);
  for (int64_t t = 0; t < frames; ++t) {
    float lowest = motion.joint(t, kLeftAnkle).z();
    for (int j : {kRightAnkle, kLeftFoot, kRightFoot}) lowest = std::min(lowest, motion.joint(t, j).z());
    heights[t] = motion.joint(t, kHead).z() - lowest;
  }
  const size_t k = static_cast<size_t>(std::floor(0.9 * static_cast<double>(frames - 1)));
  std::nth_element(heights.begin(), heights.begin() + k, heights.end());
  return heights[k];
}

}  // namespace umf
