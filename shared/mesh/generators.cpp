#include "shared/mesh/generators.hpp"

#include "shared/util/error.hpp"
#include "shared/util/memory_budget.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace fdem {

namespace {

// A generator asked for more cells than this is a typo in a size, not a mesh.
constexpr double kMaxCells = 5e7;

// H8 local corner a sits at lattice offset (dx, dy, dz) of its cell.
constexpr std::array<std::array<int, 3>, 8> kCornerOffset{{
    {0, 0, 0},
    {1, 0, 0},
    {1, 1, 0},
    {0, 1, 0},
    {0, 0, 1},
    {1, 0, 1},
    {1, 1, 1},
    {0, 1, 1},
}};

// Kuhn split: one tetrahedron per permutation (a, b, c) of the axes, along the
// path corner 0 → +e_a → +e_b → corner 6. Odd permutations have nodes 1 and 2
// swapped so that every volume is positive.
constexpr std::array<std::array<int, 4>, 6> kKuhnTets{{
    {0, 1, 2, 6}, // x, y, z
    {0, 2, 3, 6}, // y, x, z (odd)
    {0, 5, 1, 6}, // x, z, y (odd)
    {0, 4, 5, 6}, // z, x, y
    {0, 3, 7, 6}, // y, z, x
    {0, 7, 4, 6}, // z, y, x (odd)
}};

void check_positive(const char* what, const char* name, double value) {
  if (!(value > 0.0) || !std::isfinite(value))
    throw_input(what, ": ", name, " = ", value, ", allowed: a finite value > 0");
}

void check_line(std::span<const double> line, const char* axis) {
  if (line.size() < 2)
    throw_input("grid: the ", axis, " line has ", line.size(), " coordinates, at least 2 needed");
  for (std::size_t i = 0; i + 1 < line.size(); ++i)
    if (!(line[i + 1] > line[i]) || !std::isfinite(line[i]) || !std::isfinite(line[i + 1]))
      throw_input("grid: the ", axis, " line is not strictly increasing at index ", i + 1, " (",
                  line[i], " then ", line[i + 1], ")");
}

// Index of coordinate `x` in a line that was built to contain it exactly.
Index line_index(const std::vector<double>& line, double x) {
  const auto it = std::lower_bound(line.begin(), line.end(), x);
  FDEM_ASSERT(it != line.end() && *it == x);
  return static_cast<Index>(it - line.begin());
}

struct LatticeNode {
  Index i, j, k;
};

// The lattice index of every mesh node, recomputed from the layout rules so
// that generators can define groups by grid lines (exact) instead of by
// coordinates with a tolerance.
std::vector<LatticeNode> lattice_nodes(const VolumeMesh& mesh, const std::vector<double>& xs,
                                       const std::vector<double>& ys,
                                       const std::vector<double>& zs) {
  std::vector<LatticeNode> out(static_cast<std::size_t>(mesh.num_nodes()));
  for (Index v = 0; v < mesh.num_nodes(); ++v)
    out[static_cast<std::size_t>(v)] = {line_index(xs, mesh.nodes(v, 0)),
                                        line_index(ys, mesh.nodes(v, 1)),
                                        line_index(zs, mesh.nodes(v, 2))};
  return out;
}

template <class Pred>
std::vector<Index> select_nodes(const std::vector<LatticeNode>& lattice, Pred&& pred) {
  std::vector<Index> ids;
  for (std::size_t v = 0; v < lattice.size(); ++v)
    if (pred(lattice[v])) ids.push_back(static_cast<Index>(v));
  return ids;
}

std::vector<double> uniform_line(double lo, double hi, Index n) {
  std::vector<double> line(static_cast<std::size_t>(n + 1));
  for (Index i = 0; i <= n; ++i)
    line[static_cast<std::size_t>(i)] = lo + (hi - lo) * static_cast<double>(i) / n;
  line.back() = hi;
  return line;
}

// Peak bytes per kept cell of make_grid and the generators' group pass: the
// element rows (8 H8 or 6 × 4 T4 node ids), the "all" group, the node rows and
// the lattice index of each node (about one node per cell), the keep flags and
// the lattice-to-node map.
double bytes_per_cell(ElementType type) {
  const double element_ids = type == ElementType::H8 ? 8.0 : 24.0;
  const double elements = type == ElementType::H8 ? 1.0 : 6.0;
  return sizeof(Index) * (element_ids + elements) + 3 * sizeof(double) + 3 * sizeof(Index) + 1.0 +
         sizeof(Index);
}

// Refused before any coordinate line or array is allocated: a cap on the count
// (a typo in a size), then the memory the mesh itself would take.
void check_cell_count(const char* what, double nx, double ny, double nz,
                      ElementType type = ElementType::H8) {
  const double cells = nx * ny * nz;
  if (cells > kMaxCells)
    throw_input(what, ": the requested sizes give ", nx, " × ", ny, " × ", nz, " = ", cells,
                " cells, more than the limit ", kMaxCells, " (check the element sizes)");
  const double elements = cells * (type == ElementType::H8 ? 1.0 : 6.0);
  check_memory(cells * bytes_per_cell(type), cat(what, ": the mesh"),
               cat(nx, " × ", ny, " × ", nz, " cells, ", elements,
                   type == ElementType::H8 ? " H8" : " T4", " elements"),
               "use larger elements");
}

// The cells graded_grid_line gives each segment (its `total` and count), so a
// generator can check the product before it builds any line.
struct SegmentCells {
  double total = 0.0; // ∫ ds / h
  double cells = 0.0;
};
SegmentCells segment_cells(const GridStation& s0, const GridStation& s1) {
  const double len = s1.position - s0.position, dh = s1.size - s0.size;
  // With h(s) = ha + dh s / len, ∫ ds / h = len / dh ln(h / ha); a nearly
  // uniform size takes the limit len / ha to avoid 0/0.
  const bool uniform = std::abs(dh) <= 1e-9 * std::max(s0.size, s1.size);
  const double total = uniform ? len / s0.size : len / dh * std::log(s1.size / s0.size);
  return {total, std::max(1.0, std::round(total))};
}

void check_stations(std::span<const GridStation> stations) {
  if (stations.size() < 2)
    throw_input("graded grid line: ", stations.size(), " stations, at least 2 needed");
  for (std::size_t s = 0; s < stations.size(); ++s) {
    if (!(stations[s].size > 0.0) || !std::isfinite(stations[s].size))
      throw_input("graded grid line: station ", s, " has size ", stations[s].size,
                  ", allowed: a finite value > 0");
    if (!std::isfinite(stations[s].position) ||
        (s > 0 && !(stations[s].position > stations[s - 1].position)))
      throw_input("graded grid line: station ", s, " at ", stations[s].position,
                  " does not follow the previous station (positions must increase strictly)");
  }
}

// Cells of the whole line; inf when a segment's count does not fit a double.
double line_cells(std::span<const GridStation> stations) {
  check_stations(stations);
  double cells = 0.0;
  for (std::size_t s = 0; s + 1 < stations.size(); ++s)
    cells += segment_cells(stations[s], stations[s + 1]).cells;
  return cells;
}

} // namespace

