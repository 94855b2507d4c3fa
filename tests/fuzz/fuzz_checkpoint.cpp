// libFuzzer target for read_checkpoint (solver/run/checkpoint.hpp): the bytes are
// written to a scratch .h5 file and read as a checkpoint, checksums on (the seed was
// written by the solver, so its datasets and attributes carry them). A checkpoint that
// reads has its header and a /frames group.

#include "solver/run/checkpoint.hpp"
#include "tests/fuzz/fuzz_input.hpp"

#include "shared/io/h5.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto file = fdem::fuzz::write_input(data, size, ".h5");
  fdem::fuzz::expect_value_or_input_error([&] {
    const fdem::Checkpoint c = fdem::read_checkpoint(file);
    if (!c.file || !c.file->is_group("/frames"))
      fdem::fuzz::finding("read_checkpoint", "read without its /frames group");
  });
  return 0;
}
