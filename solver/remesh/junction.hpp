#pragma once
// The junction stage of an extend event: the beams that bond the kept old DEs to the new
// part, and their rest states.
//
// Cut from the packing template, the junction beams are the template's own bonds between
// new and old DEs (those of regions met only along an edge or at a corner included: the
// spheres of a cut reach across it, and the solid is one). Packed by the cooker against
// the old DEs, fewer pairs cross the junction within the packings' gap ε than cross a
// plane inside a packing, a weak plane where beams strain and break first
// (docs/remeshing.md, "Junction beams"); so the junction gets the density of a plane
// inside: pairs of spheres facing it from both sides, smallest gap first, at least every
// pair within ε and none beyond max_auto_gap_factor (the cooker's limit for a cohesive
// link) — junction_bonds.
//
// The old end of a junction beam is relaxed where the FE field of the new elements puts
// it, not at its reference (fe_relaxed_ends): the DEs that were coupled to the replaced
// faces have rolled on them by more than the FE rotates, and bonded at the reference the
// junction beams would start pre-strained beyond a typical failure strain. Relaxed this
// way a junction beam starts with the FE strain along it, as the beams inside the part do.
#include "shared/mesh/boundary_shell.hpp"
#include "solver/fem/fem_model.hpp"
#include "solver/model/de_set.hpp"
#include "solver/remesh/packing_template.hpp"

#include <array>
#include <map>
#include <span>
#include <utility>
#include <vector>

namespace fdem {

using BondList = std::vector<std::array<Index, 2>>; // (i, j), i < j, ascending

// Among the pairs (old candidate, new candidate) within max_auto_gap_factor (gap =
// |x_i − x_j| / (r_i + r_j) − 1), the `target` smallest gaps, and at least every pair
// within `gap_factor`.
BondList junction_bonds(const MatX3d& x, const Eigen::VectorXd& r,
                        const std::vector<Index>& old_candidates,
                        const std::vector<Index>& new_candidates, std::size_t target,
                        double gap_factor);

// The template's bonds between the new DEs (from `first_new` on, with `template_ids`) and
// the kept ones of `des`.
BondList template_junction(const PackingTemplate& t, const DeSet& des, Index first_new,
                           std::span<const Index> template_ids);

// Bonds across the faces the new elements share with the region `region` they extend
// (element_region: after the event): junction_bonds among the DEs within two radii of
// those faces, with the target density of a plane inside the region (n_b l̄ / 2 per unit
// area, n_b beams per unit volume of its intact beams, l̄ their mean length).
BondList gap_junction(const VolumeMesh& mesh, const FaceAdjacency& adjacency,
                      std::span<const Index> element_region, std::span<const Index> new_elements,
                      Index region, const DeSet& des, Index first_new, double gap_factor);

// Where the FE field of `elements` (about to be replaced) puts the old ends (below
// `first_new`) of the bonds: the relaxed centre x − u_FE(X) and orientation exp(−θ_FE) q,
// with u_FE extrapolated linearly from the nearest element (the old centres lie up to two
// radii outside the new elements) and θ_FE = axial(∇u) there.
std::map<Index, std::pair<Vec3, Quat>> fe_relaxed_ends(const FemModel& fe, const FemState& fs,
                                                       std::span<const Index> elements,
                                                       const BondList& bonds, Index first_new,
                                                       const DeSet& des);

// Rest states of junction beams: the old end as fe_relaxed_ends puts it, the new end at its
// reference and identity orientation (beam ids left for DeSet::append_beams to number).
std::vector<BeamRest> junction_rests(const BondList& bonds,
                                     const std::map<Index, std::pair<Vec3, Quat>>& relaxed,
                                     const DeSet& des);

// After the compatibility correction moved the new DEs (`des` as installed, `position` and
// `orientation` after the correction): each junction beam's new end relaxed at its
// reference moved by what the correction changed, so the beam keeps the FE strain along
// it instead of taking the correction's whole change (the correction holds the old DEs).
std::vector<BeamRest> corrected_junction_rests(std::span<const BeamRest> junction, const DeSet& des,
                                               const MatX3d& position,
                                               const std::vector<Quat>& orientation);

} // namespace fdem
