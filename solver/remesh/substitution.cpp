#include "solver/remesh/substitution.hpp"

#include "shared/util/error.hpp"
#include "solver/fem/element_kernels.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>
#include <type_traits>

namespace fdem {

namespace {

// Same cut-off as the force loop (central_difference.cpp): below it a parallel region costs
// more than it saves; the values do not depend on it.
constexpr Index parallel_min_elements = 256;

struct KindInfo {
  SubstitutionCriterion::Kind kind;
  std::string name;
  const char* quantity; // for describe()
  const char* unit;
};

const std::array<KindInfo, 4>& kinds() {
  static const std::array<KindInfo, 4> table{{
      {SubstitutionCriterion::Kind::max_principal_strain, "max_principal_strain", "max eps_1", ""},
      {SubstitutionCriterion::Kind::equivalent_strain, "equivalent_strain", "max sqrt(2/3 e:e)",
       ""},
      {SubstitutionCriterion::Kind::max_principal_stress, "max_principal_stress", "max sigma_1",
       " Pa"},
      {SubstitutionCriterion::Kind::energy_density, "strain_energy_density", "max 1/2 sigma:eps",
       " J/m^3"},
  }};
  return table;
}

const KindInfo& info(SubstitutionCriterion::Kind kind) {
  for (const KindInfo& k : kinds())
    if (k.kind == kind) return k;
  return kinds().front(); // unreachable: every Kind is in the table
}

// ε_eq² = ⅔ e:e, e the deviator (shear terms counted twice).
double equivalent_strain_squared(const double e[6]) {
  const double mean = (e[0] + e[1] + e[2]) / 3.0;
  const double d0 = e[0] - mean, d1 = e[1] - mean, d2 = e[2] - mean;
  const double ee = d0 * d0 + d1 * d1 + d2 * d2 + 2.0 * (e[3] * e[3] + e[4] * e[4] + e[5] * e[5]);
  return 2.0 / 3.0 * ee;
}

double equivalent_strain(const double e[6]) {
  return std::sqrt(equivalent_strain_squared(e));
}

// λ_max(A) > t for a symmetric A (Voigt, tensor shears) without an eigen-solve: it holds iff
// tI − A is not positive semidefinite, i.e. iff one of its principal minors (all seven, not
// only the leading ones) is negative. ~30 flops against ~100 ns for the closed-form
// eigenvalues (an acos and a cos); the eigenvalues dominated the element cost.
bool largest_eigenvalue_above(const double v[6], double t) {
  const double a = t - v[0], b = t - v[1], c = t - v[2];
  if (a < 0.0 || b < 0.0 || c < 0.0) return true;
  if (a * b - v[5] * v[5] < 0.0 || a * c - v[4] * v[4] < 0.0 || b * c - v[3] * v[3] < 0.0)
    return true;
  const double det =
      a * b * c - a * v[3] * v[3] - b * v[4] * v[4] - c * v[5] * v[5] - 2.0 * v[3] * v[4] * v[5];
  return det < 0.0;
}

// Calls active(e, strain, stress) with the element's Gauss-point strains and stresses (NG rows)
// for every active element and inactive(e) for the others. One instantiation per element type
// and criterion, so the per-point work inlines.
template <int NPE, int NG, class Geometry, class Kernel, class Active, class Inactive>
void over_elements(const FemModel& model, const FemState& state,
                   const std::vector<Geometry>& geometry, const Kernel& kernel,
                   const Active& active_body, const Inactive& inactive_body) {
  const Index ne = model.num_elements();
  const double lambda = model.material.lambda();
  const double mu = model.material.mu();
  const Index* conn = model.mesh.elements.data();
  const double* u = state.u.data();
  const std::uint8_t* active = state.element_active.data();
#pragma omp parallel for schedule(static) if (ne >= parallel_min_elements)
  for (Index e = 0; e < ne; ++e) {
    if (!active[e]) {
      inactive_body(e);
      continue;
    }
    double ue[NPE][3];
    for (int a = 0; a < NPE; ++a) {
      const double* ua = u + conn[e * NPE + a] * 3;
      ue[a][0] = ua[0];
      ue[a][1] = ua[1];
      ue[a][2] = ua[2];
    }
    double strain[NG][6], stress[NG][6];
    kernel(geometry[static_cast<std::size_t>(e)], ue, lambda, mu, strain, stress);
    active_body(e, strain, stress);
  }
}

void t4_kernel(const T4Geometry& g, const double ue[4][3], double lambda, double mu,
               double strain[1][6], double stress[1][6]) {
  t4_strain_stress(g, ue, lambda, mu, strain[0], stress[0]);
}

// out[e] = max over the points of point(strain, stress); −∞ when inactive.
template <class Point>
void element_max(const FemModel& model, const FemState& state, const Point& point, double* out) {
  const auto inactive = [out](Index e) { out[e] = -std::numeric_limits<double>::infinity(); };
  const auto body = [out, &point](Index e, const auto& strain, const auto& stress) {
    constexpr int ng = static_cast<int>(std::extent_v<std::remove_cvref_t<decltype(strain)>>);
    double m = point(strain[0], stress[0]);
    for (int g = 1; g < ng; ++g) m = std::max(m, point(strain[g], stress[g]));
    out[e] = m;
  };
  if (model.mesh.type == ElementType::H8)
    over_elements<8, h8_gauss_points>(model, state, model.h8, h8_gauss_strain_stress, body,
                                      inactive);
  else
    over_elements<4, t4_gauss_points>(model, state, model.t4, t4_kernel, body, inactive);
}

// flag[e] = e if some point has above(strain, stress), else −1 (the caller compacts).
template <class Above>
void element_flags(const FemModel& model, const FemState& state, const Above& above, Index* flag) {
  const auto inactive = [flag](Index e) { flag[e] = -1; };
  const auto body = [flag, &above](Index e, const auto& strain, const auto& stress) {
    constexpr int ng = static_cast<int>(std::extent_v<std::remove_cvref_t<decltype(strain)>>);
    flag[e] = -1;
    for (int g = 0; g < ng; ++g)
      if (above(strain[g], stress[g])) {
        flag[e] = e;
        break;
      }
  };
  if (model.mesh.type == ElementType::H8)
    over_elements<8, h8_gauss_points>(model, state, model.h8, h8_gauss_strain_stress, body,
                                      inactive);
  else
    over_elements<4, t4_gauss_points>(model, state, model.t4, t4_kernel, body, inactive);
}

struct UnionFind {
  std::vector<Index> parent;
  explicit UnionFind(Index n) : parent(static_cast<std::size_t>(n)) {
    std::iota(parent.begin(), parent.end(), Index{0});
  }
  Index find(Index a) {
    while (parent[static_cast<std::size_t>(a)] != a)
      a = parent[static_cast<std::size_t>(a)] =
          parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(a)])];
    return a;
  }
  // The smaller root wins, so a component's root is its smallest element.
  void unite(Index a, Index b) {
    a = find(a);
    b = find(b);
    if (a == b) return;
    if (b < a) std::swap(a, b);
    parent[static_cast<std::size_t>(b)] = a;
  }
};

} // namespace

