#pragma once
// The FE part of a run: the immutable model (mesh, material, reference element
// geometry, resolved boundary conditions) and the evolving state in
// structure-of-arrays form. The integrator is in central_difference.hpp,
// element removal in deactivation.hpp, Gauss-point output in gauss_fields.hpp.

#include "shared/geometry/types.hpp"
#include "shared/mesh/volume_mesh.hpp"
#include "solver/fem/boundary_conditions.hpp"
#include "solver/fem/element_kernels.hpp"
#include "solver/fem/material.hpp"
#include "solver/fem/surface_load.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace fdem {

// One constrained Cartesian component of one node; `condition` indexes
// FemModel::conditions.
struct ConstrainedDof {
  Index node = 0;
  int component = 0;
  int condition = 0;
};

struct ResolvedLoad {
  std::string name;
  std::vector<Index> nodes;
  Vec3 force_per_node = Vec3::Zero(); // times scale(t)
  TimeFunction scale = TimeFunction::constant(1.0);
};

struct FemState;

struct FemModel {
  VolumeMesh mesh;
  ElasticMaterial material;
  int nodes_per_element = 8;

  // Reference geometry per element; only the vector of the mesh's type is filled.
  std::vector<H8Geometry> h8;
  std::vector<T4Geometry> t4;
  std::vector<double> element_volume;    // (e)
  std::vector<double> element_length;    // (e) characteristic length L_e
  std::vector<double> element_node_mass; // (e · npe) lumped mass share of node a of e

  // Node → element incidence, CSR, elements ascending: slots
  // node_slots[node_offsets[i] .. node_offsets[i+1]) hold e · npe + a. The
  // gather sums element forces in this fixed order (thread-count independent).
  std::vector<Index> node_offsets; // (n + 1)
  std::vector<Index> node_slots;

  std::vector<BoundaryCondition> conditions;
  std::vector<ConstrainedDof> constrained;   // sorted by (node, component), each dof once
  std::vector<std::uint8_t> dof_constrained; // (3n) 1 where constrained
  std::vector<ResolvedLoad> loads;
  std::vector<SurfaceLoad> surface_loads; // on the faces of active elements
  Vec3 body_acceleration = Vec3::Zero();  // body force per unit mass (m/s²)
  // Forces that depend on the state (contact with a rigid impactor), added to f_ext at
  // state.time by compute_external_force; empty: none.
  std::function<void(const FemState&, MatX3d& f_ext)> state_force;
  std::vector<InitialVelocity> initial_velocities;

  Index num_nodes() const { return mesh.num_nodes(); }
  Index num_elements() const { return mesh.num_elements(); }
};

// Checks everything (material ranges, element connectivity, inverted or
// degenerate elements, group names, conflicting constraints, duplicate names)
// and throws InputError with the offending name or element id.
FemModel make_fem_model(VolumeMesh mesh, const ElasticMaterial& material,
                        std::vector<BoundaryCondition> conditions = {},
                        std::vector<InitialVelocity> initial_velocities = {},
                        std::vector<NodalLoad> loads = {});

// Energies at time `time` (one step behind the state, see central_difference.hpp).
struct FemEnergy {
  double time = 0.0;
  double kinetic = 0.0;       // ½ Σ m v^{n−½}·v^{n+½}, the CD-consistent kinetic energy
  double strain = 0.0;        // ½ uᵀ K u = ½ Σ u·f_int
  double external_work = 0.0; // work of f_ext and of the reactions since t0
  double initial = 0.0;       // kinetic + strain at t0
  double removed = 0.0;       // kinetic + strain carried away by deactivated elements

  // initial + external_work − removed − kinetic − strain (exactly 0 for constant
  // dt up to round-off, see central_difference.hpp)
  double balance_residual() const { return initial + external_work - removed - kinetic - strain; }
};

struct FemState {
  double time = 0.0;
  Index step = 0;
  double dt_previous = 0.0; // Δt^{n−1}

  // (n, 3) each; node-major rows, one array per field.
  MatX3d u;      // u^n
  MatX3d v;      // v^n (eq. 7)
  MatX3d v_half; // v^{n−½}, the velocity that brought u^{n−1} to u^n
  MatX3d a;      // a^n (eq. 6); 0 on constrained dofs
  MatX3d f_int;  // f_int^n
  MatX3d f_ext;  // f_ext^n (loads; the coupling may add to it)

  Eigen::VectorXd mass;                     // lumped nodal mass of the active elements
  std::vector<std::uint8_t> element_active; // (e)
  std::vector<std::uint8_t> node_active;    // (n) 0 once no active element touches it

  FemEnergy energy;           // at energy.time
  std::vector<Vec3> reaction; // per model.conditions, at energy.time
  double work_pending = 0.0;  // ½ Δt^n v^{n+½}·F^n, credited at the next step

  std::vector<double> element_force; // scratch (e · npe · 3)

  // Critical-step bound (frequency_bound.hpp): ω_e per element [rad/s] and the
  // mass split (e · npe) it was computed with; kept current by deactivation.
  std::vector<double> element_frequency;
  std::vector<double> frequency_mass_split;
};

// A state at rest at t0: initial velocities applied, imposed displacements at
// their t0 values, forces and accelerations computed.
FemState make_state(const FemModel& model, double t0 = 0.0);

// Re-establishes a consistent state at state.time after u or v were edited by
// hand (tests, restarts): enforces the constrained velocities, recomputes
// f_int, f_ext and a, and restarts the energy bookkeeping (step = 0, so the
// next step sets energy.initial from this state). Deactivated elements stay so.
void initialize_state(const FemModel& model, FemState& state);

// Critical step of the lumped-mass central-difference scheme:
//   dt_crit = 2 / max over active elements of ω_e
// with ω_e the highest frequency of element e alone, carrying a share of its
// nodes' masses (element_kernels.hpp, frequency_bound.hpp). A guaranteed bound
// (element eigenvalue inequality), kept valid through deactivations and by any
// constraints. Measured against the true 2/ω_max of whole meshes (power
// iteration, test_critical_step.cpp): equal for uniform bricks at ν = 0, and
// 0.6–0.9 of it otherwise (uniform H8 ν = 0.3: 0.77; distorted T4: 0.6–0.7).
// Apply a safety factor ≤ 1 as usual.
double critical_time_step(const FemModel& model, const FemState& state);

// The classic estimate min_e L_e / c_d, c_d = √((λ+2μ)/ρ), L_e as in
// element_kernels.hpp. NOT a bound for fully integrated H8 or for T4: on
// uniform meshes the true limit is below it by ~4 % (H8, ν = 0.3), ~18 %
// (H8, ν = 0.49) and ~6–10 % (T4); it is reported for comparison only.
double wave_speed_time_step(const FemModel& model);

Vec3 momentum(const FemState& state);           // Σ m v^n
Vec3 momentum_half_step(const FemState& state); // Σ m v^{n−½}, exactly conserved by CD
double total_mass(const FemState& state);

} // namespace fdem
