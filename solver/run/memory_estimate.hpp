#pragma once
// The memory a whole `solver run` needs at its peak, estimated from the case and its mesh
// before the FE model, the DE model or the packing template is built, so that a run that
// would not fit is refused (exit 2, shared/util/memory_budget.hpp) instead of dying of an
// out-of-memory error after it has started. docs/memory.md has the coefficients' origin
// and how close they come to measured peaks.
//
//   bytes = base + E · per_element(type) + N · per_node
//         + D · per_de + B · per_beam + P · per_packed_sphere + C · per_corrected_de
// with E elements and N nodes of the mesh, D the DEs of de.initial_region and B their
// beams (at the recipe's coordination), P the spheres cook() packs before the first step
// (the initial region, or the packing template when it is packed up front) at the
// cooker's own per-sphere peak (cooker/resource_guard.hpp, sphere_cost), and C the DEs
// the compatibility correction relaxes when the initial region is coupled to FE (its
// sparse factorisation, solver/remesh/compatibility_correction.hpp). DEs that
// substitutions add during the run are not known before it and are not counted.
#include "shared/mesh/volume_mesh.hpp"
#include "solver/run/case_file.hpp"

#include <optional>
#include <string>

namespace fdem {

struct RunMemoryCounts {
  ElementType type = ElementType::H8;
  double elements = 0.0;
  double nodes = 0.0;
  double des = 0.0;              // in the DE model at the start
  double beams = 0.0;            // of those DEs
  double packed_spheres = 0.0;   // packed by cook() before the first step
  double bytes_per_packed = 0.0; // cook()'s peak per sphere for the case's radii
  bool template_packed = false;  // the packed spheres are the whole-mesh template
  double corrected_des = 0.0;    // DEs the compatibility correction solves for at the start
};

struct RunMemoryEstimate {
  RunMemoryCounts counts;
  double base = 0.0;       // the process, libraries, history and event buffers
  double fe = 0.0;         // elements and nodes: model, state, Gauss points, frames, snapshots
  double de = 0.0;         // DEs and beams: model, coupling, frames, snapshots
  double packing = 0.0;    // cook()'s arrays while it packs
  double correction = 0.0; // the compatibility correction's factorisation
  double bytes = 0.0;      // the sum
  double bytes_per_element = 0.0, bytes_per_node = 0.0, bytes_per_de = 0.0, bytes_per_beam = 0.0,
         bytes_per_corrected_de = 0.0;
};

// Counts from the case and its mesh (element volumes, the initial region's centroids).
RunMemoryCounts run_memory_counts(const CaseFile& c, const VolumeMesh& mesh);
// FE counts of a box mesh from mesh.cells alone, before the mesh exists; none when the
// mesh is not a box or its cells are not whole positive numbers (build_mesh says why).
std::optional<RunMemoryCounts> box_memory_counts(const MeshSection& mesh);

RunMemoryEstimate estimate_run_memory(const RunMemoryCounts& counts);
RunMemoryEstimate estimate_run_memory(const CaseFile& c, const VolumeMesh& mesh);

// The estimate as one line, for the log and for the refusal.
std::string describe(const RunMemoryEstimate& e);

// InputError (exit 2) when the estimate exceeds the memory budget, with the numbers and
// what to change.
void check_run_memory(const RunMemoryEstimate& e);

} // namespace fdem
