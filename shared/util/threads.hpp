#pragma once
// How many OpenMP threads a loop gets. Results never depend on it (every
// reduction is in a fixed order), only the time does.
//
// `requested` > 0: exactly that many. Otherwise automatic: one thread for a
// small loop, else up to `cap` threads, where cap = −requested if requested <
// 0 and the OpenMP default if 0. A parallel region's barrier costs
// microseconds on an idle machine but a whole scheduler slice when another
// process holds a core: on this 2-core machine under load, 2 threads packed
// 10^6 spheres 2.6× slower than 1 (bench/cooker), and a 1,400-DE solver run took
// 7.9× longer on 2 threads than on 1; so callers cap the team at the cores left idle
// when they start (idle_cores()).

#include "shared/geometry/types.hpp"
#include "shared/util/log.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>

namespace fdem {

inline int threads_for(Index work, int requested, Index work_per_thread = 20000) {
  if (requested > 0) return requested;
  const int cap = requested < 0 ? -requested : omp_get_max_threads();
  const auto useful = static_cast<int>(std::max<Index>(1, work / work_per_thread));
  return std::max(1, std::min(cap, useful));
}

// A user's --threads above the machine's processors makes threads wait for each other at
// every barrier (30 times slower on 2 cores with 1024): said once, at the start.
inline void warn_if_oversubscribed(Index requested) {
  const int procs = omp_get_num_procs();
  if (requested > procs)
    log::warn("--threads ", requested, " is more than the ", procs,
              " processors of this machine: threads will wait for each other (much slower, same "
              "results); use at most ",
              procs);
}

// OpenMP's thread count less the 1-minute load average (rounded), at least 1.
inline int idle_cores() {
  const int all = omp_get_max_threads();
  double load[1] = {0.0};
  if (getloadavg(load, 1) != 1) return all;
  return std::clamp(all - static_cast<int>(std::lround(load[0])), 1, all);
}

} // namespace fdem
