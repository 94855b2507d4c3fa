#include "solver/remesh/junction.hpp"

#include "cooker/bonding.hpp"
#include "shared/util/log.hpp"
#include "solver/fem/face_projection.hpp"
#include "solver/remesh/field_transfer.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <tuple>
#include <unordered_map>

namespace fdem {

BondList junction_bonds(const MatX3d& x, const Eigen::VectorXd& r,
                        const std::vector<Index>& old_candidates,
                        const std::vector<Index>& new_candidates, std::size_t target,
                        double gap_factor) {
  struct Pair {
    double gap;
    Index i, j;
  };
  std::vector<Pair> pairs;
  const double r_max = r.maxCoeff();
  const double cell = 2.0 * (1.0 + max_auto_gap_factor) * r_max;
  std::map<std::array<long, 3>, std::vector<Index>> grid;
  auto key = [&](const Vec3& p) {
    return std::array<long, 3>{static_cast<long>(std::floor(p.x() / cell)),
                               static_cast<long>(std::floor(p.y() / cell)),
                               static_cast<long>(std::floor(p.z() / cell))};
  };
  for (const Index j : new_candidates) grid[key(x.row(j).transpose())].push_back(j);
  for (const Index i : old_candidates) {
    const auto k = key(x.row(i).transpose());
    for (long a = -1; a <= 1; ++a)
      for (long b = -1; b <= 1; ++b)
        for (long c = -1; c <= 1; ++c) {
          const auto it = grid.find({k[0] + a, k[1] + b, k[2] + c});
          if (it == grid.end()) continue;
          for (const Index j : it->second) {
            const double g = (x.row(i) - x.row(j)).norm() / (r[i] + r[j]) - 1.0;
            if (g <= max_auto_gap_factor) pairs.push_back({g, std::min(i, j), std::max(i, j)});
          }
        }
  }
  std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) {
    return a.gap != b.gap ? a.gap < b.gap : std::tie(a.i, a.j) < std::tie(b.i, b.j);
  });
  std::size_t within = 0;
  while (within < pairs.size() && pairs[within].gap <= gap_factor) ++within;
  const std::size_t take = std::min(pairs.size(), std::max(target, within));
  BondList out;
  for (std::size_t k = 0; k < take; ++k) out.push_back({pairs[k].i, pairs[k].j});
  log::info("junction: ", old_candidates.size(), " + ", new_candidates.size(), " facing spheres, ",
            take, " beams (target ", target, ", ", pairs.size(), " pairs within reach, gap up to ",
            take > 0 ? pairs[take - 1].gap : 0.0, ")");
  std::sort(out.begin(), out.end());
  return out;
}

BondList template_junction(const PackingTemplate& t, const DeSet& des, Index first_new,
                           std::span<const Index> template_ids) {
  std::unordered_map<Index, Index> old_of;
  for (Index k = 0; k < first_new; ++k)
    if (des.template_id[static_cast<std::size_t>(k)] >= 0)
      old_of.emplace(des.template_id[static_cast<std::size_t>(k)], k);
  BondList bonds;
  for (std::size_t p = 0; p < template_ids.size(); ++p) {
    const Index tp = template_ids[p];
    for (Index q = t.bond_offset[static_cast<std::size_t>(tp)];
         q < t.bond_offset[static_cast<std::size_t>(tp + 1)]; ++q) {
      const auto it = old_of.find(t.other_end(t.bond_list[static_cast<std::size_t>(q)], tp));
      if (it != old_of.end()) bonds.push_back({it->second, first_new + static_cast<Index>(p)});
    }
  }
  std::sort(bonds.begin(), bonds.end());
  return bonds;
}

