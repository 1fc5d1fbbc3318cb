// Errors of the motion library.
//
// Libraries never exit: bad user or file input is thrown as umf::Error with a one-line message
// that names the input and the problem ("cmu.bvh: line 12: expected OFFSET, got 'CHANNELS'").
// The CLI catches it, prints it and owns the exit code. Internal invariants use assert.
#pragma once

#include <stdexcept>
#include <string>

namespace umf {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

// Throws Error("<where>: <what>").
[[noreturn]] inline void fail(const std::string& where, const std::string& what) {
  throw Error(where + ": " + what);
}

}  // namespace umf