SubstitutionCriterion SubstitutionCriterion::from_name(std::string_view name, double threshold) {
  for (const KindInfo& k : kinds()) {
    if (k.name != name) continue;
    if (!(threshold > 0.0) || !std::isfinite(threshold))
      throw_input("substitution criterion ", name, ": threshold ", threshold,
                  " is not allowed (a finite value > 0", k.unit, ", e.g. 0.008 as in eq. 48)");
    return {k.kind, threshold};
  }
  std::string allowed;
  for (const std::string& n : names()) allowed += (allowed.empty() ? "" : ", ") + n;
  throw_input("unknown substitution criterion '", name, "' (allowed: ", allowed, ")");
}

std::vector<std::string> SubstitutionCriterion::names() {
  std::vector<std::string> out;
  for (const KindInfo& k : kinds()) out.push_back(k.name);
  return out;
}

const std::string& SubstitutionCriterion::name() const {
  return info(kind_).name;
}

std::string SubstitutionCriterion::describe() const {
  const KindInfo& k = info(kind_);
  return cat(k.name, ": ", k.quantity, " > ", threshold_, k.unit);
}

double SubstitutionCriterion::point_value(const double strain[6], const double stress[6]) const {
  switch (kind_) {
  case Kind::max_principal_strain:
    return max_principal(strain);
  case Kind::equivalent_strain:
    return equivalent_strain(strain);
  case Kind::max_principal_stress:
    return max_principal(stress);
  case Kind::energy_density:
    return energy_density(strain, stress);
  }
  return 0.0;
}

