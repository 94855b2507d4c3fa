#include "shared/util/progress.hpp"

#include "shared/util/log.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ostream>

namespace fdem {

namespace {
constexpr std::int64_t max_stride = std::int64_t(1) << 20;
constexpr double fast_poll = 1e-3; // below: read the clock less often
constexpr double slow_poll = 2e-2; // above: more often
} // namespace

Progress::Progress(std::string label, std::int64_t total)
    : Progress(std::move(label), total, Options{}) {}

Progress::Progress(std::string label, std::int64_t total, Options options)
    : label_(std::move(label)), total_(std::max<std::int64_t>(total, 0)), opt_(std::move(options)) {
  if (!opt_.clock)
    opt_.clock = [] {
      return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch())
          .count();
    };
  tty_ = opt_.tty.value_or(opt_.out == nullptr && log::stream_is_tty());
  active_ = log::enabled(log::Level::info);
  start_ = last_poll_ = now();
}

Progress::~Progress() {
  try {
    finish();
  } catch (...) { // a destructor must not throw; the output is best effort
  }
}

double Progress::now() {
  ++clock_reads_;
  return opt_.clock();
}

void Progress::poll() {
  const double t = now();
  const double dt = t - last_poll_;
  last_poll_ = t;
  if (dt < fast_poll)
    stride_ = std::min(stride_ * 2, max_stride);
  else if (dt > slow_poll)
    stride_ = std::max<std::int64_t>(stride_ / 2, 1);
  next_poll_ = done_ + stride_;
  if (active_ && tty_ && !finished_ && t - last_draw_ >= opt_.redraw_interval) draw(t, false);
}

void Progress::finish() {
  if (finished_) return;
  finished_ = true;
  if (!active_) return;
  const double t = now();
  if (tty_) {
    draw(t, true);
    return;
  }
  const std::string text =
      done_ >= total_ ? cat(label_, ": ", done_, "/", total_, " in ", format_duration(t - start_))
                      : cat(label_, ": stopped at ", done_, "/", total_, " after ",
                            format_duration(t - start_));
  if (opt_.out)
    *opt_.out << text << "\n";
  else
    log::info(text);
}

void Progress::draw(double t, bool final) {
  last_draw_ = t;
  const std::string text = line(t);
  if (opt_.out)
    *opt_.out << '\r' << text << (final ? "\n" : "") << std::flush;
  else
    log::detail::write_status(text, final);
}

std::string Progress::line(double t) const {
  const double elapsed = std::max(0.0, t - start_);
  const double fraction =
      total_ > 0 ? std::clamp(static_cast<double>(done_) / static_cast<double>(total_), 0.0, 1.0)
                 : 1.0;
  const int width = std::max(opt_.bar_width, 1);
  const int filled = static_cast<int>(std::floor(fraction * width));
  std::string bar(static_cast<std::size_t>(filled), '#');
  bar.append(static_cast<std::size_t>(width - filled), '-');
  char pct[16];
  std::snprintf(pct, sizeof pct, "%5.1f%%", 100.0 * fraction);
  std::string out = cat(label_, " [", bar, "] ", pct, "  ", done_, "/", total_, "  ",
                        format_duration(elapsed), " elapsed");
  if (done_ >= total_) return out + ", done";
  const auto remaining = eta(elapsed, done_, total_);
  return out + ", ETA " + (remaining ? format_duration(*remaining) : std::string("--"));
}

std::optional<double> Progress::eta(double elapsed, std::int64_t done, std::int64_t total) {
  if (done <= 0) return std::nullopt;
  if (done >= total) return 0.0;
  return elapsed * static_cast<double>(total - done) / static_cast<double>(done);
}

std::string Progress::format_duration(double s) {
  char buf[32];
  if (!(s >= 0)) s = 0;
  if (s < 0.9995)
    std::snprintf(buf, sizeof buf, "%.0fms", s * 1e3);
  else if (s < 59.95)
    std::snprintf(buf, sizeof buf, "%.1fs", s);
  else if (s < 3599.5) {
    const long r = std::lround(s);
    std::snprintf(buf, sizeof buf, "%ldm%02lds", r / 60, r % 60);
  } else {
    const long m = std::lround(s / 60);
    std::snprintf(buf, sizeof buf, "%ldh%02ldm", m / 60, m % 60);
  }
  return buf;
}

} // namespace fdem
