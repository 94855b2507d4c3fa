#pragma once
// The cohesive beams of a DE domain: index pairs with, per beam, its section (eq. 10 data),
// stiffness, bonding triads in the two DEs' body frames, and a broken flag. Beams keep the
// order of the packing's /bonds/pairs, so a beam index is a row of that dataset.

#include "shared/dem/beam_kernel.hpp"
#include "shared/geometry/types.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace fdem {

struct BeamSet {
  MatX2i pairs;                         // (M,2), i < j
  std::vector<BeamSection> section;     // l_μ, r_b, S, I, I_O, E_μ, G
  std::vector<BeamStiffness> stiffness; // ES/l, 2EI/l, G I_O/l
  std::vector<BeamEnds> ends;           // bonding triads, body frames
  std::vector<std::uint8_t> broken;     // 1 once broken (never heals)
  // Touch distance of the pair once its beam has broken: min(r_i + r_j, l_μ, l at break),
  // so that breaking never puts the two spheres into an overlap (no energy is created).
  Eigen::VectorXd contact_distance;
  // Per particle p: incidence[incidence_offset[p] .. incidence_offset[p+1]) = 2b + side,
  // side 0 if p = pairs(b,0), 1 if p = pairs(b,1), ascending b.
  std::vector<Index> incidence_offset, incidence;

  Index size() const { return pairs.rows(); }
  Index num_broken() const;
};

// Bonds the pairs in the given configuration (their relaxed state). Throws InputError for
// an index out of range, i ≥ j, a duplicate pair, coincident centres or a bad material,
// naming the bond row.
// `built`, when given, holds beams bonded by this function from the same first particles
// (positions, orientations, radii) and the same first pairs, with the same material: their
// sections, stiffnesses and triads are taken from it instead of computed again (a DE
// model that grows by a remeshing event). Beams it holds rebonded must be rebonded again
// by the caller; broken flags and touch distances are those of new beams either way.
BeamSet make_beams(const MatX3d& position, const std::vector<Quat>& orientation,
                   const Eigen::VectorXd& radius, const MatX2i& pairs, const BeamMaterial& material,
                   const BeamSet* built = nullptr);

// Bonds beam b of `set` anew with its two ends in the given relaxed configuration (section,
// stiffness, triads and touch distance; the pair and the broken flag stay). InputError for
// b out of range or coincident ends.
void rebond_beam(BeamSet& set, Index b, const Vec3& x_i, const Quat& q_i, double r_i,
                 const Vec3& x_j, const Quat& q_j, double r_j, const BeamMaterial& material);

} // namespace fdem