void SubstitutionCriterion::element_values(const FemModel& model, const FemState& state,
                                           Eigen::VectorXd& out) const {
  FDEM_ASSERT(state.element_active.size() == static_cast<std::size_t>(model.num_elements()));
  FDEM_ASSERT(state.u.rows() == model.num_nodes());
  out.resize(model.num_elements());
  double* v = out.data();
  switch (kind_) {
  case Kind::max_principal_strain:
    element_max(
        model, state, [](const double* e, const double*) { return max_principal(e); }, v);
    break;
  case Kind::equivalent_strain:
    element_max(
        model, state, [](const double* e, const double*) { return equivalent_strain(e); }, v);
    break;
  case Kind::max_principal_stress:
    element_max(
        model, state, [](const double*, const double* s) { return max_principal(s); }, v);
    break;
  case Kind::energy_density:
    element_max(
        model, state, [](const double* e, const double* s) { return energy_density(e, s); }, v);
    break;
  }
}

Eigen::VectorXd SubstitutionCriterion::element_values(const FemModel& model,
                                                      const FemState& state) const {
  Eigen::VectorXd out;
  element_values(model, state, out);
  return out;
}

std::vector<Index> SubstitutionCriterion::elements_meeting(const Eigen::VectorXd& values) const {
  std::vector<Index> out;
  for (Index e = 0; e < values.size(); ++e)
    if (values[e] > threshold_) out.push_back(e);
  return out;
}

void SubstitutionCriterion::elements_meeting(const FemModel& model, const FemState& state,
                                             std::vector<Index>& out) const {
  FDEM_ASSERT(state.element_active.size() == static_cast<std::size_t>(model.num_elements()));
  FDEM_ASSERT(state.u.rows() == model.num_nodes());
  out.resize(static_cast<std::size_t>(model.num_elements()));
  Index* flag = out.data();
  const double t = threshold_;
  // Same decision as point_value(...) > t; the eigenvalue criteria avoid the eigen-solve and
  // the equivalent strain its square root.
  switch (kind_) {
  case Kind::max_principal_strain:
    element_flags(
        model, state,
        [t](const double* e, const double*) { return largest_eigenvalue_above(e, t); }, flag);
    break;
  case Kind::equivalent_strain: {
    const double t2 = t * t;
    element_flags(
        model, state,
        [t2](const double* e, const double*) { return equivalent_strain_squared(e) > t2; }, flag);
    break;
  }
  case Kind::max_principal_stress:
    element_flags(
        model, state,
        [t](const double*, const double* s) { return largest_eigenvalue_above(s, t); }, flag);
    break;
  case Kind::energy_density:
    element_flags(
        model, state, [t](const double* e, const double* s) { return energy_density(e, s) > t; },
        flag);
    break;
  }
  out.erase(std::remove(out.begin(), out.end(), Index{-1}), out.end());
}

std::vector<Index> SubstitutionCriterion::elements_meeting(const FemModel& model,
                                                           const FemState& state) const {
  std::vector<Index> out;
  elements_meeting(model, state, out);
  return out;
}

namespace {

std::size_t sz(Index i) {
  return static_cast<std::size_t>(i);
}

// The state of a selection while it grows: the new elements and the merged regions.
struct Selection {
  const VolumeMesh& mesh;
  const FaceAdjacency& adjacency;
  std::span<const std::uint8_t> element_active;
  std::span<const Index> element_region;
  Index ne, num_regions;
  int npe, fpe;
  std::vector<std::uint8_t> selected, merged, node_mark;
  std::vector<Index> united; // U, ascending

