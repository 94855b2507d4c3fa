#include "cooker/cell_grid.hpp"

#include "cooker/threads.hpp"
#include "shared/util/error.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <deque>

namespace fdem::cooker {

CellGrid build_cell_grid(const ShellQuery& query, double h, double band, int threads) {
  CellGrid g;
  g.h = h;
  g.band = band;
  const Box3 box = query.geometry().bbox();
  g.origin = box.lo - Vec3::Constant(h);
  for (int k = 0; k < 3; ++k)
    g.dims[k] = static_cast<Index>(std::ceil((box.hi[k] - box.lo[k]) / h)) + 2;
  const Index nc = g.num_cells();
  g.label.assign(nc, CellLabel::outside);
  const int nthreads = threads_for(nc, threads, 5000);

  // Near triangles per cell: one bounded point query per cell; cells are
  // processed in fixed chunks whose lists are concatenated in cell order.
  const double reach = band + 0.5 * std::sqrt(3.0) * h;
  const Index chunk = 4096;
  const Index nchunks = (nc + chunk - 1) / chunk;
  std::vector<std::vector<Index>> chunk_counts(nchunks), chunk_lists(nchunks);
#pragma omp parallel num_threads(nthreads)
  {
    std::vector<Index> near;
#pragma omp for schedule(dynamic, 1)
    for (Index ch = 0; ch < nchunks; ++ch) {
      const Index c0 = ch * chunk, c1 = std::min(nc, c0 + chunk);
      auto& counts = chunk_counts[ch];
      auto& list = chunk_lists[ch];
      counts.resize(c1 - c0);
      for (Index c = c0; c < c1; ++c) {
        query.triangles_within(g.centre(c), reach, near);
        counts[c - c0] = static_cast<Index>(near.size());
        list.insert(list.end(), near.begin(), near.end());
      }
    }
  }
  g.near_offset.assign(nc + 1, 0);
  for (Index ch = 0; ch < nchunks; ++ch) {
    const Index c0 = ch * chunk;
    for (std::size_t i = 0; i < chunk_counts[ch].size(); ++i)
      g.near_offset[c0 + i + 1] = chunk_counts[ch][i];
  }
  for (Index c = 0; c < nc; ++c) g.near_offset[c + 1] += g.near_offset[c];
  g.near_triangle.reserve(g.near_offset[nc]);
  for (auto& list : chunk_lists) {
    g.near_triangle.insert(g.near_triangle.end(), list.begin(), list.end());
    std::vector<Index>().swap(list);
  }
  for (Index c = 0; c < nc; ++c)
    if (g.near_offset[c + 1] > g.near_offset[c]) g.label[c] = CellLabel::boundary;

  // Components of non-boundary cells, each labelled by one ray vote.
  std::vector<std::uint8_t> seen(nc, 0);
  std::vector<Index> stack, component;
  for (Index start = 0; start < nc; ++start) {
    if (seen[start] || g.label[start] == CellLabel::boundary) continue;
    component.clear();
    stack.push_back(start);
    seen[start] = 1;
    while (!stack.empty()) {
      const Index c = stack.back();
      stack.pop_back();
      component.push_back(c);
      const Index ix = c % g.dims[0], iy = (c / g.dims[0]) % g.dims[1],
                  iz = c / (g.dims[0] * g.dims[1]);
      const Index nb[6][3] = {{ix - 1, iy, iz}, {ix + 1, iy, iz}, {ix, iy - 1, iz},
                              {ix, iy + 1, iz}, {ix, iy, iz - 1}, {ix, iy, iz + 1}};
      for (const auto& q : nb) {
        if (q[0] < 0 || q[1] < 0 || q[2] < 0 || q[0] >= g.dims[0] || q[1] >= g.dims[1] ||
            q[2] >= g.dims[2])
          continue;
        const Index n = g.index(q[0], q[1], q[2]);
        if (seen[n] || g.label[n] == CellLabel::boundary) continue;
        seen[n] = 1;
        stack.push_back(n);
      }
    }
    // The padding layer touches the grid's faces and is outside by
    // construction; any other component takes the rays' verdict.
    const bool touches_pad = std::any_of(component.begin(), component.end(), [&](Index c) {
      const Index ix = c % g.dims[0], iy = (c / g.dims[0]) % g.dims[1],
                  iz = c / (g.dims[0] * g.dims[1]);
      return ix == 0 || iy == 0 || iz == 0 || ix == g.dims[0] - 1 || iy == g.dims[1] - 1 ||
             iz == g.dims[2] - 1;
    });
    const bool in = !touches_pad && query.inside(g.centre(component.front()));
    for (Index c : component) g.label[c] = in ? CellLabel::inside : CellLabel::outside;
  }
  return g;
}

} // namespace fdem::cooker
