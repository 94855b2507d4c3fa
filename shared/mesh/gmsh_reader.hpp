#pragma once
// Gmsh .msh files (format 2.x and 4.x, ASCII or binary) read through the Gmsh
// SDK.

#include "shared/mesh/volume_mesh.hpp"

#include <filesystem>

namespace fdem {

// Reads the 3D elements of a .msh file: all linear hexahedra (Gmsh type 5 → H8)
// or all linear tetrahedra (type 4 → T4); Gmsh's node orders are ours. Nodes
// are the ones those elements use, renumbered compactly in ascending Gmsh tag
// order; elements keep Gmsh's order. Physical groups become named groups, named
// by their physical name or "physical_<tag>" when unnamed: volume groups →
// element groups; surface, curve and point groups → node groups of the nodes of
// their elements that belong to the volume mesh (groups of one name in several
// dimensions are merged). Lower-dimensional elements are otherwise ignored.
//
// Throws InputError naming the file when it is missing, not a .msh file of a
// supported version, unreadable for Gmsh, has no 3D elements, mixes element
// types or has 3D elements other than H8/T4 (the message lists what was found),
// or has an inverted element (named by its Gmsh element tag).
//
// Gmsh runs in a forked child process, one gmsh::initialize() … gmsh::finalize()
// session per call (quiet, without reading the user's Gmsh configuration
// files), which only copies out what Gmsh read; the checks and the conversion
// run here. So a malformed file that crashes Gmsh 4.8's parser, makes it loop
// (past 60 s + 2 s per MB) or exhausts memory is an InputError as well, and the
// calling process never holds Gmsh state. Calls are serialised by a lock.
VolumeMesh read_gmsh(const std::filesystem::path& file);

} // namespace fdem