std::vector<double> graded_grid_line(std::span<const GridStation> stations) {
  const double all_cells = line_cells(stations);
  if (all_cells > kMaxCells)
    throw_input("graded grid line: ", all_cells, " cells, more than the limit ", kMaxCells,
                " (sizes too small)");
  std::vector<double> line{stations.front().position};
  for (std::size_t s = 0; s + 1 < stations.size(); ++s) {
    const double a = stations[s].position, b = stations[s + 1].position;
    const double ha = stations[s].size, hb = stations[s + 1].size;
    const double len = b - a, dh = hb - ha;
    const bool uniform = std::abs(dh) <= 1e-9 * std::max(ha, hb);
    const auto [total, cells] = segment_cells(stations[s], stations[s + 1]);
    const auto n = static_cast<Index>(cells);
    for (Index k = 1; k < n; ++k) {
      const double target = total * static_cast<double>(k) / static_cast<double>(n);
      const double offset = uniform ? len * static_cast<double>(k) / static_cast<double>(n)
                                    : (ha * std::exp(target * dh / len) - ha) * len / dh;
      line.push_back(a + offset);
    }
    line.push_back(b); // stations are exact grid coordinates
  }
  return line;
}

VolumeMesh make_grid(std::span<const double> xs, std::span<const double> ys,
                     std::span<const double> zs, ElementType type, const CellFilter& keep) {
  check_line(xs, "x");
  check_line(ys, "y");
  check_line(zs, "z");
  const Index nx = static_cast<Index>(xs.size()) - 1;
  const Index ny = static_cast<Index>(ys.size()) - 1;
  const Index nz = static_cast<Index>(zs.size()) - 1;
  check_cell_count("grid", double(nx), double(ny), double(nz), type);
  auto lattice = [&](Index i, Index j, Index k) { return i + (nx + 1) * (j + (ny + 1) * k); };

  std::vector<char> kept(static_cast<std::size_t>(nx * ny * nz), 1);
  std::vector<Index> node_id(static_cast<std::size_t>((nx + 1) * (ny + 1) * (nz + 1)), -1);
  Index num_cells = 0;
  for (Index k = 0; k < nz; ++k)
    for (Index j = 0; j < ny; ++j)
      for (Index i = 0; i < nx; ++i) {
        const auto c = static_cast<std::size_t>(i + nx * (j + ny * k));
        kept[c] = !keep || keep(i, j, k);
        if (!kept[c]) continue;
        ++num_cells;
        for (const auto& d : kCornerOffset)
          node_id[static_cast<std::size_t>(lattice(i + d[0], j + d[1], k + d[2]))] = 0;
      }

  VolumeMesh mesh;
  mesh.type = type;
  Index num_nodes = 0;
  for (auto& id : node_id)
    if (id == 0) id = num_nodes++;
  mesh.nodes.resize(num_nodes, 3);
  for (Index k = 0; k <= nz; ++k)
    for (Index j = 0; j <= ny; ++j)
      for (Index i = 0; i <= nx; ++i) {
        const Index id = node_id[static_cast<std::size_t>(lattice(i, j, k))];
        if (id < 0) continue;
        mesh.nodes.row(id) << xs[static_cast<std::size_t>(i)], ys[static_cast<std::size_t>(j)],
            zs[static_cast<std::size_t>(k)];
        const std::pair<const char*, bool> faces[] = {{"xmin", i == 0}, {"xmax", i == nx},
                                                      {"ymin", j == 0}, {"ymax", j == ny},
                                                      {"zmin", k == 0}, {"zmax", k == nz}};
        for (const auto& [name, on_face] : faces)
          if (on_face) mesh.node_groups[name].push_back(id);
      }
  for (const char* name : {"xmin", "xmax", "ymin", "ymax", "zmin", "zmax"})
    mesh.node_groups[name]; // present even when a filter removed every node on it

  const int per_cell = type == ElementType::H8 ? 1 : 6;
  mesh.elements.resize(num_cells * per_cell, nodes_per_element(type));
  Index e = 0;
  for (Index k = 0; k < nz; ++k)
    for (Index j = 0; j < ny; ++j)
      for (Index i = 0; i < nx; ++i) {
        if (!kept[static_cast<std::size_t>(i + nx * (j + ny * k))]) continue;
        std::array<Index, 8> corner{};
        for (std::size_t a = 0; a < 8; ++a) {
          const auto& d = kCornerOffset[a];
          corner[a] = node_id[static_cast<std::size_t>(lattice(i + d[0], j + d[1], k + d[2]))];
        }
        if (type == ElementType::H8) {
          for (int a = 0; a < 8; ++a) mesh.elements(e, a) = corner[static_cast<std::size_t>(a)];
          ++e;
        } else {
          for (const auto& tet : kKuhnTets) {
            for (int a = 0; a < 4; ++a)
              mesh.elements(e, a) =
                  corner[static_cast<std::size_t>(tet[static_cast<std::size_t>(a)])];
            ++e;
          }
        }
      }
  auto& all = mesh.element_groups["all"];
  all.resize(static_cast<std::size_t>(mesh.num_elements()));
  for (Index i = 0; i < mesh.num_elements(); ++i) all[static_cast<std::size_t>(i)] = i;
  return mesh;
}

