#include "ffmpeg_pipe.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/mman.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include "umf/motion/error.h"

extern char** environ;

namespace umf {
namespace {

// Blocks SIGPIPE on this thread while alive, so that a write to a pipe whose reader has exited
// fails with EPIPE instead of killing the process; a SIGPIPE raised meanwhile is consumed.
class SigpipeGuard {
 public:
  SigpipeGuard() {
    sigemptyset(&pipe_);
    sigaddset(&pipe_, SIGPIPE);
    sigset_t pending;
    sigpending(&pending);
    was_pending_ = sigismember(&pending, SIGPIPE) == 1;
    pthread_sigmask(SIG_BLOCK, &pipe_, &old_);
  }
  ~SigpipeGuard() {
    if (!was_pending_) {
      const timespec zero{0, 0};
      while (sigtimedwait(&pipe_, nullptr, &zero) == SIGPIPE) {
      }
    }
    pthread_sigmask(SIG_SETMASK, &old_, nullptr);
  }
  SigpipeGuard(const SigpipeGuard&) = delete;
  SigpipeGuard& operator=(const SigpipeGuard&) = delete;

 private:
  sigset_t pipe_, old_;
  bool was_pending_ = false;
};

bool ask_ffmpeg_for_libx264() {
  FILE* out = ::popen("ffmpeg -hide_banner -encoders 2>/dev/null", "r");
  if (out == nullptr) return false;
  std::string text;
  char buffer[4096];
  for (size_t n; (n = std::fread(buffer, 1, sizeof buffer, out)) > 0;) text.append(buffer, n);
  ::pclose(out);
  return text.find(" libx264 ") != std::string::npos;
}

std::string errno_text(int error) { return std::strerror(error); }

}  // namespace

bool ffmpeg_has_libx264() {
  static const bool has = ask_ffmpeg_for_libx264();
  return has;
}

FfmpegPipe::FfmpegPipe(const std::vector<std::string>& args, const std::string& where)
    : where_(where) {
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0)
    fail(where_, "cannot run ffmpeg (pipe: " + errno_text(errno) + ")");
  stdin_fd_ = fds[1];
  stderr_fd_ = ::memfd_create("umf-ffmpeg-stderr", MFD_CLOEXEC);
  std::vector<char*> argv;
  argv.push_back(const_cast<char*>("ffmpeg"));
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  // dup2 clears close-on-exec on the child's 0 and 2; the write end stays closed in the child,
  // so ffmpeg sees end of input when this process closes it.
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, fds[0], 0);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  if (stderr_fd_ >= 0) posix_spawn_file_actions_adddup2(&actions, stderr_fd_, 2);
  const int error = ::posix_spawnp(&pid_, "ffmpeg", &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  ::close(fds[0]);
  if (error != 0) {
    pid_ = -1;
    ::close(stdin_fd_);
    if (stderr_fd_ >= 0) ::close(stderr_fd_);
    fail(where_, "cannot run ffmpeg (" + errno_text(error) + "; scripts/setup installs it)");
  }
}

FfmpegPipe::~FfmpegPipe() {
  if (stdin_fd_ >= 0) ::close(stdin_fd_);
  if (pid_ > 0) {
    ::kill(pid_, SIGTERM);
    wait_child();
  }
  if (stderr_fd_ >= 0) ::close(stderr_fd_);
}

void FfmpegPipe::write(std::span<const uint8_t> bytes) {
  SigpipeGuard guard;
  while (!bytes.empty()) {
    const ssize_t n = ::write(stdin_fd_, bytes.data(), bytes.size());
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const int error = errno;
      const int status = wait_child();
      const std::string message = last_message();
      fail(where_, "ffmpeg stopped reading its input (" + errno_text(error) + ", exit status " +
                       std::to_string(status) + ")" + (message.empty() ? "" : ": " + message));
    }
    bytes = bytes.subspan(static_cast<size_t>(n));
  }
}

void FfmpegPipe::finish() {
  ::close(stdin_fd_);
  stdin_fd_ = -1;
  const int status = wait_child();
  if (status != 0) {
    const std::string message = last_message();
    fail(where_, "ffmpeg failed (exit status " + std::to_string(status) + ")" +
                     (message.empty() ? "" : ": " + message));
  }
}

int FfmpegPipe::wait_child() {
  int status = 0;
  pid_t r;
  while ((r = ::waitpid(pid_, &status, 0)) < 0 && errno == EINTR) {
  }
  pid_ = -1;
  if (r < 0) return -1;
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  return WIFSIGNALED(status) ? 128 + WTERMSIG(status) : -1;
}

std::string FfmpegPipe::last_message() const {
  if (stderr_fd_ < 0) return "";
  std::string text;
  char buffer[4096];
  for (off_t at = 0;;) {
    const ssize_t n = ::pread(stderr_fd_, buffer, sizeof buffer, at);
    if (n <= 0) break;
    text.append(buffer, static_cast<size_t>(n));
    at += n;
  }
  while (!text.empty() && (text.back() == '\n' || text.back() == '\r' || text.back() == ' '))
    text.pop_back();
  const size_t start = text.find_last_of("\r\n");
  return start == std::string::npos ? text : text.substr(start + 1);
}

}  // namespace umf
