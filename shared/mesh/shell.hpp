#pragma once
// Closed triangulated surfaces ("shells"): what the cooker fills.
//
// A Shell is always valid once constructed by read_shell() or make_valid_shell():
// closed, 2-manifold, consistently oriented with outward normals (right-hand
// rule on (v0, v1, v2)), free of self-intersections, with non-zero volume.

#include "shared/geometry/types.hpp"

#include <filesystem>
#include <string>
#include <vector>

namespace fdem {

struct Shell {
  MatX3d vertices;  // (V, 3)
  MatX3i triangles; // (T, 3), indices into vertices, outward orientation
};

// What validation did to the input, so callers can tell the user.
struct ShellReport {
  bool reoriented = false;                 // inside-out components were flipped to face outward
  Index duplicate_vertices_merged = 0;     // corners welded by identical coordinates
  Index unreferenced_vertices_removed = 0; // vertices no triangle uses, dropped
};

// Reads STL (ASCII or binary), OBJ or OFF (ASCII), chosen by extension
// (case-insensitive), STL and OBJ through CGAL's IO and OFF with our own reader
// (CGAL's trusts the sizes in the file), then validates as make_valid_shell().
// Sizes declared in a file are checked against its length before anything is
// allocated.
// Throws InputError naming the file and the problem (and a face or vertex id).
// Ids in messages count from 0 in file order (faces and vertices as stored;
// identical STL corners are welded first, in order of appearance).
Shell read_shell(const std::filesystem::path& file, ShellReport* report = nullptr);

// Validates a triangle soup as a shell and orients it outward. `what` names the
// source in messages (a file name, "boundary of region 3").
//
// Checks, in order, each failure one InputError line "<what>: <problem>":
// finite coordinates and ids in range; exact duplicate vertices merged (each
// keeps the smallest id, so messages use the input's ids); no zero-area face;
// no duplicate face; every edge shared by exactly two faces (more: not
// manifold; one: a hole); one fan of faces per vertex; neighbouring faces
// oriented alike (a face flipped against its neighbours is an error: which
// side is right would be a guess); no self-intersections (CGAL PMP); then each
// connected component is oriented outward, cavities inward (CGAL
// orient_to_bound_a_volume; reported as `reoriented`), and the volume must be
// positive. Unreferenced vertices are dropped; face order is kept.
Shell make_valid_shell(MatX3d vertices, MatX3i triangles, const std::string& what,
                       ShellReport* report = nullptr);

// Writers (used by tests and to export region boundaries): by extension, .stl
// (binary, so coordinates are rounded to float32), .obj or .off (17 digits,
// exact round trip). Throws InputError for an unknown extension or a path that
// cannot be opened, RuntimeError when writing fails.
void write_shell(const std::filesystem::path& file, const Shell& shell);

double shell_area(const Shell& shell);
double shell_volume(const Shell& shell); // signed; > 0 for a valid shell
Box3 shell_bbox(const Shell& shell);

} // namespace fdem
