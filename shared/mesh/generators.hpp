#pragma once
// Structured volume-mesh generators: a box, the notched tensile plate of the
// paper's Figure 19 (sec. 6.2) and the Kalthoff–Winkler half plate (sec. 6.3,
// Table 4). SI units (m).
//
// Every generator builds a tensor-product grid whose lines pass exactly
// through the geometry's features (box faces, notch faces and tips), then keeps
// the cells outside the notches. So a notch is a slot of removed cells, and its
// faces are grid planes.
//
// Layout of the result (make_grid and everything built on it):
// - cells are visited x fastest, then y, then z; kept cells give the elements
//   in that order: one H8 per cell, or for T4 six tetrahedra per cell
//   (consecutive), the Kuhn split along the cell diagonal from its (-,-,-) to
//   its (+,+,+) corner. Every cell is split the same way, so neighbouring cells'
//   face diagonals match and the T4 mesh is conforming; all volumes are > 0.
// - nodes are the grid points used by a kept cell, numbered in the same x-fastest
//   order, compactly.
// - node groups "xmin", "xmax", "ymin", "ymax", "zmin", "zmax": nodes on the
//   grid's bounding planes; element group "all". Generators add their own
//   groups (documented per spec).

#include "shared/mesh/volume_mesh.hpp"

#include <array>
#include <functional>
#include <span>
#include <vector>

namespace fdem {

// One station of a graded grid line: the line passes exactly through
// `position`, and the cell size there is about `size`.
struct GridStation {
  double position = 0.0;
  double size = 0.0;
};

// Grid coordinates through stations sorted by position (at least two). Between
// two stations the target size varies linearly from one station's size to the
// next; the segment gets max(1, round(∫ ds / h(s))) cells placed so that each
// spans the same ∫ ds / h. Throws InputError on unsorted stations or sizes ≤ 0.
std::vector<double> graded_grid_line(std::span<const GridStation> stations);

// Decides whether cell (i, j, k), spanning [xs[i], xs[i+1]] × …, is kept.
using CellFilter = std::function<bool(Index i, Index j, Index k)>;

// Tensor-product mesh over strictly increasing coordinate lines (each at least
// two values), optionally keeping only the cells `keep` accepts (all when
// empty). Layout and groups as described at the top of this file.
VolumeMesh make_grid(std::span<const double> xs, std::span<const double> ys,
                     std::span<const double> zs, ElementType type = ElementType::H8,
                     const CellFilter& keep = {});

// Box [lo, hi] with n = {nx, ny, nz} equal cells per direction: nx·ny·nz H8 or
// 6·nx·ny·nz T4, (nx+1)(ny+1)(nz+1) nodes. Cell (i, j, k) is H8 element
// i + nx (j + ny k), or T4 elements 6 (i + nx (j + ny k)) + 0…5.
VolumeMesh make_box(const Vec3& lo, const Vec3& hi, const std::array<Index, 3>& n,
                    ElementType type = ElementType::H8);

// The notched tensile specimen of Figure 19: a plate loaded along x through its
// ends x = 0 and x = length (node groups "xmin", "xmax"), with rectangular edge
// notches at mid-length that put the crack across the ligament, perpendicular to
// the load. The figure's notch dimensions are not given in the text, so they are
// parameters; the defaults (0.1 m deep, 0.02 m wide: a tenth of the width and a
// fifth of the thickness) make a sharp notch that a 0.1 m mesh still resolves
// with one cell across. Frame: x ∈ [0, length], y ∈ [0, width], z ∈ [0, thickness].
// Each notch is the slot |x − length/2| < notch_width/2, from y = 0 up to
// y = notch_depth (and, with notch_both_edges, from y = width − notch_depth up
// to y = width), through the whole thickness.
//
// Extra groups: node group "notch" (nodes on the notch faces: the two flanks
// x = length/2 ± notch_width/2 and the tip y = notch_depth, resp. width −
// notch_depth, of each notch); element group "ligament" (the elements between
// the notch tips inside the notch band, where the crack is expected).
//
// Grid: in x, stations at 0 and length with element_size and at the notch flanks
// with notch_element_size; in y, stations at the notch tips (and edges) with
// notch_element_size and element_size at mid-width (at the un-notched edge for a
// single notch); `layers` equal cells through the thickness. With the defaults:
// 31 × 10 × 1 cells, 308 H8 (the two notch cells removed).
struct NotchedPlateSpec {
  double length = 3.0;             // x, the loading direction [m]
  double width = 1.0;              // y [m]
  double thickness = 0.1;          // z [m]
  double notch_depth = 0.1;        // along y from each notched edge [m]
  double notch_width = 0.02;       // along x, centred on x = length/2 [m]
  bool notch_both_edges = true;    // false: one notch, from y = 0
  double element_size = 0.1;       // target cell size away from the notch [m]
  double notch_element_size = 0.1; // target cell size at the notch faces [m]
  Index layers = 1;                // cells through the thickness
  ElementType type = ElementType::H8;
};
VolumeMesh make_notched_plate(const NotchedPlateSpec& spec = {});

// The modelled half of the Kalthoff–Winkler plate (Table 4): the 100 × 100 mm
// half of the 100 × 200 × 9 mm plate whose two 50 mm notches are 50 mm apart.
// Frame: x along the notch with the impacted edge at x = 0, y across with the
// symmetry plane (between the two notches) at y = 0, z through the thickness.
// The notch is a slot |y − notch_offset| < notch_width/2 for 0 ≤ x ≤
// notch_length, open at x = 0, with a flat tip face at x = notch_length,
// through the thickness. Default width 1 mm: the experiments' machined notches
// are a fraction of a millimetre to about 1.5 mm wide, and 1 mm keeps one
// notch-wide cell row at a moderate aspect ratio with the 5 mm default cells.
//
// Extra node groups: "impact" = nodes on x = 0 with 0 ≤ y ≤ notch_offset −
// notch_width/2 (the projectile strikes the edge between the two notches, i.e.
// between the symmetry plane and this notch); "symmetry" = nodes on y = 0 (same
// nodes as "ymin"); "notch" = nodes on the slot's faces (both flanks and the
// tip face).
//
// Grid: in x, stations at 0 and length with element_size and at the tip with
// notch_element_size; in y, at 0 and height with element_size and at both notch
// flanks with notch_element_size; `layers` equal cells through the thickness.
// With the defaults: 20 × 21 × 2 cells, 820 H8 (the 2 × 10 slot cells removed).
// Ahead of the tip (x > notch_length) the slot-wide row and the two rows on either side
// are blended into five equal rows over two cells in x (smoothstep), so that no
// notch-wide row runs through the plate; behind the tip the grid is as above.
struct KalthoffSpec {
  double length = 0.1;               // x, from the impacted edge [m]
  double height = 0.1;               // y, from the symmetry plane [m]
  double thickness = 0.009;          // z [m]
  double notch_offset = 0.025;       // y of the notch centre line (half the 50 mm spacing) [m]
  double notch_length = 0.05;        // a: x of the notch tip [m]
  double notch_width = 0.001;        // slot width along y [m]
  double element_size = 0.005;       // target cell size away from the notch [m]
  double notch_element_size = 0.005; // target cell size at the notch tip and flanks [m]
  Index layers = 2;                  // cells through the thickness
  ElementType type = ElementType::H8;
};
VolumeMesh make_kalthoff_half_plate(const KalthoffSpec& spec = {});

} // namespace fdem
