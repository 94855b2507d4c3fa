#include "solver/dem/contact_detection.hpp"

#include <algorithm>
#include <array>
#include <cmath>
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

  CellGrid grid;
  grid.lo = position.colwise().minCoeff().transpose();
  const Vec3 extent = position.colwise().maxCoeff().transpose() - grid.lo;
  grid.h = 2.0 * radius.maxCoeff() + skin;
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
  std::vector<Index> cell(np), cell_start(num_cells + 1, 0), sorted(np);
  for (Index p = 0; p < np; ++p) {
    cell[p] = grid.cell_of(position.row(p).transpose());
    ++cell_start[cell[p] + 1];
  }
  for (Index c = 0; c < num_cells; ++c) cell_start[c + 1] += cell_start[c];
  {
    std::vector<Index> fill(cell_start.begin(), cell_start.end() - 1);
    for (Index p = 0; p < np; ++p) sorted[fill[cell[p]]++] = p;
  }

  auto visit = [&](Index i, auto&& emit) {
    const Vec3 xi = position.row(i).transpose();
    const Index ci = cell[i];
    const Index cx = ci % grid.nx, cy = (ci / grid.nx) % grid.ny, cz = ci / (grid.nx * grid.ny);
    for (Index z = std::max<Index>(cz - 1, 0); z <= std::min(cz + 1, grid.nz - 1); ++z)
      for (Index y = std::max<Index>(cy - 1, 0); y <= std::min(cy + 1, grid.ny - 1); ++y)
        for (Index x = std::max<Index>(cx - 1, 0); x <= std::min(cx + 1, grid.nx - 1); ++x) {
          const Index c = (z * grid.ny + y) * grid.nx + x;
          for (Index s = cell_start[c]; s < cell_start[c + 1]; ++s) {
            const Index j = sorted[s];
            if (j <= i) continue;
            const double range = radius[i] + radius[j] + skin;
            if ((position.row(j).transpose() - xi).squaredNorm() < range * range) emit(j);
          }
        }
  };

  // Count, then fill: each particle i owns a fixed slice of the output, so the list is the
  // same for any number of threads.
  std::vector<Index> start(np + 1, 0);
#pragma omp parallel for schedule(dynamic, 256) if (np >= 2048)
  for (Index i = 0; i < np; ++i) {
    Index k = 0;
    visit(i, [&](Index) { ++k; });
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
    visit(i, [&](Index j) {
      out.first[k] = i;
      out.second[k] = j;
      ++k;
    });
    std::sort(out.second.begin() + start[i], out.second.begin() + k);
    // Tag pairs joined by a beam (intact or broken) by scanning i's few beams.
    for (Index q = start[i]; q < k; ++q) {
      const Index j = out.second[q];
      for (Index e = beam_offset[i]; e < beam_offset[i + 1]; ++e) {
        const Index b = beam_entry[e] / 2;
        if (beam_pairs(b, 0) + beam_pairs(b, 1) - i == j) {
          out.beam[q] = b;
          break;
        }
      }
    }
  }

  // Per-particle CSR, ascending pair index.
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
