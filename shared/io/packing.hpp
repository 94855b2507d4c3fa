#pragma once
// The packing file: what the cooker writes and calibrate and the
// solver read. HDF5, row-major, float64 unless stated, SI units.
//
//   /particles/position     (N,3)          centres in the shell's frame
//   /particles/radius       (N)
//   /particles/on_boundary  (N) uint8      1 where the sphere touches the shell
//   /particles/vertex_ids   (N) int64      0, 1, …, N−1: the vertex list of the .xdmf view
//                                          (write_packing_xdmf), not read back
//   /bonds/pairs            (M,2) int64    i < j, each bonded pair once
//   /shell/vertices         (V,3)
//   /shell/triangles        (T,3) int64
//   attributes on /: seed, radius_mean, radius_spread, volume_fraction,
//                    coordination_mean, version, config (+ quality report),
//                    attributes_crc32 (the seal of the others)
//
// Checksums (docs/reliability.md): every non-empty dataset carries HDF5's Fletcher32
// checksum and the attributes on / are sealed (h5::File::seal_attributes). A flipped
// bit in a stored value is an InputError naming the dataset or attribute. A packing
// without the seal on / was written before the checksums: it is read as before, with a
// warning that it cannot be checked (cooking takes minutes, so such files are not
// refused); in a sealed packing a dataset without its checksum is refused.

#include "shared/geometry/types.hpp"
#include "shared/mesh/shell.hpp"

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace fdem {

struct PackingMeta {
  std::uint64_t seed = 0;
  double radius_mean = 0.0;
  double radius_spread = 0.0; // relative half-width (uniform) or relative std dev
  double volume_fraction = 0.0;
  double coordination_mean = 0.0;
  std::string version; // tool version that wrote the file
  std::string config;  // the full resolved configuration, as text
  // Further scalar quality figures stored as attributes on / (name → value).
  std::map<std::string, double> quality;
};

struct Packing {
  MatX3d position;                       // (N, 3)
  Eigen::VectorXd radius;                // (N)
  std::vector<std::uint8_t> on_boundary; // (N)
  MatX2i pairs;                          // (M, 2), i < j
  Shell shell;
  PackingMeta meta;

  Index num_particles() const { return position.rows(); }
  Index num_bonds() const { return pairs.rows(); }
};

// Atomic: writes <file>.tmp-<pid> then renames over <file>.
void write_packing(const std::filesystem::path& file, const Packing& packing);

// Checks every dataset's presence, type and shape and the index ranges of
// /bonds/pairs and /shell/triangles; throws InputError naming the file and the
// dataset that is wrong.
Packing read_packing(const std::filesystem::path& file);

} // namespace fdem
