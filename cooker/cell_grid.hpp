#pragma once
// The cooker's background grid: cubic cells of side h over the
// shell's box, each labelled once as outside, inside or boundary, so that only
// spheres in boundary cells ever look at the mesh.
//
// A cell is `boundary` when some triangle comes within `band` of some point of
// the cell (tested conservatively: within band + half-diagonal of its centre);
// it then lists those triangles, a superset of every triangle within `band` of
// any point of the cell. The other cells are labelled by connected component
// (6-neighbours): a component never meets the surface, so it lies wholly on one
// side, and one ray vote (ShellQuery::inside) settles it.

#include "cooker/shell_inside.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

namespace fdem::cooker {

enum class CellLabel : std::uint8_t { outside = 0, inside = 1, boundary = 2 };

struct CellGrid {
  Vec3 origin = Vec3::Zero(); // corner of cell (0, 0, 0)
  double h = 0.0;
  double band = 0.0;
  std::array<Index, 3> dims{0, 0, 0};
  std::vector<CellLabel> label;     // per cell, x fastest
  std::vector<Index> near_offset;   // CSR over cells: triangles near cell c are
  std::vector<Index> near_triangle; // near_triangle[near_offset[c] .. near_offset[c+1])

  Index num_cells() const { return dims[0] * dims[1] * dims[2]; }
  Index index(Index ix, Index iy, Index iz) const { return ix + dims[0] * (iy + dims[1] * iz); }
  std::array<Index, 3> coords(const Vec3& p) const {
    std::array<Index, 3> c;
    for (int k = 0; k < 3; ++k)
      c[k] =
          std::clamp<Index>(static_cast<Index>(std::floor((p[k] - origin[k]) / h)), 0, dims[k] - 1);
    return c;
  }
  Index cell_of(const Vec3& p) const {
    const auto c = coords(p);
    return index(c[0], c[1], c[2]);
  }
  Vec3 centre(Index cell) const {
    const Index ix = cell % dims[0], iy = (cell / dims[0]) % dims[1],
                iz = cell / (dims[0] * dims[1]);
    return origin + h * Vec3(ix + 0.5, iy + 0.5, iz + 0.5);
  }
};

// Builds the grid over the shell's box padded by one cell. `threads` ≤ 0 uses
// the OpenMP default; the result does not depend on it.
CellGrid build_cell_grid(const ShellQuery& query, double h, double band, int threads);

} // namespace fdem::cooker
