#include "io/progress.h"

#include <unistd.h>

#include <cstdio>

namespace rayspace::io {
namespace {
std::atomic<bool> globally_quiet{false};
}  // namespace

void Progress::SetGloballyQuiet(bool quiet) { globally_quiet = quiet; }
bool Progress::GloballyQuiet() { return globally_quiet; }

Progress::Progress(std::string label, int64_t total, bool quiet)
    : label_(std::move(label)),
      total_(total > 0 ? total : 1),
      enabled_(!quiet && !globally_quiet && ::isatty(STDERR_FILENO) == 1),
      start_(std::chrono::steady_clock::now()) {}

Progress::~Progress() {
  if (!enabled_) return;
  Draw(total_);
  std::fputc('\n', stderr);
}

void Progress::Advance(int64_t count) {
  const int64_t done = done_ += count;
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  std::unique_lock lock(draw_mutex_, std::try_to_lock);
  if (!lock.owns_lock() || now - last_draw_ < std::chrono::milliseconds(100)) return;
  last_draw_ = now;
  Draw(done);
}

void Progress::Draw(int64_t done) {
  constexpr int kWidth = 30;
  const double fraction = std::min(1.0, static_cast<double>(done) / static_cast<double>(total_));
  const int filled = static_cast<int>(fraction * kWidth);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  std::fprintf(stderr, "\r%s [%.*s%*s] %3d%% %.1fs", label_.c_str(), filled,
               "==============================", kWidth - filled, "",
               static_cast<int>(fraction * 100), seconds);
  std::fflush(stderr);
}

}  // namespace rayspace::io
