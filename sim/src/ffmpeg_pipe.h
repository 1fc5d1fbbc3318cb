// An ffmpeg child process fed through a pipe on its stdin (raw video frames), its stderr kept in
// memory for error messages. Private to umf::sim (render.cpp).
#pragma once

#include <sys/types.h>

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace umf {

// Whether this system's ffmpeg has the libx264 encoder (asked once: `ffmpeg -encoders`).
bool ffmpeg_has_libx264();

class FfmpegPipe {
 public:
  // Starts `ffmpeg args...` (found on PATH). `where` names the output in errors. Throws
  // Error("<where>: cannot run ffmpeg (...)") when it cannot be started.
  FfmpegPipe(const std::vector<std::string>& args, const std::string& where);
  // Without finish(): stops the child and waits for it (its output is the caller's to remove).
  ~FfmpegPipe();
  FfmpegPipe(const FfmpegPipe&) = delete;
  FfmpegPipe& operator=(const FfmpegPipe&) = delete;

  // Writes all bytes to ffmpeg's stdin. Throws Error("<where>: ffmpeg stopped reading: <its
  // last message>") when the pipe breaks (ffmpeg exited), never raising SIGPIPE.
  void write(std::span<const uint8_t> bytes);

  // Closes stdin and waits; throws Error("<where>: ffmpeg failed (exit status S): <its last
  // message>") unless it exits 0.
  void finish();

 private:
  std::string last_message() const;  // the last non-empty line ffmpeg wrote to stderr
  int wait_child();                  // exit status, or 128 + signal

  std::string where_;
  pid_t pid_ = -1;
  int stdin_fd_ = -1;   // write end of ffmpeg's stdin
  int stderr_fd_ = -1;  // memfd holding ffmpeg's stderr
};

}  // namespace umf
