#pragma once
// A progress bar with ETA for long loops:
//
//   fdem::Progress bar("packing", n_sweeps);
//   for (...) { ...; bar.tick(); }     // or bar.update(done)
//   bar.finish();                      // also done by the destructor
//
// On a terminal (the log stream is stderr and stderr is a TTY) one line is
// redrawn in place with '\r', at most every redraw_interval (0.1 s: ≤ 10 Hz):
//
//   packing [##########----------]  50.0%  500/1000  2.0s elapsed, ETA 2.0s
//
// When not on a terminal (a pipe, a file, a CI log) nothing is drawn during
// the loop and finish() writes one line through the log at info level:
//
//   [    4.012 s] info: packing: 1000/1000 in 4.0s
//
// Below info level (FDEM_LOG_LEVEL=warn, tests) the bar is silent.
//
// ETA = elapsed × (total − done) / done: the mean rate so far, unknown until
// something is done.
//
// Cost: tick()/update() are an add and a compare (~1 ns); the clock is read
// only when `done` has advanced by `stride`, the stride adapting (doubling or
// halving) so that reads are 1 to 20 ms apart whatever the loop's speed. So
// the display (and its ETA) changes only when `done` advances.
//
// Threads: a Progress is not thread-safe. Inside an OpenMP loop, count in a
// std::atomic and let one thread report it:
//   #pragma omp parallel for
//   for (...) { ...; if (++done % 64 == 0 && omp_get_thread_num() == 0) bar.update(done); }
// Log messages from any thread are safe: the logger clears the bar's line
// first and the bar redraws on its next update.

#include <cstdint>
#include <functional>
#include <iosfwd>
#include <optional>
#include <string>

namespace fdem {

class Progress {
public:
  struct Options {
    // Where to draw: nullptr = the log stream (stderr), sharing its lock.
    std::ostream* out = nullptr;
    // Draw the in-place bar? Unset: when `out` is null and stderr is a TTY.
    std::optional<bool> tty;
    // Monotonic seconds; unset: std::chrono::steady_clock. Injectable for tests.
    std::function<double()> clock;
    double redraw_interval = 0.1;
    int bar_width = 20;
  };

  Progress(std::string label, std::int64_t total);
  Progress(std::string label, std::int64_t total, Options options);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  void tick(std::int64_t n = 1) {
    done_ += n;
    if (done_ >= next_poll_) poll();
  }
  void update(std::int64_t done) {
    done_ = done;
    if (done_ >= next_poll_) poll();
  }
  // Draws the final state (terminal) or writes the one summary line (not a
  // terminal); later calls do nothing.
  void finish();

  std::int64_t done() const { return done_; }
  std::int64_t total() const { return total_; }
  // Number of clock reads so far (for tests of the stride).
  std::int64_t clock_reads() const { return clock_reads_; }

  // The bar's text at time `now` (seconds on this bar's clock).
  std::string line(double now) const;

  // Remaining seconds at the mean rate so far; nullopt until done > 0.
  static std::optional<double> eta(double elapsed, std::int64_t done, std::int64_t total);
  // "850ms", "12.3s", "4m05s", "2h03m".
  static std::string format_duration(double seconds);

private:
  void poll();
  double now();
  void draw(double t, bool final);

  std::string label_;
  std::int64_t total_;
  Options opt_;
  bool tty_ = false;
  bool active_ = false; // drawing at all (level ≥ info)
  bool finished_ = false;
  std::int64_t done_ = 0;
  std::int64_t next_poll_ = 1;
  std::int64_t stride_ = 1;
  std::int64_t clock_reads_ = 0;
  double start_ = 0, last_poll_ = 0, last_draw_ = -1e300;
};

} // namespace fdem
