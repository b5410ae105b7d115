#pragma once
// How many threads a step runs with: all the simulation has, unless one runs faster (a machine
// shared with other busy processes, where the thread a step waits for may have lost its core).
// It times its first kWindow steps on one thread, then runs all threads, watching the median step of
// each kWindow steps: where that is plainly longer than one thread's (kMargin), one thread runs,
// and all are tried again after a wait that doubles with each failed try (kPeriod up to
// kMaxPeriod steps), so that a busy neighbour costs little and its end is found. Medians: a step
// that remakes the contact list takes several times as long as the others. A try is judged on
// its steps after the first window too: a thread that has slept is favoured by the scheduler for
// a while, so all threads' first steps after one thread's can look faster than they will be.
// The results do not depend on it: a step's sums are the same for any thread count. Internal to
// the granular library.
#include <algorithm>
#include <array>
#include <cstdint>

namespace triax::detail {

class ThreadTuner {
 public:
  static constexpr std::int64_t kWindow = 10, kPeriod = 4000, kMaxPeriod = 64000;
  static constexpr double kMargin = 0.85;

  explicit ThreadTuner(int threads = 1) : threads_(threads), chosen_(threads), timing_one_(threads > 1) {}

  // The thread count for the next step.
  int threadsForStep() const { return timing_one_ ? 1 : chosen_; }

  // That step took `seconds` of wall time.
  void stepTook(double seconds) {
    ++step_;
    if (threads_ == 1) return;
    window_[static_cast<std::size_t>(seen_++ % kWindow)] = seconds;
    if (seen_ % kWindow == 0) {
      const double median = medianOf(window_);
      if (timing_one_ || chosen_ == 1) one_ = median;  // one thread's step, kept current
      if (timing_one_) {
        timing_one_ = false, chosen_ = threads_, seen_ = 0;  // now all threads, watched
        return;
      }
      if (chosen_ == threads_ && median * kMargin > one_) {  // all threads plainly slower
        chosen_ = 1;
        next_try_ = step_ + period_;
        period_ = std::min(2 * period_, kMaxPeriod);
      } else if (chosen_ == threads_ && seen_ >= 2 * kWindow) {
        period_ = kPeriod;  // a try that held
      }
    }
    if (chosen_ == 1 && step_ >= next_try_) chosen_ = threads_, seen_ = 0;
  }

 private:
  using Window = std::array<double, kWindow>;
  static double medianOf(Window t) {
    std::nth_element(t.begin(), t.begin() + kWindow / 2, t.end());
    return t[kWindow / 2];
  }

  int threads_, chosen_;
  bool timing_one_;              // the steps run on one thread to time it
  std::int64_t step_ = 0, seen_ = 0, next_try_ = 0, period_ = kPeriod;
  double one_ = 0.0;             // one thread's median step [s]; 0 until timed
  Window window_{};              // the last steps' times [s]
};

}  // namespace triax::detail