  bool in_union(Index e) const {
    const Index r = element_region[sz(e)];
    return selected[sz(e)] || (r >= 0 && merged[sz(r)]);
  }
  const Index* conn() const { return mesh.elements.data(); }
  void mark_nodes(const std::vector<Index>& nodes) {
    std::fill(node_mark.begin(), node_mark.end(), 0);
    for (const Index v : nodes) node_mark[sz(v)] = 1;
  }
  // Regions touching the selection at a node join it; then U is listed.
  void join_touching_regions();
  // The new elements alone made packable (step 3b); false when nothing is left to add.
  bool grow_new_part(const BoundaryShell& part);
  // The star of every non-manifold node of U filled with what is available there (step 3).
  void fill_stars(const BoundaryShell& shell);
  std::vector<RegionPlan> plans() const;
};

void Selection::join_touching_regions() {
  std::fill(node_mark.begin(), node_mark.end(), 0);
  for (Index e = 0; e < ne; ++e)
    if (selected[sz(e)])
      for (int a = 0; a < npe; ++a) node_mark[sz(conn()[e * npe + a])] = 1;
  for (Index e = 0; e < ne; ++e) {
    const Index r = element_region[sz(e)];
    if (r < 0 || merged[sz(r)]) continue;
    for (int a = 0; a < npe; ++a)
      if (node_mark[sz(conn()[e * npe + a])]) {
        merged[sz(r)] = 1;
        break;
      }
  }
  united.clear();
  for (Index e = 0; e < ne; ++e)
    if (in_union(e)) united.push_back(e);
}

bool Selection::grow_new_part(const BoundaryShell& part) {
  // The active elements along a non-manifold edge (two of its nodes) first, so that an
  // edge contact does not pull in the stars of both its end nodes; the whole star of a
  // node where that adds nothing (a contact at a single corner).
  mark_nodes(part.nonmanifold_nodes);
  bool grew = false;
  for (int need = 2; need >= 1 && !grew; --need)
    for (Index e = 0; e < ne; ++e) {
      if (selected[sz(e)] || !element_active[sz(e)]) continue;
      int marked = 0;
      for (int a = 0; a < npe; ++a) marked += node_mark[sz(conn()[e * npe + a])];
      if (marked >= need) {
        selected[sz(e)] = 1;
        grew = true;
      }
    }
  return grew;
}

void Selection::fill_stars(const BoundaryShell& shell) {
  mark_nodes(shell.nonmanifold_nodes);
  bool grew = false;
  for (Index e = 0; e < ne; ++e) {
    if (in_union(e)) continue;
    bool at_bad_node = false;
    for (int a = 0; a < npe && !at_bad_node; ++a) at_bad_node = node_mark[sz(conn()[e * npe + a])];
    if (!at_bad_node) continue;
    if (element_active[sz(e)]) {
      selected[sz(e)] = 1;
      grew = true;
    } else if (const Index r = element_region[sz(e)]; r >= 0) {
      merged[sz(r)] = 1;
      grew = true;
    }
  }
  if (!grew)
    throw_runtime("substitution selection: the region's boundary is not a 2-manifold at node ",
                  shell.nonmanifold_nodes.front(),
                  " and no active FE element or DE region there is left to add (removed "
                  "elements without a region, or a mesh that is not manifold at that node)");
}

// Face-connected components of U (all elements of one DE region are one piece), one plan
// each, in ascending order of its smallest new element.
std::vector<RegionPlan> Selection::plans() const {
  UnionFind components(ne);
  std::vector<Index> region_first(sz(num_regions), -1);
  for (const Index e : united) {
    for (int f = 0; f < fpe; ++f) {
      const Index n = adjacency.across(e, f);
      if (n >= 0 && in_union(n)) components.unite(e, n);
    }
    if (const Index r = element_region[sz(e)]; r >= 0) {
      if (region_first[sz(r)] < 0) region_first[sz(r)] = e;
      components.unite(e, region_first[sz(r)]);
    }
  }
  std::vector<Index> plan_of(sz(ne), -1); // by component root
  std::vector<RegionPlan> out;
  for (const Index e : united) {
    if (!selected[sz(e)]) continue;
    Index& p = plan_of[sz(components.find(e))];
    if (p < 0) {
      p = static_cast<Index>(out.size());
      out.emplace_back();
    }
    out[sz(p)].new_elements.push_back(e);
  }
  for (Index r = 0; r < num_regions; ++r) {
    if (!merged[sz(r)] || region_first[sz(r)] < 0) continue;
    const Index p = plan_of[sz(components.find(region_first[sz(r)]))];
    if (p >= 0) out[sz(p)].merged_regions.push_back(r);
  }
  return out;
}

// InputError for inputs that do not fit the mesh; the number of DE regions.
Index check_selection_input(const VolumeMesh& mesh, const FaceAdjacency& adjacency,
                            std::span<const std::uint8_t> element_active,
                            std::span<const Index> element_region, const SelectionRule& rule) {
  const Index ne = mesh.num_elements();
  const int fpe = faces_per_element(mesh.type);
  if (element_active.size() != sz(ne) || element_region.size() != sz(ne))
    throw_input("substitution selection: ", element_active.size(), " activity flags and ",
                element_region.size(), " region ids for a mesh of ", ne,
                " elements (allowed: one of each per element)");
  if (adjacency.neighbour.size() != sz(ne * fpe))
    throw_input("substitution selection: the face adjacency is not the mesh's (",
                adjacency.neighbour.size(), " entries, allowed ", ne * fpe, ")");
  if (rule.grow_layers < 0)
    throw_input("substitution selection: grow_layers ", rule.grow_layers, " (allowed >= 0)");
  Index num_regions = 0;
  for (Index e = 0; e < ne; ++e) {
    const Index r = element_region[sz(e)];
    if (r >= 0 && element_active[sz(e)])
      throw_input("substitution selection: element ", e, " is active but belongs to DE region ", r,
                  " (allowed: region -1 for active elements)");
    num_regions = std::max(num_regions, r + 1);
  }
  return num_regions;
}

// Step 1: the seeds, grown by rule.grow_layers layers of active face neighbours. False when
// there are no seeds.
bool seed_and_grow(Selection& s, std::span<const Index> seeds, int grow_layers) {
  std::vector<Index> frontier;
  for (const Index e : seeds) {
    if (e < 0 || e >= s.ne)
      throw_input("substitution selection: seed element ", e, " does not exist (allowed 0 to ",
                  s.ne - 1, ")");
    if (!s.element_active[sz(e)])
      throw_input("substitution selection: seed element ", e,
                  " is not an active finite element (allowed: active FE elements)");
    if (!s.selected[sz(e)]) frontier.push_back(e);
    s.selected[sz(e)] = 1;
  }
  if (frontier.empty()) return false;
  std::vector<Index> next;
  for (int layer = 0; layer < grow_layers && !frontier.empty(); ++layer) {
    next.clear();
    for (const Index e : frontier)
      for (int f = 0; f < s.fpe; ++f) {
        const Index n = s.adjacency.across(e, f);
        if (n < 0 || !s.element_active[sz(n)] || s.selected[sz(n)]) continue;
        s.selected[sz(n)] = 1;
        next.push_back(n);
      }
    frontier.swap(next);
  }
  return true;
}

} // namespace

