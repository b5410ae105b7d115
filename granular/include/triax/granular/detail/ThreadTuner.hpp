#pragma once
// How many threads a step runs with: all the simulation has, unless one runs faster (a machine
// shared with other busy processes, where the thread a step waits for may have lost its core).
// A trial every kPeriod steps runs kTrial steps on one thread, then kTrial on all, and the count
// with the shorter median step runs until the next trial (medians: a step that remakes the
// contact list takes several times as long as the others, and the first steps after a switch
// still meet the idle threads spinning). The results do not depend on it: a
// step's sums are the same for any thread count. Internal to the granular library.
#include <algorithm>
#include <array>
#include <cstdint>

namespace triax::detail {

class ThreadTuner {
 public:
  static constexpr std::int64_t kPeriod = 4000, kTrialStart = 20, kTrial = 20;

  explicit ThreadTuner(int threads = 1) : threads_(threads), chosen_(threads) {}

  // The thread count for the next step.
  int threadsForStep() const {
    if (threads_ == 1) return 1;
    const std::int64_t k = step_ % kPeriod - kTrialStart;
    if (k >= 0 && k < 2 * kTrial) return k < kTrial ? 1 : threads_;
    return chosen_;
  }

  // That step took `seconds` of wall time.
  void stepTook(double seconds) {
    const std::int64_t k = step_++ % kPeriod - kTrialStart;
    if (threads_ == 1 || k < 0 || k >= 2 * kTrial) return;
    (k < kTrial ? one_ : all_)[static_cast<std::size_t>(k % kTrial)] = seconds;
    if (k == 2 * kTrial - 1) chosen_ = median(one_) < median(all_) ? 1 : threads_;
  }

 private:
  using Times = std::array<double, kTrial>;
  static double median(Times t) {
    std::nth_element(t.begin(), t.begin() + kTrial / 2, t.end());
    return t[kTrial / 2];
  }

  int threads_, chosen_;
  std::int64_t step_ = 0;
  Times one_{}, all_{};  // the trial's steps on one thread and on all [s]
};

}  // namespace triax::detail
