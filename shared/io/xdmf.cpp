#include "shared/io/xdmf.hpp"

#include "shared/io/atomic_file.hpp"
#include "shared/io/h5.hpp"
#include "shared/io/packing.hpp"
#include "shared/io/text.hpp"
#include "shared/util/error.hpp"

#include <algorithm>
#include <sstream>

namespace fdem {

namespace fs = std::filesystem;

int nodes_per_cell(XdmfTopology t) {
  switch (t) {
  case XdmfTopology::polyvertex:
    return 1;
  case XdmfTopology::polyline:
    return 2;
  case XdmfTopology::triangle:
    return 3;
  case XdmfTopology::quadrilateral:
    return 4;
  case XdmfTopology::tetrahedron:
    return 4;
  case XdmfTopology::hexahedron:
    return 8;
  }
  return 0;
}

namespace {

const char* topology_name(XdmfTopology t) {
  switch (t) {
  case XdmfTopology::polyvertex:
    return "Polyvertex";
  case XdmfTopology::polyline:
    return "Polyline";
  case XdmfTopology::triangle:
    return "Triangle";
  case XdmfTopology::quadrilateral:
    return "Quadrilateral";
  case XdmfTopology::tetrahedron:
    return "Tetrahedron";
  case XdmfTopology::hexahedron:
    return "Hexahedron";
  }
  return "?";
}

// XDMF's NumberType and Precision (bytes).
std::pair<const char*, int> number_type(XdmfNumber n) {
  switch (n) {
  case XdmfNumber::float64:
    return {"Float", 8};
  case XdmfNumber::int64:
    return {"Int", 8};
  case XdmfNumber::uint8:
    return {"UChar", 1};
  }
  return {"Float", 8};
}

const char* attribute_type(const std::vector<Index>& dims) {
  if (dims.size() == 1 || (dims.size() == 2 && dims[1] == 1)) return "Scalar";
  switch (dims[1]) {
  case 3:
    return "Vector";
  case 6:
    return "Tensor6";
  case 9:
    return "Tensor";
  default:
    return "Matrix";
  }
}

std::string dims_text(const std::vector<Index>& dims) {
  std::string s;
  for (std::size_t i = 0; i < dims.size(); ++i) s += (i ? " " : "") + std::to_string(dims[i]);
  return s;
}

// Relative to the directory of the .xdmf, so the pair can move together.
std::string reference_path(const fs::path& h5_file, const fs::path& xdmf_path) {
  const fs::path base = fs::absolute(xdmf_path).parent_path().lexically_normal();
  const fs::path target = fs::absolute(h5_file).lexically_normal();
  const fs::path rel = target.lexically_relative(base);
  return (rel.empty() ? target : rel).generic_string();
}

std::string describe(const XdmfGrid& g, const XdmfDataRef& d) {
  return cat("XDMF grid '", g.name, "': ", d.file.string(), ":", d.dataset);
}

void data_item(std::ostringstream& os, const std::string& indent, const XdmfDataRef& d,
               const fs::path& xdmf_path) {
  const auto [type, precision] = number_type(d.number);
  os << indent << "<DataItem Dimensions=\"" << dims_text(d.dims) << "\" NumberType=\"" << type
     << "\" Precision=\"" << precision << "\" Format=\"HDF\">"
     << xml_escape(reference_path(d.file, xdmf_path)) << ":" << xml_escape(d.dataset)
     << "</DataItem>\n";
}

void grid_xml(std::ostringstream& os, const std::string& indent, const XdmfGrid& g,
              const fs::path& xdmf_path, const double* time = nullptr) {
  const std::string in1 = indent + "  ", in2 = indent + "    ";
  os << indent << "<Grid Name=\"" << xml_escape(g.name) << "\" GridType=\"Uniform\">\n";
  if (time) os << in1 << "<Time Value=\"" << shortest_double(*time) << "\"/>\n";
  os << in1 << "<Topology TopologyType=\"" << topology_name(g.topology) << "\" NumberOfElements=\""
     << g.num_cells() << "\" NodesPerElement=\"" << nodes_per_cell(g.topology) << "\"";
  if (g.num_cells() == 0) {
    // No cells: the XDMF 3 readers take a topology without data (a zero-length data item
    // they refuse).
    os << "/>\n";
  } else if (g.connectivity) {
    os << ">\n";
    data_item(os, in2, *g.connectivity, xdmf_path);
  } else if (g.vertex_ids) {
    const Index n = g.num_nodes();
    os << ">\n"
       << in2 << "<DataItem ItemType=\"HyperSlab\" Dimensions=\"" << n << "\" Type=\"HyperSlab\">\n"
       << in2 << "  <DataItem Dimensions=\"3 1\" Format=\"XML\">0 1 " << n << "</DataItem>\n";
    data_item(os, in2 + "  ", *g.vertex_ids, xdmf_path);
    os << in2 << "</DataItem>\n";
  } else {
    os << ">\n";
    // Readers want explicit connectivity even for points: 0..n-1 inline.
    const Index n = g.num_nodes();
    os << in2 << "<DataItem Dimensions=\"" << n
       << "\" NumberType=\"Int\" Precision=\"8\" Format=\"XML\">";
    for (Index i = 0; i < n; ++i) os << (i % 20 == 0 ? "\n" + in2 + "  " : " ") << i;
    os << "\n" << in2 << "</DataItem>\n";
  }
  if (g.num_cells() > 0) os << in1 << "</Topology>\n";
  os << in1 << "<Geometry GeometryType=\"XYZ\">\n";
  data_item(os, in2, g.geometry, xdmf_path);
  os << in1 << "</Geometry>\n";
  for (const XdmfAttribute& a : g.attributes) {
    os << in1 << "<Attribute Name=\"" << xml_escape(a.name) << "\" AttributeType=\""
       << attribute_type(a.data.dims) << "\" Center=\""
       << (a.center == XdmfCenter::node ? "Node" : "Cell") << "\">\n";
    if (!a.unit.empty())
      os << in2 << "<Information Name=\"unit\" Value=\"" << xml_escape(a.unit) << "\"/>\n";
    data_item(os, in2, a.data, xdmf_path);
    os << in1 << "</Attribute>\n";
  }
  os << indent << "</Grid>\n";
}

} // namespace

XdmfDataRef xdmf_ref(const h5::File& file, const std::string& dataset) {
  XdmfDataRef d;
  d.file = file.path();
  d.dataset = dataset;
  d.dims = file.shape(dataset);
  // The reader converts through HDF5, so only the class matters, except that
  // one-byte unsigned integers are our flag type.
  const h5::ElementType t = file.element_type(dataset);
  switch (t.element_class) {
  case h5::ElementClass::floating:
    d.number = XdmfNumber::float64;
    break;
  case h5::ElementClass::integer:
    d.number = t.bytes == 1 && !t.is_signed ? XdmfNumber::uint8 : XdmfNumber::int64;
    break;
  default:
    throw_input(file.path().string(), ": dataset ", dataset,
                " is neither floating-point nor integer, XDMF cannot show it");
  }
  return d;
}

Index XdmfGrid::num_nodes() const {
  return geometry.dims.empty() ? 0 : geometry.dims[0];
}

Index XdmfGrid::num_cells() const {
  if (connectivity) return connectivity->dims.empty() ? 0 : connectivity->dims[0];
  return topology == XdmfTopology::polyvertex ? num_nodes() : 0;
}

void XdmfWriter::add_grid(XdmfGrid grid) {
  const XdmfDataRef& geo = grid.geometry;
  if (geo.dims.size() != 2 || geo.dims[1] != 3 || geo.number != XdmfNumber::float64)
    throw_runtime(describe(grid, geo), " has shape ", h5::to_string(geo.dims),
                  ", expected (nodes,3) float64 geometry");
  if (grid.num_nodes() == 0 && steps_.empty())
    throw_runtime("XDMF grid '", grid.name, "' has no nodes: leave it out");
  if (grid.vertex_ids) {
    const XdmfDataRef& v = *grid.vertex_ids;
    if (grid.topology != XdmfTopology::polyvertex || grid.connectivity || v.dims.size() != 1 ||
        v.number == XdmfNumber::float64 || v.dims[0] < grid.num_nodes())
      throw_runtime(describe(grid, v), " has shape ", h5::to_string(v.dims),
                    ", expected a 1-D integer vertex list of at least ", grid.num_nodes(),
                    " entries for a Polyvertex grid without connectivity");
  }
  if (grid.connectivity) {
    const XdmfDataRef& c = *grid.connectivity;
    if (c.dims.size() != 2 || c.dims[1] != nodes_per_cell(grid.topology) ||
        c.number == XdmfNumber::float64)
      throw_runtime(describe(grid, c), " has shape ", h5::to_string(c.dims), ", expected (cells,",
                    nodes_per_cell(grid.topology), ") integers for ", topology_name(grid.topology));
  } else if (grid.topology != XdmfTopology::polyvertex) {
    throw_runtime("XDMF grid '", grid.name, "': a ", topology_name(grid.topology),
                  " grid needs a connectivity dataset");
  }
  if (grid.num_cells() == 0 && grid.num_nodes() > 0 && steps_.empty())
    throw_runtime("XDMF grid '", grid.name, "' has nodes but no cells: leave it out");
  for (const XdmfAttribute& a : grid.attributes) {
    const Index want = a.center == XdmfCenter::node ? grid.num_nodes() : grid.num_cells();
    if (a.data.dims.empty() || a.data.dims.size() > 2 || a.data.dims[0] != want)
      throw_runtime(describe(grid, a.data), " (attribute ", a.name, ") has shape ",
                    h5::to_string(a.data.dims), ", expected first extent ", want, " (",
                    a.center == XdmfCenter::node ? "nodes" : "cells", ")");
  }
  if (steps_.empty())
    static_grids_.push_back(std::move(grid));
  else
    steps_.back().grids.push_back(std::move(grid));
}

void XdmfWriter::begin_time_step(double time) {
  if (!steps_.empty() && !(time > steps_.back().time))
    throw_runtime("XDMF time step ", time, " does not follow ", steps_.back().time);
  steps_.push_back({time, {}});
}

namespace {

// One temporal collection named `name` of the grids named so, one unnamed spatial
// collection per step: unnamed, so the XDMF 3 readers do not number the grid's name apart
// in each step.
void grid_series_xml(std::ostringstream& os, const std::string& name,
                     const std::vector<std::pair<double, const XdmfGrid*>>& series,
                     const fs::path& xdmf_path) {
  os << "    <Grid Name=\"" << xml_escape(name)
     << "\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (const auto& [time, g] : series) {
    os << "      <Grid GridType=\"Collection\" CollectionType=\"Spatial\">\n"
       << "        <Time Value=\"" << shortest_double(time) << "\"/>\n";
    grid_xml(os, "        ", *g, xdmf_path);
    os << "      </Grid>\n";
  }
  os << "    </Grid>\n";
}

const char* xml_head = "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n"
                       "<Xdmf xmlns:xi=\"http://www.w3.org/2001/XInclude\" Version=\"3.0\">\n"
                       "  <Domain>\n";
const char* xml_tail = "  </Domain>\n</Xdmf>\n";

} // namespace

