#pragma once
// The selection stage's last step: from a region plan (substitution.hpp, select_regions)
// to what one event packs. An event replaces its new elements; with coalescence `repack`
// (the paper's way, sec. 5.2) it also packs the DE regions it merges with anew, with
// `extend` it keeps their DEs and broken beams and packs the new elements only, against
// them. Parts cut from the packing template need no shell of their own, so any new set
// extends; packed by the cooker, a new set that is not packable alone (it touches itself
// along an edge or at a corner) either splits into face-connected pieces packed one after
// the other (extend_pieces) or repacks the merged region.
#include "shared/mesh/boundary_shell.hpp"
#include "shared/mesh/volume_mesh.hpp"

#include <set>
#include <span>
#include <vector>

namespace fdem {

enum class Coalescence { extend, repack };
// Where the DEs of a new or extending part come from (repack events always pack anew).
enum class PartSource { packing_template, per_region };
// How the packing template is made (packing_template.hpp).
enum class TemplateMode { on_demand, whole };

struct EventPlan {
  std::vector<Index> new_elements;  // the FE elements this event replaces
  std::set<Index> merged;           // DE regions it coalesces with
  bool repack = false;              // the merged regions are packed anew (their DEs dropped)
  bool from_template = false;       // the DEs are cut from the packing template
  std::vector<Index> pack_elements; // ascending: the new elements, with repack the merged too
};

// element_region (e): the DE region of each element, −1 for FE. `time` names the event
// in the warning logged when a new set that is not packable alone forces a repack.
EventPlan plan_event(const VolumeMesh& mesh, const FaceAdjacency& adjacency,
                     std::span<const Index> element_region, std::vector<Index> new_elements,
                     const std::vector<Index>& merged_regions, Coalescence coalescence,
                     PartSource source, double time);

// The parts an extend event packs one after the other: the new elements' face-connected
// pieces when together they are not packable (they touch each other only along an edge or
// at a corner, across kept DEs) but each piece is; otherwise the new elements as one part.
std::vector<std::vector<Index>> extend_pieces(const VolumeMesh& mesh,
                                              const FaceAdjacency& adjacency,
                                              const std::vector<Index>& new_elements);

} // namespace fdem
