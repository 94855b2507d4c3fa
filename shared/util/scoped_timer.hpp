#pragma once
// Wall time of a phase: `ScopedTimer t; ... t.seconds()` reads the time since t was made;
// `{ ScopedTimer t(total); ... }` adds the phase's seconds to `total` when t goes out of
// scope (once).
#include <chrono>

namespace fdem {

class ScopedTimer {
public:
  ScopedTimer() : start_(std::chrono::steady_clock::now()) {}
  explicit ScopedTimer(double& accumulate) : ScopedTimer() { accumulate_ = &accumulate; }
  ~ScopedTimer() {
    if (accumulate_) *accumulate_ += seconds();
  }
  ScopedTimer(const ScopedTimer&) = delete;
  ScopedTimer& operator=(const ScopedTimer&) = delete;

  double seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

private:
  std::chrono::steady_clock::time_point start_;
  double* accumulate_ = nullptr;
};

} // namespace fdem
