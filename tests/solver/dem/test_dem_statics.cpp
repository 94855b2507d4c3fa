// A chain of beams as a cantilever, against Euler–Bernoulli beam theory: statically through
// the assembled kernel tangent, and dynamically by damped explicit dynamics.
#include "lattices.hpp"

#include "shared/dem/beam_assembly.hpp"
#include "solver/dem/dem_model.hpp"

#include <Eigen/SparseCholesky>
#include <gtest/gtest.h>

#include <cmath>

using namespace fdem;

namespace {

constexpr double kRadius = 1e-3;
constexpr Index kBeams = 8;

struct Cantilever {
  double length; // L
  double ei, es, gio;
};

Cantilever properties(const DemModel& model) {
  const BeamSection& s = model.beams().section.front();
  return {static_cast<double>(kBeams) * s.length, s.young * s.inertia, s.young * s.area,
          s.shear * s.polar};
}

// Static solve with particle 0 clamped; returns the 6 dofs of the tip.
Eigen::Matrix<double, 6, 1> static_tip(const DemModel& model,
                                       const Eigen::Matrix<double, 6, 1>& tip_load) {
  const ParticleState& st = model.particles();
  const Eigen::SparseMatrix<double> k =
      assemble_beam_tangent(st.position, st.orientation, model.beams().pairs,
                            model.beams().stiffness, model.beams().ends);
  const Index n = 6 * model.num_particles();
  const Eigen::SparseMatrix<double> kff = k.bottomRightCorner(n - 6, n - 6);
  Eigen::VectorXd f = Eigen::VectorXd::Zero(n - 6);
  f.tail<6>() = tip_load;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(kff);
  EXPECT_EQ(solver.info(), Eigen::Success);
  const Eigen::VectorXd u = solver.solve(f);
  return u.tail<6>();
}

} // namespace

TEST(DemCantilever, StaticTipResponseIsEulerBernoulli) {
  const auto c = test::chain(kBeams, kRadius);
  const DemModel model(c.position, c.radius, c.pairs, test::default_parameters());
  const Cantilever b = properties(model);
  const double l = b.length;
  Eigen::Matrix<double, 6, 1> load = Eigen::Matrix<double, 6, 1>::Zero();

  load(1) = 2.0; // transverse force P along y
  auto u = static_tip(model, load);
  // Frame elements are exact for end-loaded Euler–Bernoulli beams: round-off only.
  EXPECT_NEAR(u(1), 2.0 * l * l * l / (3 * b.ei), 1e-9 * u(1));
  EXPECT_NEAR(u(5), 2.0 * l * l / (2 * b.ei), 1e-9 * u(5));

  load.setZero();
  load(2) = -1.5; // along −z; θ_y = −dw/dx, so the tip turns by +|P| L²/(2EI)
  u = static_tip(model, load);
  EXPECT_NEAR(u(2), -1.5 * l * l * l / (3 * b.ei), 1e-9 * std::abs(u(2)));
  EXPECT_NEAR(u(4), 1.5 * l * l / (2 * b.ei), 1e-9 * std::abs(u(4)));

  load.setZero();
  load(0) = 30.0; // axial
  u = static_tip(model, load);
  EXPECT_NEAR(u(0), 30.0 * l / b.es, 1e-9 * u(0));

  load.setZero();
  load(3) = 0.02; // torsion
  u = static_tip(model, load);
  EXPECT_NEAR(u(3), 0.02 * l / b.gio, 1e-9 * u(3));
}

// The same cantilever by explicit dynamics with local damping, which leaves the static
// equilibrium unchanged: the converged tip matches the beam theory.
TEST(DemCantilever, DampedDynamicsConvergesToEulerBernoulli) {
  const auto c = test::chain(kBeams, kRadius);
  DemParameters params = test::default_parameters();
  params.local_damping = 0.7;
  const double l0 = properties(DemModel(c.position, c.radius, c.pairs, params)).length;
  struct Case {
    Vec3 force, torque;
  };
  // Small loads keep the rotation ~1e-4 rad, so the co-rotational (geometrically exact)
  // answer differs from the linear theory by ~1e-8.
  for (const Case& load :
       {Case{Vec3(0, 0.05, 0), Vec3::Zero()}, Case{Vec3(2.0, 0, 0), Vec3::Zero()},
        Case{Vec3::Zero(), Vec3(4e-4, 0, 0)}}) {
    DemModel model(c.position, c.radius, c.pairs, params);
    model.add_boundary_condition(KinematicBC::fixed("clamp", {0}));
    const Cantilever b = properties(model);
    const double dt = 0.5 * model.critical_time_step();
    // Ramped, so the load does not start with a jump (which would leave the O(Δt²)
    // Δt² f²/(8m) kinetic-energy offset of the central-difference scheme in the balance).
    model.add_load(LoadBC{
        "tip", {kBeams}, load.force, load.torque, TimeFunction::ramp(0.0, 2000 * dt, 0.0, 1.0)});
    for (int k = 0; k < 12000; ++k) model.step(dt);
    const ParticleState& st = model.particles();
    const Vec3 u = (st.position.row(kBeams) - st.reference.row(kBeams)).transpose();
    const Vec3 theta = rotation_vector_from_quat(st.orientation[kBeams]);
    if (load.force.y() != 0.0) {
      EXPECT_NEAR(u.y(), load.force.y() * l0 * l0 * l0 / (3 * b.ei), 1e-3 * u.y());
      EXPECT_NEAR(theta.z(), load.force.y() * l0 * l0 / (2 * b.ei), 1e-3 * theta.z());
    } else if (load.force.x() != 0.0) {
      EXPECT_NEAR(u.x(), load.force.x() * l0 / b.es, 1e-3 * u.x());
    } else {
      EXPECT_NEAR(theta.x(), load.torque.x() * l0 / b.gio, 1e-3 * theta.x());
    }
    // The clamp reacts with the applied load (static equilibrium).
    EXPECT_NEAR((model.reaction(0) + load.force).norm(), 0.0, 1e-3 * (load.force.norm() + 1e-30));
    // Damped to rest; the stored energy is Clapeyron's ½ (F·u + T·θ) of the tip load, and
    // the work done went into it and into damping.
    EXPECT_LT(model.energies().kinetic(), 1e-6 * model.energies().elastic());
    EXPECT_NEAR(model.energies().elastic(), 0.5 * (load.force.dot(u) + load.torque.dot(theta)),
                1e-3 * model.energies().elastic());
    EXPECT_NEAR(model.energy_balance_residual(), 0.0, 1e-6 * model.energies().work_loads);
  }
}