BondList gap_junction(const VolumeMesh& mesh, const FaceAdjacency& adjacency,
                      std::span<const Index> element_region, std::span<const Index> new_elements,
                      Index region, const DeSet& des, Index first_new, double gap_factor) {
  // The spheres facing the junction: the wall spheres of either side within 2 radii of a
  // face the new elements share with the region they extend.
  const std::set<Index> fresh(new_elements.begin(), new_elements.end());
  std::vector<std::array<Point3, 4>> faces;
  const int npf = nodes_per_face(mesh.type);
  for (const SubsetFace& f : subset_boundary_faces(mesh, adjacency, new_elements)) {
    if (f.outside_element < 0 || fresh.count(f.outside_element) ||
        element_region[static_cast<std::size_t>(f.outside_element)] != region)
      continue;
    const std::array<Index, 4> nodes = element_face(mesh, f.element, f.local_face);
    std::array<Point3, 4> c;
    for (int a = 0; a < npf; ++a)
      c[static_cast<std::size_t>(a)] =
          mesh.nodes.row(nodes[static_cast<std::size_t>(a)]).transpose();
    faces.push_back(c);
  }
  const auto facing = [&](Index k) {
    const Point3 p = des.reference.row(k).transpose();
    for (const auto& c : faces) {
      const FaceProjection pr =
          npf == 4 ? project_onto_q4(c, p) : project_onto_t3({c[0], c[1], c[2]}, p);
      if (pr.distance <= 2.0 * des.radius[k]) return true;
    }
    return false;
  };
  // A plane is crossed by n_b l̄ / 2 isotropic beams of mean length l̄ per unit area, n_b
  // per unit volume: those of the merged region over its elements' volume, times the
  // junction's area.
  double volume = 0.0, area = 0.0, length = 0.0;
  for (Index e = 0; e < static_cast<Index>(element_region.size()); ++e)
    if (element_region[static_cast<std::size_t>(e)] == region) volume += element_volume(mesh, e);
  for (const auto& c : faces)
    area += npf == 4 ? 0.5 * (c[2] - c[0]).cross(c[3] - c[1]).norm()
                     : 0.5 * (c[1] - c[0]).cross(c[2] - c[0]).norm();
  for (Index b = 0; b < des.num_beams(); ++b)
    if (des.region[static_cast<std::size_t>(des.pairs(b, 0))] == region &&
        des.region[static_cast<std::size_t>(des.pairs(b, 1))] == region)
      length += (des.reference.row(des.pairs(b, 0)) - des.reference.row(des.pairs(b, 1))).norm();
  // The part was packed against the old DEs, so the new spheres that nest in may touch the
  // old second layer: every DE facing the junction is a candidate. The gap rule alone still
  // leaves the junction below the inside density, so the target stays.
  const std::size_t target =
      volume > 0 ? static_cast<std::size_t>(std::lround(0.5 * length / volume * area)) : 0;
  std::vector<Index> old_c, new_c;
  for (Index k = 0; k < first_new; ++k)
    if (des.region[static_cast<std::size_t>(k)] == region && facing(k)) old_c.push_back(k);
  for (Index p = first_new; p < des.size(); ++p)
    if (facing(p)) new_c.push_back(p);
  return junction_bonds(des.reference, des.radius, old_c, new_c, target, gap_factor);
}

std::map<Index, std::pair<Vec3, Quat>> fe_relaxed_ends(const FemModel& fe, const FemState& fs,
                                                       std::span<const Index> elements,
                                                       const BondList& bonds, Index first_new,
                                                       const DeSet& des) {
  std::map<Index, std::pair<Vec3, Quat>> out;
  if (bonds.empty()) return out;
  const ElementLocator locator(fe.mesh, elements);
  for (const auto& b : bonds)
    for (const Index p : b) {
      if (p >= first_new || out.count(p)) continue;
      const Point3 x_ref = des.reference.row(p).transpose();
      const ElementPoint ep = locator.locate(x_ref);
      const Point3 at = map_to_reference(fe.mesh, ep.element, ep.xi);
      const Mat3 g = field_gradient(fe.mesh, fs.u, ep.element, ep.xi);
      const Vec3 u = interpolate(fe.mesh, fs.u, ep.element, ep.xi) + g * (x_ref - at);
      const Vec3 theta(0.5 * (g(2, 1) - g(1, 2)), 0.5 * (g(0, 2) - g(2, 0)),
                       0.5 * (g(1, 0) - g(0, 1)));
      out[p] = {Vec3(des.position.row(p).transpose()) - u,
                quat_from_rotation_vector(-theta) * des.orientation[static_cast<std::size_t>(p)]};
    }
  return out;
}

std::vector<BeamRest> junction_rests(const BondList& bonds,
                                     const std::map<Index, std::pair<Vec3, Quat>>& relaxed,
                                     const DeSet& des) {
  std::vector<BeamRest> out;
  for (const auto& pr : bonds) {
    const Index i = pr[0], j = pr[1]; // i < j: the old end first (old DEs come first)
    const auto& [x_i, q_i] = relaxed.at(i);
    out.push_back({0, x_i, Vec3(des.reference.row(j).transpose()), q_i, Quat::Identity()});
  }
  return out;
}

std::vector<BeamRest> corrected_junction_rests(std::span<const BeamRest> junction, const DeSet& des,
                                               const MatX3d& position,
                                               const std::vector<Quat>& orientation) {
  std::vector<BeamRest> out(junction.begin(), junction.end());
  for (BeamRest& r : out) {
    const Index j = des.pairs(r.beam, 1);
    r.x_j = des.reference.row(j).transpose() + (position.row(j) - des.position.row(j)).transpose();
    r.q_j = des.orientation[static_cast<std::size_t>(j)].conjugate() *
            orientation[static_cast<std::size_t>(j)];
  }
  return out;
}

} // namespace fdem
