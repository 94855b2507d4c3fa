// Volume meshes: element volumes, mesh checks, the structured generators, the
// boundary shell of element subsets, and reading Gmsh files.

#include "shared/mesh/boundary_shell.hpp"
#include "shared/mesh/generators.hpp"
#include "shared/mesh/gmsh_reader.hpp"
#include "shared/mesh/shell.hpp"
#include "shared/mesh/volume_mesh.hpp"
#include "shared/util/error.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <numeric>
#include <random>
#include <set>
#include <sstream>
#include <string>

namespace fdem {
namespace {

namespace fs = std::filesystem;

const fs::path kMeshes = fs::path(FDEM_DATA_DIR) / "meshes";

// ---------------------------------------------------------------------------
// Helpers

// Runs `fn`, expects an InputError and returns its message.
template <class Fn>
std::string input_error(Fn&& fn) {
  try {
    fn();
  } catch (const InputError& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected InputError, got another exception: " << e.what();
    return {};
  }
  ADD_FAILURE() << "expected InputError, nothing was thrown";
  return {};
}

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

double signed_volume(const Shell& s) {
  double v = 0.0;
  for (Index t = 0; t < s.triangles.rows(); ++t) {
    const Vec3 a = s.vertices.row(s.triangles(t, 0)).transpose();
    const Vec3 b = s.vertices.row(s.triangles(t, 1)).transpose();
    const Vec3 c = s.vertices.row(s.triangles(t, 2)).transpose();
    v += a.dot(b.cross(c)) / 6.0;
  }
  return v;
}

double triangle_area(const Shell& s, Index t) {
  const Vec3 a = s.vertices.row(s.triangles(t, 0)).transpose();
  const Vec3 b = s.vertices.row(s.triangles(t, 1)).transpose();
  const Vec3 c = s.vertices.row(s.triangles(t, 2)).transpose();
  return 0.5 * (b - a).cross(c - a).norm();
}

double area(const Shell& s) {
  double a = 0.0;
  for (Index t = 0; t < s.triangles.rows(); ++t) a += triangle_area(s, t);
  return a;
}

// Closed and consistently oriented: every directed edge occurs exactly once
// and its reverse exactly once, so each edge is in exactly two triangles that
// walk it in opposite directions.
void expect_closed_oriented(const Shell& s) {
  std::map<std::pair<Index, Index>, int> directed;
  for (Index t = 0; t < s.triangles.rows(); ++t)
    for (int c = 0; c < 3; ++c) ++directed[{s.triangles(t, c), s.triangles(t, (c + 1) % 3)}];
  for (const auto& [edge, uses] : directed) {
    EXPECT_EQ(uses, 1) << "edge " << edge.first << "-" << edge.second;
    const auto rev = directed.find({edge.second, edge.first});
    EXPECT_TRUE(rev != directed.end() && rev->second == 1)
        << "edge " << edge.first << "-" << edge.second << " has no opposite";
  }
}

double subset_volume(const VolumeMesh& mesh, const std::vector<Index>& subset) {
  double v = 0.0;
  for (Index e : subset) v += element_volume(mesh, e);
  return v;
}

// Full check of a subset's boundary: closed, outward, enclosing the subset's
// volume, accepted by the shell validator without re-orientation, and with maps
// that lead back to the right mesh faces.
void expect_valid_boundary(const VolumeMesh& mesh, const std::vector<Index>& subset,
                           const BoundaryShell& b, double expected_area) {
  expect_closed_oriented(b.shell);
  EXPECT_TRUE(b.manifold());
  const double volume = subset_volume(mesh, subset);
  EXPECT_NEAR(signed_volume(b.shell), volume, 1e-12 * volume);
  EXPECT_NEAR(area(b.shell), expected_area, 1e-12 * expected_area);
  ASSERT_EQ(b.vertex_node.size(), static_cast<std::size_t>(b.shell.vertices.rows()));
  for (std::size_t v = 0; v < b.vertex_node.size(); ++v)
    EXPECT_EQ(b.shell.vertices.row(static_cast<Index>(v)), mesh.nodes.row(b.vertex_node[v]));
  // Each triangle's nodes are nodes of the mesh face it claims to come from.
  std::set<Index> members(subset.begin(), subset.end());
  ASSERT_EQ(b.triangle_face.size(), static_cast<std::size_t>(b.shell.triangles.rows()));
  for (Index t = 0; t < b.shell.triangles.rows(); ++t) {
    const Index e = b.triangle_element(t);
    const int f = b.triangle_local_face(t);
    EXPECT_TRUE(members.count(e));
    const auto nodes = element_face(mesh, e, f);
    const std::set<Index> face_nodes(nodes.begin(), nodes.begin() + nodes_per_face(mesh.type));
    for (int c = 0; c < 3; ++c)
      EXPECT_TRUE(
          face_nodes.count(b.vertex_node[static_cast<std::size_t>(b.shell.triangles(t, c))]));
  }
  ShellReport report;
  const Shell valid = make_valid_shell(b.shell.vertices, b.shell.triangles, "boundary", &report);
  EXPECT_FALSE(report.reoriented);
  EXPECT_EQ(valid.triangles.rows(), b.shell.triangles.rows());
}

// Area of the faces of `b` that are shared with an element outside the subset.
double coupling_area(const BoundaryShell& b) {
  double a = 0.0;
  for (Index t = 0; t < b.shell.triangles.rows(); ++t)
    if (!b.face_of(t).is_free_surface()) a += triangle_area(b.shell, t);
  return a;
}

std::vector<Index> select_elements(const VolumeMesh& mesh, const std::function<bool(Point3)>& in) {
  std::vector<Index> ids;
  for (Index e = 0; e < mesh.num_elements(); ++e)
    if (in(element_centroid(mesh, e))) ids.push_back(e);
  return ids;
}

void write_text(const fs::path& file, const std::string& text) {
  fs::create_directories(file.parent_path());
  std::ofstream out(file, std::ios::binary);
  out << text;
}

std::string read_text(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

fs::path tmp_file(const std::string& name) {
  return fs::path(FDEM_TEST_TMP) / "test_volume_mesh" / name;
}

// A hand-written MSH 2.2 file: nodes given as "tag x y z" lines, elements as
// "tag type 2 1 1 n1 n2 …" lines.
std::string msh2(const std::vector<std::string>& nodes, const std::vector<std::string>& elements) {
  std::string s = "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n";
  s += std::to_string(nodes.size()) + "\n";
  for (const auto& n : nodes) s += n + "\n";
  s += "$EndNodes\n$Elements\n" + std::to_string(elements.size()) + "\n";
  for (const auto& e : elements) s += e + "\n";
  return s + "$EndElements\n";
}

const std::vector<std::string> kCubeNodes = {"1 0 0 0", "2 1 0 0", "3 1 1 0", "4 0 1 0",
                                             "5 0 0 1", "6 1 0 1", "7 1 1 1", "8 0 1 1"};

// ---------------------------------------------------------------------------
// Element volumes and mesh checks

VolumeMesh single_element(ElementType type, const MatX3d& nodes) {
  VolumeMesh m;
  m.type = type;
  m.nodes = nodes;
  m.elements.resize(1, nodes_per_element(type));
  for (int a = 0; a < nodes_per_element(type); ++a) m.elements(0, a) = a;
  return m;
}

TEST(VolumeMesh, ElementTypeNamesAndSizes) {
  EXPECT_STREQ(to_string(ElementType::H8), "H8");
  EXPECT_STREQ(to_string(ElementType::T4), "T4");
  EXPECT_EQ(nodes_per_element(ElementType::H8), 8);
  EXPECT_EQ(faces_per_element(ElementType::T4), 4);
}

TEST(VolumeMesh, T4VolumeIsTheDeterminantOverSix) {
  MatX3d x(4, 3);
  x << 0.1, 0.2, 0.3, 2.1, 0.2, 0.3, 0.1, 3.2, 0.3, 0.1, 0.2, 0.8;
  EXPECT_NEAR(element_volume(single_element(ElementType::T4, x), 0), 2.0 * 3.0 * 0.5 / 6.0, 1e-15);
}

TEST(VolumeMesh, H8VolumeIsExactForAFrustum) {
  // Bottom square [0,1]² at z = 0, top square [0,2]² at z = 1: all faces are
  // planar, so the trilinear element is the frustum, volume h/3 (A1 + A2 +
  // √(A1 A2)) = 7/3. The Jacobian determinant varies quadratically with ζ:
  // a one-point rule would give 9/4.
  MatX3d x(8, 3);
  x << 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0, 0, 1, 2, 0, 1, 2, 2, 1, 0, 2, 1;
  EXPECT_NEAR(element_volume(single_element(ElementType::H8, x), 0), 7.0 / 3.0, 1e-14);
}

TEST(VolumeMesh, H8VolumeOfAShearedRotatedBrick) {
  // Any affine image of the reference cube: volume = 8 |det A| (cube side 2).
  Mat3 a;
  a << 0.3, 0.1, 0.0, -0.05, 0.2, 0.02, 0.01, 0.03, 0.1;
  const Vec3 shift(1.0, -2.0, 0.5);
  MatX3d x(8, 3);
  for (int i = 0; i < 8; ++i) {
    const auto& r = h8_reference_nodes[static_cast<std::size_t>(i)];
    x.row(i) = (a * Vec3(r[0], r[1], r[2]) + shift).transpose();
  }
  const VolumeMesh m = single_element(ElementType::H8, x);
  EXPECT_NEAR(element_volume(m, 0), 8.0 * a.determinant(), 1e-15);
  EXPECT_NO_THROW(check_mesh(m, "brick"));
  const Point3 c = element_centroid(m, 0);
  EXPECT_NEAR((c - shift).norm(), 0.0, 1e-15);
}

TEST(VolumeMesh, BoundingBox) {
  const VolumeMesh m = make_box(Vec3(-1, 2, 3), Vec3(0.5, 2.5, 7), {2, 3, 4});
  const Box3 box = mesh_bbox(m);
  EXPECT_EQ(box.lo, Vec3(-1, 2, 3));
  EXPECT_EQ(box.hi, Vec3(0.5, 2.5, 7));
  EXPECT_TRUE(mesh_bbox(VolumeMesh{}).empty());
}

TEST(VolumeMesh, CheckMeshCatchesAnInvertedElement) {
  for (ElementType type : {ElementType::H8, ElementType::T4}) {
    VolumeMesh m = make_box(Vec3::Zero(), Vec3::Ones(), {3, 3, 3}, type);
    EXPECT_NO_THROW(check_mesh(m, "box"));
    const Index bad = 13;
    if (type == ElementType::H8) // mirror the element: bottom and top faces swapped
      for (int a = 0; a < 4; ++a) std::swap(m.elements(bad, a), m.elements(bad, a + 4));
    else
      std::swap(m.elements(bad, 1), m.elements(bad, 2));
    EXPECT_LT(element_volume(m, bad), 0.0);
    const std::string msg = input_error([&] { check_mesh(m, "box"); });
    EXPECT_TRUE(contains(msg, "box: element 13 ")) << msg;
    EXPECT_TRUE(contains(msg, "volume")) << msg;
  }
}

TEST(VolumeMesh, CheckMeshCatchesAnH8InvertedNearOneCorner) {
  // Pull corner 6 of a unit cube in far past the centre: a non-convex element
  // whose Jacobian is negative near that corner.
  MatX3d x(8, 3);
  x << 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0, 0, 1, 1, 0, 1, 0.1, 0.1, 0.1, 0, 1, 1;
  const VolumeMesh m = single_element(ElementType::H8, x);
  const std::string msg = input_error([&] { check_mesh(m, "dented"); });
  EXPECT_TRUE(contains(msg, "dented: element 0 ")) << msg;
}

TEST(VolumeMesh, CheckMeshCatchesDegenerateAndBadIndices) {
  MatX3d flat(4, 3);
  flat << 0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0; // coplanar
  EXPECT_TRUE(contains(input_error([&] { check_mesh(single_element(ElementType::T4, flat), "m"); }),
                       "element 0 has non-positive volume"));

  VolumeMesh m = make_box(Vec3::Zero(), Vec3::Ones(), {2, 2, 2}, ElementType::T4);
  VolumeMesh bad_index = m;
  bad_index.elements(5, 2) = m.num_nodes();
  std::string msg = input_error([&] { check_mesh(bad_index, "m"); });
  EXPECT_TRUE(contains(msg, "element 5 node 2 is 27")) << msg;

  VolumeMesh repeated = m;
  repeated.elements(7, 3) = repeated.elements(7, 0);
  msg = input_error([&] { check_mesh(repeated, "m"); });
  EXPECT_TRUE(contains(msg, "element 7 is degenerate")) << msg;

  VolumeMesh bad_group = m;
  bad_group.node_groups["load"] = {0, 3, 99};
  msg = input_error([&] { check_mesh(bad_group, "m"); });
  EXPECT_TRUE(contains(msg, "node group \"load\" names node 99")) << msg;

  VolumeMesh bad_elements = m;
  bad_elements.element_groups["core"] = {-1};
  msg = input_error([&] { check_mesh(bad_elements, "m"); });
  EXPECT_TRUE(contains(msg, "element group \"core\" names element -1")) << msg;

  VolumeMesh nan = m;
  nan.nodes(4, 1) = std::nan("");
  msg = input_error([&] { check_mesh(nan, "m"); });
  EXPECT_TRUE(contains(msg, "node 4 has a non-finite coordinate")) << msg;

  VolumeMesh wrong_width = m;
  wrong_width.type = ElementType::H8;
  msg = input_error([&] { check_mesh(wrong_width, "m"); });
  EXPECT_TRUE(contains(msg, "H8 elements need 8 nodes")) << msg;
}

// ---------------------------------------------------------------------------
// Generators

TEST(Generators, GradedLineHitsStationsAndGrades) {
  const GridStation uniform[] = {{0.0, 0.1}, {1.0, 0.1}};
  const auto u = graded_grid_line(uniform);
  ASSERT_EQ(u.size(), 11u);
  for (std::size_t i = 0; i < u.size(); ++i) EXPECT_NEAR(u[i], 0.1 * static_cast<double>(i), 1e-15);

  // From 0.01 to 0.1 over 1: ∫ ds/h = ln(10)/0.09 = 25.6 → 26 cells, sizes
  // growing monotonically from about 0.01 to about 0.1.
  const GridStation graded[] = {{0.0, 0.01}, {1.0, 0.1}, {1.5, 0.1}};
  const auto g = graded_grid_line(graded);
  ASSERT_EQ(g.size(), 26u + 5u + 1u);
  EXPECT_EQ(g.front(), 0.0);
  EXPECT_EQ(g[26], 1.0);
  EXPECT_EQ(g.back(), 1.5);
  for (std::size_t i = 1; i < 26; ++i) EXPECT_GT(g[i + 1] - g[i], g[i] - g[i - 1] - 1e-15);
  EXPECT_NEAR(g[1] - g[0], 0.01, 0.002);
  EXPECT_NEAR(g[26] - g[25], 0.1, 0.01);

  const GridStation backwards[] = {{1.0, 0.1}, {0.0, 0.1}};
  EXPECT_TRUE(contains(input_error([&] { graded_grid_line(backwards); }), "station 1"));
  const GridStation zero_size[] = {{0.0, 0.1}, {1.0, 0.0}};
  EXPECT_TRUE(contains(input_error([&] { graded_grid_line(zero_size); }), "size 0"));
}

TEST(Generators, BoxH8CountsVolumeAndFaceGroups) {
  const Vec3 lo(0.5, -1.0, 2.0), hi(1.5, 1.0, 2.3);
  const VolumeMesh m = make_box(lo, hi, {4, 5, 3});
  EXPECT_EQ(m.type, ElementType::H8);
  EXPECT_EQ(m.num_elements(), 4 * 5 * 3);
  EXPECT_EQ(m.num_nodes(), 5 * 6 * 4);
  EXPECT_NO_THROW(check_mesh(m, "box"));
  for (Index e = 0; e < m.num_elements(); ++e)
    EXPECT_NEAR(element_volume(m, e), 0.25 * 0.4 * 0.1, 1e-15);
  EXPECT_NEAR(mesh_volume(m), 1.0 * 2.0 * 0.3, 1e-13);
  // Cell (i, j, k) = (1, 2, 1) is element 1 + 4 (2 + 5·1) = 29.
  EXPECT_NEAR((element_centroid(m, 29) - Vec3(0.5 + 0.375, -1.0 + 1.0, 2.0 + 0.15)).norm(), 0.0,
              1e-14);
  const std::map<std::string, std::pair<int, double>> planes = {
      {"xmin", {0, lo.x()}}, {"xmax", {0, hi.x()}}, {"ymin", {1, lo.y()}},
      {"ymax", {1, hi.y()}}, {"zmin", {2, lo.z()}}, {"zmax", {2, hi.z()}}};
  const std::map<int, Index> face_nodes = {{0, 6 * 4}, {1, 5 * 4}, {2, 5 * 6}};
  for (const auto& [name, plane] : planes) {
    const auto& ids = m.node_groups.at(name);
    EXPECT_EQ(static_cast<Index>(ids.size()), face_nodes.at(plane.first)) << name;
    for (Index id : ids) EXPECT_EQ(m.nodes(id, plane.first), plane.second) << name;
  }
  EXPECT_EQ(m.element_groups.at("all").size(), 60u);
}

TEST(Generators, BoxT4SplitIsPositiveAndConforming) {
  const Index n = 3;
  const VolumeMesh m = make_box(Vec3::Zero(), Vec3(1.0, 2.0, 0.5), {n, n, n}, ElementType::T4);
  EXPECT_EQ(m.num_elements(), 6 * n * n * n);
  EXPECT_EQ(m.num_nodes(), (n + 1) * (n + 1) * (n + 1));
  EXPECT_NO_THROW(check_mesh(m, "T4 box"));
  for (Index e = 0; e < m.num_elements(); ++e) EXPECT_GT(element_volume(m, e), 0.0);
  EXPECT_NEAR(mesh_volume(m), 1.0, 1e-13);

  // Conforming: every interior face is matched, so the whole mesh's boundary is
  // exactly the 2 n² triangles of each of the 6 box faces, each on a box plane.
  const FaceAdjacency adj = build_face_adjacency(m);
  std::vector<Index> all(static_cast<std::size_t>(m.num_elements()));
  std::iota(all.begin(), all.end(), Index{0});
  const BoundaryShell b = extract_boundary_shell(m, adj, all);
  EXPECT_EQ(b.shell.triangles.rows(), 12 * n * n);
  for (Index t = 0; t < b.shell.triangles.rows(); ++t) {
    EXPECT_TRUE(b.face_of(t).is_free_surface());
    int on_plane = 0;
    for (int d = 0; d < 3; ++d) {
      const double lo = 0.0, hi = d == 0 ? 1.0 : d == 1 ? 2.0 : 0.5;
      bool all_lo = true, all_hi = true;
      for (int c = 0; c < 3; ++c) {
        const double x = b.shell.vertices(b.shell.triangles(t, c), d);
        all_lo = all_lo && x == lo;
        all_hi = all_hi && x == hi;
      }
      on_plane += all_lo || all_hi;
    }
    EXPECT_EQ(on_plane, 1) << "triangle " << t;
  }
  expect_valid_boundary(m, all, b, 2.0 * (2.0 + 0.5 + 1.0));
}

TEST(Generators, BoxRejectsBadInput) {
  EXPECT_TRUE(contains(input_error([] {
                         make_box(Vec3::Zero(), Vec3(1, 0, 1), {1, 1, 1});
                       }),
                       "direction 1"));
  EXPECT_TRUE(contains(input_error([] {
                         make_box(Vec3::Zero(), Vec3::Ones(), {1, 0, 1});
                       }),
                       "0 cells in direction 1"));
  EXPECT_TRUE(contains(input_error([] {
                         make_box(Vec3::Zero(), Vec3::Ones(), {100000, 100000, 1});
                       }),
                       "limit"));
}

// No element centroid inside any of the given slots (boxes in the x-y plane).
void expect_no_centroid_in(const VolumeMesh& m, const std::vector<Box3>& slots) {
  for (Index e = 0; e < m.num_elements(); ++e) {
    const Point3 c = element_centroid(m, e);
    for (const Box3& s : slots)
      EXPECT_FALSE(c.x() > s.lo.x() && c.x() < s.hi.x() && c.y() > s.lo.y() && c.y() < s.hi.y())
          << "element " << e << " at " << c.transpose();
  }
}

Box3 slot(double x0, double x1, double y0, double y1) {
  Box3 b;
  b.extend(Point3(x0, y0, 0.0));
  b.extend(Point3(x1, y1, 0.0));
  return b;
}

TEST(Generators, NotchedPlateDefaults) {
  const NotchedPlateSpec spec;
  const VolumeMesh m = make_notched_plate(spec);
  EXPECT_NO_THROW(check_mesh(m, "plate"));
  // 31 × 10 × 1 cells minus one notch cell at each edge.
  EXPECT_EQ(m.num_elements(), 31 * 10 - 2);
  EXPECT_EQ(m.num_nodes(), 32 * 11 * 2);
  const double w = spec.notch_width, d = spec.notch_depth, t = spec.thickness;
  EXPECT_NEAR(mesh_volume(m), 3.0 * 1.0 * t - 2.0 * d * w * t, 1e-12);
  const Box3 box = mesh_bbox(m);
  EXPECT_EQ(box.lo, Vec3::Zero());
  EXPECT_EQ(box.hi, Vec3(3.0, 1.0, 0.1));
  expect_no_centroid_in(m, {slot(1.49, 1.51, 0.0, 0.1), slot(1.49, 1.51, 0.9, 1.0)});

  // Loaded ends.
  EXPECT_EQ(m.node_groups.at("xmin").size(), 11u * 2u);
  for (Index id : m.node_groups.at("xmin")) EXPECT_EQ(m.nodes(id, 0), 0.0);
  for (Index id : m.node_groups.at("xmax")) EXPECT_EQ(m.nodes(id, 0), 3.0);

  // Nodes on both flanks and the tip of each notch, and nothing else.
  int left = 0, right = 0, tips = 0;
  for (Index id : m.node_groups.at("notch")) {
    const double x = m.nodes(id, 0), y = m.nodes(id, 1);
    const bool in_band = y <= d || y >= 1.0 - d;
    EXPECT_TRUE(in_band) << y;
    left += std::abs(x - 1.49) < 1e-12;
    right += std::abs(x - 1.51) < 1e-12;
    tips += (std::abs(y - d) < 1e-12 || std::abs(y - (1.0 - d)) < 1e-12);
  }
  EXPECT_EQ(left, 2 * 2 * 2); // 2 notches × 2 grid points per flank × 2 z levels
  EXPECT_EQ(right, 2 * 2 * 2);
  EXPECT_EQ(tips, 2 * 2 * 2);

  // The ligament: the cells between the notch tips, inside the notch band.
  const auto& lig = m.element_groups.at("ligament");
  EXPECT_EQ(lig.size(), 8u);
  double lig_volume = 0.0;
  for (Index e : lig) {
    const Point3 c = element_centroid(m, e);
    EXPECT_GT(c.x(), 1.49);
    EXPECT_LT(c.x(), 1.51);
    lig_volume += element_volume(m, e);
  }
  EXPECT_NEAR(lig_volume, w * (1.0 - 2.0 * d) * t, 1e-14);
}

TEST(Generators, NotchedPlateRefinedAndWideNotch) {
  NotchedPlateSpec spec;
  spec.notch_width = 0.2;
  spec.notch_depth = 0.2;
  spec.layers = 2;
  const VolumeMesh m = make_notched_plate(spec);
  EXPECT_NO_THROW(check_mesh(m, "plate"));
  // x: 14 + 2 + 14 cells, y: 2 + 3 + 3 + 2, two layers; each notch removes
  // 2 × 2 cells per layer. The nodes removed are those strictly inside a slot
  // or on its mouth between the flanks: 1 x line × 2 y lines × 3 z levels.
  EXPECT_EQ(m.num_elements(), 30 * 10 * 2 - 2 * 4 * 2);
  EXPECT_EQ(m.num_nodes(), 31 * 11 * 3 - 2 * 6);
  EXPECT_NEAR(mesh_volume(m), 3.0 * 0.1 - 2.0 * 0.2 * 0.2 * 0.1, 1e-12);
  expect_no_centroid_in(m, {slot(1.4, 1.6, 0.0, 0.2), slot(1.4, 1.6, 0.8, 1.0)});

  // Graded: with 0.01 m cells at the notch, the cells touching the flanks are
  // about that size and the far ones about the far-field size.
  NotchedPlateSpec fine;
  fine.notch_element_size = 0.01;
  fine.notch_both_edges = false;
  fine.type = ElementType::T4;
  const VolumeMesh f = make_notched_plate(fine);
  EXPECT_NO_THROW(check_mesh(f, "fine plate"));
  EXPECT_NEAR(mesh_volume(f), 3.0 * 0.1 - 0.1 * 0.02 * 0.1, 1e-12);
  expect_no_centroid_in(f, {slot(1.49, 1.51, 0.0, 0.1)});
  std::set<double> xs;
  for (Index i = 0; i < f.num_nodes(); ++i) xs.insert(f.nodes(i, 0));
  const std::vector<double> x(xs.begin(), xs.end());
  const auto flank = std::find(x.begin(), x.end(), 1.49);
  ASSERT_NE(flank, x.end());
  EXPECT_NEAR(*flank - *(flank - 1), 0.01, 0.002);
  EXPECT_NEAR(x[1] - x[0], 0.1, 0.01);
  // The 0.02 m notch band takes two 0.01 m cells.
  EXPECT_NEAR(*(flank + 1), 1.50, 1e-12);
  EXPECT_EQ(*(flank + 2), 1.51);
  // A single notch: no notch node near y = width.
  for (Index id : f.node_groups.at("notch")) EXPECT_LE(f.nodes(id, 1), 0.1);
}

TEST(Generators, NotchedPlateRejectsImpossibleNotches) {
  NotchedPlateSpec spec;
  spec.notch_depth = 0.5;
  EXPECT_TRUE(contains(input_error([&] { make_notched_plate(spec); }), "notch_depth = 0.5"));
  spec = {};
  spec.notch_width = 3.0;
  EXPECT_TRUE(contains(input_error([&] { make_notched_plate(spec); }), "notch_width"));
  spec = {};
  spec.element_size = -1.0;
  EXPECT_TRUE(contains(input_error([&] { make_notched_plate(spec); }), "element_size = -1"));
  spec = {};
  spec.layers = 0;
  EXPECT_TRUE(contains(input_error([&] { make_notched_plate(spec); }), "layers = 0"));
}

TEST(Generators, KalthoffHalfPlateDefaults) {
  const KalthoffSpec spec;
  const VolumeMesh m = make_kalthoff_half_plate(spec);
  EXPECT_NO_THROW(check_mesh(m, "Kalthoff"));
  // 20 × 21 × 2 cells minus the 10-cell slot row in both layers.
  EXPECT_EQ(m.num_elements(), 20 * 21 * 2 - 10 * 2);
  // The slot's mouth nodes between the flanks do not exist: the slot is one cell
  // wide, so none are lost.
  EXPECT_EQ(m.num_nodes(), 21 * 22 * 3);
  const double w = spec.notch_width;
  EXPECT_NEAR(mesh_volume(m), 0.1 * 0.1 * 0.009 - 0.05 * w * 0.009, 1e-15);
  const Box3 box = mesh_bbox(m);
  EXPECT_EQ(box.lo, Vec3::Zero());
  EXPECT_EQ(box.hi, Vec3(0.1, 0.1, 0.009));
  expect_no_centroid_in(m, {slot(0.0, 0.05, 0.025 - w / 2, 0.025 + w / 2)});

  // The impact nodes: the edge x = 0 from the symmetry plane to the notch.
  const auto& impact = m.node_groups.at("impact");
  EXPECT_EQ(impact.size(), 6u * 3u); // y = 0, 4.9, …, 24.5 mm at 3 z levels
  for (Index id : impact) {
    EXPECT_EQ(m.nodes(id, 0), 0.0);
    EXPECT_LE(m.nodes(id, 1), 0.025 - w / 2);
  }
  EXPECT_EQ(m.node_groups.at("symmetry"), m.node_groups.at("ymin"));
  for (Index id : m.node_groups.at("symmetry")) EXPECT_EQ(m.nodes(id, 1), 0.0);

  // The slot is open at x = 0 and has nodes on both flanks and on the tip.
  bool lower_mouth = false, upper_mouth = false;
  int lower = 0, upper = 0, tip = 0;
  for (Index id : m.node_groups.at("notch")) {
    const double x = m.nodes(id, 0), y = m.nodes(id, 1);
    EXPECT_LE(x, 0.05 + 1e-15);
    const bool on_lower = std::abs(y - (0.025 - w / 2)) < 1e-15;
    const bool on_upper = std::abs(y - (0.025 + w / 2)) < 1e-15;
    EXPECT_TRUE(on_lower || on_upper || x == 0.05);
    lower += on_lower;
    upper += on_upper;
    tip += x == 0.05;
    lower_mouth = lower_mouth || (on_lower && x == 0.0);
    upper_mouth = upper_mouth || (on_upper && x == 0.0);
  }
  EXPECT_EQ(lower, 11 * 3);
  EXPECT_EQ(upper, 11 * 3);
  EXPECT_EQ(tip, 2 * 3);
  EXPECT_TRUE(lower_mouth && upper_mouth);
  // Open at x = 0: the whole-mesh boundary has free faces on both flanks.
  std::vector<Index> all(static_cast<std::size_t>(m.num_elements()));
  std::iota(all.begin(), all.end(), Index{0});
  const BoundaryShell b = extract_boundary_shell(m, all);
  const double perimeter = 4 * 0.1 + 2 * 0.05; // outer edge + both flanks (mouth and tip cancel)
  expect_valid_boundary(m, all, b, 2.0 * (0.01 - 0.05 * w) + perimeter * 0.009);

  // No notch-wide row ahead of the tip: two cells past it, the five rows around the notch
  // line (4.9, 4.9, 1, 4.9, 4.9 mm behind the tip) are equal, 4.12 mm each.
  double thinnest = 1.0;
  for (Index e = 0; e < m.num_elements(); ++e) {
    if (element_centroid(m, e).x() < 0.05 + 0.01) continue;
    double lo = 1.0, hi = -1.0;
    for (Index a = 0; a < 8; ++a) {
      lo = std::min(lo, m.nodes(m.elements(e, a), 1));
      hi = std::max(hi, m.nodes(m.elements(e, a), 1));
    }
    thinnest = std::min(thinnest, hi - lo);
  }
  EXPECT_NEAR(thinnest, (0.025 + w / 2 + 2 * 0.0049 - (0.025 - w / 2 - 2 * 0.0049)) / 5, 2e-4);
}

TEST(Generators, KalthoffRefinedAtTheTip) {
  KalthoffSpec spec;
  spec.notch_element_size = 0.001;
  spec.notch_width = 0.0012; // one 1.2 mm cell across the slot
  spec.layers = 3;
  spec.type = ElementType::T4;
  const VolumeMesh m = make_kalthoff_half_plate(spec);
  EXPECT_NO_THROW(check_mesh(m, "Kalthoff"));
  EXPECT_NEAR(mesh_volume(m), 0.1 * 0.1 * 0.009 - 0.05 * 0.0012 * 0.009, 1e-15);
  expect_no_centroid_in(m, {slot(0.0, 0.05, 0.025 - 0.0006, 0.025 + 0.0006)});
  // Grid lines behind the tip (ahead of it the rows near the notch line are blended).
  std::set<double> xs, ys;
  for (Index i = 0; i < m.num_nodes(); ++i) {
    xs.insert(m.nodes(i, 0));
    if (m.nodes(i, 0) <= 0.05) ys.insert(m.nodes(i, 1));
  }
  const std::vector<double> x(xs.begin(), xs.end()), y(ys.begin(), ys.end());
  const auto tip = std::find(x.begin(), x.end(), 0.05);
  ASSERT_NE(tip, x.end());
  EXPECT_NEAR(*tip - *(tip - 1), 0.001, 0.0002);
  EXPECT_NEAR(*(tip + 1) - *tip, 0.001, 0.0002);
  EXPECT_NEAR(x[1] - x[0], 0.005, 0.0005);
  const auto flank = std::find(y.begin(), y.end(), 0.025 - 0.0006);
  ASSERT_NE(flank, y.end());
  EXPECT_EQ(*(flank + 1), 0.025 + 0.0006);
  EXPECT_NEAR(*flank - *(flank - 1), 0.001, 0.0002);
  for (Index id : m.node_groups.at("impact")) EXPECT_LE(m.nodes(id, 1), 0.025 - 0.0006);
}

TEST(Generators, KalthoffRejectsANotchOutsideThePlate) {
  KalthoffSpec spec;
  spec.notch_offset = 0.0004;
  EXPECT_TRUE(contains(input_error([&] { make_kalthoff_half_plate(spec); }), "notch spans"));
  spec = {};
  spec.notch_length = 0.1;
  EXPECT_TRUE(contains(input_error([&] { make_kalthoff_half_plate(spec); }), "notch_length"));
}

// ---------------------------------------------------------------------------
// Boundary shells of element subsets

TEST(BoundaryShell, InteriorBoxSubsetIsAllCouplingFaces) {
  const VolumeMesh m = make_box(Vec3::Zero(), Vec3::Ones(), {4, 4, 4});
  const auto subset = select_elements(
      m, [](Point3 c) { return (c.array() > 0.25).all() && (c.array() < 0.75).all(); });
  ASSERT_EQ(subset.size(), 8u);
  const BoundaryShell b = extract_boundary_shell(m, subset);
  EXPECT_EQ(b.faces.size(), 24u);
  EXPECT_EQ(b.shell.triangles.rows(), 48);
  EXPECT_EQ(b.shell.vertices.rows(), 3 * 3 * 3 - 1); // the centre node is inside
  expect_valid_boundary(m, subset, b, 6 * 0.25);
  for (const SubsetFace& f : b.faces) {
    ASSERT_FALSE(f.is_free_surface());
    const Point3 out = element_centroid(m, f.outside_element);
    EXPECT_FALSE((out.array() > 0.25).all() && (out.array() < 0.75).all());
    EXPECT_NEAR((out - element_centroid(m, f.element)).norm(), 0.25, 1e-15);
  }
  EXPECT_NEAR(coupling_area(b), 1.5, 1e-14);
}

TEST(BoundaryShell, LShapedSubsetMixesFreeAndCouplingFaces) {
  // 3 × 3 × 1 cells of size c × c × t; the L = first row plus first column.
  const double c = 0.1, t = 0.05;
  const VolumeMesh m = make_box(Vec3::Zero(), Vec3(3 * c, 3 * c, t), {3, 3, 1});
  const auto subset = select_elements(m, [&](Point3 p) { return p.x() < c || p.y() < c; });
  ASSERT_EQ(subset.size(), 5u);
  const BoundaryShell b = extract_boundary_shell(m, subset);
  // Top and bottom: 2 × 5 c²; sides: perimeter 12 c (same as the square's) × t.
  expect_valid_boundary(m, subset, b, 2 * 5 * c * c + 12 * c * t);
  // Coupled to the remaining 2 × 2 block along 4 cell faces.
  int coupling = 0;
  for (const SubsetFace& f : b.faces) coupling += !f.is_free_surface();
  EXPECT_EQ(coupling, 4);
  EXPECT_NEAR(coupling_area(b), 4 * c * t, 1e-15);
}

TEST(BoundaryShell, NonConvexUShapeH8) {
  // A 3 × 3 × 3 box of unit cells minus a slot of two cells through z from the
  // top middle: a U prism, 2D area 7, perimeter 12 + 2 × 2, height 3.
  const VolumeMesh m = make_box(Vec3::Zero(), Vec3(3, 3, 3), {3, 3, 3});
  const auto subset =
      select_elements(m, [](Point3 p) { return !(p.x() > 1 && p.x() < 2 && p.y() > 1); });
  ASSERT_EQ(subset.size(), 21u);
  const BoundaryShell b = extract_boundary_shell(m, subset);
  expect_valid_boundary(m, subset, b, 2 * 7 + 16 * 3);
  EXPECT_NEAR(signed_volume(b.shell), 21.0, 1e-12);
}

TEST(BoundaryShell, RingAroundAHoleT4) {
  // 3 × 3 × 3 T4 box minus its central column: genus 1, area outer 54 − 2 + inner 12.
  const VolumeMesh m = make_box(Vec3::Zero(), Vec3(3, 3, 3), {3, 3, 3}, ElementType::T4);
  const auto subset = select_elements(
      m, [](Point3 p) { return !(p.x() > 1 && p.x() < 2 && p.y() > 1 && p.y() < 2); });
  ASSERT_EQ(subset.size(), 6u * 24u);
  const BoundaryShell b = extract_boundary_shell(m, subset);
  expect_valid_boundary(m, subset, b, 64.0);
  EXPECT_NEAR(coupling_area(b), 12.0, 1e-12); // the hole's walls face the removed column
}

TEST(BoundaryShell, AroundTheNotchOfThePlate) {
  NotchedPlateSpec spec;
  spec.notch_width = 0.1;
  spec.notch_depth = 0.2;
  spec.layers = 2;
  const VolumeMesh m = make_notched_plate(spec);
  // The cells within 0.35 m of the lower notch centre line, below y = 0.42
  // (3 cells on each side of the notch band, 4 rows).
  const auto subset =
      select_elements(m, [](Point3 p) { return std::abs(p.x() - 1.5) < 0.35 && p.y() < 0.42; });
  ASSERT_FALSE(subset.empty());
  const BoundaryShell b = extract_boundary_shell(m, subset);
  // The subset is a rectangle of cells (extent from its nodes) with the notch
  // cut into its bottom edge: the notch mouth leaves the perimeter and the two
  // flanks and the tip join it.
  Box3 box;
  for (Index node : b.vertex_node) box.extend(m.nodes.row(node).transpose());
  const double a = box.size().x(), h = box.size().y(), t = spec.thickness;
  const double w = spec.notch_width, d = spec.notch_depth;
  const double plan_area = a * h - w * d;
  const double perimeter = 2 * (a + h) + 2 * d;
  expect_valid_boundary(m, subset, b, 2 * plan_area + perimeter * t);
  // Coupled to the rest of the plate through the two sides and the top.
  EXPECT_NEAR(coupling_area(b), (2 * h + a) * t, 1e-12);
  int notch_faces = 0;
  for (Index tri = 0; tri < b.shell.triangles.rows(); ++tri) {
    const Vec3 p = (b.shell.vertices.row(b.shell.triangles(tri, 0)) +
                    b.shell.vertices.row(b.shell.triangles(tri, 1)) +
                    b.shell.vertices.row(b.shell.triangles(tri, 2)))
                       .transpose() /
                   3.0;
    notch_faces += std::abs(p.x() - 1.5) < 0.05 + 1e-12 && p.y() < d + 1e-12 && p.z() > 1e-12 &&
                   p.z() < t - 1e-12;
  }
  EXPECT_EQ(notch_faces, 2 * (2 * 2 * 2 + 1 * 2)); // flanks: 2 cells × 2 layers each, tip 1 × 2
}

TEST(BoundaryShell, SubsetsTouchingAlongAnEdgeOrAPointAreFlagged) {
  const VolumeMesh m = make_box(Vec3::Zero(), Vec3(2, 2, 2), {2, 2, 2});
  // Cells (0,0,0) and (1,1,0): they share the edge x = y = 1, z ∈ [0, 1].
  const std::vector<Index> edge_pair = {0, 3};
  const BoundaryShell e = extract_boundary_shell(m, edge_pair);
  EXPECT_NEAR(signed_volume(e.shell), 2.0, 1e-14);
  std::vector<Point3> flagged;
  for (Index node : e.nonmanifold_nodes) flagged.push_back(m.nodes.row(node).transpose());
  ASSERT_EQ(flagged.size(), 2u);
  EXPECT_EQ(flagged[0], Point3(1, 1, 0));
  EXPECT_EQ(flagged[1], Point3(1, 1, 1));

  // Cells (0,0,0) and (1,1,1): they share only the centre node.
  const std::vector<Index> point_pair = {0, 7};
  const BoundaryShell p = extract_boundary_shell(m, point_pair);
  ASSERT_EQ(p.nonmanifold_nodes.size(), 1u);
  EXPECT_EQ(m.nodes.row(p.nonmanifold_nodes[0]).transpose(), Point3(1, 1, 1));
  EXPECT_NEAR(signed_volume(p.shell), 2.0, 1e-14);

  // The same in T4.
  const VolumeMesh t4 = make_box(Vec3::Zero(), Vec3(2, 2, 2), {2, 2, 2}, ElementType::T4);
  std::vector<Index> tets;
  for (Index cell : {0, 7})
    for (Index k = 0; k < 6; ++k) tets.push_back(6 * cell + k);
  EXPECT_EQ(extract_boundary_shell(t4, tets).nonmanifold_nodes.size(), 1u);
}

TEST(BoundaryShell, EmptyAndBadSubsets) {
  const VolumeMesh m = make_box(Vec3::Zero(), Vec3::Ones(), {2, 2, 2});
  const BoundaryShell empty = extract_boundary_shell(m, std::vector<Index>{});
  EXPECT_EQ(empty.shell.triangles.rows(), 0);
  EXPECT_TRUE(empty.manifold());
  EXPECT_TRUE(contains(input_error([&] {
                         extract_boundary_shell(m, std::vector<Index>{0, 8});
                       }),
                       "element 8 does not exist"));
  EXPECT_TRUE(contains(input_error([&] {
                         extract_boundary_shell(m, std::vector<Index>{1, 1});
                       }),
                       "element 1 is listed twice"));
}

TEST(BoundaryShell, FaceSharedByThreeElementsIsRejected) {
  VolumeMesh m = make_box(Vec3::Zero(), Vec3(2, 1, 1), {2, 1, 1});
  // A third element reusing element 0's nodes shares every face of it.
  m.elements.conservativeResize(3, 8);
  m.elements.row(2) = m.elements.row(0);
  const std::string msg = input_error([&] { build_face_adjacency(m, "stacked"); });
  EXPECT_TRUE(contains(msg, "stacked: a face of element 2 is also a face of elements 0 and 1"))
      << msg;
}

// ---------------------------------------------------------------------------
// Gmsh files

// Counts the elements of one Gmsh type in an ASCII MSH 4.1 file, independently
// of the SDK: block headers in $Elements are "dim entity type count".
Index count_msh4_elements(const fs::path& file, int type) {
  std::istringstream in(read_text(file));
  std::string line;
  while (std::getline(in, line) && line != "$Elements") {
  }
  Index blocks = 0, total = 0, count = 0;
  in >> blocks >> total >> count >> count; // numEntityBlocks numElements min max
  Index sum = 0;
  for (Index b = 0; b < blocks; ++b) {
    int dim = 0, entity = 0, block_type = 0;
    Index n = 0;
    in >> dim >> entity >> block_type >> n;
    std::getline(in, line);
    for (Index i = 0; i < n; ++i) std::getline(in, line);
    if (block_type == type) sum += n;
  }
  return sum;
}

TEST(GmshReader, ReadsTheTetBoxMsh4) {
  const fs::path file = kMeshes / "box_t4.msh";
  ASSERT_TRUE(fs::exists(file)) << file;
  EXPECT_LT(fs::file_size(file), 200'000u);
  const VolumeMesh m = read_gmsh(file);
  EXPECT_EQ(m.type, ElementType::T4);
  EXPECT_EQ(m.num_elements(), count_msh4_elements(file, 4));
  EXPECT_GT(m.num_elements(), 100);
  EXPECT_NEAR(mesh_volume(m), 0.2 * 0.1 * 0.05, 1e-15);
  const Box3 box = mesh_bbox(m);
  EXPECT_NEAR((box.lo - Vec3::Zero()).norm(), 0.0, 1e-15);
  EXPECT_NEAR((box.hi - Vec3(0.2, 0.1, 0.05)).norm(), 0.0, 1e-15);
  ASSERT_EQ(m.element_groups.count("solid"), 1u);
  EXPECT_EQ(static_cast<Index>(m.element_groups.at("solid").size()), m.num_elements());

  // Each face group lies on its plane, and together they are exactly the nodes
  // of the mesh's boundary.
  const std::map<std::string, std::pair<int, double>> planes = {
      {"xmin", {0, 0.0}}, {"xmax", {0, 0.2}}, {"ymin", {1, 0.0}},
      {"ymax", {1, 0.1}}, {"zmin", {2, 0.0}}, {"zmax", {2, 0.05}}};
  std::set<Index> on_faces;
  for (const auto& [name, plane] : planes) {
    ASSERT_EQ(m.node_groups.count(name), 1u) << name;
    const auto& ids = m.node_groups.at(name);
    EXPECT_FALSE(ids.empty()) << name;
    for (Index id : ids) EXPECT_NEAR(m.nodes(id, plane.first), plane.second, 1e-12) << name;
    on_faces.insert(ids.begin(), ids.end());
  }
  std::vector<Index> all(static_cast<std::size_t>(m.num_elements()));
  std::iota(all.begin(), all.end(), Index{0});
  const BoundaryShell b = extract_boundary_shell(m, all);
  expect_valid_boundary(m, all, b, 2 * (0.2 * 0.1 + 0.1 * 0.05 + 0.2 * 0.05));
  EXPECT_EQ(std::set<Index>(b.vertex_node.begin(), b.vertex_node.end()), on_faces);
}

TEST(GmshReader, ReadsTheTransfiniteHexBoxMsh2) {
  const fs::path file = kMeshes / "box_h8_v2.msh";
  ASSERT_TRUE(fs::exists(file)) << file;
  EXPECT_LT(fs::file_size(file), 200'000u);
  EXPECT_EQ(read_text(file).substr(0, 20), "$MeshFormat\n2.2 0 8\n");
  const VolumeMesh m = read_gmsh(file);
  // The .geo: 4 × 2 × 2 transfinite cells.
  EXPECT_EQ(m.type, ElementType::H8);
  EXPECT_EQ(m.num_elements(), 16);
  EXPECT_EQ(m.num_nodes(), 5 * 3 * 3);
  // Gmsh writes the transfinite nodes with ~1e-13 m round-off.
  EXPECT_NEAR(mesh_volume(m), 0.2 * 0.1 * 0.05, 1e-12 * 1e-3);
  for (Index e = 0; e < m.num_elements(); ++e)
    EXPECT_NEAR(element_volume(m, e), 0.05 * 0.05 * 0.025, 1e-10 * 6.25e-5);
  EXPECT_EQ(m.element_groups.at("solid").size(), 16u);
  EXPECT_EQ(m.node_groups.at("xmin").size(), 3u * 3u);
  EXPECT_EQ(m.node_groups.at("ymax").size(), 5u * 3u);
  EXPECT_EQ(m.node_groups.at("zmax").size(), 5u * 3u);
  // The unnamed physical surface (tag 15) is the z = 0 face.
  ASSERT_EQ(m.node_groups.count("physical_15"), 1u);
  EXPECT_EQ(m.node_groups.at("physical_15").size(), 5u * 3u);
  for (Index id : m.node_groups.at("physical_15")) EXPECT_NEAR(m.nodes(id, 2), 0.0, 1e-15);
  for (Index id : m.node_groups.at("xmin")) EXPECT_NEAR(m.nodes(id, 0), 0.0, 1e-15);
}

TEST(GmshReader, HandWrittenHexAndUnnamedVolumeGroup) {
  const fs::path file = tmp_file("one_hex.msh");
  write_text(file, msh2(kCubeNodes, {"1 5 2 7 3 1 2 3 4 5 6 7 8"}));
  const VolumeMesh m = read_gmsh(file);
  EXPECT_EQ(m.type, ElementType::H8);
  EXPECT_NEAR(mesh_volume(m), 1.0, 1e-15);
  ASSERT_EQ(m.element_groups.count("physical_7"), 1u);
  EXPECT_EQ(m.element_groups.at("physical_7"), std::vector<Index>{0});
}

TEST(GmshReader, UnusedAndSparseNodesAreRenumberedCompactly) {
  const fs::path file = tmp_file("sparse.msh");
  write_text(file, msh2({"10 0 0 0", "20 1 0 0", "5 7 7 7", "30 0 1 0", "40 0 0 1"},
                        {"1 4 2 1 1 10 20 30 40"}));
  const VolumeMesh m = read_gmsh(file);
  EXPECT_EQ(m.type, ElementType::T4);
  ASSERT_EQ(m.num_nodes(), 4); // node 5 is used by no element
  EXPECT_NEAR(mesh_volume(m), 1.0 / 6.0, 1e-15);
  EXPECT_EQ(m.nodes.row(0), Eigen::RowVector3d(0, 0, 0));
  EXPECT_EQ(m.nodes.row(3), Eigen::RowVector3d(0, 0, 1));
}

TEST(GmshReader, BadFilesAreInputErrorsNamingTheFile) {
  const std::string full_t4 = read_text(kMeshes / "box_t4.msh");
  const std::string full_h8 = read_text(kMeshes / "box_h8_v2.msh");
  std::mt19937 rng(7);
  std::string noise(4000, '\0');
  for (char& ch : noise) ch = static_cast<char>(rng() & 0xff);
  const std::string header4 = "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n";
  const std::vector<std::string> tet = {"1 0 0 0", "2 1 0 0", "3 0 1 0", "4 0 0 1"};

  struct Case {
    std::string name, text, expect;
  };
  const std::vector<Case> cases = {
      {"empty.msh", "", "line 1 must be $MeshFormat"},
      {"noise.msh", noise, "line 1 must be $MeshFormat"},
      {"script.msh", "Point(1) = {0, 0, 0};\n", "line 1 must be $MeshFormat"},
      {"v3.msh", "$MeshFormat\n3.0 0 8\n$EndMeshFormat\n", "unsupported .msh format version"},
      {"header_noise.msh", header4 + noise, ""},
      {"binary_noise.msh", "$MeshFormat\n4.1 1 8\n" + noise, ""},
      {"cut_in_nodes.msh", full_t4.substr(0, full_t4.find("$Nodes") + 400), ""},
      {"cut_in_elements.msh", full_t4.substr(0, full_t4.size() * 3 / 4), ""},
      {"cut_v2.msh", full_h8.substr(0, full_h8.size() / 2), ""},
      {"surface_only.msh", msh2(tet, {"1 2 2 1 1 1 2 3"}), "no 3D elements"},
      {"wedge.msh",
       msh2({"1 0 0 0", "2 1 0 0", "3 0 1 0", "4 0 0 1", "5 1 0 1", "6 0 1 1"},
            {"1 6 2 1 1 1 2 3 4 5 6"}),
       "1 × Prism 6 (Gmsh type 6)"},
      {"mixed.msh",
       msh2(
           [] {
             auto n = kCubeNodes;
             n.push_back("9 0 0 2");
             return n;
           }(),
           {"1 5 2 1 1 1 2 3 4 5 6 7 8", "2 4 2 1 1 5 6 8 9"}),
       "Tetrahedron 4 (Gmsh type 4)"},
      {"inverted.msh", msh2(tet, {"17 4 2 1 1 1 3 2 4"}), "Gmsh tag 17 is inverted"},
      {"missing_node.msh", msh2(tet, {"1 4 2 1 1 1 2 3 99"}), "Gmsh cannot read it"},
  };
  std::vector<Case> all_cases = cases;
#if !defined(__SANITIZE_ADDRESS__)
  // Counts no file of this size can hold: Gmsh's allocation fails with
  // std::bad_alloc, reported as an InputError. (AddressSanitizer's allocator
  // aborts on such a request instead of throwing, so the asan build skips it.)
  all_cases.push_back({"huge_count.msh",
                       header4 + "$Entities\n0 0 0 1\n1 0 0 0 1 1 1 0 0\n$EndEntities\n"
                                 "$Nodes\n1 999999999999 1 999999999999\n3 1 0 999999999999\n"
                                 "1\n$EndNodes\n",
                       ""});
#endif
  for (const Case& c : all_cases) {
    const fs::path file = tmp_file(c.name);
    write_text(file, c.text);
    const std::string msg = input_error([&] { read_gmsh(file); });
    EXPECT_TRUE(contains(msg, file.string())) << c.name << ": " << msg;
    EXPECT_TRUE(contains(msg, c.expect)) << c.name << ": " << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << c.name << ": " << msg;
  }
  // A failed read leaves nothing behind: the next good file reads normally.
  EXPECT_EQ(read_gmsh(kMeshes / "box_h8_v2.msh").num_elements(), 16);

  const fs::path missing = tmp_file("does_not_exist.msh");
  EXPECT_TRUE(contains(input_error([&] { read_gmsh(missing); }), "no such file"));
  const fs::path geo = kMeshes / "box_t4.geo";
  EXPECT_TRUE(contains(input_error([&] { read_gmsh(geo); }), "extension .msh"));
}

} // namespace
} // namespace fdem
