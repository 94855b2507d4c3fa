#pragma once
// Reductions whose result does not depend on the number of OpenMP threads:
// the range is cut into fixed blocks (independent of the thread count), each
// block is summed in order, then the block sums are added in order. An OpenMP
// `reduction(+:)` would add partial sums in a thread-dependent order.

#include "shared/geometry/types.hpp"

#include <algorithm>
#include <vector>

namespace fdem::detail {

inline constexpr Index sum_block = 1024;

// zero + Σ_{i<n} term(i), T = double or Vec3.
template <class T, class Term>
T deterministic_sum(Index n, const T& zero, const Term& term) {
  const Index blocks = (n + sum_block - 1) / sum_block;
  std::vector<T> partial(static_cast<std::size_t>(blocks), zero);
#pragma omp parallel for schedule(static) if (blocks > 1)
  for (Index b = 0; b < blocks; ++b) {
    T acc = zero;
    const Index end = std::min(n, (b + 1) * sum_block);
    for (Index i = b * sum_block; i < end; ++i) acc += term(i);
    partial[static_cast<std::size_t>(b)] = acc;
  }
  T total = zero;
  for (const T& p : partial) total += p;
  return total;
}

} // namespace fdem::detail
