// libFuzzer target for read_packing (shared/io/packing.hpp): the bytes are
// written to a scratch .h5 file and opened through the HDF5 library (the Debian
// shared library, not instrumented), then checked by our reader. A packing that
// reads must hold what packing.hpp promises.

#include "shared/io/packing.hpp"
#include "tests/fuzz/fuzz_input.hpp"

#include <cmath>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto file = fdem::fuzz::write_input(data, size, ".h5");
  fdem::fuzz::expect_value_or_input_error([&] {
    const fdem::Packing p = fdem::read_packing(file);
    const fdem::Index n = p.num_particles();
    if (p.radius.size() != n || static_cast<fdem::Index>(p.on_boundary.size()) != n)
      fdem::fuzz::finding("read_packing", "per-particle arrays of different lengths");
    for (fdem::Index k = 0; k < p.num_bonds(); ++k)
      if (!(0 <= p.pairs(k, 0) && p.pairs(k, 0) < p.pairs(k, 1) && p.pairs(k, 1) < n))
        fdem::fuzz::finding("read_packing", "bond index out of range");
  });
  return 0;
}
