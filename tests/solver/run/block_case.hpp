#pragma once
// The small case the run tests build on: a 0.04 x 0.04 x 0.08 m steel block, 4 x 4 x 8 H8,
// r = 2.5 mm DEs (the calibration shipped in data/), remeshing armed but never triggered
// by the criterion (tests script their events).
#include "solver/run/case_file.hpp"

namespace fdem::test {

inline CaseFile steel_block() {
  CaseFile c;
  c.mesh.source = MeshSource::box;
  c.mesh.lo = {0, 0, 0};
  c.mesh.hi = {0.04, 0.04, 0.08};
  c.mesh.cells = {4, 4, 8};
  c.material = {200e9, 0.3, 8000};
  c.time.end_time = 1e-4;
  c.de.radius_mean = 2.5e-3;
  c.de.calibration_cache = "calibrations.h5";
  c.remesh.enabled = true;
  c.remesh.threshold = 1.0; // never met
  return c;
}

} // namespace fdem::test
