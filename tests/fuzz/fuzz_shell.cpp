// libFuzzer target for read_shell (shared/mesh/shell.hpp), built once per
// format with FDEM_FUZZ_SHELL_EXTENSION ".stl", ".obj" or ".off": the reader
// chooses the parser by extension.
//
// A shell that reads must satisfy what shell.hpp promises: ids in range,
// finite coordinates, positive volume.

#include "shared/mesh/shell.hpp"
#include "tests/fuzz/fuzz_input.hpp"

#include <cmath>

#ifndef FDEM_FUZZ_SHELL_EXTENSION
#error "define FDEM_FUZZ_SHELL_EXTENSION (\".stl\", \".obj\" or \".off\")"
#endif

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto file = fdem::fuzz::write_input(data, size, FDEM_FUZZ_SHELL_EXTENSION);
  fdem::fuzz::expect_value_or_input_error([&] {
    const fdem::Shell shell = fdem::read_shell(file);
    const fdem::Index nv = shell.vertices.rows();
    if (shell.triangles.rows() < 4) fdem::fuzz::finding("read_shell", "fewer than 4 triangles");
    if (!shell.vertices.allFinite()) fdem::fuzz::finding("read_shell", "non-finite vertex");
    if (shell.triangles.minCoeff() < 0 || shell.triangles.maxCoeff() >= nv)
      fdem::fuzz::finding("read_shell", "triangle id out of range");
    if (!(fdem::shell_volume(shell) > 0)) fdem::fuzz::finding("read_shell", "volume not > 0");
  });
  return 0;
}
