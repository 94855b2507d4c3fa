// calibrate: fits the cohesive beams' micro parameters (E_mu, r_mu) to a target macroscopic
// E and nu on packed reference blocks, and keeps the calibration cache the solver reads
// (shared/io/calibration_cache.hpp). A thin driver over calibrate/calibrate.hpp.
//
//   calibrate --E 200e9 --nu 0.3 [--recipe NAME] [--cache data/calibrations.h5] [--json]
//   calibrate --list | --show KEY [--json]          (calibrate --help)

#include "calibrate/calibrate.hpp"

int main(int argc, char** argv) {
  return fdem::calibration::calibrate_main(argc, argv);
}
