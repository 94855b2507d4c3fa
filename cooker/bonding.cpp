#include "cooker/bonding.hpp"

#include "cooker/cell_list.hpp"
#include "cooker/threads.hpp"
#include "shared/util/error.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <tuple>
#include <vector>

namespace fdem {

namespace {

struct Candidate {
  double gap; // relative: |x_i − x_j| / (r_i + r_j) − 1
  Index i, j;
  bool operator<(const Candidate& o) const {
    return std::tie(gap, i, j) < std::tie(o.gap, o.i, o.j);
  }
};

// Every pair i < j with relative gap ≤ max_gap, in (i, j) order.
std::vector<Candidate> near_pairs(const MatX3d& x, const Eigen::VectorXd& r, double max_gap,
                                  int threads) {
  const Index n = x.rows();
  if (n < 2) return {};
  const double reach = (1.0 + max_gap) * 2.0 * r.maxCoeff();
  const cooker::CellList cells(x, reach);
  const Index chunk = 1024, nchunks = (n + chunk - 1) / chunk;
  std::vector<std::vector<Candidate>> found(nchunks);
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
  for (Index ch = 0; ch < nchunks; ++ch) {
    auto& out = found[ch];
    std::vector<Candidate> mine;
    for (Index i = ch * chunk; i < std::min(n, (ch + 1) * chunk); ++i) {
      const Vec3 xi = x.row(i).transpose();
      mine.clear();
      cells.for_each_near(xi, [&](Index j) {
        if (j <= i) return;
        const double sum = r[i] + r[j];
        const double lim = (1.0 + max_gap) * sum;
        const double d2 = (xi - x.row(j).transpose()).squaredNorm();
        if (d2 <= lim * lim) mine.push_back({std::sqrt(d2) / sum - 1.0, i, j});
      });
      std::sort(mine.begin(), mine.end(),
                [](const Candidate& a, const Candidate& b) { return a.j < b.j; });
      out.insert(out.end(), mine.begin(), mine.end());
    }
  }
  std::vector<Candidate> all;
  for (auto& f : found) all.insert(all.end(), f.begin(), f.end());
  return all;
}

} // namespace

const char* to_string(CoordinationScope scope) {
  return scope == CoordinationScope::bulk ? "bulk" : "all";
}

CoordinationScope coordination_scope_from_string(std::string_view name) {
  if (name == "all") return CoordinationScope::all;
  if (name == "bulk") return CoordinationScope::bulk;
  throw_input("coordination scope '", name, "' is unknown; allowed: all, bulk");
}

Bonding bond_neighbours(const MatX3d& position, const Eigen::VectorXd& radius,
                        double coordination_target, std::optional<double> gap_factor, int threads,
                        const std::vector<std::uint8_t>* counted) {
  const Index n = position.rows();
  threads = cooker::threads_for(n, threads);
  Bonding out;
  std::vector<Candidate> chosen;
  if (gap_factor) {
    if (!(std::isfinite(*gap_factor) && *gap_factor >= 0.0 && *gap_factor < 1.0))
      throw_input("bond gap factor ", *gap_factor, " is invalid; allowed: 0 <= epsilon < 1");
    out.gap_factor = *gap_factor;
    chosen = near_pairs(position, radius, *gap_factor, threads);
  } else {
    if (!(std::isfinite(coordination_target) && coordination_target >= 0.0 &&
          coordination_target <= 14.0))
      throw_input("coordination target ", coordination_target, " is invalid; allowed: 0 to 14");
    if (counted && static_cast<Index>(counted->size()) != n)
      throw_input("bonding: ", counted->size(), " counted flags for ", n, " spheres");
    // A bond adds one end to the count per counted sphere it joins: 2 everywhere
    // without a mask, so that `wanted` ends are round(C·N/2) pairs.
    const auto weight = [&](const Candidate& c) -> Index {
      return counted ? Index((*counted)[c.i] != 0) + Index((*counted)[c.j] != 0) : 2;
    };
    out.counted = counted ? static_cast<Index>(std::count_if(counted->begin(), counted->end(),
                                                             [](std::uint8_t f) { return f; }))
                          : n;
    const Index wanted =
        counted ? static_cast<Index>(std::llround(coordination_target * double(out.counted)))
                : 2 * static_cast<Index>(std::llround(coordination_target * n / 2.0));
    if (wanted == 0) {
      out.pairs.resize(0, 2);
      return out;
    }
    // Widen the search until it holds enough bond ends; dense packings need one pass.
    for (double max_gap = 0.1;; max_gap *= 2.0) {
      if (max_gap > max_auto_gap_factor)
        throw_input("bonding: a mean coordination of ", coordination_target,
                    counted ? " in the bulk" : "", " would need bonds across gaps wider than ",
                    max_auto_gap_factor,
                    " (r_i + r_j); the part is too thin or the packing too loose for it (lower the "
                    "radius or the coordination target)");
      chosen = near_pairs(position, radius, std::min(max_gap, max_auto_gap_factor), threads);
      Index ends = 0;
      for (const Candidate& c : chosen) ends += weight(c);
      if (ends >= wanted) break;
    }
    double eps = 0.0;
    if (!counted) {
      const auto k = static_cast<std::ptrdiff_t>(wanted / 2 - 1);
      std::nth_element(chosen.begin(), chosen.begin() + k, chosen.end());
      eps = chosen[static_cast<std::size_t>(k)].gap;
    } else {
      // The smallest gap at which the counted ends add up to `wanted`.
      std::vector<Candidate> weighted;
      for (const Candidate& c : chosen)
        if (weight(c) > 0) weighted.push_back(c);
      std::sort(weighted.begin(), weighted.end());
      Index ends = 0;
      for (const Candidate& c : weighted) {
        ends += weight(c);
        eps = c.gap;
        if (ends >= wanted) break;
      }
    }
    out.gap_factor = eps;
    std::erase_if(chosen, [&](const Candidate& c) { return c.gap > eps; });
    std::sort(chosen.begin(), chosen.end(), [](const Candidate& a, const Candidate& b) {
      return std::tie(a.i, a.j) < std::tie(b.i, b.j);
    });
  }
  out.pairs.resize(static_cast<Index>(chosen.size()), 2);
  for (std::size_t k = 0; k < chosen.size(); ++k) {
    out.pairs(k, 0) = chosen[k].i;
    out.pairs(k, 1) = chosen[k].j;
  }
  return out;
}

} // namespace fdem
