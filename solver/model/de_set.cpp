#include "solver/model/de_set.hpp"

#include "shared/util/error.hpp"
#include "solver/common/state_archive.hpp"

namespace fdem {

namespace {

using RestRows = Eigen::Matrix<double, Eigen::Dynamic, 14, Eigen::RowMajor>;

std::size_t at(Index i) {
  return static_cast<std::size_t>(i);
}

} // namespace

void DeSet::resize(Index n) {
  reference.conservativeResize(n, 3);
  position.conservativeResize(n, 3);
  velocity.conservativeResize(n, 3);
  angular_velocity.conservativeResize(n, 3);
  radius.conservativeResize(n);
  density.conservativeResize(n);
  on_boundary.resize(at(n));
  orientation.resize(at(n));
  region.resize(at(n));
  template_id.resize(at(n), -1);
}

void DeSet::copy_de(Index to, const DeSet& from, Index q) {
  reference.row(to) = from.reference.row(q);
  position.row(to) = from.position.row(q);
  velocity.row(to) = from.velocity.row(q);
  angular_velocity.row(to) = from.angular_velocity.row(q);
  radius[to] = from.radius[q];
  density[to] = from.density[q];
  on_boundary[at(to)] = from.on_boundary[at(q)];
  orientation[at(to)] = from.orientation[at(q)];
  region[at(to)] = from.region[at(q)];
  template_id[at(to)] = from.template_id[at(q)];
}

DeSet DeSet::select(std::span<const std::uint8_t> keep, std::vector<Index>& old_to_new) const {
  if (static_cast<Index>(keep.size()) != size())
    throw_input("DE selection: ", keep.size(), " flags for ", size(), " DEs");
  old_to_new.assign(keep.size(), -1);
  Index n = 0;
  for (std::size_t q = 0; q < keep.size(); ++q)
    if (keep[q]) old_to_new[q] = n++;
  DeSet out;
  out.resize(n);
  for (Index q = 0; q < size(); ++q)
    if (old_to_new[at(q)] >= 0) out.copy_de(old_to_new[at(q)], *this, q);
  std::vector<std::array<Index, 2>> kept;
  std::vector<BeamRest> rests;
  std::size_t next_rest = 0;
  for (Index b = 0; b < num_beams(); ++b) {
    const Index i = old_to_new[at(pairs(b, 0))], j = old_to_new[at(pairs(b, 1))];
    while (next_rest < rest.size() && rest[next_rest].beam < b) ++next_rest;
    if (i < 0 || j < 0) continue;
    if (next_rest < rest.size() && rest[next_rest].beam == b) {
      BeamRest r = rest[next_rest];
      r.beam = static_cast<Index>(kept.size());
      out.rest.push_back(r);
    }
    kept.push_back({i, j});
    out.broken.push_back(broken[at(b)]);
  }
  out.pairs.resize(static_cast<Index>(kept.size()), 2);
  for (std::size_t b = 0; b < kept.size(); ++b)
    out.pairs.row(static_cast<Index>(b)) << kept[b][0], kept[b][1];
  return out;
}

void DeSet::append(const DeSet& other) {
  const Index n0 = size(), m0 = num_beams();
  resize(n0 + other.size());
  for (Index q = 0; q < other.size(); ++q) copy_de(n0 + q, other, q);
  pairs.conservativeResize(m0 + other.num_beams(), 2);
  for (Index b = 0; b < other.num_beams(); ++b)
    pairs.row(m0 + b) << n0 + other.pairs(b, 0), n0 + other.pairs(b, 1);
  broken.insert(broken.end(), other.broken.begin(), other.broken.end());
  for (BeamRest r : other.rest) {
    r.beam += m0;
    rest.push_back(r);
  }
}

void DeSet::append_beams(std::span<const std::array<Index, 2>> new_pairs,
                         std::span<const BeamRest> rests) {
  if (!rests.empty() && rests.size() != new_pairs.size())
    throw_input("DE set: ", rests.size(), " rest states for ", new_pairs.size(), " new beams");
  const Index m0 = num_beams();
  pairs.conservativeResize(m0 + static_cast<Index>(new_pairs.size()), 2);
  for (std::size_t k = 0; k < new_pairs.size(); ++k) {
    const Index b = m0 + static_cast<Index>(k);
    pairs.row(b) << new_pairs[k][0], new_pairs[k][1];
    broken.push_back(0);
    if (!rests.empty()) {
      BeamRest r = rests[k];
      r.beam = b;
      rest.push_back(r);
    }
  }
}

void DeSet::check(const std::string& what) const {
  const Index n = size();
  if (reference.rows() != n || position.rows() != n || velocity.rows() != n ||
      angular_velocity.rows() != n || density.size() != n ||
      static_cast<Index>(on_boundary.size()) != n || static_cast<Index>(orientation.size()) != n ||
      static_cast<Index>(region.size()) != n || static_cast<Index>(template_id.size()) != n)
    throw_input(what, ": the DE arrays disagree on the particle count (", n, ")");
  if (static_cast<Index>(broken.size()) != num_beams())
    throw_input(what, ": ", broken.size(), " broken flags for ", num_beams(), " beams");
  for (Index b = 0; b < num_beams(); ++b)
    if (pairs(b, 0) < 0 || pairs(b, 1) >= n || pairs(b, 0) >= pairs(b, 1))
      throw_input(what, ": beam ", b, " joins particles ", pairs(b, 0), " and ", pairs(b, 1),
                  " (allowed 0 <= i < j < ", n, ")");
  for (std::size_t k = 0; k < rest.size(); ++k) {
    const Index b = rest[k].beam;
    if (b < 0 || b >= num_beams() || (k > 0 && b <= rest[k - 1].beam))
      throw_input(what, ": relaxed beam ", b, " (allowed ascending in [0, ", num_beams(), "))");
  }
}

void DeSet::save_topology(StateArchive& a, const std::string& p) const {
  a.put_matrix(p + "reference", reference);
  a.put(p + "radius", std::span<const double>(radius.data(), at(radius.size())));
  a.put(p + "on_boundary", std::span<const std::uint8_t>(on_boundary));
  a.put_matrix(p + "pairs", pairs);
  a.put(p + "region", std::span<const std::int64_t>(region));
  a.put(p + "template", std::span<const std::int64_t>(template_id));
  // Rest states: beam, then x_i, q_i, x_j, q_j (quaternions as x, y, z, w).
  RestRows rows(static_cast<Index>(rest.size()), 14);
  std::vector<std::int64_t> beam;
  for (std::size_t k = 0; k < rest.size(); ++k) {
    const BeamRest& r = rest[k];
    beam.push_back(r.beam);
    rows.row(static_cast<Index>(k)) << r.x_i.transpose(), r.q_i.coeffs().transpose(),
        r.x_j.transpose(), r.q_j.coeffs().transpose();
  }
  a.put(p + "rest_beam", std::span<const std::int64_t>(beam));
  a.put_matrix(p + "rest", rows);
}

DeSet DeSet::restore_topology(const StateArchive& a, const std::string& p, double rho) {
  DeSet d;
  d.reference = a.matrix<MatX3d>(p + "reference");
  const Index n = d.reference.rows();
  const std::vector<double> r = a.doubles(p + "radius");
  d.radius = Eigen::Map<const Eigen::VectorXd>(r.data(), static_cast<Index>(r.size()));
  d.on_boundary = a.bytes(p + "on_boundary");
  d.pairs = a.matrix<MatX2i>(p + "pairs");
  const std::vector<std::int64_t> region = a.integers(p + "region");
  const std::vector<std::int64_t> tid = a.integers(p + "template");
  d.region.assign(region.begin(), region.end());
  d.template_id.assign(tid.begin(), tid.end());
  if (d.radius.size() != n || static_cast<Index>(d.on_boundary.size()) != n ||
      static_cast<Index>(d.region.size()) != n || static_cast<Index>(d.template_id.size()) != n)
    throw_input("checkpoint: the DE arrays disagree on the particle count (", n, ")");
  const std::vector<std::int64_t> beam = a.integers(p + "rest_beam");
  const RestRows rows = a.matrix<RestRows>(p + "rest");
  if (rows.rows() != static_cast<Index>(beam.size())) throw_bad_shape(p + "rest");
  for (std::size_t k = 0; k < beam.size(); ++k) {
    const auto row = rows.row(static_cast<Index>(k));
    BeamRest rs;
    rs.beam = beam[k];
    rs.x_i = row.segment<3>(0).transpose();
    rs.q_i.coeffs() = row.segment<4>(3).transpose();
    rs.x_j = row.segment<3>(7).transpose();
    rs.q_j.coeffs() = row.segment<4>(10).transpose();
    d.rest.push_back(rs);
  }
  d.position = d.reference;
  d.velocity = MatX3d::Zero(n, 3);
  d.angular_velocity = MatX3d::Zero(n, 3);
  d.orientation.assign(at(n), Quat::Identity());
  d.density = Eigen::VectorXd::Constant(n, rho);
  d.broken.assign(at(d.pairs.rows()), 0);
  d.check("checkpoint");
  return d;
}

} // namespace fdem
