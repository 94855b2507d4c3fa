#include "shared/util/error.hpp"
#include "shared/util/log.hpp"
#include "shared/util/progress.hpp"
#include "shared/util/scoped_timer.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <vector>

namespace {

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

// "[    12.345 s] <rest>": the stamp is right-aligned seconds with 3 decimals.
// Returns <rest>, or "<bad stamp>". (No std::regex: GCC 12 warns inside it
// under the sanitizers.)
std::string after_stamp(const std::string& line) {
  const auto close = line.find(" s] ");
  if (line.empty() || line[0] != '[' || close == std::string::npos) return "<bad stamp>";
  const std::string number = line.substr(1, close - 1);
  const auto first = number.find_first_not_of(' ');
  const auto dot = number.find('.');
  if (first == std::string::npos || dot == std::string::npos || number.size() - dot != 4 ||
      number.find_first_not_of("0123456789.", first) != std::string::npos)
    return "<bad stamp>";
  return line.substr(close + 4);
}

// Counts how often it is formatted.
struct Printer {
  int* n;
  friend std::ostream& operator<<(std::ostream& os, const Printer& p) {
    ++*p.n;
    return os << "x";
  }
};

// A clock the test moves by hand; counts its reads.
struct FakeClock {
  double t = 100.0;
  double step = 0; // added after each read
  int reads = 0;
  std::function<double()> fn() {
    return [this] {
      ++reads;
      const double now = t;
      t += step;
      return now;
    };
  }
};

} // namespace

// ------------------------------------------------------------------ log ----

TEST(Log, LevelFiltering) {
  fdem::log::Capture cap(fdem::log::Level::warn);
  fdem::log::error("e ", 1);
  fdem::log::warn("w ", 2);
  fdem::log::info("i ", 3);
  fdem::log::debug("d ", 4);
  const auto lines = lines_of(cap.text());
  ASSERT_EQ(lines.size(), 2u) << cap.text();
  EXPECT_NE(lines[0].find("error: e 1"), std::string::npos);
  EXPECT_NE(lines[1].find("warn: w 2"), std::string::npos);

  fdem::log::set_level(fdem::log::Level::debug);
  fdem::log::debug("now visible");
  EXPECT_NE(cap.text().find("debug: now visible"), std::string::npos);

  fdem::log::set_level(fdem::log::Level::quiet);
  fdem::log::error("not even errors");
  EXPECT_EQ(cap.text().find("not even errors"), std::string::npos);
}

TEST(Log, ArgumentsAreOnlyFormattedWhenEnabled) {
  fdem::log::Capture cap(fdem::log::Level::info);
  int formatted = 0;
  fdem::log::debug(Printer{&formatted});
  EXPECT_EQ(formatted, 0);
  fdem::log::info(Printer{&formatted});
  EXPECT_EQ(formatted, 1);
}

TEST(Log, LineFormatHasElapsedTimeAndLevel) {
  fdem::log::Capture cap;
  fdem::log::info("packed ", 12000, " spheres");
  const auto lines = lines_of(cap.text());
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(after_stamp(lines[0]), "info: packed 12000 spheres") << lines[0];
  EXPECT_EQ(cap.text().back(), '\n');
  EXPECT_GE(fdem::log::elapsed_seconds(), 0.0);
}

TEST(Log, CaptureRestoresStreamAndLevel) {
  fdem::log::set_level(fdem::log::Level::info);
  std::ostream* before = fdem::log::stream();
  {
    fdem::log::Capture cap(fdem::log::Level::debug);
    EXPECT_EQ(fdem::log::level(), fdem::log::Level::debug);
    EXPECT_NE(fdem::log::stream(), before);
  }
  EXPECT_EQ(fdem::log::level(), fdem::log::Level::info);
  EXPECT_EQ(fdem::log::stream(), before);
}

TEST(Log, ParseLevel) {
  using fdem::log::Level;
  EXPECT_EQ(fdem::log::parse_level("error"), Level::error);
  EXPECT_EQ(fdem::log::parse_level("WARNING"), Level::warn);
  EXPECT_EQ(fdem::log::parse_level("Info"), Level::info);
  EXPECT_EQ(fdem::log::parse_level("debug"), Level::debug);
  EXPECT_EQ(fdem::log::parse_level("off"), Level::quiet);
  try {
    fdem::log::parse_level("loud");
    ADD_FAILURE() << "no InputError";
  } catch (const fdem::InputError& e) {
    EXPECT_STREQ(e.what(), "unknown log level 'loud' (allowed: error, warn, info, debug, quiet)");
  }
}

