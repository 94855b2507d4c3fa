#pragma once
// Closed, outward-oriented triangulations of simple solids: the reference
// geometries of the cooker's tests and benchmarks, and the calibrator's block.
// Every shell returned passes ShellGeometry's checks without reorientation.

#include "shared/mesh/shell.hpp"

#include <array>

namespace fdem {

// Box [lo, hi], each face cut into a grid of quads (two triangles each);
// `cuts` = quads along x, y, z. {1, 1, 1} gives the 12-triangle box.
Shell make_box_shell(const Vec3& lo, const Vec3& hi, std::array<int, 3> cuts = {1, 1, 1});

// Sphere by `subdivisions` rounds of 4-to-1 splits of an icosahedron, the new
// vertices pushed onto the sphere (20 · 4^k triangles). The polyhedron is
// inscribed: its volume is slightly below 4/3 π R³.
Shell make_icosphere_shell(const Vec3& centre, double radius, int subdivisions);

// Torus about the z axis: tube radius `minor` around a circle of radius `major`,
// `n_major` × `n_minor` quads.
Shell make_torus_shell(const Vec3& centre, double major, double minor, int n_major, int n_minor);

// L bracket: the L-shaped profile with legs of length `leg` and thickness
// `thickness` along +x and +y from the origin, extruded over [0, depth] in z.
Shell make_l_bracket_shell(double leg, double thickness, double depth);

} // namespace fdem
