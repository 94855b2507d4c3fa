#include "shared/util/memory_budget.hpp"

#include "shared/util/error.hpp"

#include <sys/resource.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string_view>

namespace fdem {

namespace {

// "<digits>[.<digits>][k|M|G|T][B]" in bytes, or a negative value when malformed.
double parse_limit(std::string_view text) {
  while (!text.empty() && std::isspace(static_cast<unsigned char>(text.back())))
    text.remove_suffix(1);
  while (!text.empty() && std::isspace(static_cast<unsigned char>(text.front())))
    text.remove_prefix(1);
  if (!text.empty() && (text.back() == 'B' || text.back() == 'b')) text.remove_suffix(1);
  double scale = 1.0;
  if (!text.empty()) {
    switch (text.back()) {
    case 'k':
    case 'K':
      scale = 1e3;
      break;
    case 'M':
      scale = 1e6;
      break;
    case 'G':
      scale = 1e9;
      break;
    case 'T':
      scale = 1e12;
      break;
    default:
      break;
    }
    if (scale != 1.0) text.remove_suffix(1);
  }
  if (text.empty() || !std::isdigit(static_cast<unsigned char>(text.front()))) return -1.0;
  double value = 0.0;
  const auto res = std::from_chars(text.data(), text.data() + text.size(), value);
  if (res.ec != std::errc() || res.ptr != text.data() + text.size() || !std::isfinite(value) ||
      !(value > 0.0))
    return -1.0;
  return value * scale;
}

// MemAvailable of /proc/meminfo in bytes, 0 when not there.
double mem_available() {
  std::ifstream in("/proc/meminfo");
  std::string key;
  double kb = 0.0;
  std::string unit;
  while (in >> key >> kb) {
    std::getline(in, unit);
    if (key == "MemAvailable:") return kb * 1024.0;
  }
  return 0.0;
}

// A cgroup v2 limit less the group's current use, 0 when unlimited or unknown.
double cgroup_room() {
  std::ifstream max_file("/sys/fs/cgroup/memory.max"),
      current_file("/sys/fs/cgroup/memory.current");
  std::string max_text;
  double current = 0.0;
  if (!(max_file >> max_text) || max_text == "max" || !(current_file >> current)) return 0.0;
  const double limit = std::strtod(max_text.c_str(), nullptr);
  return limit > 0.0 ? std::max(limit - current, 1.0) : 0.0;
}

double address_space_limit() {
  rlimit lim{};
  if (getrlimit(RLIMIT_AS, &lim) != 0 || lim.rlim_cur == RLIM_INFINITY) return 0.0;
  return static_cast<double>(lim.rlim_cur);
}

} // namespace

MemoryBudget memory_budget() {
  if (const char* env = std::getenv("FDEM_MEMORY_LIMIT"); env != nullptr && *env != '\0') {
    const double limit = parse_limit(env);
    if (!(limit > 0.0))
      throw_input("FDEM_MEMORY_LIMIT='", env,
                  "': expected a number of bytes > 0 with an optional suffix k, M, G or T (e.g. "
                  "8G)");
    return {limit, "FDEM_MEMORY_LIMIT"};
  }
  MemoryBudget budget;
  const auto consider = [&](double bytes, const char* source) {
    if (bytes > 0.0 && (budget.bytes == 0.0 || bytes < budget.bytes)) budget = {bytes, source};
  };
  consider(mem_available(), "MemAvailable in /proc/meminfo");
  consider(cgroup_room(), "the cgroup memory limit");
  consider(address_space_limit(), "ulimit -v");
  return budget;
}

std::string format_bytes(double bytes) {
  if (!std::isfinite(bytes)) return "an unbounded amount of memory";
  static constexpr const char* units[] = {"B", "kB", "MB", "GB", "TB"};
  int u = 0;
  while (u < 4 && bytes >= 1000.0) {
    bytes /= 1000.0;
    ++u;
  }
  char text[64];
  if (bytes >= 1e4)
    std::snprintf(text, sizeof text, "%.2g %s", bytes, units[u]); // beyond TB: 1.2e+06 TB
  else
    std::snprintf(text, sizeof text, bytes < 10.0 && u > 0 ? "%.1f %s" : "%.0f %s", bytes,
                  units[u]);
  return text;
}

void check_memory(double bytes, const std::string& what, const std::string& detail,
                  const std::string& advice) {
  if (std::isnan(bytes)) return;
  const MemoryBudget budget = memory_budget();
  if (std::isfinite(bytes) && (budget.bytes == 0.0 || bytes <= budget.bytes)) return;
  throw_input(what, " needs about ", format_bytes(bytes), " (", detail, "), more than the ",
              budget.bytes > 0.0 ? format_bytes(budget.bytes) : std::string("memory"),
              " available (", budget.bytes > 0.0 ? budget.source : "no budget known", "); ",
              advice);
}

} // namespace fdem
