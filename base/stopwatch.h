// Wall-clock seconds since a start time, for the timings in reports.
#pragma once

#include <chrono>

namespace rayspace {

using Clock = std::chrono::steady_clock;

// Seconds elapsed since `start` (steady clock).
inline double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

}  // namespace rayspace
