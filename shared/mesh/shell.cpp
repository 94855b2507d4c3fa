#include "shared/mesh/shell.hpp"

#include "shared/util/error.hpp"
#include "shared/util/input_file.hpp"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/IO/OBJ.h>
#include <CGAL/IO/OFF.h>
#include <CGAL/IO/STL.h>
#include <CGAL/Polygon_mesh_processing/orientation.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Surface_mesh.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <numeric>
#include <sstream>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

namespace fdem {
namespace {

namespace PMP = CGAL::Polygon_mesh_processing;
using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using CgalPoint = Kernel::Point_3;
using SurfaceMesh = CGAL::Surface_mesh<CgalPoint>;

// A face whose height over its longest edge is below this fraction of that
// edge has no usable normal in double precision: treated as zero area.
constexpr double kDegenerateAspect = 1e-12;
// |volume| below this fraction of the bounding-box diagonal cubed is zero.
constexpr double kZeroVolumeFraction = 1e-12;

CgalPoint to_cgal(const MatX3d& v, Index i) {
  return {v(i, 0), v(i, 1), v(i, 2)};
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

std::string list_ids(const std::vector<Index>& ids, std::size_t max_shown = 6) {
  std::ostringstream os;
  for (std::size_t i = 0; i < ids.size() && i < max_shown; ++i) os << (i ? ", " : "") << ids[i];
  if (ids.size() > max_shown) os << ", ...";
  return os.str();
}

// Union-find over 0..n-1 with path halving.
struct DisjointSets {
  std::vector<Index> parent;
  explicit DisjointSets(Index n) : parent(static_cast<std::size_t>(n)) {
    std::iota(parent.begin(), parent.end(), Index{0});
  }
  Index find(Index i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  }
  void join(Index a, Index b) {
    a = find(a);
    b = find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
};

// One side of an undirected edge: the face it belongs to and whether the face
// walks it from lo to hi.
struct EdgeUse {
  Index lo, hi, face;
  bool forward;
};

void check_shapes(const MatX3d& vertices, const MatX3i& triangles, const std::string& what) {
  if (triangles.rows() == 0) throw_input(what, ": the shell has no triangles");
  const Index nv = vertices.rows();
  for (Index v = 0; v < nv; ++v)
    if (!vertices.row(v).allFinite())
      throw_input(what, ": vertex ", v, " has a non-finite coordinate");
  for (Index f = 0; f < triangles.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const Index v = triangles(f, k);
      if (v < 0 || v >= nv)
        throw_input(what, ": face ", f, " refers to vertex ", v, ", but the vertex ids are 0..",
                    nv - 1);
    }
}

// Exact coordinate duplicates get the smallest id among them, so that the ids
// in later messages are the input's ids. Returns the number of vertices merged.
Index merge_duplicate_vertices(const MatX3d& vertices, MatX3i& triangles) {
  const Index nv = vertices.rows();
  std::vector<Index> order(static_cast<std::size_t>(nv));
  std::iota(order.begin(), order.end(), Index{0});
  auto key = [&](Index i) { return std::array{vertices(i, 0), vertices(i, 1), vertices(i, 2)}; };
  std::sort(order.begin(), order.end(), [&](Index a, Index b) {
    const auto ka = key(a), kb = key(b);
    return ka != kb ? ka < kb : a < b;
  });
  std::vector<Index> representative(static_cast<std::size_t>(nv));
  Index merged = 0;
  for (std::size_t i = 0; i < order.size(); ++i) {
    if (i > 0 && key(order[i]) == key(order[i - 1])) {
      representative[order[i]] = representative[order[i - 1]];
      ++merged;
    } else {
      representative[order[i]] = order[i];
    }
  }
  for (Index f = 0; f < triangles.rows(); ++f)
    for (int k = 0; k < 3; ++k) triangles(f, k) = representative[triangles(f, k)];
  return merged;
}

void check_degenerate_faces(const MatX3d& vertices, const MatX3i& triangles,
                            const std::string& what) {
  for (Index f = 0; f < triangles.rows(); ++f) {
    const Index a = triangles(f, 0), b = triangles(f, 1), c = triangles(f, 2);
    if (a == b || b == c || c == a)
      throw_input(what, ": face ", f, " is degenerate: it uses vertex ", a == b || a == c ? a : b,
                  " twice");
    const CgalPoint p = to_cgal(vertices, a), q = to_cgal(vertices, b), r = to_cgal(vertices, c);
    const Vec3 pa = vertices.row(a), pb = vertices.row(b), pc = vertices.row(c);
    const double longest =
        std::max({(pb - pa).squaredNorm(), (pc - pb).squaredNorm(), (pa - pc).squaredNorm()});
    const double twice_area = (pb - pa).cross(pc - pa).norm();
    if (CGAL::collinear(p, q, r) || twice_area <= kDegenerateAspect * longest)
      throw_input(what, ": face ", f, " is degenerate: zero area (vertices ", a, ", ", b, ", ", c,
                  " are collinear to double precision)");
  }
}

void check_duplicate_faces(const MatX3i& triangles, const std::string& what) {
  std::vector<std::pair<std::array<Index, 3>, Index>> sorted;
  sorted.reserve(static_cast<std::size_t>(triangles.rows()));
  for (Index f = 0; f < triangles.rows(); ++f) {
    std::array<Index, 3> t{triangles(f, 0), triangles(f, 1), triangles(f, 2)};
    std::sort(t.begin(), t.end());
    sorted.emplace_back(t, f);
  }
  std::sort(sorted.begin(), sorted.end());
  for (std::size_t i = 1; i < sorted.size(); ++i)
    if (sorted[i].first == sorted[i - 1].first)
      throw_input(what, ": face ", sorted[i].second, " duplicates face ", sorted[i - 1].second,
                  " (same three vertices)");
}

// Sorted so that the (at most two) uses of an edge are adjacent.
std::vector<EdgeUse> edge_uses(const MatX3i& triangles) {
  std::vector<EdgeUse> uses;
  uses.reserve(3 * static_cast<std::size_t>(triangles.rows()));
  for (Index f = 0; f < triangles.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const Index a = triangles(f, k), b = triangles(f, (k + 1) % 3);
      uses.push_back({std::min(a, b), std::max(a, b), f, a < b});
    }
  std::sort(uses.begin(), uses.end(), [](const EdgeUse& x, const EdgeUse& y) {
    return std::tie(x.lo, x.hi, x.face) < std::tie(y.lo, y.hi, y.face);
  });
  return uses;
}

// Calls fn(first, count) for each run of uses of one undirected edge.
template <class Fn>
void for_each_edge(const std::vector<EdgeUse>& uses, Fn&& fn) {
  for (std::size_t i = 0; i < uses.size();) {
    std::size_t j = i + 1;
    while (j < uses.size() && uses[j].lo == uses[i].lo && uses[j].hi == uses[i].hi) ++j;
    fn(i, j - i);
    i = j;
  }
}

void check_edges_manifold_and_closed(const std::vector<EdgeUse>& uses, const std::string& what) {
  // Non-manifold edges first: a T-shaped junction also looks like a border.
  for_each_edge(uses, [&](std::size_t first, std::size_t count) {
    if (count <= 2) return;
    std::vector<Index> faces;
    for (std::size_t k = first; k < first + count; ++k) faces.push_back(uses[k].face);
    throw_input(what, ": not manifold: edge (", uses[first].lo, ", ", uses[first].hi,
                ") is shared by ", count, " faces (", list_ids(faces),
                "); each edge of a closed shell belongs to exactly 2");
  });
  Index borders = 0;
  const EdgeUse* first_border = nullptr;
  for_each_edge(uses, [&](std::size_t first, std::size_t count) {
    if (count != 1) return;
    if (!first_border) first_border = &uses[first];
    ++borders;
  });
  if (first_border)
    throw_input(what, ": not closed: it has a hole; edge (", first_border->lo, ", ",
                first_border->hi, ") of face ", first_border->face,
                " is a border edge that no other face shares (", borders, " border edges in all)");
}

// Every vertex of a closed manifold is surrounded by one fan of faces; two
// fans mean two surfaces touching at a point.
void check_vertices_manifold(const MatX3i& triangles, const std::vector<EdgeUse>& uses,
                             const std::string& what) {
  auto corner = [&](Index f, Index v) {
    for (int k = 0; k < 3; ++k)
      if (triangles(f, k) == v) return 3 * f + k;
    FDEM_ASSERT(false);
    return Index{-1};
  };
  DisjointSets fans(3 * triangles.rows());
  for_each_edge(uses, [&](std::size_t first, std::size_t count) {
    FDEM_ASSERT(count == 2);
    (void)count;
    const EdgeUse& e1 = uses[first];
    const EdgeUse& e2 = uses[first + 1];
    fans.join(corner(e1.face, e1.lo), corner(e2.face, e1.lo));
    fans.join(corner(e1.face, e1.hi), corner(e2.face, e1.hi));
  });
  // Corner roots per vertex: the first root seen, then any other is a second fan.
  std::vector<Index> root_of_vertex;
  for (Index f = 0; f < triangles.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const Index v = triangles(f, k);
      if (static_cast<std::size_t>(v) >= root_of_vertex.size())
        root_of_vertex.resize(static_cast<std::size_t>(v) + 1, -1);
      const Index root = fans.find(3 * f + k);
      if (root_of_vertex[v] < 0) {
        root_of_vertex[v] = root;
      } else if (root_of_vertex[v] != root) {
        throw_input(what, ": not manifold: vertex ", v, " joins separate fans of faces (face ",
                    root_of_vertex[v] / 3, " and face ", f,
                    " meet only at that vertex); split or weld the surfaces there");
      }
    }
}

// Neighbouring faces must walk their shared edge in opposite directions. The
// whole shell being inside out is fixed later; a few faces disagreeing with
// the rest is an error, because which side is right is a guess.
void check_consistent_orientation(const MatX3i& triangles, const std::vector<EdgeUse>& uses,
                                  const std::string& what) {
  const Index nf = triangles.rows();
  // neighbours[3f + k]: the face across edge k of face f, and whether both
  // walk it the same way.
  std::vector<std::pair<Index, bool>> neighbours(3 * static_cast<std::size_t>(nf));
  std::vector<int> filled(static_cast<std::size_t>(nf), 0);
  for_each_edge(uses, [&](std::size_t first, std::size_t) {
    const EdgeUse& e1 = uses[first];
    const EdgeUse& e2 = uses[first + 1];
    const bool same = e1.forward == e2.forward;
    neighbours[3 * e1.face + filled[e1.face]++] = {e2.face, same};
    neighbours[3 * e2.face + filled[e2.face]++] = {e1.face, same};
  });
  std::vector<int> flip(static_cast<std::size_t>(nf), -1);
  for (Index seed = 0; seed < nf; ++seed) {
    if (flip[seed] >= 0) continue;
    std::vector<Index> component{seed};
    flip[seed] = 0;
    for (std::size_t head = 0; head < component.size(); ++head) {
      const Index f = component[head];
      for (int k = 0; k < 3; ++k) {
        const auto [g, same] = neighbours[3 * f + k];
        const int want = flip[f] ^ static_cast<int>(same);
        if (flip[g] < 0) {
          flip[g] = want;
          component.push_back(g);
        } else if (flip[g] != want) {
          throw_input(what, ": not orientable: the faces around face ", g,
                      " cannot all be oriented consistently (a Moebius-like surface)");
        }
      }
    }
    std::vector<Index> flipped;
    for (const Index f : component)
      if (flip[f]) flipped.push_back(f);
    if (flipped.empty() || flipped.size() == component.size()) continue;
    // Name the smaller group: those are the faces that were flipped by mistake.
    std::vector<Index> odd = flipped;
    if (2 * flipped.size() > component.size()) {
      odd.clear();
      for (const Index f : component)
        if (!flip[f]) odd.push_back(f);
    }
    std::sort(odd.begin(), odd.end());
    const Index f = odd.front();
    std::vector<Index> around;
    for (int k = 0; k < 3; ++k) around.push_back(neighbours[3 * f + k].first);
    throw_input(what, ": inconsistent orientation: face ", f,
                " is flipped relative to its neighbours (faces ", list_ids(around), ")",
                odd.size() > 1 ? cat(", one of ", odd.size(),
                                     " faces that disagree with the rest (", list_ids(odd), ")")
                               : std::string(),
                "; reverse its vertex order");
  }
}

// Face i of the result is triangle i: Surface_mesh numbers faces in the order
// they are added.
SurfaceMesh build_mesh(const MatX3d& vertices, const MatX3i& triangles, const std::string& what) {
  std::vector<std::array<std::size_t, 3>> polygons(static_cast<std::size_t>(triangles.rows()));
  for (Index f = 0; f < triangles.rows(); ++f)
    for (int k = 0; k < 3; ++k) polygons[f][k] = static_cast<std::size_t>(triangles(f, k));
  // Our own checks above name ids; CGAL's is the reference definition.
  if (!PMP::is_polygon_soup_a_polygon_mesh(polygons))
    throw_input(what, ": not a valid polygon mesh (CGAL is_polygon_soup_a_polygon_mesh)");
  SurfaceMesh mesh;
  std::vector<SurfaceMesh::Vertex_index> vmap(static_cast<std::size_t>(vertices.rows()));
  for (Index v = 0; v < vertices.rows(); ++v) vmap[v] = mesh.add_vertex(to_cgal(vertices, v));
  for (Index f = 0; f < triangles.rows(); ++f) {
    const auto face =
        mesh.add_face(vmap[triangles(f, 0)], vmap[triangles(f, 1)], vmap[triangles(f, 2)]);
    if (face == SurfaceMesh::null_face() || static_cast<Index>(face.idx()) != f)
      throw_input(what, ": face ", f, " cannot be added to a manifold surface mesh");
  }
  return mesh;
}

void check_self_intersections(const SurfaceMesh& mesh, const std::string& what) {
  if (!PMP::does_self_intersect(mesh)) return;
  std::vector<std::pair<SurfaceMesh::Face_index, SurfaceMesh::Face_index>> pairs;
  PMP::self_intersections(mesh, std::back_inserter(pairs));
  FDEM_ASSERT(!pairs.empty());
  auto ids = [](const auto& p) {
    const Index a = p.first.idx(), b = p.second.idx();
    return std::pair{std::min(a, b), std::max(a, b)};
  };
  auto first = ids(pairs.front());
  for (const auto& p : pairs) first = std::min(first, ids(p));
  throw_input(what, ": self-intersecting: face ", first.first, " intersects face ", first.second,
              " (", pairs.size(), " intersecting face pairs in all)");
}

// Is (a, b, c) a cyclic rotation of triangle row t?
bool same_cycle(const MatX3i& t, Index f, Index a, Index b, Index c) {
  for (int k = 0; k < 3; ++k)
    if (t(f, k) == a && t(f, (k + 1) % 3) == b && t(f, (k + 2) % 3) == c) return true;
  return false;
}

// Outward per connected component, inward for cavities (CGAL nests them).
// Returns whether any face was flipped.
bool orient_outward(SurfaceMesh& mesh, MatX3i& triangles) {
  PMP::orient_to_bound_a_volume(mesh);
  bool flipped_any = false;
  for (const auto face : mesh.faces()) {
    const Index f = face.idx();
    std::array<Index, 3> cycle{};
    int k = 0;
    for (const auto v : CGAL::vertices_around_face(mesh.halfedge(face), mesh)) cycle[k++] = v.idx();
    if (same_cycle(triangles, f, cycle[0], cycle[1], cycle[2])) continue;
    FDEM_ASSERT(same_cycle(triangles, f, cycle[0], cycle[2], cycle[1]));
    std::swap(triangles(f, 1), triangles(f, 2));
    flipped_any = true;
  }
  return flipped_any;
}

// Keeps the referenced vertices in input order.
Index compact_vertices(MatX3d& vertices, MatX3i& triangles) {
  std::vector<Index> new_id(static_cast<std::size_t>(vertices.rows()), -1);
  for (Index f = 0; f < triangles.rows(); ++f)
    for (int k = 0; k < 3; ++k) new_id[triangles(f, k)] = 0;
  Index n = 0;
  for (auto& id : new_id)
    if (id == 0) id = n++;
  const Index removed = vertices.rows() - n;
  if (removed == 0) return 0;
  MatX3d kept(n, 3);
  for (Index v = 0; v < vertices.rows(); ++v)
    if (new_id[v] >= 0) kept.row(new_id[v]) = vertices.row(v);
  for (Index f = 0; f < triangles.rows(); ++f)
    for (int k = 0; k < 3; ++k) triangles(f, k) = new_id[triangles(f, k)];
  vertices = std::move(kept);
  return removed;
}

// ---- reading ---------------------------------------------------------------

using Soup = std::pair<std::vector<CgalPoint>, std::vector<std::vector<std::size_t>>>;

std::uintmax_t file_size_or_throw(const std::filesystem::path& file) {
  std::error_code ec;
  require_regular_file(file, "shell file");
  const auto size = std::filesystem::file_size(file, ec);
  if (ec) throw_input(file.string(), ": cannot read its size (", ec.message(), ")");
  if (size == 0) throw_input(file.string(), ": the file is empty");
  return size;
}

std::string head_bytes(const std::filesystem::path& file, std::size_t n) {
  std::ifstream is(file, std::ios::binary);
  std::string head(n, '\0');
  is.read(head.data(), static_cast<std::streamsize>(n));
  head.resize(static_cast<std::size_t>(is.gcount()));
  return head;
}

// CGAL's binary STL reader welds corners through an ordered map of points, and
// a NaN coordinate breaks that order (undefined behaviour; in practice the NaN
// corner is silently welded to some other vertex): refuse non-finite corners
// before CGAL sees them. The facet normals are not used, so they may be anything.
void check_binary_stl_coordinates(const std::filesystem::path& file, std::uint32_t triangles) {
  std::ifstream is(file, std::ios::binary);
  is.seekg(84);
  char record[50];
  for (std::uint32_t t = 0; t < triangles; ++t) {
    if (!is.read(record, sizeof record)) throw_input(file.string(), ": cannot read facet ", t);
    for (int k = 0; k < 9; ++k) {
      float x = 0;
      std::memcpy(&x, record + 12 + 4 * k, 4); // after the normal; little-endian
      if (!std::isfinite(x))
        throw_input(file.string(), ": facet ", t, " corner ", k / 3,
                    " has a non-finite coordinate (", x, ")");
    }
  }
}

// CGAL's STL reader guesses ASCII or binary and accepts a short file as an
// empty binary one; decide here so that the error can say what is wrong.
// CGAL's text readers stop at a coordinate they cannot read (or read "nan" and weld it
// anywhere) and say only that the file does not parse: the lines that start with
// `keyword` ("v" in OBJ, "vertex" in ASCII STL) are checked first for three finite numbers,
// so a bad one is named by its line.
void check_text_coordinates(const std::filesystem::path& file, std::string_view keyword) {
  std::ifstream is(file, std::ios::binary);
  std::string line;
  for (std::size_t number = 1; std::getline(is, line); ++number) {
    std::istringstream words(line);
    std::string first;
    if (!(words >> first) || first != keyword) continue;
    int finite = 0;
    for (std::string w; finite < 3 && words >> w; ++finite) {
      double v = 0.0;
      const char* begin = w.data() + (w.front() == '+' ? 1 : 0);
      const char* end = w.data() + w.size();
      const auto [ptr, ec] = std::from_chars(begin, end, v);
      if (ec != std::errc() || ptr != end || !std::isfinite(v)) break;
    }
    if (finite < 3) {
      while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
      throw_input(file.string(), ":", number, ": '", line.substr(line.find_first_not_of(" \t")),
                  "': a vertex needs three finite coordinates");
    }
  }
}

void check_stl_layout(const std::filesystem::path& file, std::uintmax_t size) {
  const std::string head = head_bytes(file, 84);
  const auto text_start = head.find_first_not_of(" \t\r\n");
  const bool says_solid =
      text_start != std::string::npos && head.compare(text_start, 5, "solid") == 0;
  if (head.size() >= 84) {
    std::uint32_t n = 0;
    std::memcpy(&n, head.data() + 80, 4); // little-endian, as the format says
    const std::uintmax_t expected = 84 + 50 * static_cast<std::uintmax_t>(n);
    if (expected == size) { // binary, even when the header starts with "solid"
      check_binary_stl_coordinates(file, n);
      return;
    }
    if (says_solid) { // ASCII
      check_text_coordinates(file, "vertex");
      return;
    }
    throw_input(file.string(), ": not a valid binary STL: the header declares ", n, " triangles (",
                expected, " bytes) but the file has ", size, " bytes",
                size < expected ? " (truncated, or not an STL file)" : " (not an STL file)");
  }
  if (!says_solid)
    throw_input(file.string(), ": not an STL file: no 'solid' keyword (ASCII) and shorter than ",
                "the 84-byte binary header (", size, " bytes)");
  check_text_coordinates(file, "vertex");
}

// OFF is read here rather than by CGAL's reader, which trusts the file: it
// allocates whatever size a face declares and converts face entries from double
// to std::size_t unchecked (undefined for "1e30" or "-1"; found by fuzzing).
// ASCII only: "[ST][C][N]OFF", the counts "V F E", then V vertex records and F
// face records, each one line (blank lines and '#' comments skipped, a '#' ends
// a line). A vertex is its first three numbers, a face "n i_1 ... i_n"; further
// numbers (normals, colours, texture coordinates) are ignored.
class OffReader {
public:
  OffReader(const std::filesystem::path& file, std::uintmax_t size)
      : name_(file.string()), size_(size), in_(file, std::ios::binary) {}

  Soup read() {
    std::string word;
    if (!(in_ >> word) || word.size() < 3 || word.compare(word.size() - 3, 3, "OFF") != 0)
      fail("not an OFF file: it does not start with 'OFF'");
    const std::string prefix = word.substr(0, word.size() - 3);
    if (prefix.find_first_not_of("STCN") != std::string::npos)
      fail(cat("'", word, "' files are not supported (allowed: OFF, COFF, NOFF, STOFF; no ",
               "homogeneous or n-dimensional variants)"));
    std::string rest;
    std::getline(in_, rest);
    if (const auto hash = rest.find('#'); hash != std::string::npos) rest.resize(hash);
    if (rest.find("BINARY") != std::string::npos)
      fail("binary OFF is not supported (write it as ASCII OFF, STL or OBJ)");
    if (rest.find_first_not_of(" \t\r") == std::string::npos && !next_record(rest))
      fail("not a valid OFF file: no vertex/face counts after 'OFF'");
    std::istringstream counts(rest);
    long long nv = -1, nf = -1;
    counts >> nv >> nf;
    // Each vertex takes at least 6 bytes ("0 0 0\n"), each face 8 ("3 0 1 2\n"):
    // checked before anything is allocated.
    if (!counts || nv < 0 || nf < 0 || 6 * static_cast<std::uintmax_t>(nv) > size_ ||
        8 * static_cast<std::uintmax_t>(nf) > size_)
      fail(cat("not a valid OFF file: bad vertex/face counts in the header (", nv, " vertices, ",
               nf, " faces for a ", size_, "-byte file)"));

    Soup soup;
    auto& [points, polygons] = soup;
    points.reserve(static_cast<std::size_t>(nv));
    polygons.reserve(static_cast<std::size_t>(nf));
    std::string line;
    for (long long v = 0; v < nv; ++v) {
      if (!next_record(line))
        fail(cat("truncated: the header declares ", nv, " vertices, the file ends after ", v));
      const std::vector<double> xyz = numbers(line, 3);
      if (xyz.size() < 3) fail(cat("vertex ", v, ": expected 3 coordinates, got '", line, "'"));
      points.emplace_back(xyz[0], xyz[1], xyz[2]);
    }
    for (long long f = 0; f < nf; ++f) {
      if (!next_record(line))
        fail(cat("truncated: the header declares ", nf, " faces, the file ends after ", f));
      std::istringstream items(line);
      long long n = -1;
      if (!(items >> n) || n < 1)
        fail(cat("face ", f, ": expected a vertex count >= 1, got '", line, "'"));
      if (n != 3)
        fail(cat("face ", f, " has ", n,
                 " vertices; only triangles are supported (triangulate the surface first)"));
      std::vector<std::size_t> ids;
      for (long long k = 0; k < n; ++k) {
        long long id = -1;
        if (!(items >> id))
          fail(cat("face ", f, ": expected ", n, " vertex ids, got '", line, "'"));
        if (id < 0 || id >= nv)
          fail(cat("face ", f, " refers to vertex ", id, ", but the vertex ids are 0..", nv - 1));
        ids.push_back(static_cast<std::size_t>(id));
      }
      polygons.push_back(std::move(ids));
    }
    return soup;
  }

private:
  [[noreturn]] void fail(const std::string& what) const { throw_input(name_, ": ", what); }

  // The next line that is not blank or a comment, with any comment cut off.
  bool next_record(std::string& line) {
    while (std::getline(in_, line)) {
      if (const auto hash = line.find('#'); hash != std::string::npos) line.resize(hash);
      if (line.find_first_not_of(" \t\r") != std::string::npos) return true;
    }
    return false;
  }

  // Up to `count` leading numbers of a line ("nan" and "inf" included: the
  // shell check names the vertex).
  static std::vector<double> numbers(const std::string& line, std::size_t count) {
    std::vector<double> out;
    const char* p = line.c_str();
    while (out.size() < count) {
      char* end = nullptr;
      const double x = std::strtod(p, &end);
      if (end == p) break;
      out.push_back(x);
      p = end;
    }
    return out;
  }

  std::string name_;
  std::uintmax_t size_;
  std::ifstream in_;
};

Soup read_soup(const std::filesystem::path& file, const std::string& ext, std::uintmax_t size) {
  Soup soup;
  auto& [points, polygons] = soup;
  bool ok = false;
  try {
    if (ext == ".stl") {
      check_stl_layout(file, size);
      std::ifstream is(file, std::ios::binary);
      CGAL::IO::set_mode(is, CGAL::IO::BINARY);
      ok = CGAL::IO::read_STL(is, points, polygons);
    } else if (ext == ".obj") {
      check_text_coordinates(file, "v");
      std::ifstream is(file);
      ok = CGAL::IO::read_OBJ(is, points, polygons);
    } else {
      soup = OffReader(file, size).read();
      ok = true;
    }
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw_input(file.string(), ": cannot parse as ", ext.substr(1), " (", e.what(), ")");
  }
  if (!ok)
    throw_input(file.string(), ": cannot parse as ", ext.substr(1),
                ext == ".obj"   ? " (expected 'v x y z' and 'f i j k' lines)"
                : ext == ".off" ? " (expected 'OFF', counts, vertices, then faces)"
                                : " (expected 'solid', 'facet ... endfacet' blocks, 'endsolid')");
  if (polygons.empty()) throw_input(file.string(), ": the file has no faces");
  return soup;
}

} // namespace

Shell make_valid_shell(MatX3d vertices, MatX3i triangles, const std::string& what,
                       ShellReport* report) {
  check_shapes(vertices, triangles, what);
  const Index merged = merge_duplicate_vertices(vertices, triangles);
  check_degenerate_faces(vertices, triangles, what);
  check_duplicate_faces(triangles, what);
  const std::vector<EdgeUse> uses = edge_uses(triangles);
  check_edges_manifold_and_closed(uses, what);
  check_vertices_manifold(triangles, uses, what);
  check_consistent_orientation(triangles, uses, what);

  // Vertex ids are no longer named past this point; CGAL wants no isolated
  // vertices.
  const Index unreferenced = compact_vertices(vertices, triangles);
  bool reoriented = false;
  try {
    SurfaceMesh mesh = build_mesh(vertices, triangles, what);
    check_self_intersections(mesh, what);
    reoriented = orient_outward(mesh, triangles);
  } catch (const CGAL::Failure_exception& e) {
    // Our checks establish CGAL's preconditions; this is a safety net.
    throw_input(what, ": CGAL rejected the shell (", e.message(), ")");
  }

  Shell shell;
  shell.vertices = std::move(vertices);
  shell.triangles = std::move(triangles);

  const double volume = shell_volume(shell);
  const double diagonal = shell_bbox(shell).size().norm();
  if (!(volume > kZeroVolumeFraction * diagonal * diagonal * diagonal))
    throw_input(what, ": encloses zero volume (", volume, " m^3 for a bounding-box diagonal of ",
                diagonal, " m)");

  if (report) {
    report->reoriented = reoriented;
    report->duplicate_vertices_merged = merged;
    report->unreferenced_vertices_removed = unreferenced;
  }
  return shell;
}

Shell read_shell(const std::filesystem::path& file, ShellReport* report) {
  const std::string ext = lower(file.extension().string());
  if (ext != ".stl" && ext != ".obj" && ext != ".off")
    throw_input(file.string(), ": unknown shell format '", file.extension().string(),
                "' (allowed: .stl, .obj, .off)");
  const std::uintmax_t size = file_size_or_throw(file);
  const auto [points, polygons] = read_soup(file, ext, size);

  MatX3d vertices(static_cast<Index>(points.size()), 3);
  for (std::size_t i = 0; i < points.size(); ++i)
    vertices.row(static_cast<Index>(i)) << points[i].x(), points[i].y(), points[i].z();
  MatX3i triangles(static_cast<Index>(polygons.size()), 3);
  for (std::size_t f = 0; f < polygons.size(); ++f) {
    if (polygons[f].size() != 3)
      throw_input(file.string(), ": face ", f, " has ", polygons[f].size(),
                  " vertices; only triangles are supported (triangulate the surface first)");
    for (int k = 0; k < 3; ++k) triangles(static_cast<Index>(f), k) = polygons[f][k];
  }

  ShellReport local;
  Shell shell = make_valid_shell(std::move(vertices), std::move(triangles), file.string(), &local);
  // An STL file stores every corner separately; CGAL's reader welds identical
  // corners while reading, and those count as merged too.
  if (ext == ".stl")
    local.duplicate_vertices_merged +=
        3 * static_cast<Index>(polygons.size()) - static_cast<Index>(points.size());
  if (report) *report = local;
  return shell;
}

void write_shell(const std::filesystem::path& file, const Shell& shell) {
  const std::string ext = lower(file.extension().string());
  if (ext != ".stl" && ext != ".obj" && ext != ".off")
    throw_input(file.string(), ": unknown shell format '", file.extension().string(),
                "' (allowed: .stl, .obj, .off)");
  std::vector<CgalPoint> points;
  points.reserve(static_cast<std::size_t>(shell.vertices.rows()));
  for (Index v = 0; v < shell.vertices.rows(); ++v) points.push_back(to_cgal(shell.vertices, v));
  std::vector<std::array<std::size_t, 3>> polygons(
      static_cast<std::size_t>(shell.triangles.rows()));
  for (Index f = 0; f < shell.triangles.rows(); ++f)
    for (int k = 0; k < 3; ++k) polygons[f][k] = static_cast<std::size_t>(shell.triangles(f, k));

  std::ofstream os(file, std::ios::binary);
  if (!os) throw_input(file.string(), ": cannot open for writing");
  bool ok = false;
  if (ext == ".stl") {
    CGAL::IO::set_mode(os, CGAL::IO::BINARY);
    ok = CGAL::IO::write_STL(os, points, polygons);
  } else if (ext == ".obj") {
    ok = CGAL::IO::write_OBJ(os, points, polygons, CGAL::parameters::stream_precision(17));
  } else {
    ok = CGAL::IO::write_OFF(os, points, polygons, CGAL::parameters::stream_precision(17));
  }
  os.close();
  if (!ok || !os) throw_runtime(file.string(), ": writing the shell failed");
}

double shell_area(const Shell& shell) {
  double area = 0;
  for (Index f = 0; f < shell.triangles.rows(); ++f) {
    const Vec3 a = shell.vertices.row(shell.triangles(f, 0));
    const Vec3 b = shell.vertices.row(shell.triangles(f, 1));
    const Vec3 c = shell.vertices.row(shell.triangles(f, 2));
    area += 0.5 * (b - a).cross(c - a).norm();
  }
  return area;
}

// Divergence theorem with div(x/3) = 1: V = Σ_f (a·(b×c))/6. Taking the
// origin at a vertex keeps the terms small for shells far from the origin.
double shell_volume(const Shell& shell) {
  if (shell.vertices.rows() == 0) return 0;
  const Vec3 origin = shell.vertices.row(0);
  double six_volume = 0;
  for (Index f = 0; f < shell.triangles.rows(); ++f) {
    const Vec3 a = Vec3(shell.vertices.row(shell.triangles(f, 0))) - origin;
    const Vec3 b = Vec3(shell.vertices.row(shell.triangles(f, 1))) - origin;
    const Vec3 c = Vec3(shell.vertices.row(shell.triangles(f, 2))) - origin;
    six_volume += a.dot(b.cross(c));
  }
  return six_volume / 6;
}

Box3 shell_bbox(const Shell& shell) {
  Box3 box;
  for (Index v = 0; v < shell.vertices.rows(); ++v) box.extend(shell.vertices.row(v).transpose());
  return box;
}

} // namespace fdem
