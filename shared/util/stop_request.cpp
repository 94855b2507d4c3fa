#include "shared/util/stop_request.hpp"

namespace fdem {

namespace {

volatile std::sig_atomic_t received = 0;

extern "C" void record_stop(int sig) {
  if (received != 0) {
    // The second request: the default action, now.
    std::signal(sig, SIG_DFL);
    std::raise(sig);
    return;
  }
  received = sig;
}

} // namespace

StopRequest::StopRequest() {
  received = 0;
  struct sigaction sa {};
  sa.sa_handler = record_stop;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART; // a write interrupted by the signal goes on
  sigaction(SIGINT, &sa, &old_int_);
  sigaction(SIGTERM, &sa, &old_term_);
  // A signal ignored when the program started stays ignored: a shell without job control
  // starts background jobs with SIGINT ignored so that Ctrl-C reaches only the foreground.
  if (old_int_.sa_handler == SIG_IGN) sigaction(SIGINT, &old_int_, nullptr);
  if (old_term_.sa_handler == SIG_IGN) sigaction(SIGTERM, &old_term_, nullptr);
}

StopRequest::~StopRequest() {
  sigaction(SIGINT, &old_int_, nullptr);
  sigaction(SIGTERM, &old_term_, nullptr);
}

int StopRequest::signal() const {
  return received;
}

const char* StopRequest::name(int signal) {
  return signal == SIGINT ? "SIGINT" : signal == SIGTERM ? "SIGTERM" : "a signal";
}

} // namespace fdem
