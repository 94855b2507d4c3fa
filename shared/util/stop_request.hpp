#pragma once
// SIGINT and SIGTERM as a request to stop at the next point where stopping is clean (the
// solver: after a whole step, with a checkpoint when checkpointing is on), instead of
// killing the process mid-step. While a StopRequest lives, the first signal is recorded;
// a second one of the same kind kills as before (a user who presses Ctrl-C twice means
// it). A signal the process was started with ignored stays ignored. The previous
// handlers are restored when it ends.

#include <csignal>

namespace fdem {

class StopRequest {
public:
  StopRequest();
  ~StopRequest();
  StopRequest(const StopRequest&) = delete;
  StopRequest& operator=(const StopRequest&) = delete;

  // 0, or the number of the signal received.
  int signal() const;
  // "SIGINT", "SIGTERM"
  static const char* name(int signal);

private:
  struct sigaction old_int_ {
  }, old_term_{};
};

} // namespace fdem
