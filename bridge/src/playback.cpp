// Playback pacing against absolute deadlines (playback.h).
#include "umf/bridge/playback.h"

#include <cmath>
#include <string>

#include "umf/motion/error.h"

namespace umf::bridge {
namespace {

void check_rate(double rate) {
  if (!(rate > 0.0 && rate <= kMaxPlaybackRate))
    fail("playback", "rate " + std::to_string(rate) + " outside (0, 100]");
}

}  // namespace

const char* playback_state_name(PlaybackState state) {
  switch (state) {
    case PlaybackState::kStopped:
      return "stopped";
    case PlaybackState::kPlaying:
      return "playing";
    case PlaybackState::kPaused:
      return "paused";
    case PlaybackState::kFinished:
      return "finished";
  }
  return "stopped";
}

Playback::Playback(int64_t num_frames, double fps) : num_frames_(num_frames), fps_(fps) {
  if (num_frames < 1) fail("playback", "a scene needs at least one frame");
  if (!(fps > 0.0 && fps <= 1000.0)) fail("playback", "fps must lie in (0, 1000]");
}

void Playback::anchor(Clock::time_point now) {
  anchor_time_ = now;
  anchor_emitted_ = emitted_;
}

Clock::time_point Playback::deadline_of(uint64_t emitted) const {
  const double seconds = static_cast<double>(emitted - anchor_emitted_) / (fps_ * rate_);
  return anchor_time_ +
         std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
}

void Playback::play(Clock::time_point now, double rate, bool loop, int64_t from, bool as_fast) {
  check_rate(rate);
  if (from < 0 || from >= num_frames_)
    fail("playback",
         "frame " + std::to_string(from) + " outside [0, " + std::to_string(num_frames_ - 1) + "]");
  rate_ = rate;
  loop_ = loop;
  as_fast_ = as_fast;
  cursor_ = from;
  state_ = PlaybackState::kPlaying;
  anchor(now);
}

void Playback::pause() {
  if (state_ != PlaybackState::kPlaying) return;
  state_ = PlaybackState::kPaused;
}

void Playback::resume(Clock::time_point now) {
  if (state_ != PlaybackState::kPaused) return;
  state_ = PlaybackState::kPlaying;
  anchor(now);  // the next frame is due now, the rest one period apart
}

void Playback::seek(Clock::time_point now, int64_t frame) {
  if (frame < 0 || frame >= num_frames_)
    fail("playback", "frame " + std::to_string(frame) + " outside [0, " +
                         std::to_string(num_frames_ - 1) + "]");
  cursor_ = frame;
  if (state_ == PlaybackState::kFinished) state_ = PlaybackState::kPaused;
  anchor(now);
}

void Playback::set_rate(Clock::time_point now, double rate) {
  check_rate(rate);
  // re-anchor at the next frame's deadline: it keeps its time, the later ones follow at the new
  // rate (resume re-anchors anyway when paused)
  const Clock::time_point next = state_ == PlaybackState::kPlaying ? deadline_of(emitted_) : now;
  rate_ = rate;
  anchor(next);
}

void Playback::stop() {
  state_ = PlaybackState::kStopped;
  cursor_ = 0;
}

int64_t Playback::take_due(Clock::time_point now, int64_t max_frames, std::vector<DueFrame>& out) {
  int64_t taken = 0;
  while (state_ == PlaybackState::kPlaying && taken < max_frames) {
    const Clock::time_point deadline = as_fast_ ? now : deadline_of(emitted_);
    if (deadline > now) break;
    out.push_back({cursor_, emitted_, deadline});
    ++emitted_;
    ++taken;
    if (++cursor_ < num_frames_) continue;
    if (loop_) {
      cursor_ = 0;
    } else {
      cursor_ = num_frames_ - 1;
      state_ = PlaybackState::kFinished;
    }
  }
  return taken;
}

std::optional<Clock::time_point> Playback::next_deadline() const {
  if (state_ != PlaybackState::kPlaying) return std::nullopt;
  if (as_fast_) return anchor_time_;
  return deadline_of(emitted_);
}

}  // namespace umf::bridge
