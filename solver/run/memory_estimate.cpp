#include "solver/run/memory_estimate.hpp"

#include "shared/io/calibration_recipes.hpp"
#include "shared/util/error.hpp"
#include "shared/util/memory_budget.hpp"
#include "solver/remesh/remesher.hpp"

#include <cmath>

namespace fdem {

namespace {

// Coefficients fitted to peak resident memory (getrusage, summary.json
// memory_peak_bytes) of release-build runs, one thread; docs/memory.md has the table. What
// each one pays for, in bytes of the arrays it counts:
// - an H8 element: the reference geometry (∂ξ/∂x and weights at 8 Gauss points, 640), the
//   connectivity in the mesh, in the frame and in the node-slot map (3 × 64), the lumped
//   mass and frequency shares (2 × 64), the element force scratch (192), face adjacency,
//   and, while a frame is made, the Gauss-point strain, stress, principal strain and
//   energy of its 8 points (896);
// - a T4 element: the same for 4 nodes and one Gauss point (geometry 104, fields 112);
// - a node: coordinates, u, v, v^{n-1/2}, a, f_int, f_ext and mass (64 B each row of
//   three), the copy of the state kept as the last good snapshot (solver/run/run_case.cpp),
//   and the frame's coordinates and displacements;
// - a DE and a beam: the DE model's particle and beam arrays, contact candidates, the
//   coupling and template indices, their rows in frames and snapshots;
// - a DE the compatibility correction relaxes: the reduced beam stiffness (6 dofs per
//   DE) and its sparse LDLT factor. Fill-in makes this grow faster than the DE count in
//   bulky regions; measured on the coupled bar, whose separators are its cross-section,
//   it stayed within 10.5-11.5 kB per DE from 700 to 15,000 DEs.
constexpr double base_bytes = 6.0e7;
constexpr double h8_element_bytes = 1250.0;
constexpr double t4_element_bytes = 490.0;
constexpr double node_bytes = 500.0;
constexpr double de_bytes = 1900.0;
constexpr double beam_bytes = 400.0;
constexpr double corrected_de_bytes = 11000.0;

long long count(double v) {
  return std::llround(v);
}

Vec3 vec(const std::array<double, 3>& a) {
  return Vec3(a[0], a[1], a[2]);
}

// The packing the solver would use for the case's DEs (make_remesher's settings), or none
// when the DE keys are unset or invalid: the model factory reports those.
std::optional<PackingCost> packing_cost_of(const CaseFile& c, const VolumeMesh& mesh) {
  if (!(c.de.radius_mean > 0.0)) return std::nullopt;
  try {
    PackingSettings p;
    p.radius_distribution = c.de.radius_distribution;
    p.radius_mean = c.de.radius_mean;
    p.radius_spread = c.de.radius_spread;
    p.coordination_target = calibration::recipe_by_name(c.de.recipe).coordination_target;
    return packing_cost(p, mesh, c.remesh.template_tile_size);
  } catch (const InputError&) {
    return std::nullopt;
  }
}

} // namespace

RunMemoryCounts run_memory_counts(const CaseFile& c, const VolumeMesh& mesh) {
  RunMemoryCounts n;
  n.type = mesh.type;
  n.elements = static_cast<double>(mesh.num_elements());
  n.nodes = static_cast<double>(mesh.num_nodes());
  const DeSection& d = c.de;
  const RemeshSection& r = c.remesh;
  if (d.initial_region == InitialRegion::none && !r.enabled) return n;
  const std::optional<PackingCost> cost = packing_cost_of(c, mesh);
  if (!cost) return n;
  const double coordination = calibration::recipe_by_name(c.de.recipe).coordination_target;

  double whole = 0.0, region = 0.0;
  Box3 box;
  box.lo = vec(d.region_lo);
  box.hi = vec(d.region_hi);
  for (Index e = 0; e < mesh.num_elements(); ++e) {
    const double v = element_volume(mesh, e);
    whole += v;
    if (d.initial_region == InitialRegion::all ||
        (d.initial_region == InitialRegion::box && box.contains(element_centroid(mesh, e))))
      region += v;
  }
  n.des = cost->spheres_per_volume * region;
  n.beams = 0.5 * coordination * n.des;

  // What cook() packs before the first step: the template when it is made whole up front
  // (Simulation's constructor, Remesher::make_template), the tiles under the initial
  // region when it is made on demand (the whole mesh when that is one tile), or the
  // initial region itself.
  const bool from_template =
      r.coalescence == Coalescence::extend && r.packing == PartSource::packing_template;
  const bool on_demand =
      r.template_mode == TemplateMode::on_demand && d.initial_region != InitialRegion::all;
  if (from_template && !on_demand) {
    n.template_packed = true;
  } else if (from_template && d.initial_region != InitialRegion::none) {
    n.template_packed = cost->one_tile;
  }
  n.packed_spheres = n.template_packed ? cost->spheres_per_volume * whole : n.des;
  n.bytes_per_packed = cost->bytes_per_sphere;
  // A region that leaves FE elements is coupled to them, and corrected (Remesher::substitute).
  if (r.compatibility_correction && region < whole) n.corrected_des = n.des;
  return n;
}

std::optional<RunMemoryCounts> box_memory_counts(const MeshSection& m) {
  if (m.source != MeshSource::box) return std::nullopt;
  double cells = 1.0, nodes = 1.0;
  for (const double k : m.cells) {
    if (!(k >= 1.0) || k != std::floor(k)) return std::nullopt;
    cells *= k;
    nodes *= k + 1.0;
  }
  RunMemoryCounts n;
  n.type = m.element;
  // make_box cuts each cell into 6 tetrahedra (shared/mesh/generators.hpp).
  n.elements = m.element == ElementType::H8 ? cells : 6.0 * cells;
  n.nodes = nodes;
  return n;
}

RunMemoryEstimate estimate_run_memory(const RunMemoryCounts& n) {
  RunMemoryEstimate e;
  e.counts = n;
  e.bytes_per_element = n.type == ElementType::H8 ? h8_element_bytes : t4_element_bytes;
  e.bytes_per_node = node_bytes;
  e.bytes_per_de = de_bytes;
  e.bytes_per_beam = beam_bytes;
  e.base = base_bytes;
  e.fe = n.elements * e.bytes_per_element + n.nodes * e.bytes_per_node;
  e.de = n.des * e.bytes_per_de + n.beams * e.bytes_per_beam;
  e.packing = n.packed_spheres * n.bytes_per_packed;
  e.bytes_per_corrected_de = corrected_de_bytes;
  e.correction = n.corrected_des * e.bytes_per_corrected_de;
  e.bytes = e.base + e.fe + e.de + e.packing + e.correction;
  return e;
}

RunMemoryEstimate estimate_run_memory(const CaseFile& c, const VolumeMesh& mesh) {
  return estimate_run_memory(run_memory_counts(c, mesh));
}

std::string describe(const RunMemoryEstimate& e) {
  const RunMemoryCounts& n = e.counts;
  std::string out =
      cat(count(n.elements), n.type == ElementType::H8 ? " H8" : " T4", " elements at ",
          std::lround(e.bytes_per_element), " B and ", count(n.nodes), " nodes at ",
          std::lround(e.bytes_per_node), " B: ", format_bytes(e.fe));
  if (n.des > 0.0)
    out +=
        cat("; ", count(n.des), " DEs at ", std::lround(e.bytes_per_de), " B and ", count(n.beams),
            " beams at ", std::lround(e.bytes_per_beam), " B: ", format_bytes(e.de));
  if (n.packed_spheres > 0.0)
    out += cat("; packing ", count(n.packed_spheres), " spheres",
               n.template_packed ? " (template)" : "", " at ", std::lround(n.bytes_per_packed),
               " B: ", format_bytes(e.packing));
  if (n.corrected_des > 0.0)
    out += cat("; compatibility correction of ", count(n.corrected_des), " DEs at ",
               std::lround(e.bytes_per_corrected_de), " B: ", format_bytes(e.correction));
  out += cat("; base ", format_bytes(e.base));
  return out;
}

void check_run_memory(const RunMemoryEstimate& e) {
  std::string advice = "use a coarser mesh (larger elements, fewer mesh.cells)";
  if (e.counts.template_packed && e.packing > e.fe && e.packing > e.de)
    advice = "use a larger de.radius_mean, or remesh.packing per_region (the remesh.packing "
             "template is one packing of the whole mesh)";
  else if (e.de + e.packing + e.correction > e.fe)
    advice = "use a larger de.radius_mean or a smaller de.initial_region";
  check_memory(e.bytes, "the run", describe(e), advice);
}

} // namespace fdem
