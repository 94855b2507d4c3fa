// Shells: reading each format, our writer read back, area/volume/bbox against
// analytic values, the shipped reference shells, outward reorientation, and
// one clear error per kind of broken input.

#include "shared/mesh/shell.hpp"
#include "shared/util/error.hpp"

#include <gtest/gtest.h>

#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <numbers>
#include <random>
#include <set>
#include <string>

namespace fdem {
namespace {

namespace fs = std::filesystem;

const fs::path kShells = fs::path(FDEM_DATA_DIR) / "shells";

fs::path tmp_path(const std::string& name) {
  const fs::path dir = fs::path(FDEM_TEST_TMP) / "test_shell";
  fs::create_directories(dir);
  return dir / name;
}

void write_bytes(const fs::path& file, const std::string& bytes) {
  std::ofstream os(file, std::ios::binary);
  os.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::string read_bytes(const fs::path& file) {
  std::ifstream is(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(is), std::istreambuf_iterator<char>()};
}

struct Soup {
  MatX3d vertices;
  MatX3i triangles;
};

// Axis-aligned box [lo, lo + size], 8 vertices (bit 0: x, bit 1: y, bit 2: z
// at the high side), 12 outward triangles, two per side.
Soup box_soup(const Vec3& lo, const Vec3& size) {
  Soup s;
  s.vertices.resize(8, 3);
  for (int v = 0; v < 8; ++v)
    s.vertices.row(v) =
        lo + Vec3((v & 1) * size.x(), ((v >> 1) & 1) * size.y(), ((v >> 2) & 1) * size.z());
  s.triangles.resize(12, 3);
  s.triangles << 0, 4, 6, 0, 6, 2, // x = lo
      1, 3, 7, 1, 7, 5,            // x = hi
      0, 1, 5, 0, 5, 4,            // y = lo
      2, 6, 7, 2, 7, 3,            // y = hi
      0, 2, 3, 0, 3, 1,            // z = lo
      4, 5, 7, 4, 7, 6;            // z = hi
  return s;
}

Soup cube_soup(double edge, const Vec3& lo = Vec3::Zero()) {
  return box_soup(lo, Vec3::Constant(edge));
}

// Two soups side by side, the second's ids shifted (no vertices shared until
// make_valid_shell merges identical ones).
Soup concat(const Soup& a, const Soup& b) {
  Soup s;
  s.vertices.resize(a.vertices.rows() + b.vertices.rows(), 3);
  s.vertices << a.vertices, b.vertices;
  s.triangles.resize(a.triangles.rows() + b.triangles.rows(), 3);
  s.triangles << a.triangles, (b.triangles.array() + a.vertices.rows()).matrix();
  return s;
}

// Icosahedron subdivided `levels` times, vertices projected onto the sphere.
Soup icosphere(double radius, int levels) {
  const double t = (1 + std::sqrt(5.0)) / 2;
  std::vector<Vec3> v = {{-1, t, 0},  {1, t, 0},  {-1, -t, 0}, {1, -t, 0}, {0, -1, t},  {0, 1, t},
                         {0, -1, -t}, {0, 1, -t}, {t, 0, -1},  {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
  for (auto& p : v) p = radius * p.normalized();
  std::vector<std::array<Index, 3>> f = {
      {0, 11, 5},  {0, 5, 1},  {0, 1, 7},  {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
      {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
      {3, 8, 9},   {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<Index, Index>, Index> mid;
    auto midpoint = [&](Index a, Index b) {
      const auto key = std::minmax(a, b);
      auto [it, added] = mid.try_emplace(key, static_cast<Index>(v.size()));
      if (added) v.push_back(radius * (v[a] + v[b]).normalized());
      return it->second;
    };
    std::vector<std::array<Index, 3>> refined;
    for (const auto& [a, b, c] : f) {
      const Index ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
      refined.insert(refined.end(), {{a, ab, ca}, {b, bc, ab}, {c, ca, bc}, {ab, bc, ca}});
    }
    f = std::move(refined);
  }
  Soup s;
  s.vertices.resize(static_cast<Index>(v.size()), 3);
  for (std::size_t i = 0; i < v.size(); ++i) s.vertices.row(static_cast<Index>(i)) = v[i];
  s.triangles.resize(static_cast<Index>(f.size()), 3);
  for (std::size_t i = 0; i < f.size(); ++i)
    s.triangles.row(static_cast<Index>(i)) << f[i][0], f[i][1], f[i][2];
  return s;
}

Shell valid(const Soup& s, ShellReport* report = nullptr) {
  return make_valid_shell(s.vertices, s.triangles, "test soup", report);
}

// The InputError message of fn(); fails the test when there is none.
std::string input_error(const std::function<void()>& fn) {
  try {
    fn();
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_EQ(message.find('\n'), std::string::npos) << "not one line: " << message;
    return message;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected InputError, got: " << e.what();
    return {};
  }
  ADD_FAILURE() << "expected InputError, got none";
  return {};
}

std::string soup_error(const Soup& s) {
  return input_error([&] { valid(s); });
}

std::string file_error(const fs::path& file) {
  return input_error([&] { read_shell(file); });
}

Index edge_count(const Shell& s) {
  std::set<std::pair<Index, Index>> edges;
  for (Index f = 0; f < s.triangles.rows(); ++f)
    for (int k = 0; k < 3; ++k)
      edges.insert(std::minmax(s.triangles(f, k), s.triangles(f, (k + 1) % 3)));
  return static_cast<Index>(edges.size());
}

Index euler_characteristic(const Shell& s) {
  return s.vertices.rows() - edge_count(s) + s.triangles.rows();
}

// Σ_f area_f · (distance of the face plane from c) / 3: the cone decomposition
// from an interior point, a different formula from shell_volume's.
double cone_volume(const Shell& s, const Vec3& c) {
  double v = 0;
  for (Index f = 0; f < s.triangles.rows(); ++f) {
    const Vec3 a = s.vertices.row(s.triangles(f, 0)), b = s.vertices.row(s.triangles(f, 1)),
               d = s.vertices.row(s.triangles(f, 2));
    const Vec3 n = (b - a).cross(d - a);
    v += 0.5 * n.norm() * n.normalized().dot(a - c) / 3;
  }
  return v;
}

// The corners of face f as coordinates, so that shells with renumbered
// vertices compare face by face.
Eigen::Matrix3d corners(const Shell& s, Index f) {
  Eigen::Matrix3d m;
  for (int k = 0; k < 3; ++k) m.row(k) = s.vertices.row(s.triangles(f, k));
  return m;
}

// The number after the first "<prefix> " in message, or -1.
Index face_id_after(const std::string& message, const std::string& prefix) {
  const auto at = message.find(prefix + " ");
  const auto digits = at == std::string::npos ? at : at + prefix.size() + 1;
  if (digits >= message.size() || !std::isdigit(static_cast<unsigned char>(message[digits]))) {
    ADD_FAILURE() << "no '" << prefix << " N' in: " << message;
    return -1;
  }
  return std::stoll(message.substr(digits));
}

bool share_edge(const MatX3i& t, Index f, Index g) {
  int shared = 0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) shared += t(f, i) == t(g, j);
  return shared == 2;
}

// ---- reading each format and the shipped shells ----------------------------

TEST(Shell, AsciiStlCubeHasExactAreaVolumeAndBox) {
  ShellReport report;
  const Shell s = read_shell(kShells / "cube.stl", &report);
  const double a = 0.020;
  EXPECT_EQ(s.vertices.rows(), 8);
  EXPECT_EQ(s.triangles.rows(), 12);
  EXPECT_FALSE(report.reoriented);
  EXPECT_EQ(report.duplicate_vertices_merged, 36 - 8); // every STL corner stored apart
  EXPECT_NEAR(shell_area(s), 6 * a * a, 1e-15);
  EXPECT_NEAR(shell_volume(s), a * a * a, 1e-18);
  const Box3 box = shell_bbox(s);
  EXPECT_EQ(box.lo, Vec3::Constant(-a / 2));
  EXPECT_EQ(box.hi, Vec3::Constant(a / 2));
  EXPECT_EQ(euler_characteristic(s), 2);
}

TEST(Shell, ObjIcosphereVolumeMatchesItsPolyhedronAndApproachesTheSphere) {
  ShellReport report;
  const Shell s = read_shell(kShells / "sphere.obj", &report);
  const double r = 0.010;
  EXPECT_EQ(s.triangles.rows(), 1280);
  EXPECT_EQ(s.vertices.rows(), 642);
  EXPECT_FALSE(report.reoriented);
  EXPECT_EQ(report.duplicate_vertices_merged, 0);
  EXPECT_EQ(euler_characteristic(s), 2);
  for (Index v = 0; v < s.vertices.rows(); ++v) ASSERT_NEAR(s.vertices.row(v).norm(), r, 1e-15);
  const double volume = shell_volume(s);
  EXPECT_NEAR(volume, cone_volume(s, Vec3::Zero()), 1e-12 * volume);
  // Inscribed, so smaller than the sphere, by the level-3 error of a second-order
  // approximation (0.86 %, see the convergence test).
  const double sphere = 4.0 / 3.0 * std::numbers::pi * r * r * r;
  EXPECT_LT(volume, sphere);
  EXPECT_GT(volume, 0.99 * sphere);
  EXPECT_LT(shell_area(s), 4 * std::numbers::pi * r * r);
  EXPECT_GT(shell_area(s), 0.98 * 4 * std::numbers::pi * r * r);
  const Box3 box = shell_bbox(s);
  EXPECT_NEAR(box.hi.maxCoeff(), r, 1e-15);
  EXPECT_NEAR(box.lo.minCoeff(), -r, 1e-15);
}

TEST(Shell, IcosphereVolumeConvergesAtSecondOrder) {
  // Halving the edge length divides the volume error by 4.
  const double sphere = 4.0 / 3.0 * std::numbers::pi;
  std::vector<double> errors;
  for (int level = 1; level <= 4; ++level)
    errors.push_back(sphere - shell_volume(valid(icosphere(1, level))));
  for (std::size_t i = 0; i + 1 < errors.size(); ++i) {
    EXPECT_GT(errors[i + 1], 0);
    EXPECT_LT(errors[i + 1], errors[i]);
  }
  EXPECT_NEAR(errors[2] / errors[3], 4.0, 0.15);
}

TEST(Shell, OffTorusHasGenusOneAndTheTorusVolume) {
  ShellReport report;
  const Shell s = read_shell(kShells / "torus.off", &report);
  const double R = 0.012, r = 0.005;
  EXPECT_FALSE(report.reoriented);
  EXPECT_EQ(euler_characteristic(s), 0); // V - E + F = 2 - 2g with one hole
  EXPECT_NEAR(shell_volume(s) / (2 * std::numbers::pi * std::numbers::pi * R * r * r), 1.0, 0.02);
  EXPECT_NEAR(shell_area(s) / (4 * std::numbers::pi * std::numbers::pi * R * r), 1.0, 0.02);
  const Box3 box = shell_bbox(s);
  EXPECT_NEAR(box.hi.x(), R + r, 1e-15);
  // 24 points round the tube put vertices at its top and bottom.
  EXPECT_NEAR(box.hi.z(), r, 1e-15);
  EXPECT_NEAR(box.lo.z(), -r, 1e-15);
}

TEST(Shell, BinaryStlBracketHasTheLProfileVolume) {
  ShellReport report;
  const Shell s = read_shell(kShells / "bracket.stl", &report);
  EXPECT_FALSE(report.reoriented);
  // (60 × 10 + 10 × 30) mm² profile × 20 mm; float32 coordinates.
  EXPECT_NEAR(shell_volume(s), 900e-6 * 0.020, 1e-6 * 1.8e-5);
  // Perimeter 200 mm × 20 mm plus two profiles.
  EXPECT_NEAR(shell_area(s), 0.200 * 0.020 + 2 * 900e-6, 1e-6 * 5.8e-3);
  const Box3 box = shell_bbox(s);
  EXPECT_TRUE(box.lo.isZero());
  EXPECT_NEAR((box.hi - Vec3(0.060, 0.020, 0.040)).norm(), 0, 1e-8);
  // Non-convex: more volume would fit in its convex hull than the profile has.
  EXPECT_LT(shell_volume(s), 0.5 * box.size().prod());
}

TEST(Shell, BinaryStlCupIsThinWalled) {
  const Shell s = read_shell(kShells / "cup.stl");
  // 30 × 30 × 20 mm minus the 28 × 28 × 19 mm inside.
  EXPECT_NEAR(shell_volume(s), (18000 - 14896) * 1e-9, 1e-6 * 3.1e-6);
  EXPECT_NEAR(shell_area(s), (900 + 2400 + 116 + 2128 + 784) * 1e-6, 1e-6 * 6.3e-3);
  EXPECT_EQ(euler_characteristic(s), 2);
}

TEST(Shell, EveryShippedShellReadsValidAndOutward) {
  int count = 0;
  for (const auto& entry : fs::directory_iterator(kShells)) {
    SCOPED_TRACE(entry.path().string());
    ShellReport report;
    const Shell s = read_shell(entry.path(), &report);
    EXPECT_FALSE(report.reoriented);
    EXPECT_EQ(report.unreferenced_vertices_removed, 0);
    EXPECT_GT(shell_volume(s), 0);
    EXPECT_LT(fs::file_size(entry.path()), 500u * 1024u);
    ++count;
  }
  EXPECT_GE(count, 5);
}

// ---- our writer, read back -------------------------------------------------

TEST(Shell, WrittenFilesReadBackFaceByFace) {
  const Shell original = valid(icosphere(0.01, 2));
  for (const std::string ext : {".stl", ".obj", ".off", ".OBJ"}) {
    SCOPED_TRACE(ext);
    const fs::path file = tmp_path("roundtrip" + ext);
    write_shell(file, original);
    const Shell back = read_shell(file);
    ASSERT_EQ(back.vertices.rows(), original.vertices.rows());
    ASSERT_EQ(back.triangles.rows(), original.triangles.rows());
    // Binary STL stores float32; OBJ and OFF are written with 17 digits.
    const double tol = ext == ".stl" ? 1e-9 : 0.0;
    for (Index f = 0; f < original.triangles.rows(); ++f)
      ASSERT_LE((corners(back, f) - corners(original, f)).cwiseAbs().maxCoeff(), tol)
          << "face " << f;
    EXPECT_NEAR(shell_volume(back), shell_volume(original),
                ext == ".stl" ? 1e-6 * shell_volume(original) : 1e-20);
  }
}

TEST(Shell, WriterRejectsUnknownExtension) {
  const Shell s = valid(cube_soup(1));
  const std::string m = input_error([&] { write_shell(tmp_path("cube.ply"), s); });
  EXPECT_NE(m.find("unknown shell format"), std::string::npos) << m;
}

// ---- orientation -----------------------------------------------------------

TEST(Shell, InsideOutShellIsReorientedAndSaysSo) {
  Soup inward = cube_soup(2.0);
  inward.triangles.col(1).swap(inward.triangles.col(2));
  ShellReport report;
  const Shell s = valid(inward, &report);
  EXPECT_TRUE(report.reoriented);
  EXPECT_NEAR(shell_volume(s), 8.0, 1e-14);
  EXPECT_EQ(s.triangles, cube_soup(2.0).triangles); // each face flipped back

  ShellReport untouched;
  valid(cube_soup(2.0), &untouched);
  EXPECT_FALSE(untouched.reoriented);
}

TEST(Shell, InsideOutFileIsReoriented) {
  Shell inward = valid(icosphere(0.01, 1));
  inward.triangles.col(1).swap(inward.triangles.col(2));
  ASSERT_LT(shell_volume(inward), 0);
  write_shell(tmp_path("inward.off"), inward);
  ShellReport report;
  const Shell s = read_shell(tmp_path("inward.off"), &report);
  EXPECT_TRUE(report.reoriented);
  EXPECT_NEAR(shell_volume(s), -shell_volume(inward), 1e-20);
}

TEST(Shell, CavityIsOrientedInward) {
  // A 4 m box with a 2 m void inside, both given outward: the void's faces
  // must turn inward so that the shell bounds the material between them.
  const Soup box = concat(cube_soup(4.0), cube_soup(2.0, Vec3::Constant(1.0)));
  ShellReport report;
  const Shell s = valid(box, &report);
  EXPECT_TRUE(report.reoriented);
  EXPECT_NEAR(shell_volume(s), 64.0 - 8.0, 1e-12);
  EXPECT_NEAR(shell_area(s), 6 * 16.0 + 6 * 4.0, 1e-12);
  for (Index f = 0; f < 12; ++f) EXPECT_EQ(s.triangles.row(f), box.triangles.row(f));
  for (Index f = 12; f < 24; ++f) EXPECT_NE(s.triangles.row(f), box.triangles.row(f));
}

TEST(Shell, VolumeDoesNotDependOnWhereTheShellIs) {
  const Soup near = icosphere(0.01, 2);
  Soup far = near;
  far.vertices.rowwise() += Vec3(1e3, -2e3, 5e2).transpose();
  const double v = shell_volume(valid(near));
  EXPECT_NEAR(shell_volume(valid(far)), v, 1e-9 * v);
  EXPECT_NEAR(shell_area(valid(far)), shell_area(valid(near)), 1e-9 * shell_area(valid(near)));
}

TEST(Shell, SoupVerticesAreMergedAndCounted) {
  // Every triangle with its own three vertices, as STL stores them.
  const Soup cube = cube_soup(1.0);
  Soup soup;
  soup.vertices.resize(36, 3);
  soup.triangles.resize(12, 3);
  for (Index f = 0; f < 12; ++f)
    for (int k = 0; k < 3; ++k) {
      soup.vertices.row(3 * f + k) = cube.vertices.row(cube.triangles(f, k));
      soup.triangles(f, k) = 3 * f + k;
    }
  ShellReport report;
  const Shell s = valid(soup, &report);
  EXPECT_EQ(report.duplicate_vertices_merged, 28);
  EXPECT_EQ(s.vertices.rows(), 8);
  EXPECT_NEAR(shell_volume(s), 1.0, 1e-15);
}

TEST(Shell, UnreferencedVerticesAreDropped) {
  Soup cube = cube_soup(1.0);
  cube.vertices.conservativeResize(9, 3);
  cube.vertices.row(8) = Vec3(5, 5, 5);
  ShellReport report;
  const Shell s = valid(cube, &report);
  EXPECT_EQ(report.unreferenced_vertices_removed, 1);
  EXPECT_EQ(s.vertices.rows(), 8);
  EXPECT_EQ(s.triangles, cube_soup(1.0).triangles);
}

// ---- broken shells: one clear error each -------------------------------------

TEST(ShellErrors, HoleNamesAFaceNextToIt) {
  Soup cube = cube_soup(1.0);
  const MatX3i all = cube.triangles;
  const Index removed = 5;
  cube.triangles.resize(11, 3);
  cube.triangles << all.topRows(removed), all.bottomRows(11 - removed);
  const std::string m = soup_error(cube);
  EXPECT_NE(m.find("hole"), std::string::npos) << m;
  EXPECT_NE(m.find("border"), std::string::npos) << m;
  // The named face (an id in the shortened soup) shares an edge with the removed one.
  const Index f = face_id_after(m, "of face");
  ASSERT_GE(f, 0);
  EXPECT_TRUE(share_edge(all, f < removed ? f : f + 1, removed)) << m;
}

TEST(ShellErrors, FlippedFaceIsNamed) {
  Soup sphere = icosphere(1.0, 2);
  std::swap(sphere.triangles(7, 1), sphere.triangles(7, 2));
  const std::string m = soup_error(sphere);
  EXPECT_NE(m.find("face 7 is flipped"), std::string::npos) << m;
  EXPECT_NE(m.find("orientation"), std::string::npos) << m;
}

TEST(ShellErrors, OverlappingCubesSelfIntersect) {
  const std::string m = soup_error(concat(cube_soup(1.0), cube_soup(1.0, Vec3::Constant(0.5))));
  EXPECT_NE(m.find("self-intersecting"), std::string::npos) << m;
  const Index a = face_id_after(m, "face");
  const Index b = face_id_after(m, "intersects face");
  EXPECT_LT(a, 12) << m; // one face of each cube
  EXPECT_GE(b, 12) << m;
}

TEST(ShellErrors, VertexPushedThroughTheOppositeSide) {
  Soup cube = cube_soup(1.0);
  cube.vertices.row(7) = Vec3(0.6, 0.6, -0.5); // the (1,1,1) corner, through z = 0
  const std::string m = soup_error(cube);
  EXPECT_NE(m.find("self-intersecting"), std::string::npos) << m;
}

TEST(ShellErrors, NonManifoldEdgeNamesItsVertices) {
  // Two cubes sharing only the edge x = y = 1: after merging, that edge joins
  // the first cube's vertices 3 (1,1,0) and 7 (1,1,1) and four faces.
  const std::string m = soup_error(concat(cube_soup(1.0), cube_soup(1.0, Vec3(1, 1, 0))));
  EXPECT_NE(m.find("not manifold"), std::string::npos) << m;
  EXPECT_NE(m.find("edge (3, 7)"), std::string::npos) << m;
  EXPECT_NE(m.find("4 faces"), std::string::npos) << m;
}

TEST(ShellErrors, NonManifoldVertexIsNamed) {
  // Two cubes touching at the corner (1,1,1), the first cube's vertex 7.
  const std::string m = soup_error(concat(cube_soup(1.0), cube_soup(1.0, Vec3::Constant(1))));
  EXPECT_NE(m.find("not manifold"), std::string::npos) << m;
  EXPECT_NE(m.find("vertex 7"), std::string::npos) << m;
}

TEST(ShellErrors, ZeroAreaFaceIsNamed) {
  // A cap, as STL exporters leave them: vertex 8 splits edge (4, 5), the top
  // side's face (4, 5, 7) becomes (4, 8, 7) and (8, 5, 7), and the sliver
  // (4, 5, 8) pairs up with the side face's edge (5, 4). Closed and manifold,
  // but face 12 has no area.
  Soup cube = cube_soup(1.0);
  cube.vertices.conservativeResize(9, 3);
  cube.vertices.row(8) = Vec3(0.5, 0, 1);
  cube.triangles.conservativeResize(14, 3);
  cube.triangles.row(10) << 4, 8, 7;
  cube.triangles.row(12) << 4, 5, 8;
  cube.triangles.row(13) << 8, 5, 7;
  const std::string m = soup_error(cube);
  EXPECT_NE(m.find("face 12 is degenerate"), std::string::npos) << m;
  EXPECT_NE(m.find("zero area"), std::string::npos) << m;
}

TEST(ShellErrors, NonOrientableSurfaceIsRejected) {
  // The 6-vertex projective plane: closed, every edge in two faces, every
  // vertex one fan, yet no consistent orientation exists. Vertices on the
  // moment curve (t, t², t³) so that no three are collinear.
  Soup rp2;
  rp2.vertices.resize(6, 3);
  for (int v = 0; v < 6; ++v) rp2.vertices.row(v) = Vec3(v, v * v, v * v * v);
  rp2.triangles.resize(10, 3);
  rp2.triangles << 0, 1, 2, 0, 2, 3, 0, 3, 4, 0, 4, 5, 0, 5, 1, 1, 2, 4, 2, 3, 5, 3, 4, 1, 4, 5, 2,
      5, 1, 3;
  const std::string m = soup_error(rp2);
  EXPECT_NE(m.find("not orientable"), std::string::npos) << m;
}

TEST(ShellErrors, RepeatedVertexInAFace) {
  Soup cube = cube_soup(1.0);
  cube.triangles(3, 2) = cube.triangles(3, 0);
  const std::string m = soup_error(cube);
  EXPECT_NE(m.find("face 3 is degenerate"), std::string::npos) << m;
}

TEST(ShellErrors, DuplicateFaceIsNamed) {
  Soup cube = cube_soup(1.0);
  cube.triangles.conservativeResize(13, 3);
  cube.triangles.row(12) = cube.triangles.row(4);
  const std::string m = soup_error(cube);
  EXPECT_NE(m.find("face 12 duplicates face 4"), std::string::npos) << m;
}

TEST(ShellErrors, BadIndicesAndCoordinates) {
  Soup cube = cube_soup(1.0);
  cube.triangles(2, 1) = 8;
  EXPECT_NE(soup_error(cube).find("face 2 refers to vertex 8"), std::string::npos);
  cube = cube_soup(1.0);
  cube.vertices(5, 2) = std::nan("");
  EXPECT_NE(soup_error(cube).find("vertex 5 has a non-finite"), std::string::npos);
  EXPECT_NE(soup_error(Soup{}).find("no triangles"), std::string::npos);
}

TEST(ShellErrors, FlatDoubleSheetIsRejected) {
  // Two triangles on top of each other, opposite ways: closed and manifold
  // edges, but no volume between them.
  Soup sheet;
  sheet.vertices.resize(3, 3);
  sheet.vertices << 0, 0, 0, 1, 0, 0, 0, 1, 0;
  sheet.triangles.resize(2, 3);
  sheet.triangles << 0, 1, 2, 0, 2, 1;
  const std::string m = soup_error(sheet);
  EXPECT_NE(m.find("face 1 duplicates face 0"), std::string::npos) << m;
}

// ---- broken files ----------------------------------------------------------

TEST(ShellFileErrors, EmptyFile) {
  for (const std::string ext : {".stl", ".obj", ".off"}) {
    const fs::path file = tmp_path("empty" + ext);
    write_bytes(file, "");
    const std::string m = file_error(file);
    EXPECT_NE(m.find(file.string()), std::string::npos) << m;
    EXPECT_NE(m.find("empty"), std::string::npos) << m;
  }
}

TEST(ShellFileErrors, BinaryNoise) {
  std::mt19937 rng(12345);
  std::string noise(4000, '\0');
  for (auto& c : noise) c = static_cast<char>(rng() & 0xff);
  for (const std::string ext : {".stl", ".obj", ".off"}) {
    const fs::path file = tmp_path("noise" + ext);
    write_bytes(file, noise);
    const std::string m = file_error(file);
    EXPECT_EQ(m.rfind(file.string() + ": ", 0), 0u) << m;
  }
}

TEST(ShellFileErrors, TruncatedBinaryStl) {
  const fs::path whole = tmp_path("whole.stl");
  write_shell(whole, valid(icosphere(0.01, 1)));
  const std::string bytes = read_bytes(whole);
  ASSERT_EQ(bytes.size(), 84u + 50u * 80u);
  const fs::path cut = tmp_path("truncated.stl");
  write_bytes(cut, bytes.substr(0, bytes.size() / 2 + 7));
  const std::string m = file_error(cut);
  EXPECT_NE(m.find("truncated"), std::string::npos) << m;
  EXPECT_NE(m.find("80 triangles"), std::string::npos) << m;
}

TEST(ShellFileErrors, TruncatedAsciiStl) {
  const std::string text = read_bytes(kShells / "cube.stl");
  const fs::path cut = tmp_path("truncated_ascii.stl");
  write_bytes(cut, text.substr(0, text.size() / 2));
  const std::string m = file_error(cut);
  EXPECT_NE(m.find("cannot parse as stl"), std::string::npos) << m;
}

TEST(ShellFileErrors, OpenAsciiStlNamesTheHole) {
  // The shipped cube with its last facet cut out.
  std::string text = read_bytes(kShells / "cube.stl");
  const auto last = text.rfind("  facet normal");
  text = text.substr(0, last) + "endsolid cube\n";
  const fs::path file = tmp_path("open_cube.stl");
  write_bytes(file, text);
  const std::string m = file_error(file);
  EXPECT_NE(m.find("hole"), std::string::npos) << m;
}

TEST(ShellFileErrors, OffHeaderWithAbsurdCounts) {
  const fs::path file = tmp_path("absurd.off");
  write_bytes(file, "OFF\n1000000000 1000000000 0\n0 0 0\n");
  const std::string m = file_error(file);
  EXPECT_NE(m.find("counts"), std::string::npos) << m;
}

TEST(ShellFileErrors, QuadsAreRejected) {
  const fs::path file = tmp_path("quads.obj");
  write_bytes(file, "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\nf 1 4 3 2\n");
  const std::string m = file_error(file);
  EXPECT_NE(m.find("face 0 has 4 vertices"), std::string::npos) << m;
}

TEST(ShellFileErrors, UnknownExtensionAndMissingFile) {
  EXPECT_NE(file_error(tmp_path("part.ply")).find("unknown shell format '.ply'"),
            std::string::npos);
  EXPECT_NE(file_error(tmp_path("does_not_exist.stl")).find("no such file"), std::string::npos);
}

} // namespace
} // namespace fdem
