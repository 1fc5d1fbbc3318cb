// Tests for playback.cpp: frames fall due on absolute deadlines (an hour of 30 Hz ends on the
// hour), rate, pause / resume, seek, loop with running sequence numbers, as-fast mode, finish,
// stop, bounded bursts, and bad arguments.
#include "umf/bridge/playback.h"

#include <gtest/gtest.h>

#include "errors.h"

namespace umf::bridge {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;

const Clock::time_point t0 = Clock::time_point() + seconds(1000);

std::vector<DueFrame> take(Playback& p, Clock::time_point now, int64_t max = 1000000) {
  std::vector<DueFrame> out;
  p.take_due(now, max, out);
  return out;
}

TEST(PlaybackTest, FramesFallDueOnTheirDeadlines) {
  Playback p(100, 30.0);
  EXPECT_EQ(p.state(), PlaybackState::kStopped);
  EXPECT_FALSE(p.next_deadline());
  p.play(t0);
  std::vector<DueFrame> due = take(p, t0);
  ASSERT_EQ(due.size(), 1u);  // frame 0 at once
  EXPECT_EQ(due[0].frame, 0);
  EXPECT_EQ(due[0].sequence, 0u);
  EXPECT_TRUE(take(p, t0 + milliseconds(33)).empty());  // frame 1 is due at 33.3 ms
  due = take(p, t0 + milliseconds(34));
  ASSERT_EQ(due.size(), 1u);
  EXPECT_EQ(due[0].frame, 1);
  due = take(p, t0 + milliseconds(1000));  // frames 2..30 (frame 30 at exactly 1 s)
  ASSERT_EQ(due.size(), 29u);
  EXPECT_EQ(due.back().frame, 30);
  EXPECT_EQ(due.back().deadline, t0 + seconds(1));
  EXPECT_EQ(p.next_frame(), 31);
  EXPECT_GT(*p.next_deadline(), t0 + seconds(1));
  EXPECT_LT(*p.next_deadline(), t0 + seconds(1) + milliseconds(34));
}

TEST(PlaybackTest, NoDriftOverAnHourOfLoopedPlayback) {
  Playback p(90, 30.0);  // 3 s, looped 1200 times
  p.play(t0, 1.0, /*loop=*/true);
  std::vector<DueFrame> due;
  for (int minute = 1; minute <= 60; ++minute)
    p.take_due(t0 + std::chrono::minutes(minute), 1 << 30, due);
  ASSERT_EQ(due.size(), 108001u);  // frames at 0, 1/30 s, ..., 3600 s
  EXPECT_EQ(due.back().deadline, t0 + std::chrono::hours(1));
  EXPECT_EQ(due.back().sequence, 108000u);
  EXPECT_EQ(due.back().frame, 108000 % 90);
  for (size_t k = 1; k < due.size(); ++k) {
    ASSERT_EQ(due[k].sequence, due[k - 1].sequence + 1);
    ASSERT_EQ(due[k].frame, (due[k - 1].frame + 1) % 90);
  }
}

TEST(PlaybackTest, RateScalesTheClock) {
  Playback p(100, 30.0);
  p.play(t0, 2.0);
  EXPECT_EQ(take(p, t0 + seconds(1)).size(), 61u);  // 60 frames per second at rate 2
  p.set_rate(t0 + seconds(1), 0.5);
  EXPECT_EQ(take(p, t0 + seconds(3)).size(), 30u);  // then 15 per second (next due at 1 s + 1/60)
}

TEST(PlaybackTest, PauseResumeSeek) {
  Playback p(100, 10.0);
  p.play(t0);
  EXPECT_EQ(take(p, t0 + milliseconds(450)).size(), 5u);  // frames 0..4
  p.pause();
  EXPECT_EQ(p.state(), PlaybackState::kPaused);
  EXPECT_TRUE(take(p, t0 + seconds(10)).empty());
  EXPECT_FALSE(p.next_deadline());
  p.resume(t0 + seconds(10));  // frame 5 due at once, then every 100 ms
  std::vector<DueFrame> due = take(p, t0 + seconds(10) + milliseconds(150));
  ASSERT_EQ(due.size(), 2u);
  EXPECT_EQ(due[0].frame, 5);
  EXPECT_EQ(due[0].sequence, 5u);
  p.seek(t0 + seconds(11), 80);
  due = take(p, t0 + seconds(11));
  ASSERT_EQ(due.size(), 1u);
  EXPECT_EQ(due[0].frame, 80);
  EXPECT_EQ(due[0].sequence, 7u);  // sequence numbers keep counting across a seek
}

TEST(PlaybackTest, FinishesWithoutLoopAndStops) {
  Playback p(5, 30.0);
  p.play(t0, 1.0, false, 2);
  std::vector<DueFrame> due = take(p, t0 + seconds(5));
  ASSERT_EQ(due.size(), 3u);  // frames 2, 3, 4
  EXPECT_EQ(due.back().frame, 4);
  EXPECT_EQ(p.state(), PlaybackState::kFinished);
  EXPECT_TRUE(take(p, t0 + seconds(6)).empty());
  p.seek(t0 + seconds(6), 0);  // a finished playback can be sought and resumed
  EXPECT_EQ(p.state(), PlaybackState::kPaused);
  p.resume(t0 + seconds(6));
  EXPECT_EQ(take(p, t0 + seconds(6)).size(), 1u);
  p.stop();
  EXPECT_EQ(p.state(), PlaybackState::kStopped);
  EXPECT_EQ(p.next_frame(), 0);
  EXPECT_STREQ(playback_state_name(p.state()), "stopped");
}

TEST(PlaybackTest, AsFastAsPossibleInBoundedBursts) {
  Playback p(1000, 30.0);
  p.play(t0, 1.0, false, 0, /*as_fast=*/true);
  EXPECT_EQ(*p.next_deadline(), t0);
  EXPECT_EQ(take(p, t0, 256).size(), 256u);  // the caller bounds a burst
  EXPECT_EQ(take(p, t0, 1 << 20).size(), 744u);
  EXPECT_EQ(p.state(), PlaybackState::kFinished);
  EXPECT_EQ(p.frames_emitted(), 1000u);
}

TEST(PlaybackTest, BadArgumentsThrow) {
  EXPECT_EQ(test::error_of([] { Playback(0, 30.0); }),
            "playback: a scene needs at least one frame");
  EXPECT_EQ(test::error_of([] { Playback(10, 0.0); }), "playback: fps must lie in (0, 1000]");
  Playback p(10, 30.0);
  EXPECT_NE(test::error_of([&] { p.play(t0, 0.0); }).find("rate 0"), std::string::npos);
  EXPECT_NE(test::error_of([&] { p.play(t0, 101.0); }).find("outside (0, 100]"), std::string::npos);
  EXPECT_EQ(test::error_of([&] { p.play(t0, 1.0, false, 10); }),
            "playback: frame 10 outside [0, 9]");
  EXPECT_EQ(test::error_of([&] { p.seek(t0, -1); }), "playback: frame -1 outside [0, 9]");
  EXPECT_EQ(p.state(), PlaybackState::kStopped);  // nothing changed
}

}  // namespace
}  // namespace umf::bridge
