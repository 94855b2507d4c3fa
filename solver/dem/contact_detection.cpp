#include "solver/dem/contact_detection.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

namespace fdem {

namespace {

struct CellGrid {
  Vec3 lo;
  double h = 1.0;
  Index nx = 1, ny = 1, nz = 1;

  Index clamp_cell(double coordinate, double origin, Index n) const {
    return std::clamp<Index>(static_cast<Index>(std::floor((coordinate - origin) / h)), 0, n - 1);
  }
  Index cell_of(const Vec3& x) const {
    return (clamp_cell(x.z(), lo.z(), nz) * ny + clamp_cell(x.y(), lo.y(), ny)) * nx +
           clamp_cell(x.x(), lo.x(), nx);
  }
};

// Particles sorted into cells at least 2 r_max + reach wide, so every pair within
// r_i + r_j + reach lies in neighbouring cells.
struct CellList {
  CellGrid grid;
  std::vector<Index> cell, cell_start, sorted;

  CellList(const MatX3d& position, const Eigen::VectorXd& radius, double reach) {
    const Index np = position.rows();
    grid.lo = position.colwise().minCoeff().transpose();
    const Vec3 extent = position.colwise().maxCoeff().transpose() - grid.lo;
    grid.h = 2.0 * radius.maxCoeff() + reach;
    // At most ~2 cells per particle: a sparse cloud in a large box would otherwise allocate
    // cells it never uses. Cells are at least h wide, so the 27-cell stencil stays complete.
    auto cells_along = [&](double e) { return std::max<Index>(1, static_cast<Index>(e / grid.h)); };
    while (static_cast<double>(cells_along(extent.x())) *
               static_cast<double>(cells_along(extent.y())) *
               static_cast<double>(cells_along(extent.z())) >
           2.0 * static_cast<double>(np) + 8.0)
      grid.h *= 1.26;
    grid.nx = cells_along(extent.x());
    grid.ny = cells_along(extent.y());
    grid.nz = cells_along(extent.z());
    const Index num_cells = grid.nx * grid.ny * grid.nz;
    // Counting sort of particles by cell (stable: ascending inside a cell).
    cell.resize(np);
    cell_start.assign(num_cells + 1, 0);
    sorted.resize(np);
    for (Index p = 0; p < np; ++p) {
      cell[p] = grid.cell_of(position.row(p).transpose());
      ++cell_start[cell[p] + 1];
    }
    for (Index c = 0; c < num_cells; ++c) cell_start[c + 1] += cell_start[c];
    std::vector<Index> fill(cell_start.begin(), cell_start.end() - 1);
    for (Index p = 0; p < np; ++p) sorted[fill[cell[p]]++] = p;
  }

