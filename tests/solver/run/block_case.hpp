#pragma once
// The small case the run tests build on: a 0.04 x 0.04 x 0.08 m steel block, 4 x 4 x 8 H8,
// r = 2.5 mm DEs (the calibration shipped in data/), remeshing armed but never triggered
// by the criterion (tests script their events).
#include "solver/common/state_archive.hpp"
#include "solver/run/case_file.hpp"
#include "solver/run/simulation.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <memory>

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

// A simulation of case `c` restored from `saved` (a checkpoint of `sim` now), stepped
// `steps` times beside `sim` with `dt`: both must then hold the same DE positions and FE
// displacements, bit for bit. Returns the copy for further checks.
inline std::unique_ptr<Simulation> restored_beside(Simulation& sim, const CaseFile& c,
                                                   const StateArchive& saved, double dt,
                                                   int steps) {
  auto copy = std::make_unique<Simulation>(c, std::filesystem::path(FDEM_DATA_DIR));
  copy->restore_state(saved);
  for (int k = 0; k < steps; ++k) {
    sim.step(dt);
    copy->step(dt);
  }
  EXPECT_EQ(sim.de()->particles().position, copy->de()->particles().position);
  EXPECT_EQ(sim.fe_state().u, copy->fe_state().u);
  return copy;
}

} // namespace fdem::test
