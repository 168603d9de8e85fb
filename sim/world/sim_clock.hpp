#pragma once
#include <cstdint>

namespace cocarry::sim {

// Simulated time as an integer count of fixed physics steps, so that time never
// accumulates rounding error and two runs with the same seed step identically.
class SimClock {
 public:
  explicit SimClock(double step_s) : step_s_(step_s) {}
  void tick() { ++steps_; }
  std::int64_t steps() const { return steps_; }
  double step_s() const { return step_s_; }
  double now_s() const { return static_cast<double>(steps_) * step_s_; }

 private:
  double step_s_;
  std::int64_t steps_ = 0;
};

}  // namespace cocarry::sim
