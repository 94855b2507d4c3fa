#pragma once
// Broad phase for DE contact: a uniform cell list (cell size ≥ the largest contact range)
// gives every pair whose centres are closer than r_i + r_j + skin. The list is a Verlet
// list: it stays valid until some particle has moved more than skin/2 since it was built
// (two such particles cannot close a gap of `skin`), which DemModel checks every step.
//
// Deterministic: pairs come out in ascending (i, j) order for any number of threads.

#include "shared/geometry/types.hpp"

#include <Eigen/Core>

#include <vector>

namespace fdem {

struct ContactCandidates {
  std::vector<Index> first, second; // pair k = (first[k], second[k]), first < second
  std::vector<Index> beam;          // beam joining the pair, or −1
  // Per particle p: entries offset[p] .. offset[p+1]−1 of `entry`, each 2k + side with
  // side 0 if p = first[k] and 1 if p = second[k], in ascending k.
  std::vector<Index> offset, entry;
  MatX3d position_at_build; // to test the skin criterion
  double skin = 0.0;
  Index size() const { return static_cast<Index>(first.size()); }
};

// Fills `out` (reusing its storage). beam_offset/beam_entry: per particle, the beams it
// belongs to (CSR, entry = 2b + side) and beam_pairs their end indices, used to tag each
// candidate with the beam that joins it.
void find_contact_candidates(const MatX3d& position, const Eigen::VectorXd& radius, double skin,
                             const MatX2i& beam_pairs, const std::vector<Index>& beam_offset,
                             const std::vector<Index>& beam_entry, ContactCandidates& out);

// Largest displacement since the candidates were built.
double max_displacement_since_build(const MatX3d& position, const ContactCandidates& c);

} // namespace fdem
