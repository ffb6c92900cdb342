// A progress bar on stderr, drawn only when stderr is a terminal and not quiet.
// Thread-safe: Advance may be called from TBB workers.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>

namespace rayspace::io {

class Progress {
 public:
  Progress(std::string label, int64_t total, bool quiet);
  ~Progress();  // finishes the line
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  void Advance(int64_t count = 1);
  bool enabled() const { return enabled_; }

  // Process-wide switch set by the CLI's --quiet; Progress objects created while
  // it is on are silent.
  static void SetGloballyQuiet(bool quiet);
  static bool GloballyQuiet();

 private:
  void Draw(int64_t done);

  std::string label_;
  int64_t total_;
  bool enabled_;
  std::atomic<int64_t> done_{0};
  std::mutex draw_mutex_;
  std::chrono::steady_clock::time_point last_draw_;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace rayspace::io
