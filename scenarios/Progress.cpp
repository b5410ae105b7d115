#include "Progress.hpp"

#include <cstdio>

namespace triax::cli {

Progress::Progress(std::int64_t total_steps, bool quiet)
    : total_(total_steps), quiet_(quiet), start_(Clock::now()), last_(start_) {}

void Progress::update(std::int64_t done, const std::string& extra) {
  if (quiet_) return;
  const auto now = Clock::now();
  if (now - last_ < std::chrono::seconds(1)) return;
  last_ = now;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double rate = elapsed > 0 ? static_cast<double>(done) / elapsed : 0.0;
  const double left = rate > 0 ? static_cast<double>(total_ - done) / rate : 0.0;
  std::fprintf(stderr, "\rstep %lld/%lld  %.0f steps/s  %.0f s left%s%s   ", static_cast<long long>(done),
               static_cast<long long>(total_), rate, left, extra.empty() ? "" : "  ", extra.c_str());
  std::fflush(stderr);
}

void Progress::finish(std::int64_t done) {
  if (quiet_) return;
  const double elapsed = std::chrono::duration<double>(Clock::now() - start_).count();
  std::fprintf(stderr, "\r%lld steps in %.1f s (%.0f steps/s)%40s\n", static_cast<long long>(done), elapsed,
               elapsed > 0 ? static_cast<double>(done) / elapsed : 0.0, "");
}

}  // namespace triax::cli
