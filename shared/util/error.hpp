#pragma once
// Two kinds of checks: FDEM_ASSERT for internal invariants (debug
// builds only), and exceptions that carry context for everything a user can get
// wrong. Programs map InputError to exit code 2 and RuntimeError to exit code 1
// (see main_guard.hpp).

#include <cassert>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

namespace fdem {

// Bad usage or bad input: a file that does not parse, a value out of range, a
// broken shell. The message is one line: what, where, what is allowed.
class InputError : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

// A failure while computing on good input: non-convergence, an inverted
// element, an I/O error mid-run.
class RuntimeError : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

// A run stopped on request (SIGINT, SIGTERM) at a point where it could stop cleanly;
// programs exit with 128 + the signal's number, as a shell reports a signal.
class Interrupted : public std::runtime_error {
public:
  Interrupted(int signal, const std::string& what) : std::runtime_error(what), signal_(signal) {}
  int signal() const { return signal_; }

private:
  int signal_;
};

// Concatenates anything streamable; the project's one message builder (GCC 12
// has no <format>).
template <class... Args>
std::string cat(Args&&... args) {
  std::ostringstream os;
  os.precision(10);
  (os << ... << std::forward<Args>(args));
  return os.str();
}

template <class... Args>
[[noreturn]] void throw_input(Args&&... args) {
  throw InputError(cat(std::forward<Args>(args)...));
}

template <class... Args>
[[noreturn]] void throw_runtime(Args&&... args) {
  throw RuntimeError(cat(std::forward<Args>(args)...));
}

} // namespace fdem

#define FDEM_ASSERT(cond) assert(cond)
