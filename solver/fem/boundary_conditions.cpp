#include "solver/fem/boundary_conditions.hpp"

#include "shared/util/error.hpp"

namespace fdem {

BoundaryCondition BoundaryCondition::fixed(std::string name, NodeSelector nodes,
                                           std::array<bool, 3> components) {
  return {std::move(name), std::move(nodes), Kind::fixed, components, TimeFunction::constant(0.0)};
}

BoundaryCondition BoundaryCondition::symmetry(std::string name, NodeSelector nodes, int axis) {
  if (axis < 0 || axis > 2)
    throw_input("boundary condition '", name, "': symmetry axis ", axis,
                " is not allowed; use 0, 1 or 2 (plane normal to x, y or z)");
  std::array<bool, 3> c{false, false, false};
  c[static_cast<std::size_t>(axis)] = true;
  return {std::move(name), std::move(nodes), Kind::symmetry, c, TimeFunction::constant(0.0)};
}

BoundaryCondition BoundaryCondition::displacement(std::string name, NodeSelector nodes,
                                                  std::array<bool, 3> components, TimeFunction f) {
  return {std::move(name), std::move(nodes), Kind::displacement, components, std::move(f)};
}

BoundaryCondition BoundaryCondition::velocity(std::string name, NodeSelector nodes,
                                              std::array<bool, 3> components, TimeFunction f) {
  return {std::move(name), std::move(nodes), Kind::velocity, components, std::move(f)};
}

const char* to_string(BoundaryCondition::Kind k) {
  switch (k) {
  case BoundaryCondition::Kind::fixed:
    return "fixed";
  case BoundaryCondition::Kind::symmetry:
    return "symmetry";
  case BoundaryCondition::Kind::displacement:
    return "displacement";
  case BoundaryCondition::Kind::velocity:
    return "velocity";
  }
  return "?";
}

} // namespace fdem
