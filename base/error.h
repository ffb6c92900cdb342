// Error conventions shared by every module (see STYLE.md, "Errors").
//
//  - InputError: the user gave something bad (a file, a JSON field, an option).
//    The message names the file and the field and says what was expected. The CLI
//    prints it on one line and exits with code 2.
//  - RAYSPACE_CHECK: a programming error (a broken invariant). Throws
//    std::logic_error with the condition, the place and a message; exit code 1.
//
// Expected numerical outcomes (a point on a slit, a ray behind a camera) are not
// errors: they are std::optional or result structs.
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>

namespace rayspace {

class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The first line of a library's message (OpenCV's and others span several), for
// one-line errors; trailing spaces and '\r' dropped.
inline std::string FirstLine(const std::string& text) {
  std::string line = text.substr(0, text.find('\n'));
  while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
  return line;
}

namespace internal {
[[noreturn]] inline void CheckFailed(const char* condition, const char* file, int line,
                                     const std::string& message) {
  std::ostringstream out;
  out << "internal check failed: " << condition << " at " << file << ":" << line;
  if (!message.empty()) out << ": " << message;
  throw std::logic_error(out.str());
}
}  // namespace internal

}  // namespace rayspace

// RAYSPACE_CHECK(cond) or RAYSPACE_CHECK(cond, "message " << value).
#define RAYSPACE_CHECK(condition, ...)                                  \
  do {                                                                  \
    if (!(condition)) {                                                 \
      std::ostringstream rayspace_check_message_;                       \
      rayspace_check_message_ << "" __VA_OPT__(<< __VA_ARGS__);         \
      ::rayspace::internal::CheckFailed(#condition, __FILE__, __LINE__, \
                                        rayspace_check_message_.str()); \
    }                                                                   \
  } while (false)
