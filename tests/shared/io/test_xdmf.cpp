// XDMF: the XML is well formed, every `file.h5:/path` it names exists in the
// .h5 with the declared Dimensions and number type, the grid structure is
// self-consistent (cell and node counts, time steps in order), and the writer
// refuses grids ParaView would reject.

#include "shared/io/h5.hpp"
#include "shared/io/packing.hpp"
#include "shared/io/xdmf.hpp"
#include "shared/util/error.hpp"
#include "tests/shared/io/io_test_util.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <sstream>

namespace fdem {
namespace {

using namespace fdem::testing;

// Checks every HDF reference of the .xdmf against the .h5 it names; returns
// how many there were.
int check_references(const fs::path& xdmf) {
  const std::string xml = read_bytes(xdmf);
  // Hand-rolled scan instead of std::regex: GCC 12 warns inside <regex> under
  // the sanitizer flags, which -Werror turns into a build failure.
  struct Item {
    std::string dims, number, precision, ref;
  };
  const auto attribute = [](const std::string& tag, const std::string& name) {
    const std::string key = " " + name + "=\"";
    const std::size_t at = tag.find(key);
    if (at == std::string::npos) return std::string();
    const std::size_t from = at + key.size();
    return tag.substr(from, tag.find('"', from) - from);
  };
  std::vector<Item> items;
  for (std::size_t at = xml.find("<DataItem "); at != std::string::npos;
       at = xml.find("<DataItem ", at + 1)) {
    const std::size_t tag_end = xml.find('>', at);
    const std::string tag = xml.substr(at, tag_end - at);
    if (attribute(tag, "Format") != "HDF") continue;
    const std::size_t close = xml.find("</DataItem>", tag_end);
    items.push_back({attribute(tag, "Dimensions"), attribute(tag, "NumberType"),
                     attribute(tag, "Precision"), xml.substr(tag_end + 1, close - tag_end - 1)});
  }
  int count = 0;
  for (const Item& item : items) {
    ++count;
    std::vector<Index> dims;
    std::istringstream ds(item.dims);
    for (Index d; ds >> d;) dims.push_back(d);
    const std::string& ref = item.ref;
    const std::size_t colon = ref.find(":/");
    EXPECT_NE(colon, std::string::npos) << ref;
    const fs::path file = xdmf.parent_path() / ref.substr(0, colon);
    EXPECT_TRUE(fs::path(ref.substr(0, colon)).is_relative()) << ref;
    const std::string dataset = ref.substr(colon + 1);
    const h5::File f = h5::File::open_read(file);
    EXPECT_TRUE(f.is_dataset(dataset)) << ref;
    if (!f.is_dataset(dataset)) continue;
    EXPECT_EQ(f.shape(dataset), dims) << ref;
    const h5::ElementType t = f.element_type(dataset);
    const std::string& number = item.number;
    if (number == "Float") {
      EXPECT_EQ(t.element_class, h5::ElementClass::floating) << ref;
      EXPECT_EQ(item.precision, "8");
    } else if (number == "Int") {
      EXPECT_EQ(t.element_class, h5::ElementClass::integer) << ref;
      EXPECT_EQ(item.precision, "8");
    } else {
      EXPECT_EQ(number, "UChar") << ref;
      EXPECT_EQ(t.bytes, 1u) << ref;
      EXPECT_EQ(item.precision, "1");
    }
  }
  return count;
}

// Well-formedness and structure, with Python's XML parser (independent of our
// writer): per Uniform grid, the topology's cell count matches its
// connectivity, geometry is (n 3), attributes match nodes or cells; time
// values increase. Returns the number of Uniform grids, or -1 if skipped.
int check_structure_with_python(const fs::path& xdmf) {
  if (!python_available()) return -1;
  const fs::path script = xdmf.parent_path() / "check_xdmf.py";
  write_bytes(script, R"py(
import sys, xml.dom.minidom as md
doc = md.parse(sys.argv[1])
root = doc.documentElement
assert root.tagName == "Xdmf" and root.getAttribute("Version") == "3.0"
def dims(item):
    return [int(x) for x in item.getAttribute("Dimensions").split()]
def kids(e, tag):
    return [c for c in e.childNodes if c.nodeType == c.ELEMENT_NODE and c.tagName == tag]
uniform = 0
for g in doc.getElementsByTagName("Grid"):
    if g.getAttribute("GridType") == "Collection":
        if g.getAttribute("CollectionType") == "Temporal":
            times = [float(kids(s, "Time")[0].getAttribute("Value")) for s in kids(g, "Grid")]
            assert times == sorted(times) and len(set(times)) == len(times), times
        continue
    uniform += 1
    (top,) = kids(g, "Topology"); (geo,) = kids(g, "Geometry")
    cells = int(top.getAttribute("NumberOfElements"))
    per = int(top.getAttribute("NodesPerElement"))
    (conn,) = kids(top, "DataItem")
    (xyz,) = kids(geo, "DataItem")
    assert geo.getAttribute("GeometryType") == "XYZ"
    n = dims(xyz)[0]; assert dims(xyz) == [n, 3]
    if conn.getAttribute("Format") == "XML":
        values = [int(v) for v in conn.firstChild.data.split()]
        assert values == list(range(n)) and cells == n and per == 1
    elif conn.getAttribute("ItemType") == "HyperSlab":
        (slab, ids) = kids(conn, "DataItem")
        assert [int(v) for v in slab.firstChild.data.split()] == [0, 1, n], slab.firstChild.data
        assert dims(conn) == [n] and cells == n and per == 1 and dims(ids)[0] >= n
    else:
        assert dims(conn) == [cells, per], (dims(conn), cells, per)
    for a in kids(g, "Attribute"):
        (item,) = kids(a, "DataItem")
        want = n if a.getAttribute("Center") == "Node" else cells
        assert dims(item)[0] == want, (a.getAttribute("Name"), dims(item), want)
print(uniform)
)py");
  const fs::path out = xdmf.parent_path() / "check_xdmf.out";
  const std::string cmd =
      "/usr/bin/python3 " + script.string() + " " + xdmf.string() + " > " + out.string() + " 2>&1";
  const int rc = std::system(cmd.c_str());
  EXPECT_EQ(rc, 0) << read_bytes(out);
  return rc == 0 ? std::stoi(read_bytes(out)) : 0;
}

// Two unit hexahedra side by side along x (nodes on a 3×2×2 lattice, VTK
// ordering), one tetrahedron, five particles with four beams.
void write_run_h5(const fs::path& file) {
  h5::File f = h5::File::create(file);
  MatX3d nodes(12, 3);
  auto id = [](int i, int j, int k) { return Index(i + 3 * (j + 2 * k)); };
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 3; ++i) nodes.row(id(i, j, k)) = Vec3(i, j, k);
  MatXi hexes(2, 8);
  for (int e = 0; e < 2; ++e)
    hexes.row(e) << id(e, 0, 0), id(e + 1, 0, 0), id(e + 1, 1, 0), id(e, 1, 0), id(e, 0, 1),
        id(e + 1, 0, 1), id(e + 1, 1, 1), id(e, 1, 1);
  f.write("/mesh/nodes", nodes);
  f.write("/mesh/elements", hexes);
  f.write("/mesh/max_principal_strain", Eigen::VectorXd::Constant(2, 1e-4));
  MatX3d tet(4, 3);
  tet << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1;
  f.write("/tet/nodes", tet);
  MatXi tet_elements(1, 4);
  tet_elements << 0, 1, 2, 3;
  f.write("/tet/elements", tet_elements);
  for (int k = 0; k < 3; ++k) {
    const std::string frame = "/frames/" + std::to_string(k);
    f.write(frame + "/fe/displacement", (nodes * (1e-3 * k)).eval());
    MatX3d centres = MatX3d::Random(5, 3);
    f.write(frame + "/de/position", centres);
    f.write(frame + "/de/radius", Eigen::VectorXd::Constant(5, 0.1));
    Eigen::Matrix<double, Eigen::Dynamic, 4, Eigen::RowMajor> q(5, 4);
    q.setZero();
    q.col(0).setOnes();
    f.write(frame + "/de/rotation", q);
    MatX2i pairs(4, 2);
    pairs << 0, 1, 1, 2, 2, 3, 3, 4;
    f.write(frame + "/beams/pairs", pairs);
    std::vector<std::uint8_t> broken{0, 0, std::uint8_t(k > 1), 0};
    f.write(frame + "/beams/broken", std::span<const std::uint8_t>(broken));
  }
  f.close();
}

TEST(Xdmf, MeshParticlesBondsAndTimeSeries) {
  const fs::path dir = scratch_dir("xdmf_run");
  fs::create_directories(dir / "data");
  const fs::path h5_path = dir / "data" / "run.h5";
  write_run_h5(h5_path);
  const h5::File f = h5::File::open_read(h5_path);

  XdmfWriter w;
  XdmfGrid tet{
      "tet", XdmfTopology::tetrahedron, xdmf_ref(f, "/tet/nodes"), xdmf_ref(f, "/tet/elements"), {},
      {}};
  w.add_grid(tet);
  const double times[3] = {0.0, 0.5, 1.25};
  for (int k = 0; k < 3; ++k) {
    const std::string frame = "/frames/" + std::to_string(k);
    w.begin_time_step(times[k]);
    XdmfGrid fe{"fe",
                XdmfTopology::hexahedron,
                xdmf_ref(f, "/mesh/nodes"),
                xdmf_ref(f, "/mesh/elements"),
                {},
                {}};
    fe.attributes.push_back(
        {"displacement", XdmfCenter::node, xdmf_ref(f, frame + "/fe/displacement"), "m"});
    fe.attributes.push_back(
        {"max_principal_strain", XdmfCenter::cell, xdmf_ref(f, "/mesh/max_principal_strain"), ""});
    w.add_grid(fe);
    XdmfGrid de{
        "de", XdmfTopology::polyvertex, xdmf_ref(f, frame + "/de/position"), std::nullopt, {}, {}};
    de.attributes.push_back({"radius", XdmfCenter::node, xdmf_ref(f, frame + "/de/radius"), "m"});
    de.attributes.push_back(
        {"rotation", XdmfCenter::node, xdmf_ref(f, frame + "/de/rotation"), ""});
    w.add_grid(de);
    XdmfGrid beams{"beams",
                   XdmfTopology::polyline,
                   xdmf_ref(f, frame + "/de/position"),
                   xdmf_ref(f, frame + "/beams/pairs"),
                   {},
                   {}};
    beams.attributes.push_back(
        {"broken", XdmfCenter::cell, xdmf_ref(f, frame + "/beams/broken"), ""});
    w.add_grid(beams);
  }
  EXPECT_EQ(w.num_time_steps(), 3u);
  const fs::path xdmf = dir / "run.xdmf";
  w.write(xdmf);
  EXPECT_EQ(listing(dir), (std::vector<std::string>{"data", "run.xdmf"}));

  // 2 refs for the tet; per step: fe 4, de 3, beams 3.
  EXPECT_EQ(check_references(xdmf), 2 + 3 * (4 + 3 + 3));
  const int grids = check_structure_with_python(xdmf);
  if (grids >= 0) {
    EXPECT_EQ(grids, 1 + 3 * 3);
  }

  const std::string xml = read_bytes(xdmf);
  for (const char* part :
       {"TopologyType=\"Hexahedron\" NumberOfElements=\"2\" NodesPerElement=\"8\"",
        "TopologyType=\"Tetrahedron\" NumberOfElements=\"1\" NodesPerElement=\"4\"",
        "TopologyType=\"Polyline\" NumberOfElements=\"4\" NodesPerElement=\"2\"",
        "TopologyType=\"Polyvertex\" NumberOfElements=\"5\" NodesPerElement=\"1\"",
        "CollectionType=\"Temporal\"", "<Time Value=\"1.25\"/>",
        "Name=\"displacement\" AttributeType=\"Vector\" Center=\"Node\"",
        "Name=\"max_principal_strain\" AttributeType=\"Scalar\" Center=\"Cell\"",
        "Name=\"rotation\" AttributeType=\"Matrix\"",
        "NumberType=\"UChar\" Precision=\"1\" Format=\"HDF\">data/run.h5:/frames/2/beams/broken<"})
    EXPECT_NE(xml.find(part), std::string::npos) << part;
  if (grids < 0) GTEST_SKIP() << "/usr/bin/python3 not available: XML structure not checked";
}

Packing small_packing(bool with_bonds) {
  Packing p;
  p.position.resize(3, 3);
  p.position << 0, 0, 0, 1, 0, 0, 0, 1, 0;
  p.radius = Eigen::VectorXd::Constant(3, 0.5);
  p.on_boundary = {1, 0, 1};
  if (with_bonds) {
    p.pairs.resize(2, 2);
    p.pairs << 0, 1, 0, 2;
  }
  p.shell.vertices.resize(4, 3);
  p.shell.vertices << -1, -1, -1, 3, -1, -1, -1, 3, -1, -1, -1, 3;
  p.shell.triangles.resize(4, 3);
  p.shell.triangles << 0, 2, 1, 0, 1, 3, 1, 2, 3, 0, 3, 2;
  p.meta.version = "test";
  return p;
}

TEST(Xdmf, PackingViewBesideItsH5) {
  const fs::path dir = scratch_dir("xdmf_packing");
  fs::create_directories(dir / "packings");
  fs::create_directories(dir / "views");
  const Packing p = small_packing(true);
  write_packing(dir / "packings" / "pack.h5", p);
  const fs::path xdmf = dir / "views" / "pack.xdmf";
  write_packing_xdmf(xdmf, dir / "packings" / "pack.h5", p);

  const std::string xml = read_bytes(xdmf);
  EXPECT_NE(xml.find(">../packings/pack.h5:/particles/position<"), std::string::npos) << xml;
  EXPECT_NE(xml.find("Name=\"on_boundary\""), std::string::npos);
  EXPECT_NE(xml.find("TopologyType=\"Triangle\" NumberOfElements=\"4\""), std::string::npos);
  // particles: position, vertex ids, radius, on_boundary; bonds: pairs, position; shell: 2.
  EXPECT_EQ(check_references(xdmf), 4 + 2 + 2);
  const int grids = check_structure_with_python(xdmf);
  if (grids < 0) GTEST_SKIP() << "/usr/bin/python3 not available: XML structure not checked";
  EXPECT_EQ(grids, 3);
}

TEST(Xdmf, PackingWithoutBondsHasNoBondGrid) {
  const fs::path dir = scratch_dir("xdmf_no_bonds");
  const Packing p = small_packing(false);
  write_packing(dir / "pack.h5", p);
  write_packing_xdmf(dir / "pack.xdmf", dir / "pack.h5", p);
  const std::string xml = read_bytes(dir / "pack.xdmf");
  EXPECT_EQ(xml.find("Name=\"bonds\""), std::string::npos);
  EXPECT_EQ(check_references(dir / "pack.xdmf"), 4 + 2);
}

TEST(Xdmf, ReferenceReadsShapeAndTypeFromTheFile) {
  const fs::path dir = scratch_dir("xdmf_ref");
  write_packing(dir / "pack.h5", small_packing(true));
  const h5::File f = h5::File::open_read(dir / "pack.h5");
  const XdmfDataRef flags = xdmf_ref(f, "/particles/on_boundary");
  EXPECT_EQ(flags.dims, std::vector<Index>{3});
  EXPECT_EQ(flags.number, XdmfNumber::uint8);
  EXPECT_EQ(xdmf_ref(f, "/bonds/pairs").number, XdmfNumber::int64);
  EXPECT_EQ(xdmf_ref(f, "/particles/position").dims, (std::vector<Index>{3, 3}));
  EXPECT_THROW(xdmf_ref(f, "/nothing"), InputError);
}

TEST(Xdmf, WriterRefusesInconsistentGrids) {
  const fs::path h5 = "run.h5";
  const XdmfDataRef nodes{h5, "/n", {8, 3}, XdmfNumber::float64};
  XdmfWriter w;
  EXPECT_MESSAGE_HAS(message_of<RuntimeError>([&] {
                       w.add_grid({"flat",
                                   XdmfTopology::polyvertex,
                                   XdmfDataRef{h5, "/n", {8, 2}, XdmfNumber::float64},
                                   std::nullopt,
                                   {},
                                   {}});
                     }),
                     "flat", "(8,2)", "(nodes,3)");
  EXPECT_MESSAGE_HAS(message_of<RuntimeError>([&] {
                       w.add_grid({"hex",
                                   XdmfTopology::hexahedron,
                                   nodes,
                                   XdmfDataRef{h5, "/e", {1, 4}, XdmfNumber::int64},
                                   {},
                                   {}});
                     }),
                     "hex", "(1,4)", "(cells,8)");
  EXPECT_MESSAGE_HAS(message_of<RuntimeError>([&] {
                       w.add_grid({"lines", XdmfTopology::polyline, nodes, std::nullopt, {}, {}});
                     }),
                     "lines", "connectivity");
  EXPECT_MESSAGE_HAS(
      message_of<RuntimeError>([&] {
        w.add_grid({"pts",
                    XdmfTopology::polyvertex,
                    nodes,
                    std::nullopt,
                    {{"radius", XdmfCenter::node, {h5, "/r", {7}, XdmfNumber::float64}, "m"}},
                    {}});
      }),
      "pts", "radius", "(7)", "first extent 8");
  EXPECT_MESSAGE_HAS(message_of<RuntimeError>([&] {
                       w.add_grid({"none",
                                   XdmfTopology::polyvertex,
                                   XdmfDataRef{h5, "/n", {0, 3}, XdmfNumber::float64},
                                   std::nullopt,
                                   {},
                                   {}});
                     }),
                     "none", "no nodes");
  w.begin_time_step(1.0);
  EXPECT_THROW(w.begin_time_step(1.0), RuntimeError);
  EXPECT_THROW(w.begin_time_step(0.5), RuntimeError);
}

TEST(Xdmf, EscapesNamesInXml) {
  const fs::path dir = scratch_dir("xdmf_escape");
  {
    h5::File f = h5::File::create(dir / "a&b.h5");
    f.write("/p", MatX3d::Zero(2, 3));
    f.close();
  }
  const h5::File f = h5::File::open_read(dir / "a&b.h5");
  XdmfWriter w;
  w.add_grid({"<particles> & \"friends\"",
              XdmfTopology::polyvertex,
              xdmf_ref(f, "/p"),
              std::nullopt,
              {},
              {}});
  w.write(dir / "x.xdmf");
  const std::string xml = read_bytes(dir / "x.xdmf");
  EXPECT_NE(xml.find("Name=\"&lt;particles&gt; &amp; &quot;friends&quot;\""), std::string::npos);
  EXPECT_NE(xml.find(">a&amp;b.h5:/p<"), std::string::npos);
  if (check_structure_with_python(dir / "x.xdmf") < 0) GTEST_SKIP() << "no /usr/bin/python3";
}

} // namespace
} // namespace fdem
