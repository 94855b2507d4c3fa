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
//
// Made on demand (the default), the template is packed tile by tile: the elements are
// grouped into tiles a few element sizes across, and a tile is packed the first time an
// event needs DEs in it or in an element touching it, against the spheres of the tiles
// packed before it (their shared faces open, so the new spheres nest into the old ones as
// inside one packing), with the bonds across the seam by the same gap rule. Tiles no event
// needs are never packed, so packing and memory follow the DE zone, not the body
// (docs/remeshing.md, "A template made on demand").
#include "cooker/cook.hpp"
#include "cooker/shell_inside.hpp"
#include "shared/io/packing.hpp"
#include "shared/mesh/boundary_shell.hpp"
#include "shared/mesh/volume_mesh.hpp"
#include "solver/remesh/region_packing.hpp"

#include <array>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <span>
#include <vector>

namespace fdem {

// Elements grouped by the cube of a grid of edge `size` that holds their centroid, each
// group face-connected with a closed 2-manifold boundary (a group that is not, or that is
// smaller than an eighth of a cube, is merged into the neighbour it shares most faces with,
// until none is), numbered by their lowest element.
struct TileLayout {
  double size = 0.0;
  std::vector<Index> tile_of;     // (E)
  std::vector<Index> offset;      // (T+1) elements of tile t: members[offset[t]..offset[t+1])
  std::vector<Index> members;     // ascending within each tile
  std::vector<Index> node_offset; // (nodes+1) elements around node a: node_elements[..]
  std::vector<Index> node_elements;

  Index num_tiles() const { return offset.empty() ? 0 : static_cast<Index>(offset.size()) - 1; }
  std::span<const Index> elements(Index t) const {
    return std::span(members).subspan(
        static_cast<std::size_t>(offset[static_cast<std::size_t>(t)]),
        static_cast<std::size_t>(offset[static_cast<std::size_t>(t + 1)] -
                                 offset[static_cast<std::size_t>(t)]));
  }
};

// InputError for a size that is not positive and finite (or whole_mesh_tile: one tile).
TileLayout make_tile_layout(const VolumeMesh& mesh, const FaceAdjacency& adjacency, double size);
inline constexpr double whole_mesh_tile = std::numeric_limits<double>::max();
// A body of at most this many spheres is one tile: one packing of it costs seconds. Made
// of tiles, the Kalthoff plate (94,000 spheres) broke 13–21 % more beams than packed whole
// (seeds 1 and 2, docs/remeshing.md), and a small body's tile is too small a sample for the
// bond gap factor (the coupled bar's DE reference, six DEs across, scattered by ±10 % in
// stiffness over three seeds).
inline constexpr double whole_template_spheres = 150000;
// A tile's automatic size holds at least and at most about these many spheres: a tile of
// a few hundred, in a T4 mesh, was as jagged as its elements and its packing against the
// tiles around it took seconds to relax; one of 200,000 costs seconds by itself.
inline constexpr double tile_spheres_at_least = 4000;
inline constexpr double tile_spheres_at_most = 200000;
// whole_mesh_tile for a body of at most whole_template_spheres at the configuration's
// volume fraction, and for a T4 mesh (its tiles are as jagged as its elements: on the
// Charpy bar a tile took 31 s to relax against its neighbours, and one region stayed
// pinched at an edge between packed tiles, docs/remeshing.md); else three element sizes
// (the cube root of the median element volume), within the sizes that hold
// tile_spheres_at_least and tile_spheres_at_most.
double automatic_tile_size(const VolumeMesh& mesh, const CookConfig& cook);

// Volumes at the depths below the body's boundary of boundary_depth_bins (mean radii; the
// last entry: the bulk below the deepest).
inline constexpr std::array<double, 4> boundary_depth_bins{1.0, 2.0, 3.0, 4.0};
using DepthVolumes = std::array<double, boundary_depth_bins.size() + 1>;

struct PackingTemplate {
  Packing packing;                    // the spheres packed so far (bonds by the cook's rule)
  double gap_factor = 0.0;            // ε of its bonds (the cooker's quality figure)
  double seconds = 0.0;               // packing time
  std::vector<Index> element;         // (N) the element holding each centre
  std::vector<Index> element_offset;  // (E+1) DEs of element e: element_members[offset[e]..]
  std::vector<Index> element_members; // ascending within each element
  std::vector<Index> bond_offset;     // (N+1) bonds of DE p: bond_list[offset[p]..], ascending
  std::vector<Index> bond_list;       // bond ids into packing.pairs

