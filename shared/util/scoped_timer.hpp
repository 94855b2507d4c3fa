#pragma once
// Wall-clock timing of a phase, on the steady clock (never jumps with the system time):
//
//   const ScopedTimer t;                  // starts now
//   ...; log::info(t.seconds(), " s");    // elapsed so far, as often as wanted
//
//   { const ScopedTimer t(rec.seconds_packing); ...; }   // adds the phase's seconds to
//                                                        // rec.seconds_packing on leaving
//                                                        // the scope, once, also on a throw
//
// Timings are reported only: results never depend on them.

#include <chrono>

namespace fdem {

class ScopedTimer {
public:
  using Clock = std::chrono::steady_clock;

  ScopedTimer() = default;
  // `accumulate` must outlive the timer.
  explicit ScopedTimer(double& accumulate) : accumulate_(&accumulate) {}
  ~ScopedTimer() {
    if (accumulate_) *accumulate_ += seconds();
  }
  // Not copyable: a copy would add the same phase twice.
  ScopedTimer(const ScopedTimer&) = delete;
  ScopedTimer& operator=(const ScopedTimer&) = delete;

  double seconds() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }

private:
  Clock::time_point start_ = Clock::now();
  double* accumulate_ = nullptr;
};

} // namespace fdem
