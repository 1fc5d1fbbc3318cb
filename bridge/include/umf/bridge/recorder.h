// Rebuilding a scene from its stream: the scene header plus frame messages, in any order and
// possibly with gaps.
//
// Gaps are counted by sequence number: over the received range [lowest, highest] every number
// not received is a lost message (a late frame fills its gap, so the count is final once the
// stream ends). Frames are kept by frame index; a frame received twice (a looping playback)
// keeps the later sequence's copy, which carries the same values.
//
// The rebuilt scene has the header's texts, seed, model, source and extra_meta, every person's
// joints at the header's fps, and, for a retargeted stream, the extra arrays "qpos" (N, T, nq)
// and "qvel" (N, T, nv) float32 with extra_meta "qpos_names" / "qvel_names" /
// "humanoid_recipes", plus the header's frame_arrays (N, T, ...) float32: a full playback
// records to the source scene file bit for bit (unless the header lists arrays as not_streamed).
#pragma once

#include <cstdint>
#include <string>
#include <unordered_set>
#include <vector>

#include "umf/bridge/protocol.h"

namespace umf::bridge {

class SceneRecorder {
 public:
  // `where` labels errors ("tcp://127.0.0.1:5556 scene s1").
  SceneRecorder(SceneHeader header, std::string where);

  // Stores a frame; throws Error when it does not fit the header (people, nq / nv, frame index).
  void add(const DecodedFrame& frame);

  const SceneHeader& header() const { return header_; }
  uint64_t frames_received() const { return received_; }  // messages, duplicates included
  int64_t frames_missing() const;                         // frame indexes never received
  uint64_t missed_messages() const;                       // sequence gaps, see above
  bool complete() const { return frames_missing() == 0; }

  // The scene; throws Error naming the first missing frame unless complete().
  Scene scene() const;

 private:
  SceneHeader header_;
  std::string where_;
  std::vector<float> joints_;               // (N, T, 22, 3)
  std::vector<float> qpos_;                 // (N, T, nq)
  std::vector<float> qvel_;                 // (N, T, nv)
  std::vector<std::vector<float>> arrays_;  // per frame array: (N, T, k)
  std::vector<uint64_t> frame_sequence_;    // per frame index: sequence stored, or kNone
  std::unordered_set<uint64_t> sequences_;  // distinct sequence numbers received
  uint64_t lowest_sequence_ = 0, highest_sequence_ = 0;
  uint64_t received_ = 0;
  int64_t frames_stored_ = 0;
};

}  // namespace umf::bridge
