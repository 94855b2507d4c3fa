// libFuzzer target for the calibration cache reader (shared/io/calibration_cache.hpp):
// the bytes are written to a scratch .h5 file, opened as a cache and every entry is
// looked up. The seeds are sealed (their attributes carry checksums), so most
// mutations of a value must end in the checksum's InputError; an entry that is found
// must hold what calibration_entry_problem accepts.

#include "shared/io/calibration_cache.hpp"
#include "shared/util/log.hpp"
#include "tests/fuzz/fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool quiet = [] { // unsealed entries warn; that is not a finding
    fdem::log::set_level(fdem::log::Level::error);
    return true;
  }();
  (void)quiet;
  const auto file = fdem::fuzz::write_input(data, size, ".h5");
  fdem::fuzz::expect_value_or_input_error([&] {
    const fdem::CalibrationCache cache = fdem::CalibrationCache::open(file);
    for (const std::string& key : cache.keys()) {
      const auto e = cache.find(key);
      if (e && !fdem::calibration_entry_problem(*e).empty())
        fdem::fuzz::finding("CalibrationCache::find", fdem::calibration_entry_problem(*e));
    }
  });
  return 0;
}
