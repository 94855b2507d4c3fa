#include "solver/remesh/filler.hpp"

#include "shared/util/log.hpp"

#include <limits>

namespace fdem {

namespace {

const char* what_of(bool initial) {
  return initial ? "de.initial_region" : "substitution";
}

} // namespace

Filling fill_from_template(const PackingTemplate& t, const VolumeMesh& mesh,
                           const FaceAdjacency& adjacency, const EventPlan& plan, double fe_density,
                           std::span<const std::uint8_t> element_active, bool initial) {
  Filling out;
  try {
    out.region = cut_from_template(
        t, mesh, adjacency, plan.pack_elements, fe_density, what_of(initial), out.template_ids,
        [&](Index e) { return element_active[static_cast<std::size_t>(e)] != 0; });
  } catch (const std::runtime_error& e) {
    // Elements smaller than the spheres may hold none: the caller grows the region.
    if (initial) throw;
    throw RegionNotPackable(e.what());
  }
  return out;
}

Filling fill_with_cooker(const VolumeMesh& mesh, const FaceAdjacency& adjacency,
                         const EventPlan& plan, CookConfig cook, double fe_density,
                         const DeSet& old, std::span<const Index> element_region,
                         const JunctionGap& gap, bool initial) {
  Filling out;
  try {
    // Extending a region: the new part is bonded to it across the junction, its other
    // walls coupled. With the calibrated rule the part takes the calibration's own gap
    // factor, so its bulk is the calibrated lattice (docs/remeshing.md, "Bond rule of the
    // extensions"). Either way a small part need not reach the target coordination alone
    // (its surface dominates): the junction bonds supply what its wall layer lacks. New and
    // repacked regions keep the coordination rule, which also refuses parts too thin for
    // the particles.
    std::function<bool(Index)> open_across;
    if (!plan.repack && !plan.merged.empty()) {
      if (gap.calibrated)
        cook.bond_gap_factor = gap.calibrated_factor;
      else if (gap.largest_so_far > 0.0)
        cook.bond_gap_factor = gap.largest_so_far;
      // The part is packed against the old DEs: its faces towards them are open, so its
      // spheres nest into the old wall layer as inside a packing; two flat wall layers
      // meeting there made seams that broke first (docs/remeshing.md).
      open_across = [&](Index e) {
        return plan.merged.count(element_region[static_cast<std::size_t>(e)]) > 0;
      };
      cook.around =
          junction_surroundings(old, plan.merged, mesh, plan.pack_elements, cook.radii.r_max());
    }
    try {
      out.region = pack_region(mesh, adjacency, plan.pack_elements, cook, fe_density,
                               what_of(initial), open_across);
    } catch (const RuntimeError& e) {
      // The relaxation did not reach the overlap tolerance (narrow slots, sharp corners):
      // once more, a little looser and with more sweeps.
      log::info("packing: ", e.what(), "; retrying at a volume fraction ",
                cook.volume_fraction - 0.02);
      cook.volume_fraction -= 0.02;
      cook.max_sweeps *= 2;
      out.region = pack_region(mesh, adjacency, plan.pack_elements, cook, fe_density,
                               what_of(initial), open_across);
    }
  } catch (const std::runtime_error& e) {
    // Too thin for the particles, or a relaxation that did not converge: nothing has
    // changed yet, so the caller may grow the region and retry (with the next seed).
    if (initial) throw;
    throw RegionNotPackable(e.what());
  }
  return out;
}

cooker::Surroundings junction_surroundings(const DeSet& old, const std::set<Index>& merged,
                                           const VolumeMesh& mesh, std::span<const Index> elements,
                                           double r_max) {
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (const Index e : elements)
    for (Index a = 0; a < mesh.elements.cols(); ++a) {
      const Vec3 p = mesh.nodes.row(mesh.elements(e, a)).transpose();
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
  lo.array() -= 2.0 * r_max;
  hi.array() += 2.0 * r_max;
  std::vector<Index> ids;
  for (Index q = 0; q < old.size(); ++q) {
    const Vec3 p = old.reference.row(q).transpose();
    if (merged.count(old.region[static_cast<std::size_t>(q)]) && (p.array() >= lo.array()).all() &&
        (p.array() <= hi.array()).all())
      ids.push_back(q);
  }
  return fixed_spheres(old.reference, old.radius, ids);
}

} // namespace fdem
