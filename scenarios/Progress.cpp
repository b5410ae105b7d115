#include "Progress.hpp"

#include <unistd.h>

#include <cstdio>

namespace triax::cli {

Progress::Progress(std::int64_t total_steps, bool quiet)
    : total_(total_steps), quiet_(quiet), terminal_(::isatty(2) != 0), start_(Clock::now()), last_(start_) {}

void Progress::update(std::int64_t done, const std::string& extra) {
  if (quiet_) return;
  const auto now = Clock::now();
  // A terminal gets one line redrawn every second; a log file a new line every 10 s.
  if (now - last_ < std::chrono::seconds(terminal_ ? 1 : 10)) return;
  last_ = now;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double rate = elapsed > 0 ? static_cast<double>(done) / elapsed : 0.0;
  char how_far[96];
  if (total_ > 0) {
    const double left = rate > 0 ? static_cast<double>(total_ - done) / rate : 0.0;
    std::snprintf(how_far, sizeof how_far, "step %lld/%lld  %.0f steps/s  %.0f s left", static_cast<long long>(done),
                  static_cast<long long>(total_), rate, left);
  } else {
    std::snprintf(how_far, sizeof how_far, "step %lld  %.0f steps/s", static_cast<long long>(done), rate);
  }
  std::fprintf(stderr, "%s%s%s%s%s", terminal_ ? "\r" : "", how_far, extra.empty() ? "" : "  ", extra.c_str(),
               terminal_ ? "   " : "\n");
  std::fflush(stderr);
}

void Progress::finish(std::int64_t done) {
  if (quiet_) return;
  const double elapsed = std::chrono::duration<double>(Clock::now() - start_).count();
  std::fprintf(stderr, "%s%lld steps in %.1f s (%.0f steps/s)%s\n", terminal_ ? "\r" : "",
               static_cast<long long>(done), elapsed, elapsed > 0 ? static_cast<double>(done) / elapsed : 0.0,
               terminal_ ? "                                        " : "");
}

}  // namespace triax::cli
