#include "solver/fem/node_selector.hpp"

#include "shared/util/error.hpp"

#include <algorithm>

namespace fdem {

NodeSelector NodeSelector::all_nodes() {
  return {};
}

NodeSelector NodeSelector::named(std::string group) {
  NodeSelector s;
  s.kind = Kind::group;
  s.group = std::move(group);
  return s;
}

NodeSelector NodeSelector::in_box(const Box3& box, double tolerance) {
  NodeSelector s;
  s.kind = Kind::box;
  s.box = box;
  s.tolerance = tolerance;
  return s;
}

NodeSelector NodeSelector::on_plane(const Point3& point, const Vec3& normal, double tolerance) {
  NodeSelector s;
  s.kind = Kind::plane;
  s.point = point;
  s.normal = normal;
  s.tolerance = tolerance;
  return s;
}

std::string NodeSelector::describe() const {
  const auto v = [](const Vec3& p) { return cat("(", p.x(), ", ", p.y(), ", ", p.z(), ")"); };
  switch (kind) {
  case Kind::all:
    return "all nodes";
  case Kind::group:
    return cat("node group '", group, "'");
  case Kind::box:
    return cat("box ", v(box.lo), "-", v(box.hi));
  case Kind::plane:
    return cat("plane through ", v(point), " with normal ", v(normal));
  }
  return "?";
}

std::vector<Index> select_nodes(const VolumeMesh& mesh, const NodeSelector& s,
                                const std::string& context) {
  std::vector<Index> out;
  const Index n = mesh.num_nodes();
  double tol = s.tolerance;
  if (tol <= 0.0) {
    Box3 bb;
    for (Index i = 0; i < n; ++i) bb.extend(mesh.nodes.row(i).transpose());
    tol = 1e-9 * bb.size().norm();
  }
  switch (s.kind) {
  case NodeSelector::Kind::all:
    out.resize(static_cast<std::size_t>(n));
    for (Index i = 0; i < n; ++i) out[static_cast<std::size_t>(i)] = i;
    break;
  case NodeSelector::Kind::group: {
    const auto it = mesh.node_groups.find(s.group);
    if (it == mesh.node_groups.end()) {
      std::string have;
      for (const auto& [name, nodes] : mesh.node_groups) have += (have.empty() ? "" : ", ") + name;
      throw_input(context, ": the mesh has no node group '", s.group,
                  "'; it has: ", have.empty() ? "(none)" : have);
    }
    out = it->second;
    for (const Index i : out)
      if (i < 0 || i >= n)
        throw_input(context, ": node group '", s.group, "' names node ", i, ", the mesh has ", n,
                    " nodes");
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    break;
  }
  case NodeSelector::Kind::box:
    for (Index i = 0; i < n; ++i) {
      const Vec3 p = mesh.nodes.row(i).transpose();
      if ((p.array() >= s.box.lo.array() - tol).all() &&
          (p.array() <= s.box.hi.array() + tol).all())
        out.push_back(i);
    }
    break;
  case NodeSelector::Kind::plane: {
    const double len = s.normal.norm();
    if (!(len > 0.0)) throw_input(context, ": the plane selector has a zero normal");
    const Vec3 nrm = s.normal / len;
    for (Index i = 0; i < n; ++i) {
      const Vec3 p = mesh.nodes.row(i).transpose();
      if (std::abs(nrm.dot(p - s.point)) <= tol) out.push_back(i);
    }
    break;
  }
  }
  if (out.empty()) throw_input(context, ": ", s.describe(), " selects no node of the mesh");
  return out;
}

} // namespace fdem