  // emit(j) for every j > i (or every j ≠ i) closer to i than r_i + r_j + reach.
  template <bool kAboveOnly, class Emit>
  void visit(const MatX3d& position, const Eigen::VectorXd& radius, double reach, Index i,
             Emit&& emit) const {
    const Vec3 xi = position.row(i).transpose();
    const Index ci = cell[i];
    const Index cx = ci % grid.nx, cy = (ci / grid.nx) % grid.ny, cz = ci / (grid.nx * grid.ny);
    for (Index z = std::max<Index>(cz - 1, 0); z <= std::min(cz + 1, grid.nz - 1); ++z)
      for (Index y = std::max<Index>(cy - 1, 0); y <= std::min(cy + 1, grid.ny - 1); ++y)
        for (Index x = std::max<Index>(cx - 1, 0); x <= std::min(cx + 1, grid.nx - 1); ++x) {
          const Index c = (z * grid.ny + y) * grid.nx + x;
          for (Index s = cell_start[c]; s < cell_start[c + 1]; ++s) {
            const Index j = sorted[s];
            if (kAboveOnly ? j <= i : j == i) continue;
            const double range = radius[i] + radius[j] + reach;
            if ((position.row(j).transpose() - xi).squaredNorm() < range * range) emit(j);
          }
        }
  }
};

// The beam joining i and j (intact or broken), found among i's few beams, or −1.
Index beam_between(Index i, Index j, const MatX2i& beam_pairs,
                   const std::vector<Index>& beam_offset, const std::vector<Index>& beam_entry) {
  for (Index e = beam_offset[i]; e < beam_offset[i + 1]; ++e) {
    const Index b = beam_entry[e] / 2;
    if (beam_pairs(b, 0) + beam_pairs(b, 1) - i == j) return b;
  }
  return -1;
}

// Per-particle CSR of the pairs, ascending pair index.
void index_pairs(Index np, ContactCandidates& out) {
  const Index num_pairs = out.size();
  out.offset.assign(np + 1, 0);
  for (Index k = 0; k < num_pairs; ++k) {
    ++out.offset[out.first[k] + 1];
    ++out.offset[out.second[k] + 1];
  }
  for (Index p = 0; p < np; ++p) out.offset[p + 1] += out.offset[p];
  out.entry.resize(2 * num_pairs);
  std::vector<Index> fill(out.offset.begin(), out.offset.end() - 1);
  for (Index k = 0; k < num_pairs; ++k) {
    out.entry[fill[out.first[k]]++] = 2 * k;
    out.entry[fill[out.second[k]]++] = 2 * k + 1;
  }
}

} // namespace

void find_contact_candidates(const MatX3d& position, const Eigen::VectorXd& radius, double skin,
                             const MatX2i& beam_pairs, const std::vector<Index>& beam_offset,
                             const std::vector<Index>& beam_entry, ContactCandidates& out) {
  const Index np = position.rows();
  out.first.clear();
  out.second.clear();
  out.beam.clear();
  out.offset.assign(np + 1, 0);
  out.entry.clear();
  out.position_at_build = position;
  out.skin = skin;
  if (np < 2) return;
  const CellList cells(position, radius, skin);

  // Count, then fill: each particle i owns a fixed slice of the output, so the list is the
  // same for any number of threads.
  std::vector<Index> start(np + 1, 0);
#pragma omp parallel for schedule(dynamic, 256) if (np >= 2048)
  for (Index i = 0; i < np; ++i) {
    Index k = 0;
    cells.visit<true>(position, radius, skin, i, [&](Index) { ++k; });
    start[i + 1] = k;
  }
  for (Index i = 0; i < np; ++i) start[i + 1] += start[i];
  const Index num_pairs = start[np];
  out.first.resize(num_pairs);
  out.second.resize(num_pairs);
  out.beam.assign(num_pairs, -1);
#pragma omp parallel for schedule(dynamic, 256) if (np >= 2048)
  for (Index i = 0; i < np; ++i) {
    Index k = start[i];
    cells.visit<true>(position, radius, skin, i, [&](Index j) {
      out.first[k] = i;
      out.second[k] = j;
      ++k;
    });
    std::sort(out.second.begin() + start[i], out.second.begin() + k);
    for (Index q = start[i]; q < k; ++q)
      out.beam[q] = beam_between(i, out.second[q], beam_pairs, beam_offset, beam_entry);
  }
  index_pairs(np, out);
}

ContactPairs find_pairs_near(const MatX3d& position, const Eigen::VectorXd& radius, double reach,
                             std::span<const std::uint8_t> flagged, const MatX2i& beam_pairs,
                             const std::vector<Index>& beam_offset,
                             const std::vector<Index>& beam_entry) {
  ContactPairs out;
  const Index np = position.rows();
  if (np < 2) return out;
  const CellList cells(position, radius, reach);
  std::vector<std::array<Index, 2>> pairs;
  for (Index i = 0; i < np; ++i) {
    if (!flagged[static_cast<std::size_t>(i)]) continue;
    cells.visit<false>(position, radius, reach, i, [&](Index j) {
      // A pair of two flagged particles is met from both ends; its lower end keeps it.
      if (j > i || !flagged[static_cast<std::size_t>(j)])
        pairs.push_back({std::min(i, j), std::max(i, j)});
    });
  }
  std::sort(pairs.begin(), pairs.end());
  out.first.reserve(pairs.size());
  out.second.reserve(pairs.size());
  out.beam.reserve(pairs.size());
  for (const auto& [i, j] : pairs) {
    out.first.push_back(i);
    out.second.push_back(j);
    out.beam.push_back(beam_between(i, j, beam_pairs, beam_offset, beam_entry));
  }
  return out;
}

void extend_contact_candidates(const MatX3d& position, const Eigen::VectorXd& radius,
                               Index first_new, const MatX2i& beam_pairs,
                               const std::vector<Index>& beam_offset,
                               const std::vector<Index>& beam_entry, const ContactCandidates& c,
                               ContactCandidates& out) {
  const Index np = position.rows();
  const double skin = c.skin;
  if (first_new <= 0 || first_new > np || c.position_at_build.rows() != first_new ||
      !(skin > 0.0)) {
    find_contact_candidates(position, radius, skin, beam_pairs, beam_offset, beam_entry, out);
    return;
  }
  // d: how far an old particle has moved since the list was built (exact, any order).
  double d2 = 0.0;
  for (Index p = 0; p < first_new; ++p)
    d2 = std::max(d2, (position.row(p) - c.position_at_build.row(p)).squaredNorm());
  const double d = std::sqrt(d2);
  if (d > 0.5 * skin) {
    find_contact_candidates(position, radius, skin, beam_pairs, beam_offset, beam_entry, out);
    return;
  }
  // A pair of an old particle j and a new one i found beyond r_i + r_j + skin + d now
  // cannot touch before the skin test rebuilds the list: i moves at most skin/2 from here,
  // j at most skin/2 from where it was built, which is within d of here.
  std::vector<std::uint8_t> is_new(static_cast<std::size_t>(np), 0);
  std::fill(is_new.begin() + first_new, is_new.end(), std::uint8_t{1});
  const ContactPairs added =
      find_pairs_near(position, radius, skin + d, is_new, beam_pairs, beam_offset, beam_entry);
  // Merge: both lists ascend in (first, second), and no pair is in both.
  ContactCandidates& merged = out;
  merged = ContactCandidates();
  const std::size_t total = c.first.size() + added.first.size();
  merged.first.reserve(total);
  merged.second.reserve(total);
  merged.beam.reserve(total);
  std::size_t a = 0, b = 0;
  const auto before = [&](std::size_t x, std::size_t y) {
    return c.first[x] != added.first[y] ? c.first[x] < added.first[y]
                                        : c.second[x] < added.second[y];
  };
  while (a < c.first.size() || b < added.first.size()) {
    const bool old_first = b == added.first.size() || (a < c.first.size() && before(a, b));
    const ContactPairs& from = old_first ? static_cast<const ContactPairs&>(c) : added;
    const std::size_t k = old_first ? a++ : b++;
    merged.first.push_back(from.first[k]);
    merged.second.push_back(from.second[k]);
    merged.beam.push_back(from.beam[k]);
  }
  merged.position_at_build.resize(np, 3);
  merged.position_at_build.topRows(first_new) = c.position_at_build;
  merged.position_at_build.bottomRows(np - first_new) = position.bottomRows(np - first_new);
  merged.skin = skin;
  index_pairs(np, merged);
}

double max_displacement_since_build(const MatX3d& position, const ContactCandidates& c) {
  if (c.position_at_build.rows() != position.rows()) return std::numeric_limits<double>::infinity();
  double m2 = 0.0;
  const Index n = position.rows();
  // max is exact in any order, so this reduction is thread-count independent.
#pragma omp parallel for reduction(max : m2) schedule(static) if (n >= 2048)
  for (Index p = 0; p < n; ++p)
    m2 = std::max(m2, (position.row(p) - c.position_at_build.row(p)).squaredNorm());
  return std::sqrt(m2);
}

} // namespace fdem
