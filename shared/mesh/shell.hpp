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
  bool reoriented = false; // all faces flipped to face outward
  Index duplicate_vertices_merged = 0;
};

// Reads STL (ASCII or binary), OBJ or OFF, chosen by extension
// (case-insensitive), through CGAL's IO, then validates as make_valid_shell().
// Throws InputError naming the file and the problem (and a face or vertex id).
Shell read_shell(const std::filesystem::path& file, ShellReport* report = nullptr);

// Validates a triangle soup as a shell and orients it outward. `what` names the
// source in messages (a file name, "boundary of region 3").
Shell make_valid_shell(MatX3d vertices, MatX3i triangles, const std::string& what,
                       ShellReport* report = nullptr);

// Writers (used by tests and to export region boundaries): by extension, .stl
// (binary), .obj or .off.
void write_shell(const std::filesystem::path& file, const Shell& shell);

double shell_area(const Shell& shell);
double shell_volume(const Shell& shell); // signed; > 0 for a valid shell
Box3 shell_bbox(const Shell& shell);

} // namespace fdem
