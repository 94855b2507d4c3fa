#pragma once
// Broad phase for DE contact: a uniform cell list (cell size ≥ the largest contact range)
// gives every pair whose centres are closer than r_i + r_j + skin. The list is a Verlet
// list: it stays valid until some particle has moved more than skin/2 since it was built
// (two such particles cannot close a gap of `skin`), which DemModel checks every step.
//
// Deterministic: pairs come out in ascending (i, j) order for any number of threads.

#include "shared/geometry/types.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <span>
#include <vector>

namespace fdem {

struct ContactPairs {
  std::vector<Index> first, second; // pair k = (first[k], second[k]), first < second
  std::vector<Index> beam;          // beam joining the pair, or −1
  Index size() const { return static_cast<Index>(first.size()); }
};

struct ContactCandidates : ContactPairs {
  // Per particle p: entries offset[p] .. offset[p+1]−1 of `entry`, each 2k + side with
  // side 0 if p = first[k] and 1 if p = second[k], in ascending k.
  std::vector<Index> offset, entry;
  MatX3d position_at_build; // to test the skin criterion
  double skin = 0.0;
};

// Fills `out` (reusing its storage). beam_offset/beam_entry: per particle, the beams it
// belongs to (CSR, entry = 2b + side) and beam_pairs their end indices, used to tag each
// candidate with the beam that joins it.
void find_contact_candidates(const MatX3d& position, const Eigen::VectorXd& radius, double skin,
                             const MatX2i& beam_pairs, const std::vector<Index>& beam_offset,
                             const std::vector<Index>& beam_entry, ContactCandidates& out);

// The pairs with at least one end flagged whose centres are closer than r_i + r_j + reach,
// ascending in (first, second) and tagged like find_contact_candidates: restricted to the
// flagged particles, the very pairs (in the same order) a full search with skin = reach
// would give, at a cost in proportion to the flagged particles' neighbourhoods.
ContactPairs find_pairs_near(const MatX3d& position, const Eigen::VectorXd& radius, double reach,
                             std::span<const std::uint8_t> flagged, const MatX2i& beam_pairs,
                             const std::vector<Index>& beam_offset,
                             const std::vector<Index>& beam_entry);

// `out`: the list `c` (another object), built for particles 0 … first_new−1, extended to
// particles added after them (their beams in beam_pairs): only pairs with a new end are searched,
// so the cost follows the new particles. The old pairs keep their beam tags, which is right when
// the old particles' beams keep their indices and no new beam joins two old particles (the caller
// checks). The list stays a valid Verlet list: new pairs are searched within
// r_i + r_j + skin + d, d the old particles' largest displacement since the list was built,
// and new particles start their skin test from here. Falls back to a full search when
// the list was not built for first_new particles or the old ones moved more than skin/2.
void extend_contact_candidates(const MatX3d& position, const Eigen::VectorXd& radius,
                               Index first_new, const MatX2i& beam_pairs,
                               const std::vector<Index>& beam_offset,
                               const std::vector<Index>& beam_entry, const ContactCandidates& c,
                               ContactCandidates& out);

// Largest displacement since the candidates were built.
double max_displacement_since_build(const MatX3d& position, const ContactCandidates& c);

} // namespace fdem
