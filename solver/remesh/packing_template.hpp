#pragma once
// One packing of the whole mesh, from which every DE part is cut (`remesh.packing:
// template`). A part packed alone inside a few elements is looser than the bulk: it fills
// less of its volume, has fewer bonds per DE, and its beams strain unevenly and break all
// over the DE regions (measured in docs/remeshing.md, "Parts cut from one packing"). Cut
// from one packing, every part is a piece of the fully DEM lattice: parts meet as inside
// it, and junction beams are the packing's own bonds across the cut.
//
// A template DE belongs to the element that holds its centre, so a part's spheres reach
// up to one radius into its neighbours (a cut through a packing, not a wall layer): the
// coupled layer is as dense as the bulk. The part's DEs get the density that gives them
// the mass of its elements, as a packed part does.
#include "cooker/cook.hpp"
#include "shared/io/packing.hpp"
#include "shared/mesh/boundary_shell.hpp"
#include "shared/mesh/volume_mesh.hpp"
#include "solver/remesh/region_packing.hpp"

#include <functional>
#include <span>
#include <vector>

namespace fdem {

struct PackingTemplate {
  Packing packing;                    // of the whole mesh (its bonds by the cook's rule)
  double gap_factor = 0.0;            // ε of its bonds (the cooker's quality figure)
  double seconds = 0.0;               // packing time
  std::vector<Index> element;         // (N) the element holding each centre
  std::vector<Index> element_offset;  // (E+1) DEs of element e: element_members[offset[e]..]
  std::vector<Index> element_members; // ascending within each element
  std::vector<Index> bond_offset;     // (N+1) bonds of DE p: bond_list[offset[p]..], ascending
  std::vector<Index> bond_list;       // bond ids into packing.pairs

  Index size() const { return packing.num_particles(); }
  // The DE bond b (one of p's) joins p to.
  Index other_end(Index b, Index p) const {
    return packing.pairs(b, 0) == p ? packing.pairs(b, 1) : packing.pairs(b, 0);
  }
};

// Packs the boundary shell of all elements with `cook` and files every DE under its
// element. InputError if the mesh's boundary is not a closed 2-manifold; the cooker's
// errors pass through.
PackingTemplate make_packing_template(const VolumeMesh& mesh, const FaceAdjacency& adjacency,
                                      const CookConfig& cook);

// The part of the template inside `elements` as a packed region: its DEs (template ids in
// `ids`, ascending), the template bonds between them, on_boundary for the DEs whose centre
// lies within (1 + ε) r of a boundary face of the part and for those bonded in the template
// to a DE of an element outside it, touching their own (sharing a node), that
// `coupled_across` (if given; else any) says stays FE, and the density that gives them the
// elements' mass. InputError (naming `what`) when the elements hold no template DE.
PackedRegion cut_from_template(const PackingTemplate& t, const VolumeMesh& mesh,
                               const FaceAdjacency& adjacency, std::span<const Index> elements,
                               double fe_density, const std::string& what, std::vector<Index>& ids,
                               const std::function<bool(Index)>& coupled_across = {});

} // namespace fdem