VolumeMesh make_box(const Vec3& lo, const Vec3& hi, const std::array<Index, 3>& n,
                    ElementType type) {
  for (int d = 0; d < 3; ++d) {
    if (!(hi[d] > lo[d]) || !std::isfinite(lo[d]) || !std::isfinite(hi[d]))
      throw_input("box: hi must exceed lo in every direction, direction ", d, " has lo = ", lo[d],
                  ", hi = ", hi[d]);
    if (n[static_cast<std::size_t>(d)] < 1)
      throw_input("box: ", n[static_cast<std::size_t>(d)], " cells in direction ", d,
                  ", allowed: ≥ 1");
  }
  check_cell_count("box", double(n[0]), double(n[1]), double(n[2]), type);
  const auto xs = uniform_line(lo.x(), hi.x(), n[0]);
  const auto ys = uniform_line(lo.y(), hi.y(), n[1]);
  const auto zs = uniform_line(lo.z(), hi.z(), n[2]);
  return make_grid(xs, ys, zs, type);
}

VolumeMesh make_notched_plate(const NotchedPlateSpec& spec) {
  const char* what = "notched plate";
  check_positive(what, "length", spec.length);
  check_positive(what, "width", spec.width);
  check_positive(what, "thickness", spec.thickness);
  check_positive(what, "notch_depth", spec.notch_depth);
  check_positive(what, "notch_width", spec.notch_width);
  check_positive(what, "element_size", spec.element_size);
  check_positive(what, "notch_element_size", spec.notch_element_size);
  if (spec.layers < 1) throw_input(what, ": layers = ", spec.layers, ", allowed: ≥ 1");
  if (!(spec.notch_width < spec.length))
    throw_input(what, ": notch_width = ", spec.notch_width, " must be < length = ", spec.length);
  const double max_depth = spec.notch_both_edges ? 0.5 * spec.width : spec.width;
  if (!(spec.notch_depth < max_depth))
    throw_input(what, ": notch_depth = ", spec.notch_depth, " must be < ", max_depth,
                spec.notch_both_edges ? " (half the width: two notches leave a ligament)"
                                      : " (the width)");

  const double x_lo = 0.5 * (spec.length - spec.notch_width);
  const double x_hi = 0.5 * (spec.length + spec.notch_width);
  const double h = spec.element_size, hn = spec.notch_element_size;
  const GridStation x_stations[] = {{0.0, h}, {x_lo, hn}, {x_hi, hn}, {spec.length, h}};
  const double y_tip_lo = spec.notch_depth;
  const double y_tip_hi = spec.width - spec.notch_depth;
  std::vector<GridStation> y_stations;
  if (spec.notch_both_edges)
    y_stations = {
        {0.0, hn}, {y_tip_lo, hn}, {0.5 * spec.width, h}, {y_tip_hi, hn}, {spec.width, hn}};
  else
    y_stations = {{0.0, hn}, {y_tip_lo, hn}, {spec.width, h}};
  check_cell_count(what, line_cells(x_stations), line_cells(y_stations), double(spec.layers),
                   spec.type);
  const auto xs = graded_grid_line(x_stations);
  const auto ys = graded_grid_line(y_stations);
  const auto zs = uniform_line(0.0, spec.thickness, spec.layers);

  const Index i_lo = line_index(xs, x_lo), i_hi = line_index(xs, x_hi);
  const Index j_tip_lo = line_index(ys, y_tip_lo);
  const Index j_tip_hi = spec.notch_both_edges ? line_index(ys, y_tip_hi) : Index(ys.size());
  // Cell (i, j) lies in a notch when its x-span is inside the notch band and its
  // y-span below the lower tip or above the upper one.
  auto in_notch = [&](Index i, Index j) {
    return i >= i_lo && i < i_hi && (j < j_tip_lo || j >= j_tip_hi);
  };
  VolumeMesh mesh =
      make_grid(xs, ys, zs, spec.type, [&](Index i, Index j, Index) { return !in_notch(i, j); });

  const auto lattice = lattice_nodes(mesh, xs, ys, zs);
  mesh.node_groups["notch"] = select_nodes(lattice, [&](const LatticeNode& n) {
    const bool flank = (n.i == i_lo || n.i == i_hi) && (n.j <= j_tip_lo || n.j >= j_tip_hi);
    const bool tip = (n.j == j_tip_lo || n.j == j_tip_hi) && n.i >= i_lo && n.i <= i_hi;
    return flank || tip;
  });
  auto& ligament = mesh.element_groups["ligament"];
  const int per_cell = spec.type == ElementType::H8 ? 1 : 6;
  for (Index e = 0; e < mesh.num_elements(); e += per_cell) {
    // The first node of a cell's element(s) is its (-,-,-) corner.
    const auto& n = lattice[static_cast<std::size_t>(mesh.elements(e, 0))];
    if (n.i >= i_lo && n.i < i_hi)
      for (Index t = 0; t < per_cell; ++t) ligament.push_back(e + t);
  }
  return mesh;
}

