#pragma once
// A progress line on stderr for long runs: how far, how fast, how long to go.
#include <chrono>
#include <cstdint>
#include <string>

namespace triax::cli {

class Progress {
 public:
  // total_steps <= 0: not known in advance (no time left is shown).
  Progress(std::int64_t total_steps, bool quiet);
  // Prints at most about once a second; extra is appended (e.g. "strain 1.2 %").
  void update(std::int64_t steps_done, const std::string& extra = {});
  void finish(std::int64_t steps_done);
  void setTotal(std::int64_t total_steps) { total_ = total_steps; }
  // Counts time from now (the work before, such as a settling phase, is not in the speed).
  void restart() { start_ = last_ = Clock::now(); }

 private:
  using Clock = std::chrono::steady_clock;
  std::int64_t total_;
  bool quiet_;
  bool terminal_;  // stderr is a terminal: redraw one line
  Clock::time_point start_, last_;
};

}  // namespace triax::cli
