#pragma once
// How much memory a request may take, so that one that would not fit is
// refused before it allocates (a resource guard), with its estimate in
// the message instead of an out-of-memory kill halfway through.
//
// The budget is the environment variable FDEM_MEMORY_LIMIT when set (bytes,
// with an optional suffix k, M, G or T for 10^3 … 10^12: "8G"), otherwise the
// smallest of what the system would give a new allocation now: MemAvailable in
// /proc/meminfo, the cgroup (v2) limit less its current use, and the address-
// space limit (ulimit -v).

#include <string>

namespace fdem {

struct MemoryBudget {
  double bytes = 0.0; // 0: unknown (nothing readable); then no memory check is made
  std::string source; // where the figure comes from, for messages
};

// Throws InputError for a malformed FDEM_MEMORY_LIMIT.
MemoryBudget memory_budget();

// "3.2 GB", "640 MB", "12 kB", "512 B" (powers of 1000, 2 significant digits).
std::string format_bytes(double bytes);

// Throws InputError "<what> needs about <bytes> (<detail>), more than the
// <budget> available (<source>); <advice>" when `bytes` exceeds the budget. An
// infinite estimate is always refused; with an unknown budget nothing is.
void check_memory(double bytes, const std::string& what, const std::string& detail,
                  const std::string& advice);

} // namespace fdem
