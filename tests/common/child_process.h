// A child process for cross-process tests (a real `umf serve`): started with its stdout on a
// pipe, read line by line, signalled and reaped. The destructor kills a child still running.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <optional>
#include <string>
#include <vector>

namespace umf::test {

class ChildProcess {
 public:
  // Starts `program args...` (no shell); stderr goes to `stderr_file`.
  ChildProcess(const std::string& program, const std::vector<std::string>& args,
               const std::string& stderr_file);
  ~ChildProcess();
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  // The next line of stdout (without the newline), or nullopt at end of output or timeout.
  std::optional<std::string> read_line(std::chrono::milliseconds timeout);
  // Sends a signal (SIGTERM, SIGINT, ...).
  void signal(int sig);
  // Waits for the exit; returns the exit code, 128 + signal when killed, -1 on timeout.
  int wait(std::chrono::milliseconds timeout);
  pid_t pid() const { return pid_; }

 private:
  pid_t pid_ = -1;
  int stdout_fd_ = -1;
  std::string buffer_;
  bool reaped_ = false;
};

// The data and control endpoints from `umf serve`'s first line ("umf serve: data on X, control
// on Y..."), empty strings when the line is not that.
struct ServeEndpoints {
  std::string pub, ctl;
};
ServeEndpoints parse_serve_line(const std::string& line);

}  // namespace umf::test
