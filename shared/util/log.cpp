#include "shared/util/log.hpp"

#include <atomic>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <mutex>
#include <unistd.h>

namespace fdem::log {

namespace {

using Clock = std::chrono::steady_clock;

// The start of the clock: at the first use, which static initialisation
// below moves to before main.
Clock::time_point start() {
  static const Clock::time_point t = Clock::now();
  return t;
}
const Clock::time_point g_start_at_load = start();

struct State {
  std::mutex mutex;
  std::atomic<int> level{static_cast<int>(Level::info)};
  std::ostream* out = &std::cerr; // guarded by mutex
  bool status_shown = false;      // a progress line is on screen, guarded by mutex
};

State& state() {
  // Function-local: usable from other static initialisers; reads the
  // environment exactly once.
  static State* s = [] {
    auto* st = new State; // never destroyed: logging stays valid during exit
    if (const char* env = std::getenv("FDEM_LOG_LEVEL")) {
      try {
        st->level = static_cast<int>(parse_level(env));
      } catch (const InputError& e) {
        std::cerr << "fdem: warning: FDEM_LOG_LEVEL: " << e.what() << "\n";
      }
    }
    return st;
  }();
  return *s;
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

} // namespace

Level level() {
  return static_cast<Level>(state().level.load(std::memory_order_relaxed));
}

void set_level(Level l) {
  state().level.store(static_cast<int>(l), std::memory_order_relaxed);
}

bool enabled(Level l) {
  return l != Level::quiet && static_cast<int>(l) <= state().level.load(std::memory_order_relaxed);
}

Level parse_level(std::string_view name) {
  const std::string n = lower(name);
  if (n == "error") return Level::error;
  if (n == "warn" || n == "warning") return Level::warn;
  if (n == "info") return Level::info;
  if (n == "debug") return Level::debug;
  if (n == "quiet" || n == "off") return Level::quiet;
  throw_input("unknown log level '", name, "' (allowed: error, warn, info, debug, quiet)");
}

std::string_view level_name(Level l) {
  switch (l) {
  case Level::quiet:
    return "quiet";
  case Level::error:
    return "error";
  case Level::warn:
    return "warn";
  case Level::info:
    return "info";
  case Level::debug:
    return "debug";
  }
  return "?";
}

void init_from_env() {
  const char* env = std::getenv("FDEM_LOG_LEVEL");
  if (!env) return;
  try {
    set_level(parse_level(env));
  } catch (const InputError& e) {
    warn("FDEM_LOG_LEVEL: ", e.what());
  }
}

void set_stream(std::ostream* out) {
  State& s = state();
  std::lock_guard lock(s.mutex);
  s.out = out;
  s.status_shown = false;
}

std::ostream* stream() {
  State& s = state();
  std::lock_guard lock(s.mutex);
  return s.out;
}

bool stream_is_tty() {
  State& s = state();
  std::lock_guard lock(s.mutex);
  return s.out == &std::cerr && ::isatty(STDERR_FILENO) == 1;
}

double elapsed_seconds() {
  return std::chrono::duration<double>(Clock::now() - start()).count();
}

void write(Level l, std::string_view message) {
  char stamp[32];
  std::snprintf(stamp, sizeof stamp, "[%10.3f s] ", elapsed_seconds());
  std::string line = stamp;
  line += level_name(l);
  line += ": ";
  line += message;
  line += '\n';
  State& s = state();
  std::lock_guard lock(s.mutex);
  if (!s.out) return;
  if (s.status_shown) {
    *s.out << "\r\033[K"; // clear the progress line; the bar redraws itself
    s.status_shown = false;
  }
  *s.out << line << std::flush;
}

namespace detail {
void write_status(std::string_view line, bool final) {
  State& s = state();
  std::lock_guard lock(s.mutex);
  if (!s.out) return;
  *s.out << '\r' << line << "\033[K";
  if (final) *s.out << '\n';
  *s.out << std::flush;
  s.status_shown = !final;
}
} // namespace detail

Capture::Capture(Level l) : previous_stream_(stream()), previous_level_(level()) {
  set_stream(&out_);
  set_level(l);
}

Capture::~Capture() {
  set_stream(previous_stream_);
  set_level(previous_level_);
}

} // namespace fdem::log
