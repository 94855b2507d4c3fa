#pragma once
// What one substitution event did (results.h5 /events/, one row per event): its time, the
// counts it changed and the seconds of each stage (wall time, so they differ from run to
// run), and the relative change of the total mechanical energy across it.
#include "shared/geometry/types.hpp"

#include <algorithm>
#include <cmath>

namespace fdem {

struct EventRecord {
  double time = 0.0;
  Index elements_removed = 0;
  Index des_added = 0;
  Index beams_added = 0;
  double seconds_packing = 0.0;
  double seconds_transfer = 0.0;
  double seconds_correction = 0.0;
  double seconds_factorisation = 0.0;
  double energy_jump = 0.0; // relative change of the total energy across the event

  // Another piece of the same event: counts and timings add up, the jump is the worst.
  void merge(const EventRecord& r) {
    elements_removed += r.elements_removed;
    des_added += r.des_added;
    beams_added += r.beams_added;
    seconds_packing += r.seconds_packing;
    seconds_transfer += r.seconds_transfer;
    seconds_correction += r.seconds_correction;
    seconds_factorisation += r.seconds_factorisation;
    if (std::abs(r.energy_jump) > std::abs(energy_jump)) energy_jump = r.energy_jump;
  }
};

} // namespace fdem