std::vector<std::pair<double, const XdmfGrid*>>
XdmfWriter::series_of(const std::string& grid) const {
  std::vector<std::pair<double, const XdmfGrid*>> out;
  for (const Step& s : steps_) {
    const XdmfGrid* found = nullptr;
    for (const XdmfGrid& g : s.grids)
      if (g.name == grid) found = &g;
    if (!found)
      throw_runtime("XDMF: time step ", s.time, " has no grid '", grid,
                    "' (by-grid layout needs every grid in every step)");
    out.emplace_back(s.time, found);
  }
  return out;
}

bool XdmfWriter::every_step_has(const std::string& grid) const {
  for (const Step& s : steps_)
    if (std::none_of(s.grids.begin(), s.grids.end(),
                     [&](const XdmfGrid& g) { return g.name == grid; }))
      return false;
  return true;
}

std::string XdmfWriter::xml_of_grid(const fs::path& xdmf_path, const std::string& grid) const {
  // The grids straight in the temporal collection: with no spatial collection around them
  // the flattening reader too gives the grid itself.
  std::ostringstream os;
  os << xml_head << "    <Grid Name=\"" << xml_escape(grid)
     << "\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (const auto& [time, g] : series_of(grid)) grid_xml(os, "      ", *g, xdmf_path, &time);
  os << "    </Grid>\n" << xml_tail;
  return os.str();
}

