// libFuzzer target for read_gmsh (shared/mesh/gmsh_reader.hpp). The bytes go
// through our header check and then the Gmsh SDK's own .msh parser (not
// instrumented: it is the Debian shared library), then our conversion of what
// Gmsh returns. A mesh that reads must pass check_mesh (volume_mesh.hpp).

#include "shared/mesh/gmsh_reader.hpp"
#include "shared/mesh/volume_mesh.hpp"
#include "tests/fuzz/fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto file = fdem::fuzz::write_input(data, size, ".msh");
  fdem::fuzz::expect_value_or_input_error([&] {
    const fdem::VolumeMesh mesh = fdem::read_gmsh(file);
    try {
      fdem::check_mesh(mesh, "fuzz");
    } catch (const fdem::InputError& e) {
      fdem::fuzz::finding("read_gmsh returned a mesh that check_mesh rejects", e.what());
    }
  });
  return 0;
}
