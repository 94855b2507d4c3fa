#pragma once
// Logging: one line per message on stderr, tagged with the seconds since the
// program started and the level:
//
//   [     1.234 s] info: packed 12000 spheres
//
//   fdem::log::info("packed ", n, " spheres");   // arguments as in fdem::cat
//   fdem::log::debug("cell list: ", nx, "x", ny, "x", nz);
//
// - Levels error < warn < info < debug; a message is written when its level is
//   at most the global level (default info). The global level comes from the
//   environment variable FDEM_LOG_LEVEL (error, warn, info, debug, or quiet)
//   at first use, and set_level() changes it at any time.
// - Thread-safe: OpenMP workers may log; each message is written whole under a
//   lock, and the arguments are only formatted when the level is enabled.
// - Tests: log::Capture collects the output instead of stderr; set_level(
//   Level::quiet) or set_stream(nullptr) silences everything.
// - A progress bar drawn on a terminal (progress.hpp) is cleared before a
//   message is written, so the two never share a line.
// - In namespace fdem, write std::log for the logarithm: fdem::log is this
//   namespace.

#include "shared/util/error.hpp"

#include <iosfwd>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>

namespace fdem::log {

enum class Level : int { quiet = -1, error = 0, warn = 1, info = 2, debug = 3 };

Level level();
void set_level(Level level);
bool enabled(Level level);

// "error", "warn" (or "warning"), "info", "debug", "quiet" (or "off"), any
// case; throws InputError naming the allowed values.
Level parse_level(std::string_view name);
std::string_view level_name(Level level);

// Re-reads FDEM_LOG_LEVEL (done automatically at first use). An unknown value
// is reported as a warning and leaves the level unchanged.
void init_from_env();

// Where messages go: std::cerr by default; nullptr discards them.
void set_stream(std::ostream* out);
std::ostream* stream();
// Whether the stream is a terminal (stderr attached to a TTY).
bool stream_is_tty();

// Seconds since the program started (the logger's clock).
double elapsed_seconds();

void write(Level level, std::string_view message);

template <class... Args>
void error(Args&&... args) {
  if (enabled(Level::error)) write(Level::error, cat(std::forward<Args>(args)...));
}
template <class... Args>
void warn(Args&&... args) {
  if (enabled(Level::warn)) write(Level::warn, cat(std::forward<Args>(args)...));
}
template <class... Args>
void info(Args&&... args) {
  if (enabled(Level::info)) write(Level::info, cat(std::forward<Args>(args)...));
}
template <class... Args>
void debug(Args&&... args) {
  if (enabled(Level::debug)) write(Level::debug, cat(std::forward<Args>(args)...));
}

// For tests: while alive, messages go to text() at the given level; the
// previous stream and level come back on destruction.
class Capture {
public:
  explicit Capture(Level level = Level::debug);
  ~Capture();
  Capture(const Capture&) = delete;
  Capture& operator=(const Capture&) = delete;
  std::string text() const { return out_.str(); }

private:
  std::ostringstream out_;
  std::ostream* previous_stream_;
  Level previous_level_;
};

namespace detail {
// The progress bar's line on a terminal: `line` replaces the current status
// line (no newline); final = true ends it with a newline.
void write_status(std::string_view line, bool final);
} // namespace detail

} // namespace fdem::log
