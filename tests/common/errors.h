// The message of the umf::Error a callable throws, for tests of error texts.
#pragma once

#include <string>

#include "umf/motion/error.h"

namespace umf::test {

// What f() throws as umf::Error, or "no error" when it returns.
template <typename F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const umf::Error& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace umf::test
