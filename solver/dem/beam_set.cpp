#include "solver/dem/beam_set.hpp"

#include "shared/util/error.hpp"

#include <algorithm>

namespace fdem {

Index BeamSet::num_broken() const {
  return std::count(broken.begin(), broken.end(), std::uint8_t{1});
}

BeamSet make_beams(const MatX3d& position, const std::vector<Quat>& orientation,
                   const Eigen::VectorXd& radius, const MatX2i& pairs, const BeamMaterial& material,
                   const BeamSet* built) {
  const Index np = position.rows(), nb = pairs.rows();
  // Validate the material once, even without beams, so a bad deck fails early.
  make_beam_section(material, 1.0, 1.0, 1.0);
  BeamSet set;
  set.pairs = pairs;
  set.section.resize(nb);
  set.stiffness.resize(nb);
  set.ends.resize(nb);
  set.broken.assign(nb, 0);
  set.contact_distance.resize(nb);
  for (Index b = 0; b < nb; ++b) {
    const Index i = pairs(b, 0), j = pairs(b, 1);
    if (i < 0 || j < 0 || i >= np || j >= np)
      throw_input("bond ", b, " = (", i, ", ", j, "): particle index out of range [0, ", np, ")");
    if (i >= j) throw_input("bond ", b, " = (", i, ", ", j, "): pairs must have i < j");
    if (!((position.row(j) - position.row(i)).norm() > 0.0))
      throw_input("bond ", b, " = (", i, ", ", j, "): the two centres coincide");
    if (!(radius[i] > 0.0) || !(radius[j] > 0.0))
      throw_input("bond ", b, " = (", i, ", ", j, "): radii ", radius[i], " and ", radius[j],
                  " m (allowed > 0)");
  }
  const Index known = built ? std::min(built->size(), nb) : 0;
  FDEM_ASSERT(known == 0 || built->pairs.topRows(known) == pairs.topRows(known));
  std::copy_n(built ? built->section.begin() : set.section.begin(), known, set.section.begin());
  std::copy_n(built ? built->stiffness.begin() : set.stiffness.begin(), known,
              set.stiffness.begin());
  std::copy_n(built ? built->ends.begin() : set.ends.begin(), known, set.ends.begin());
  for (Index b = 0; b < known; ++b) {
    const Index i = pairs(b, 0), j = pairs(b, 1);
    set.contact_distance[b] =
        std::min(radius[i] + radius[j], (position.row(j) - position.row(i)).norm());
  }
  // Each other beam on its own, from inputs checked above.
#pragma omp parallel for schedule(static) if (nb - known >= 4096)
  for (Index b = known; b < nb; ++b) {
    const Index i = pairs(b, 0), j = pairs(b, 1);
    const Vec3 xi = position.row(i).transpose(), xj = position.row(j).transpose();
    const double length = (xj - xi).norm();
    set.section[b] = make_beam_section(material, radius[i], radius[j], length);
    set.stiffness[b] = beam_stiffness(set.section[b]);
    set.ends[b] = bond_beam(xi, orientation[i], xj, orientation[j]);
    set.contact_distance[b] = std::min(radius[i] + radius[j], length);
  }
  set.incidence_offset.assign(np + 1, 0);
  for (Index b = 0; b < nb; ++b) {
    ++set.incidence_offset[pairs(b, 0) + 1];
    ++set.incidence_offset[pairs(b, 1) + 1];
  }
  for (Index p = 0; p < np; ++p) set.incidence_offset[p + 1] += set.incidence_offset[p];
  set.incidence.resize(2 * nb);
  std::vector<Index> fill(set.incidence_offset.begin(), set.incidence_offset.end() - 1);
  for (Index b = 0; b < nb; ++b) {
    set.incidence[fill[pairs(b, 0)]++] = 2 * b;
    set.incidence[fill[pairs(b, 1)]++] = 2 * b + 1;
  }
  // Duplicates, through each particle's beams to higher neighbours (linear in the beams).
  std::vector<Index> seen_from(np, -1), seen_beam(np, -1);
  for (Index p = 0; p < np; ++p)
    for (Index e = set.incidence_offset[p]; e < set.incidence_offset[p + 1]; ++e) {
      if (set.incidence[e] & 1) continue; // p is the beam's second end
      const Index b = set.incidence[e] >> 1, q = pairs(b, 1);
      if (seen_from[q] == p)
        throw_input("bonds ", seen_beam[q], " and ", b, " both join particles (", p, ", ", q,
                    "): each pair may be bonded once");
      seen_from[q] = p;
      seen_beam[q] = b;
    }
  return set;
}

void rebond_beam(BeamSet& set, Index b, const Vec3& x_i, const Quat& q_i, double r_i,
                 const Vec3& x_j, const Quat& q_j, double r_j, const BeamMaterial& material) {
  if (b < 0 || b >= set.size())
    throw_input("rebond: beam ", b, " out of range [0, ", set.size(), ")");
  const double length = (x_j - x_i).norm();
  if (!(length > 0.0)) throw_input("rebond: beam ", b, ": the two relaxed centres coincide");
  set.section[b] = make_beam_section(material, r_i, r_j, length);
  set.stiffness[b] = beam_stiffness(set.section[b]);
  set.ends[b] = bond_beam(x_i, q_i, x_j, q_j);
  set.contact_distance[b] = std::min(r_i + r_j, length);
}

} // namespace fdem