TEST(Log, LevelFromEnvironment) {
  fdem::log::Capture cap(fdem::log::Level::info);
  ASSERT_EQ(::setenv("FDEM_LOG_LEVEL", "debug", 1), 0);
  fdem::log::init_from_env();
  EXPECT_EQ(fdem::log::level(), fdem::log::Level::debug);
  ASSERT_EQ(::setenv("FDEM_LOG_LEVEL", "chatty", 1), 0);
  fdem::log::init_from_env(); // a bad value warns and changes nothing
  EXPECT_EQ(fdem::log::level(), fdem::log::Level::debug);
  EXPECT_NE(cap.text().find("warn: FDEM_LOG_LEVEL: unknown log level 'chatty'"), std::string::npos)
      << cap.text();
  ::unsetenv("FDEM_LOG_LEVEL");
}

TEST(Log, ThreadsWriteWholeLines) {
  fdem::log::Capture cap(fdem::log::Level::info);
  constexpr int threads = 4, per_thread = 200;
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t)
    pool.emplace_back([t] {
      for (int i = 0; i < per_thread; ++i) fdem::log::info("thread ", t, " message ", i, " end");
    });
  for (auto& th : pool) th.join();
  const auto lines = lines_of(cap.text());
  ASSERT_EQ(lines.size(), std::size_t(threads * per_thread));
  // Every line whole, and every message of every thread there exactly once.
  std::vector<int> seen(threads * per_thread, 0);
  for (const auto& l : lines) {
    int t = -1, i = -1;
    char end[4] = {};
    const std::string rest = after_stamp(l);
    ASSERT_EQ(std::sscanf(rest.c_str(), "info: thread %d message %d %3s", &t, &i, end), 3) << l;
    ASSERT_STREQ(end, "end") << l;
    ASSERT_TRUE(t >= 0 && t < threads && i >= 0 && i < per_thread) << l;
    ++seen[static_cast<std::size_t>(t * per_thread + i)];
  }
  EXPECT_TRUE(std::all_of(seen.begin(), seen.end(), [](int n) { return n == 1; }));
}

// ------------------------------------------------------------- progress ----

TEST(Progress, EtaArithmetic) {
  EXPECT_FALSE(fdem::Progress::eta(5.0, 0, 100).has_value()); // nothing done: unknown
  EXPECT_DOUBLE_EQ(*fdem::Progress::eta(5.0, 25, 100), 15.0); // 25 in 5 s: 75 more in 15 s
  EXPECT_DOUBLE_EQ(*fdem::Progress::eta(2.0, 1, 3), 4.0);
  EXPECT_DOUBLE_EQ(*fdem::Progress::eta(7.0, 100, 100), 0.0);
  EXPECT_DOUBLE_EQ(*fdem::Progress::eta(7.0, 120, 100), 0.0);
}

TEST(Progress, DurationFormat) {
  EXPECT_EQ(fdem::Progress::format_duration(0.0123), "12ms");
  EXPECT_EQ(fdem::Progress::format_duration(0.9999), "1.0s");
  EXPECT_EQ(fdem::Progress::format_duration(12.34), "12.3s");
  EXPECT_EQ(fdem::Progress::format_duration(59.97), "1m00s");
  EXPECT_EQ(fdem::Progress::format_duration(245), "4m05s");
  EXPECT_EQ(fdem::Progress::format_duration(7380), "2h03m");
  EXPECT_EQ(fdem::Progress::format_duration(-1), "0ms");
}

TEST(Progress, LineShowsFractionElapsedAndEta) {
  fdem::log::Capture cap(fdem::log::Level::info);
  FakeClock clock;
  std::ostringstream out;
  fdem::Progress bar("packing", 1000,
                     {.out = &out, .tty = false, .clock = clock.fn(), .bar_width = 20});
  bar.update(250);
  EXPECT_EQ(bar.line(clock.t + 2.0),
            "packing [#####---------------]  25.0%  250/1000  2.0s elapsed, ETA 6.0s");
  bar.update(1000);
  EXPECT_EQ(bar.line(clock.t + 8.0),
            "packing [####################] 100.0%  1000/1000  8.0s elapsed, done");
  fdem::Progress empty("nothing", 0,
                       {.out = &out, .tty = false, .clock = clock.fn(), .bar_width = 4});
  EXPECT_EQ(empty.line(clock.t), "nothing [####] 100.0%  0/0  0ms elapsed, done");
  fdem::Progress fresh("fresh", 10,
                       {.out = &out, .tty = false, .clock = clock.fn(), .bar_width = 4});
  EXPECT_EQ(fresh.line(clock.t + 1), "fresh [----]   0.0%  0/10  1.0s elapsed, ETA --");
}