std::string XdmfWriter::xml(const fs::path& xdmf_path, XdmfLayout layout) const {
  std::ostringstream os;
  os << xml_head;
  for (const XdmfGrid& g : static_grids_) grid_xml(os, "    ", g, xdmf_path);
  if (layout == XdmfLayout::by_grid && !steps_.empty()) {
    std::vector<std::string> names;
    for (const XdmfGrid& g : steps_.front().grids) names.push_back(g.name);
    for (const std::string& name : names) grid_series_xml(os, name, series_of(name), xdmf_path);
  } else if (!steps_.empty()) {
    os << "    <Grid Name=\"time series\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
    for (std::size_t k = 0; k < steps_.size(); ++k) {
      const Step& s = steps_[k];
      os << "      <Grid Name=\"step " << k
         << "\" GridType=\"Collection\" CollectionType=\"Spatial\">\n"
         << "        <Time Value=\"" << shortest_double(s.time) << "\"/>\n";
      for (const XdmfGrid& g : s.grids) grid_xml(os, "        ", g, xdmf_path);
      os << "      </Grid>\n";
    }
    os << "    </Grid>\n";
  }
  os << xml_tail;
  return os.str();
}

void XdmfWriter::write(const fs::path& xdmf_path) const {
  write_text_atomically(xdmf_path, xml(xdmf_path));
}

