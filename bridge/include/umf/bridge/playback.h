// Real-time pacing of one scene's playback: which frames are due when, against absolute
// deadlines, with a rate multiplier, pause / resume, seek, loop and an as-fast-as-possible mode.
// Pure logic (the caller passes the clock's time), so the server's loop and the tests share it.
//
// Deadlines (why there is no drift): the n-th frame emitted since the last anchor is due at
//     t_anchor + n / (fps * rate)
// computed from the anchor every time, never by adding frame periods one after another, so an
// hour of 30 Hz playback ends on the hour to the clock's resolution. play, resume, seek and a
// rate change re-anchor at the current time; looping does not (the count n keeps running while
// the frame index wraps to 0).
//
// Sequence numbers count every frame emitted by this playback (0, 1, 2, ...; docs/PROTOCOL.md)
// across loops and seeks, so a subscriber can count what it missed.
#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <vector>

namespace umf::bridge {

using Clock = std::chrono::steady_clock;

inline constexpr double kMaxPlaybackRate = 100.0;

enum class PlaybackState {
  kStopped,  // not started, or stopped
  kPlaying,
  kPaused,
  kFinished,  // played the last frame without loop
};

const char* playback_state_name(PlaybackState state);  // "stopped", "playing", ...

struct DueFrame {
  int64_t frame = 0;      // frame index in [0, T)
  uint64_t sequence = 0;  // 0 for the first frame this playback emitted
  Clock::time_point deadline;
};

class Playback {
 public:
  // T frames at fps. Throws Error("playback: ...") for T < 1 or fps not in (0, 1000].
  Playback(int64_t num_frames, double fps);

  // Starts (or restarts) at frame `from`. rate: speed multiplier in (0, 100]; as_fast: ignore
  // the clock (every remaining frame is due at once). Throws Error for a rate or frame out of
  // range.
  void play(Clock::time_point now, double rate = 1.0, bool loop = false, int64_t from = 0,
            bool as_fast = false);
  void pause();                                     // no-op unless playing
  void resume(Clock::time_point now);               // no-op unless paused
  void seek(Clock::time_point now, int64_t frame);  // keeps the state; Error when out of range
  void set_rate(Clock::time_point now, double rate);
  void stop();

  // Appends the frames due at `now` (in order, at most max_frames) to `out` and advances past
  // them; returns how many. A playback that reaches the end without loop becomes kFinished
  // after emitting the last frame.
  int64_t take_due(Clock::time_point now, int64_t max_frames, std::vector<DueFrame>& out);

  // When the next frame is due (nothing when not playing; `now` or earlier when one is due).
  std::optional<Clock::time_point> next_deadline() const;

  PlaybackState state() const { return state_; }
  int64_t next_frame() const { return cursor_; }  // the frame the next take_due emits
  int64_t num_frames() const { return num_frames_; }
  double fps() const { return fps_; }
  double rate() const { return rate_; }
  bool loop() const { return loop_; }
  bool as_fast() const { return as_fast_; }
  uint64_t frames_emitted() const { return emitted_; }

 private:
  Clock::time_point deadline_of(uint64_t emitted) const;
  void anchor(Clock::time_point now);

  int64_t num_frames_;
  double fps_;
  PlaybackState state_ = PlaybackState::kStopped;
  double rate_ = 1.0;
  bool loop_ = false;
  bool as_fast_ = false;
  int64_t cursor_ = 0;
  uint64_t emitted_ = 0;         // frames emitted since construction (the sequence counter)
  uint64_t anchor_emitted_ = 0;  // emitted_ at the anchor
  Clock::time_point anchor_time_{};
};

}  // namespace umf::bridge
