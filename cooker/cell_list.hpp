#pragma once
// A plain cell list over points (counting sort by cell, x fastest), for the
// one-off neighbour searches of bonding and of the quality report. The
// relaxation keeps its own Verlet lists.

#include "shared/geometry/types.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

namespace fdem::cooker {

class CellList {
public:
  // Cells of side ≥ min_cell (> 0) over the points' box.
  CellList(const MatX3d& points, double min_cell) {
    Box3 box;
    for (Index i = 0; i < points.rows(); ++i) box.extend(points.row(i).transpose());
    if (box.empty()) box.extend(Vec3::Zero());
    lo_ = box.lo;
    h_ = min_cell;
    for (int k = 0; k < 3; ++k)
      dims_[k] = std::max<Index>(1, static_cast<Index>(std::floor(box.size()[k] / h_)) + 1);
    // Keep the cell count near the point count for sparse, elongated sets.
    while (dims_[0] * dims_[1] * dims_[2] > 8 * points.rows() + 64) {
      h_ *= 1.25;
      for (int k = 0; k < 3; ++k)
        dims_[k] = std::max<Index>(1, static_cast<Index>(std::floor(box.size()[k] / h_)) + 1);
    }
    const Index nc = dims_[0] * dims_[1] * dims_[2], n = points.rows();
    start_.assign(nc + 1, 0);
    std::vector<Index> cell(n);
    for (Index i = 0; i < n; ++i) {
      cell[i] = index(coords(points.row(i).transpose()));
      ++start_[cell[i] + 1];
    }
    for (Index c = 0; c < nc; ++c) start_[c + 1] += start_[c];
    std::vector<Index> fill(start_.begin(), start_.end() - 1);
    items_.resize(n);
    for (Index i = 0; i < n; ++i) items_[fill[cell[i]]++] = i;
  }

  double cell_size() const { return h_; }

  // Calls f(j) for every point j in the 27 cells around p, in a fixed order.
  // Only points within cell_size() of p are guaranteed to be visited.
  template <class F>
  void for_each_near(const Vec3& p, F&& f) const {
    const auto c = coords(p);
    for (Index z = std::max<Index>(c[2] - 1, 0); z <= std::min(c[2] + 1, dims_[2] - 1); ++z)
      for (Index y = std::max<Index>(c[1] - 1, 0); y <= std::min(c[1] + 1, dims_[1] - 1); ++y)
        for (Index x = std::max<Index>(c[0] - 1, 0); x <= std::min(c[0] + 1, dims_[0] - 1); ++x) {
          const Index cc = index({x, y, z});
          for (Index k = start_[cc]; k < start_[cc + 1]; ++k) f(items_[k]);
        }
  }

private:
  std::array<Index, 3> coords(const Vec3& p) const {
    std::array<Index, 3> c;
    for (int k = 0; k < 3; ++k)
      c[k] =
          std::clamp<Index>(static_cast<Index>(std::floor((p[k] - lo_[k]) / h_)), 0, dims_[k] - 1);
    return c;
  }
  Index index(const std::array<Index, 3>& c) const {
    return c[0] + dims_[0] * (c[1] + dims_[1] * c[2]);
  }

  Vec3 lo_;
  double h_;
  std::array<Index, 3> dims_;
  std::vector<Index> start_, items_;
};

} // namespace fdem::cooker