void write_packing_xdmf(const fs::path& xdmf_path, const fs::path& h5_path,
                        const Packing& packing) {
  const Index n = packing.num_particles();
  const Index m = packing.num_bonds();
  const Index v = packing.shell.vertices.rows();
  const Index t = packing.shell.triangles.rows();
  const XdmfDataRef centres{h5_path, "/particles/position", {n, 3}, XdmfNumber::float64};

  XdmfWriter w;
  if (n > 0) {
    XdmfGrid particles{
        "particles", XdmfTopology::polyvertex,
        centres,     std::nullopt,
        {},          XdmfDataRef{h5_path, "/particles/vertex_ids", {n}, XdmfNumber::int64}};
    particles.attributes.push_back({"radius",
                                    XdmfCenter::node,
                                    {h5_path, "/particles/radius", {n}, XdmfNumber::float64},
                                    "m"});
    particles.attributes.push_back({"on_boundary",
                                    XdmfCenter::node,
                                    {h5_path, "/particles/on_boundary", {n}, XdmfNumber::uint8},
                                    "1"});
    w.add_grid(particles);
  }
  if (n > 0 && m > 0) {
    XdmfGrid bonds{"bonds", XdmfTopology::polyline,
                   centres, XdmfDataRef{h5_path, "/bonds/pairs", {m, 2}, XdmfNumber::int64},
                   {},      {}};
    w.add_grid(bonds);
  }
  if (v > 0 && t > 0) {
    XdmfGrid shell{"shell",
                   XdmfTopology::triangle,
                   {h5_path, "/shell/vertices", {v, 3}, XdmfNumber::float64},
                   XdmfDataRef{h5_path, "/shell/triangles", {t, 3}, XdmfNumber::int64},
                   {},
                   {}};
    w.add_grid(shell);
  }
  w.write(xdmf_path);
}

} // namespace fdem
