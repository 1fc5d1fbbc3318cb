// SceneRecorder: a scene rebuilt from its frame messages (recorder.h).
#include "umf/bridge/recorder.h"

#include <algorithm>
#include <limits>

#include "umf/motion/error.h"

namespace umf::bridge {
namespace {

constexpr uint64_t kNone = std::numeric_limits<uint64_t>::max();
constexpr size_t kJointFloats = kNumJoints * 3;

// Copies `count` floats per person from a frame's (N, count) block into a (N, T, count) array.
void scatter(const std::vector<float>& frame, std::vector<float>& all, int num_people,
             int64_t num_frames, int64_t t, size_t count) {
  for (int n = 0; n < num_people; ++n)
    std::copy_n(frame.begin() + n * count, count, all.begin() + (n * num_frames + t) * count);
}

NpyArray float32_array(const std::vector<float>& values, std::vector<int64_t> shape) {
  NpyArray a;
  a.shape = std::move(shape);
  a.dtype = DType::kFloat32;
  a.data.assign(values.begin(), values.end());
  return a;
}

}  // namespace

SceneRecorder::SceneRecorder(SceneHeader header, std::string where)
    : header_(std::move(header)), where_(std::move(where)) {
  const size_t NT = static_cast<size_t>(header_.num_people) * header_.num_frames;
  joints_.assign(NT * kJointFloats, 0.f);
  qpos_.assign(NT * header_.nq, 0.f);
  qvel_.assign(NT * header_.nv, 0.f);
  for (const FrameArray& a : header_.frame_arrays) arrays_.emplace_back(NT * a.floats(), 0.f);
  frame_sequence_.assign(header_.num_frames, kNone);
  sequences_.reserve(header_.num_frames);
}

void SceneRecorder::add(const DecodedFrame& frame) {
  const FrameHeader& h = frame.header;
  const std::string at =
      "frame " + std::to_string(h.frame_index) + " (sequence " + std::to_string(h.sequence) + ")";
  if (h.num_people != static_cast<uint32_t>(header_.num_people))
    fail(where_, at + ": " + std::to_string(h.num_people) + " people, the scene header says " +
                     std::to_string(header_.num_people));
  if (h.nq != header_.nq || h.nv != header_.nv)
    fail(where_, at + ": nq " + std::to_string(h.nq) + ", nv " + std::to_string(h.nv) +
                     ", the scene header says " + std::to_string(header_.nq) + ", " +
                     std::to_string(header_.nv));
  size_t array_floats = 0;
  for (const FrameArray& a : header_.frame_arrays) array_floats += a.floats();
  if (frame.arrays.size() != array_floats * header_.num_people)
    fail(where_, at + ": " + std::to_string(frame.arrays.size()) +
                     " frame-array values, the scene header's frame_arrays need " +
                     std::to_string(array_floats * header_.num_people));
  if (h.frame_index >= static_cast<uint64_t>(header_.num_frames))
    fail(where_, at + ": beyond the scene's " + std::to_string(header_.num_frames) + " frames");

  // Sequence bookkeeping first: a duplicate message changes nothing.
  ++received_;
  if (!sequences_.insert(h.sequence).second) return;
  lowest_sequence_ = sequences_.size() == 1 ? h.sequence : std::min(lowest_sequence_, h.sequence);
  highest_sequence_ = std::max(highest_sequence_, h.sequence);

  const int64_t t = static_cast<int64_t>(h.frame_index);
  uint64_t& stored = frame_sequence_[t];
  if (stored != kNone && stored > h.sequence) return;  // a newer copy of this frame is kept
  if (stored == kNone) ++frames_stored_;
  stored = h.sequence;
  const int N = header_.num_people;
  const int64_t T = header_.num_frames;
  scatter(frame.joints, joints_, N, T, t, kJointFloats);
  scatter(frame.qpos, qpos_, N, T, t, header_.nq);
  scatter(frame.qvel, qvel_, N, T, t, header_.nv);
  // frame.arrays holds, for each array, (N, k) values
  size_t offset = 0;
  for (size_t a = 0; a < arrays_.size(); ++a) {
    const size_t k = header_.frame_arrays[a].floats();
    for (int n = 0; n < N; ++n)
      std::copy_n(frame.arrays.begin() + offset + n * k, k, arrays_[a].begin() + (n * T + t) * k);
    offset += N * k;
  }
}

int64_t SceneRecorder::frames_missing() const { return header_.num_frames - frames_stored_; }

uint64_t SceneRecorder::missed_messages() const {
  if (sequences_.empty()) return 0;
  return highest_sequence_ - lowest_sequence_ + 1 - sequences_.size();
}

Scene SceneRecorder::scene() const {
  if (!complete()) {
    const auto first = std::find(frame_sequence_.begin(), frame_sequence_.end(), kNone);
    fail(where_, std::to_string(frames_missing()) + " of " + std::to_string(header_.num_frames) +
                     " frames never received, the first frame " +
                     std::to_string(first - frame_sequence_.begin()));
  }
  const int N = header_.num_people;
  const int64_t T = header_.num_frames;
  Scene scene;
  for (int n = 0; n < N; ++n) {
    Motion m(T, header_.fps);
    const auto begin = joints_.begin() + n * T * kJointFloats;
    std::copy(begin, begin + T * kJointFloats, m.p_W.begin());
    scene.people.push_back(std::move(m));
  }
  scene.texts = header_.texts;
  scene.seed = header_.seed;
  scene.model = header_.model;
  scene.source = header_.source;
  scene.extra_meta = header_.extra_meta;
  if (header_.nq > 0) {
    scene.extra_arrays["qpos"] = float32_array(qpos_, {N, T, header_.nq});
    scene.extra_arrays["qvel"] = float32_array(qvel_, {N, T, header_.nv});
  }
  if (!header_.qpos_names.empty()) scene.extra_meta["qpos_names"] = header_.qpos_names;
  if (!header_.qvel_names.empty()) scene.extra_meta["qvel_names"] = header_.qvel_names;
  if (!header_.humanoid_recipes.is_null())
    scene.extra_meta["humanoid_recipes"] = header_.humanoid_recipes;
  for (size_t a = 0; a < arrays_.size(); ++a) {
    std::vector<int64_t> shape = {N, T};
    for (int64_t d : header_.frame_arrays[a].shape) shape.push_back(d);
    scene.extra_arrays[header_.frame_arrays[a].name] = float32_array(arrays_[a], std::move(shape));
  }
  return scene;
}

}  // namespace umf::bridge
