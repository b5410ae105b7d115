#pragma once
// How many threads a step runs with: all the simulation has, unless one runs faster (a machine
// shared with other busy processes, where the thread a step waits for may have lost its core).
// A trial every kPeriod steps times kTrial steps on one thread and kTrial on all, and the faster
// count runs until the next trial. The results do not depend on it: a step's sums are the same
// for any thread count. Internal to the granular library.
#include <cstdint>

namespace triax::detail {

class ThreadTuner {
 public:
  static constexpr std::int64_t kPeriod = 4000, kTrialStart = 100, kTrial = 30;

  explicit ThreadTuner(int threads = 1) : threads_(threads), chosen_(threads) {}

  // The thread count for the next step.
  int threadsForStep() const {
    if (threads_ == 1) return 1;
    const std::int64_t at = step_ % kPeriod;
    if (at >= kTrialStart && at < kTrialStart + kTrial) return 1;
    if (at >= kTrialStart + kTrial && at < kTrialStart + 2 * kTrial) return threads_;
    return chosen_;
  }

  // That step took `seconds` of wall time.
  void stepTook(double seconds) {
    const std::int64_t at = step_++ % kPeriod;
    if (threads_ == 1) return;
    if (at == kTrialStart) one_ = all_ = 0.0;
    if (at >= kTrialStart && at < kTrialStart + kTrial) one_ += seconds;
    if (at >= kTrialStart + kTrial && at < kTrialStart + 2 * kTrial) all_ += seconds;
    if (at == kTrialStart + 2 * kTrial - 1) chosen_ = one_ < all_ ? 1 : threads_;
  }

 private:
  int threads_, chosen_;
  std::int64_t step_ = 0;
  double one_ = 0.0, all_ = 0.0;  // the trial's steps on one thread and on all [s]
};

}  // namespace triax::detail
