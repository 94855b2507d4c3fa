#pragma once
// The filler stage: the DEs of an event's part, cut from the packing template
// (packing_template.hpp) or packed by the cooker (region_packing.hpp), in the reference
// configuration. A part the cooker cannot pack (too thin for the particles, a relaxation
// that does not converge) throws RegionNotPackable before anything has changed, so the
// remesher may grow the region by a layer and try again.
#include "shared/util/error.hpp"
#include "solver/model/de_set.hpp"
#include "solver/remesh/event_plan.hpp"
#include "solver/remesh/packing_template.hpp"
#include "solver/remesh/region_packing.hpp"

#include <span>
#include <vector>

namespace fdem {

struct RegionNotPackable : InputError {
  using InputError::InputError;
};

struct Filling {
  PackedRegion region;
  std::vector<Index> template_ids; // per new DE, its template id (from the template only)
};

// The part of `t` inside plan.pack_elements. element_active (e): which elements stay FE
// (a template DE bonded across to one of those is flagged for coupling). The initial
// region's errors pass through; an event's become RegionNotPackable.
Filling fill_from_template(const PackingTemplate& t, const VolumeMesh& mesh,
                           const FaceAdjacency& adjacency, const EventPlan& plan, double fe_density,
                           std::span<const std::uint8_t> element_active, bool initial);

// The bond gap factor ε of a part an extend event packs against the old DEs.
struct JunctionGap {
  bool calibrated = true;         // de.bond_rule calibrated: the calibration entry's ε
  double calibrated_factor = 0.0; // that ε
  double largest_so_far = 0.0;    // de.bond_rule coordination: the largest ε of the regions
};

// plan.pack_elements packed by the cooker with `cook`. Extending a region (no repack, some
// merged), the part is packed against the old DEs (`old`, with element_region (e) the
// elements' regions) across its faces towards the merged regions, with the ε of `gap`; new
// and repacked regions follow the coordination rule. One retry, a little looser, when the
// relaxation does not reach the overlap tolerance.
Filling fill_with_cooker(const VolumeMesh& mesh, const FaceAdjacency& adjacency,
                         const EventPlan& plan, CookConfig cook, double fe_density,
                         const DeSet& old, std::span<const Index> element_region,
                         const JunctionGap& gap, bool initial);

// The old DEs an extension is packed against: those of the merged regions whose reference
// centre lies within two of the largest radii r_max of the new elements' box (more are
// harmless: they stay fixed and only cost neighbour searches).
cooker::Surroundings junction_surroundings(const DeSet& old, const std::set<Index>& merged,
                                           const VolumeMesh& mesh, std::span<const Index> elements,
                                           double r_max);

} // namespace fdem