TEST(Progress, QuietWhenNotATerminal) {
  fdem::log::Capture cap(fdem::log::Level::info);
  FakeClock clock;
  clock.step = 0.05;
  std::ostringstream out;
  {
    fdem::Progress bar("packing", 500,
                       {.out = &out, .tty = false, .clock = clock.fn(), .bar_width = 20});
    for (int i = 0; i < 500; ++i) bar.tick();
    EXPECT_EQ(out.str(), ""); // nothing during the loop
    bar.finish();
    bar.finish(); // once only
  }
  const auto lines = lines_of(out.str());
  ASSERT_EQ(lines.size(), 1u) << out.str();
  EXPECT_EQ(lines[0].rfind("packing: 500/500 in ", 0), 0u) << lines[0];
  EXPECT_EQ(out.str().find('\r'), std::string::npos);
}

TEST(Progress, DefaultStreamIsTheLogWhichIsNotATerminalUnderCapture) {
  fdem::log::Capture cap(fdem::log::Level::info);
  {
    fdem::Progress bar("sweeps", 3);
    bar.tick();
    bar.tick();
  } // destructor finishes, reports the early stop
  const auto lines = lines_of(cap.text());
  ASSERT_EQ(lines.size(), 1u) << cap.text();
  EXPECT_NE(lines[0].find("info: sweeps: stopped at 2/3 after "), std::string::npos) << lines[0];
}

TEST(Progress, SilentBelowInfoLevel) {
  fdem::log::Capture cap(fdem::log::Level::warn);
  FakeClock clock;
  clock.step = 1.0;
  std::ostringstream out;
  {
    fdem::Progress bar("packing", 10,
                       {.out = &out, .tty = true, .clock = clock.fn(), .bar_width = 20});
    for (int i = 0; i < 10; ++i) bar.tick();
  }
  EXPECT_EQ(out.str(), "");
  EXPECT_EQ(cap.text(), "");
}

TEST(Progress, TerminalRedrawIsRateLimited) {
  fdem::log::Capture cap(fdem::log::Level::info);
  FakeClock clock;
  clock.step = 0.03; // a slow loop: every call reads the clock
  std::ostringstream out;
  const int n = 100;
  {
    fdem::Progress bar("relax", n,
                       {.out = &out, .tty = true, .clock = clock.fn(), .bar_width = 10});
    for (int i = 0; i < n; ++i) bar.tick();
    bar.finish();
  }
  const std::string s = out.str();
  const auto draws = std::count(s.begin(), s.end(), '\r');
  // 100 calls over ~3 s at ≤ 10 Hz: about 30 redraws, never one per call.
  const double span = clock.t - 100.0;
  EXPECT_LE(draws, static_cast<long>(span / 0.1) + 2) << s;
  EXPECT_GE(draws, static_cast<long>(span / 0.1) / 2) << s;
  EXPECT_EQ(std::count(s.begin(), s.end(), '\n'), 1); // only the final line ends
  EXPECT_NE(s.find("relax [##########] 100.0%  100/100"), std::string::npos) << s;
}

TEST(Progress, ClockIsReadRarelyInAFastLoop) {
  fdem::log::Capture cap(fdem::log::Level::info);
  FakeClock clock;
  clock.step = 1e-7; // 0.1 µs between reads: a very fast loop
  std::ostringstream out;
  const int n = 1'000'000;
  fdem::Progress bar("fast", n, {.out = &out, .tty = true, .clock = clock.fn(), .bar_width = 10});
  for (int i = 0; i < n; ++i) bar.tick();
  // The stride doubles while reads are < 1 ms apart: ~log2(n) reads, not n.
  EXPECT_LT(bar.clock_reads(), 100) << bar.clock_reads();
  EXPECT_EQ(bar.done(), n);
  bar.finish();
  EXPECT_NE(out.str().find("1000000/1000000"), std::string::npos);
}

// ----------------------------------------------------------- timer ----
// Lower bounds only: a loaded machine may stretch any interval.

TEST(ScopedTimer, SecondsFollowTheClock) {
  const fdem::ScopedTimer t;
  const double before = t.seconds();
  EXPECT_GE(before, 0.0);
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  const double after = t.seconds();
  EXPECT_GE(after, 0.02);
  EXPECT_GE(after, before);
}

TEST(ScopedTimer, AddsThePhaseOnceOnLeavingTheScope) {
  double total = 1.0; // added to, not overwritten
  double inside = 0.0;
  const fdem::ScopedTimer outer;
  {
    const fdem::ScopedTimer t(total);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    inside = t.seconds();
    EXPECT_EQ(total, 1.0); // nothing before the end of the scope
  }
  const double span = outer.seconds();
  const double added = total - 1.0;
  EXPECT_GE(inside, 0.02);
  EXPECT_GE(added, inside);
  // Added twice it would be ≥ 2 × inside, more than the outer interval (≈ inside) holds.
  EXPECT_LE(added, span);
}

TEST(ScopedTimer, AddsThePhaseWhenLeftByAThrow) {
  double total = 0.0;
  try {
    const fdem::ScopedTimer t(total);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    throw std::runtime_error("phase failed");
  } catch (const std::runtime_error&) {
  }
  EXPECT_GE(total, 0.02);
}