VolumeMesh make_kalthoff_half_plate(const KalthoffSpec& spec) {
  const char* what = "Kalthoff half plate";
  check_positive(what, "length", spec.length);
  check_positive(what, "height", spec.height);
  check_positive(what, "thickness", spec.thickness);
  check_positive(what, "notch_offset", spec.notch_offset);
  check_positive(what, "notch_length", spec.notch_length);
  check_positive(what, "notch_width", spec.notch_width);
  check_positive(what, "element_size", spec.element_size);
  check_positive(what, "notch_element_size", spec.notch_element_size);
  if (spec.layers < 1) throw_input(what, ": layers = ", spec.layers, ", allowed: ≥ 1");
  const double y_lo = spec.notch_offset - 0.5 * spec.notch_width;
  const double y_hi = spec.notch_offset + 0.5 * spec.notch_width;
  if (!(y_lo > 0.0) || !(y_hi < spec.height))
    throw_input(what, ": the notch spans y = ", y_lo, " to ", y_hi,
                ", allowed: strictly inside 0 to height = ", spec.height);
  if (!(spec.notch_length < spec.length))
    throw_input(what, ": notch_length = ", spec.notch_length, " must be < length = ", spec.length);

  const double h = spec.element_size, hn = spec.notch_element_size;
  const GridStation x_stations[] = {{0.0, h}, {spec.notch_length, hn}, {spec.length, h}};
  const GridStation y_stations[] = {{0.0, h}, {y_lo, hn}, {y_hi, hn}, {spec.height, h}};
  check_cell_count(what, line_cells(x_stations), line_cells(y_stations), double(spec.layers),
                   spec.type);
  const auto xs = graded_grid_line(x_stations);
  const auto ys = graded_grid_line(y_stations);
  const auto zs = uniform_line(0.0, spec.thickness, spec.layers);
  const Index i_tip = line_index(xs, spec.notch_length);
  const Index j_lo = line_index(ys, y_lo), j_hi = line_index(ys, y_hi);

  VolumeMesh mesh = make_grid(xs, ys, zs, spec.type, [&](Index i, Index j, Index) {
    return !(i < i_tip && j >= j_lo && j < j_hi);
  });
  const auto lattice = lattice_nodes(mesh, xs, ys, zs);
  mesh.node_groups["impact"] =
      select_nodes(lattice, [&](const LatticeNode& n) { return n.i == 0 && n.j <= j_lo; });
  mesh.node_groups["symmetry"] = mesh.node_groups.at("ymin");
  mesh.node_groups["notch"] = select_nodes(lattice, [&](const LatticeNode& n) {
    const bool flank = (n.j == j_lo || n.j == j_hi) && n.i <= i_tip;
    const bool tip = n.i == i_tip && n.j >= j_lo && n.j <= j_hi;
    return flank || tip;
  });

  // Ahead of the tip the notch-wide cell row widens to the height of its neighbours within
  // two cells: the rows from two below the slot to two above it are blended into equal
  // rows. Left as a 1 mm row through the whole plate, it was the first thing substituted
  // (thin cells resolve the shear band along the notch line best) and packed one DE thick,
  // a weak line that led the crack straight ahead instead of at the kink angle.
  const Index j_a = std::max<Index>(j_lo - 2, 0);
  const Index j_b = std::min<Index>(j_hi + 2, static_cast<Index>(ys.size()) - 1);
  const Index i_end = std::min<Index>(i_tip + 2, static_cast<Index>(xs.size()) - 1);
  const double x_tip = xs[static_cast<std::size_t>(i_tip)];
  const double blend = xs[static_cast<std::size_t>(i_end)] - x_tip;
  if (j_a < j_lo && j_b > j_hi && blend > 0.0) {
    const double y_a = ys[static_cast<std::size_t>(j_a)], y_b = ys[static_cast<std::size_t>(j_b)];
    for (Index v = 0; v < mesh.num_nodes(); ++v) {
      const LatticeNode& n = lattice[static_cast<std::size_t>(v)];
      if (n.i <= i_tip || n.j <= j_a || n.j >= j_b) continue;
      const double s = std::min(1.0, (mesh.nodes(v, 0) - x_tip) / blend);
      const double w = s * s * (3.0 - 2.0 * s);
      const double even =
          y_a + (y_b - y_a) * static_cast<double>(n.j - j_a) / static_cast<double>(j_b - j_a);
      mesh.nodes(v, 1) = (1.0 - w) * ys[static_cast<std::size_t>(n.j)] + w * even;
    }
  }
  return mesh;
}

} // namespace fdem