std::vector<RegionPlan> select_regions(const VolumeMesh& mesh, const FaceAdjacency& adjacency,
                                       std::span<const Index> seeds,
                                       std::span<const std::uint8_t> element_active,
                                       std::span<const Index> element_region,
                                       const SelectionRule& rule) {
  const Index num_regions =
      check_selection_input(mesh, adjacency, element_active, element_region, rule);
  const Index ne = mesh.num_elements();
  Selection s{mesh,
              adjacency,
              element_active,
              element_region,
              ne,
              num_regions,
              nodes_per_element(mesh.type),
              faces_per_element(mesh.type),
              std::vector<std::uint8_t>(sz(ne), 0),
              std::vector<std::uint8_t>(sz(num_regions), 0),
              std::vector<std::uint8_t>(sz(mesh.num_nodes()), 0),
              {}};
  if (!seed_and_grow(s, seeds, rule.grow_layers)) return {};
  for (;;) {
    s.join_touching_regions();
    const BoundaryShell shell = extract_boundary_shell(mesh, adjacency, s.united);
    if (shell.manifold()) {
      if (!rule.new_part_manifold) break;
      std::vector<Index> fresh;
      for (Index e = 0; e < ne; ++e)
        if (s.selected[sz(e)]) fresh.push_back(e);
      const BoundaryShell part = extract_boundary_shell(mesh, adjacency, fresh);
      if (part.manifold() || !s.grow_new_part(part)) break;
      continue;
    }
    s.fill_stars(shell);
  }
  return s.plans();
}

} // namespace fdem