  // Made on demand: the tiles, those packed (in the order packed), and how they are packed
  // (each with a seed from `cook.seed` and its index; every bond with the gap factor above,
  // the first tile's automatic one unless it was fixed).
  TileLayout tiles;
  std::vector<Index> tile_order;
  std::vector<std::uint8_t> tile_packed; // (T)
  CookConfig cook;
  int margin_rings = 1; // element rings around a tile packed with it
  // ε is set by this tile (when not given), packed before any other: the one whose volume
  // lies at the depths below the body's boundary most as the body's does.
  Index probe_tile = -1;
  std::vector<DepthVolumes> depth_volumes; // per element (with the probe)
  // Spheres a tile's margin left in elements not packed yet (the latest margin's in each
  // element): the tile packed there next starts from them, so the two meet as inside one
  // packing.
  MatX3d margin_position;
  Eigen::VectorXd margin_radius;
  std::vector<Index> margin_element;
  std::vector<Index> margin_source; // the place in tile_order of the packing that left it

  bool on_demand() const { return tiles.num_tiles() > 0; }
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

// A template made on demand, with no tile packed yet. gap_factor: the ε of every bond
// (none: estimated_gap from the probe tile, for the configuration's coordination).
PackingTemplate make_tiled_template(const VolumeMesh& mesh, const FaceAdjacency& adjacency,
                                    const CookConfig& cook, double tile_size,
                                    std::optional<double> gap_factor);

// Packs, in ascending order, the tiles not packed yet that hold one of `elements` or an
// element sharing a node with one (so the cut's rule for DEs bonded across it sees every
// bond), each against the spheres of the packed tiles it touches. Returns the tiles packed;
// none for a template of the whole mesh. The cooker's errors pass through (the template is
// then as before the call).
std::vector<Index> pack_tiles_for(PackingTemplate& t, const VolumeMesh& mesh,
                                  const FaceAdjacency& adjacency, std::span<const Index> elements);
// The bond gap factor of an on-demand template, set by one tile so that the body would
// reach the mean coordination one packing of it reaches (the automatic ε: the target over
// all its spheres). The `counted` spheres of x (the sample) give the coordination at each
// depth below the body's boundary (`boundary`) and their number per volume there
// (`sample_volume`: the sample's volume at each depth); the body's volume at each depth
// (`body_volume`) weights them. InputError when it would need ε > max_auto_gap_factor.
double estimated_gap(const MatX3d& x, const Eigen::VectorXd& radius, std::span<const Index> counted,
                     const cooker::ShellQuery& boundary, double radius_mean,
                     const DepthVolumes& sample_volume, const DepthVolumes& body_volume,
                     double coordination);
// Each element's volume at those depths, from points drawn in it (about 50,000 over the
// body, at least 8 per element); their sum over a set of elements.
std::vector<DepthVolumes> element_depth_volumes(const VolumeMesh& mesh,
                                                const cooker::ShellQuery& boundary,
                                                double radius_mean, std::uint64_t seed);
DepthVolumes depth_volumes_of(const std::vector<DepthVolumes>& per_element,
                              std::span<const Index> elements);

// Packs one tile (which must not be packed yet).
void pack_tile(PackingTemplate& t, const VolumeMesh& mesh, const FaceAdjacency& adjacency,
               Index tile);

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
