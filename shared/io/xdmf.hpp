#pragma once
// XDMF 3 descriptions of data in HDF5 files, so that ParaView (Xdmf3 reader)
// opens meshes, particle sets and bond networks, and whole runs over time.
//
// The XML only points into the .h5 files ("pack.h5:/particles/position", by a
// path relative to the .xdmf file so the pair can be moved together); it holds
// no heavy data except the implicit 0..n-1 connectivity of a Polyvertex grid
// that has no connectivity dataset of its own.
//
// Structure written:
//   <Xdmf Version="3.0"><Domain>
//     static grids (added before any begin_time_step), each a Uniform grid
//     <Grid GridType="Collection" CollectionType="Temporal">   if there are time steps
//       <Grid GridType="Collection" CollectionType="Spatial"> <Time Value="t"/>
//         the grids of that step
//
// Conventions: node ordering of Hexahedron and Tetrahedron is VTK's, which is
// ours (shared/mesh/volume_mesh.hpp). An attribute's AttributeType follows
// from its dataset's shape: (n) or (n,1) Scalar, (n,3) Vector, (n,6) Tensor6,
// (n,9) Tensor, any other (n,k) Matrix (e.g. quaternions (n,4)).

#include "shared/geometry/types.hpp"

#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace fdem {

struct Packing;
namespace h5 {
class File;
}

enum class XdmfTopology { polyvertex, polyline, triangle, quadrilateral, tetrahedron, hexahedron };
enum class XdmfCenter { node, cell };
enum class XdmfNumber { float64, int64, uint8 };

int nodes_per_cell(XdmfTopology t); // polyline: 2 (one segment per cell)

// One dataset in an HDF5 file. `file` is a file-system path as the program
// sees it (absolute or relative to the working directory); the writer makes it
// relative to the .xdmf file's directory.
struct XdmfDataRef {
  std::filesystem::path file;
  std::string dataset; // "/particles/position"
  std::vector<Index> dims;
  XdmfNumber number = XdmfNumber::float64;
};

// A reference whose dims and number type are read from the file, so the XML
// cannot disagree with the data. InputError if the dataset is missing or not
// float64/int64/uint8-like (floating → float64; integer of 1 byte → uint8,
// other integers → int64).
XdmfDataRef xdmf_ref(const h5::File& file, const std::string& dataset);

struct XdmfAttribute {
  std::string name;
  XdmfCenter center = XdmfCenter::node;
  XdmfDataRef data; // first extent = number of nodes or cells
  std::string unit; // SI unit ("m", "m/s", "1" for ratios), as <Information Name="unit">
};

struct XdmfGrid {
  std::string name;
  XdmfTopology topology = XdmfTopology::polyvertex;
  XdmfDataRef geometry; // (nodes, 3) float64, XYZ
  // (cells, nodes_per_cell) integers into geometry's rows. A polyvertex grid
  // may leave it empty: one vertex per node, listed by `vertex_ids` or inline.
  std::optional<XdmfDataRef> connectivity;
  std::vector<XdmfAttribute> attributes;
  // Polyvertex without connectivity: a 1-D integer dataset 0, 1, 2, … at least as long as
  // the grid has nodes; its first entries are the vertex list (an XDMF hyperslab), so the
  // list is neither inline nor stored per grid. Without it the list is written inline.
  std::optional<XdmfDataRef> vertex_ids;

  Index num_nodes() const;
  Index num_cells() const;
};

// How the time steps are laid out. by_step: one temporal collection whose steps are spatial
// collections of the step's grids (named by the step). by_grid: one temporal collection per
// grid name, each step an unnamed spatial collection holding that grid, so every XDMF
// reader of ParaView 5.11 but the flattening Xdmf3ReaderS keeps the names from step to step
// (docs/results_format.md, "Opening results in ParaView"); every step must then hold the
// same grid names.
enum class XdmfLayout { by_step, by_grid };

class XdmfWriter {
public:
  // Checks the grid's shapes (geometry (n,3), connectivity (c, nodes per
  // cell), each attribute's first extent) and throws RuntimeError on a
  // mismatch: that is a bug in the caller, and a file ParaView would reject.
  // Goes to the current time step, or to the static part if none was begun. A grid with
  // no nodes is allowed in a time step (by_grid keeps a grid's name in every step).
  void add_grid(XdmfGrid grid);
  // Starts a time step; times must increase strictly.
  void begin_time_step(double time);

  std::size_t num_time_steps() const { return steps_.size(); }
  // Whether every time step holds a grid named `grid` (what by_grid needs).
  bool every_step_has(const std::string& grid) const;

  // The XML as it would be written to `xdmf_path` (references relative to its
  // directory).
  std::string xml(const std::filesystem::path& xdmf_path,
                  XdmfLayout layout = XdmfLayout::by_step) const;
  // by_grid restricted to the grids named `grid`: a file of one dataset per step, which
  // every reader opens as that dataset.
  std::string xml_of_grid(const std::filesystem::path& xdmf_path, const std::string& grid) const;
  // Atomic (write_text_atomically).
  void write(const std::filesystem::path& xdmf_path) const;

private:
  struct Step {
    double time;
    std::vector<XdmfGrid> grids;
  };
  // The grid named `grid` in every step, with the step's time (RuntimeError if a step has
  // none).
  std::vector<std::pair<double, const XdmfGrid*>> series_of(const std::string& grid) const;
  std::vector<XdmfGrid> static_grids_;
  std::vector<Step> steps_;
};

// Writes an .xdmf beside a packing .h5 written by write_packing: grid
// "particles" (Polyvertex listed by /particles/vertex_ids, attributes radius and
// on_boundary), "bonds"
// (Polyline on the particle centres; omitted without bonds) and "shell"
// (Triangle surface; omitted when empty).
void write_packing_xdmf(const std::filesystem::path& xdmf_path,
                        const std::filesystem::path& h5_path, const Packing& packing);

} // namespace fdem
