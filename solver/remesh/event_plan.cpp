#include "solver/remesh/event_plan.hpp"

#include "shared/util/log.hpp"

#include <algorithm>
#include <map>

namespace fdem {

EventPlan plan_event(const VolumeMesh& mesh, const FaceAdjacency& adjacency,
                     std::span<const Index> element_region, std::vector<Index> new_elements,
                     const std::vector<Index>& merged_regions, Coalescence coalescence,
                     PartSource source, double time) {
  EventPlan plan;
  plan.repack = coalescence == Coalescence::repack && !merged_regions.empty();
  plan.from_template = coalescence == Coalescence::extend && source == PartSource::packing_template;
  if (!plan.repack && !plan.from_template && !merged_regions.empty() &&
      !extract_boundary_shell(mesh, adjacency, new_elements).manifold()) {
    // The merged union is packable (select_regions makes it so) but the new elements alone
    // touch themselves along an edge or at a corner: this event repacks the union.
    log::warn("substitution at t = ", time, " s: the ", new_elements.size(),
              " new elements alone are not packable (edge or corner contacts); repacking the "
              "merged region instead (its broken beams are lost)");
    plan.repack = true;
  }
  plan.merged = std::set<Index>(merged_regions.begin(), merged_regions.end());
  plan.pack_elements = new_elements;
  if (plan.repack)
    for (Index e = 0; e < static_cast<Index>(element_region.size()); ++e)
      if (plan.merged.count(element_region[static_cast<std::size_t>(e)]))
        plan.pack_elements.push_back(e);
  std::sort(plan.pack_elements.begin(), plan.pack_elements.end());
  plan.new_elements = std::move(new_elements);
  return plan;
}

std::vector<std::vector<Index>> extend_pieces(const VolumeMesh& mesh,
                                              const FaceAdjacency& adjacency,
                                              const std::vector<Index>& new_elements) {
  if (extract_boundary_shell(mesh, adjacency, new_elements).manifold()) return {new_elements};
  std::map<Index, std::size_t> slot;
  for (std::size_t k = 0; k < new_elements.size(); ++k) slot[new_elements[k]] = k;
  std::vector<int> piece_of(new_elements.size(), -1);
  std::vector<std::vector<Index>> pieces;
  const int fpe = faces_per_element(mesh.type);
  for (std::size_t k = 0; k < new_elements.size(); ++k) {
    if (piece_of[k] >= 0) continue;
    const int id = static_cast<int>(pieces.size());
    pieces.emplace_back();
    std::vector<std::size_t> stack{k};
    piece_of[k] = id;
    while (!stack.empty()) {
      const Index e = new_elements[stack.back()];
      stack.pop_back();
      pieces.back().push_back(e);
      for (int f = 0; f < fpe; ++f) {
        const auto it = slot.find(adjacency.across(e, f));
        if (it == slot.end() || piece_of[it->second] >= 0) continue;
        piece_of[it->second] = id;
        stack.push_back(it->second);
      }
    }
    std::sort(pieces.back().begin(), pieces.back().end());
  }
  if (pieces.size() < 2) return {new_elements};
  for (const auto& p : pieces)
    if (!extract_boundary_shell(mesh, adjacency, p).manifold()) return {new_elements};
  return pieces;
}

} // namespace fdem
