// ErrorOf(f): the message of the InputError that f() throws, or "(no error)".
// Shared by the test folders.
#pragma once

#include <string>

#include "base/error.h"

namespace rayspace::test_support {

template <typename F>
std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const InputError& error) {
    return error.what();
  }
  return "(no error)";
}

}  // namespace rayspace::test_support
