#pragma once
// Boundary conditions, loads and initial conditions of the FE part, declared on
// node selectors and resolved once against the mesh (fem_model.hpp).
//
// Essential conditions act on Cartesian components (dofs) of the selected nodes:
//   fixed         v = 0 on the chosen components
//   symmetry      a plane of symmetry normal to a coordinate axis: v_axis = 0
//                 (an oblique plane would need a rotated frame; not offered)
//   displacement  u_i(t) = f(t) on the chosen components. The half-step velocity
//                 is set to (f(t^{n+1}) − u^n)/Δt^n, so u^{n+1} = f(t^{n+1})
//                 exactly and nothing drifts.
//   velocity      v_i(t) = f(t), applied as v^{n+1/2} = f(t^{n+1/2}).
// A dof constrained by several conditions belongs to the first; that is allowed
// only when none of them imposes a non-zero motion (corner of two clamped faces).

#include "solver/common/time_function.hpp"
#include "solver/fem/node_selector.hpp"

#include <array>
#include <string>

namespace fdem {

struct BoundaryCondition {
  enum class Kind { fixed, symmetry, displacement, velocity };

  std::string name; // unique; keys the reaction-force history
  NodeSelector nodes;
  Kind kind = Kind::fixed;
  std::array<bool, 3> components{true, true, true};
  TimeFunction function = TimeFunction::constant(0.0); // displacement / velocity

  static BoundaryCondition fixed(std::string name, NodeSelector nodes,
                                 std::array<bool, 3> components = {true, true, true});
  // axis = 0, 1, 2 for a plane normal to x, y, z.
  static BoundaryCondition symmetry(std::string name, NodeSelector nodes, int axis);
  static BoundaryCondition displacement(std::string name, NodeSelector nodes,
                                        std::array<bool, 3> components, TimeFunction f);
  static BoundaryCondition velocity(std::string name, NodeSelector nodes,
                                    std::array<bool, 3> components, TimeFunction f);
};

// v(t0) = velocity on the selected nodes (later entries override earlier ones).
struct InitialVelocity {
  NodeSelector nodes;
  Vec3 velocity = Vec3::Zero();
};

// External force total_force · scale(t), shared equally by the selected nodes.
struct NodalLoad {
  std::string name;
  NodeSelector nodes;
  Vec3 total_force = Vec3::Zero();
  TimeFunction scale = TimeFunction::constant(1.0);
};

const char* to_string(BoundaryCondition::Kind k);

} // namespace fdem
