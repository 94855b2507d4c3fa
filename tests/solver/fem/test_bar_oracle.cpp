// 1D bar oracle: ν = 0, lateral faces free, clamped at x = 0,
// u(L, t) = U₀ sin ωt. The exact solution by the method of images,
//   u(x,t) = Σ_{m≥0} [f(t − ((2m+1)L − x)/c) − f(t − ((2m+1)L + x)/c)],
//   f(s) = U₀ sin(ωs) H(s), c = √(E/ρ),
// compared at x = L/2 over 6 L/c. With ν = 0 and one H8 across, the 3D mesh is
// exactly the lumped-mass 1D bar, so the reference errors of lumped-mass CD at
// Courant 0.9, ωL/c = 2.7π (4.0 %, 1.4 %, 0.56 % with 50, 200, 800 elements;
// the error is max |u − u_exact| / max |u_exact|) must be reproduced, and at
// Courant 1 the scheme is exact. 800 elements run in bench/fem.

#include "solver/fem/central_difference.hpp"
#include "tests/solver/fem/fem_test_meshes.hpp"
#include "tests/solver/fem/fem_test_support.hpp"

#include <gtest/gtest.h>

#include <numbers>

namespace fdem {
namespace {

constexpr double bar_length = 1.0;
constexpr double young = 200e9, density = 7800.0, amplitude = 1e-4;

double images(double x, double t, double c, double omega) {
  const auto f = [&](double s) { return s > 0.0 ? amplitude * std::sin(omega * s) : 0.0; };
  double u = 0.0;
  for (int m = 0; t - ((2 * m + 1) * bar_length - x) / c > 0.0; ++m)
    u += f(t - ((2 * m + 1) * bar_length - x) / c) - f(t - ((2 * m + 1) * bar_length + x) / c);
  return u;
}

struct BarResult {
  double error = 0.0;           // max |u − u_exact| / max |u_exact| at x = L/2
  double energy_residual = 0.0; // max over steps of the relative energy-balance residual
  double max_lateral = 0.0;     // max |u_y|, |u_z| (0 for an exact 1D response)
};

BarResult run_bar(int elements, double courant) {
  const double h = bar_length / elements;
  VolumeMesh mesh =
      make_box(Vec3::Zero(), Vec3(bar_length, h, h), {elements, 1, 1}, ElementType::H8);
  const double c = std::sqrt(young / density);
  const double omega = 2.7 * std::numbers::pi * c / bar_length;
  const FemModel model =
      make_fem_model(mesh, elastic_material(young, 0.0, density),
                     {BoundaryCondition::fixed("clamp", NodeSelector::named("xmin")),
                      BoundaryCondition::displacement(
                          "shaker", NodeSelector::named("xmax"), {true, false, false},
                          TimeFunction::sinusoid(amplitude, 2.0 * std::numbers::pi / omega))});
  FemState s = make_state(model);
  const double dt = courant * h / c;
  const int steps = static_cast<int>(std::ceil(6.0 * bar_length / c / dt - 1e-9));
  // The station x = L/2 (node (N/2, 0, 0) of the generator's numbering).
  const Index mid = elements / 2;
  EXPECT_NEAR(mesh.nodes(mid, 0), 0.5 * bar_length, 1e-12);
  double err = 0.0, ref = 0.0;
  BarResult r;
  for (int n = 0; n < steps; ++n) {
    step(model, s, dt);
    const double ue = images(0.5 * bar_length, s.time, c, omega);
    err = std::max(err, std::abs(s.u(mid, 0) - ue));
    ref = std::max(ref, std::abs(ue));
    if (n > 0) r.energy_residual = std::max(r.energy_residual, test::relative_residual(s.energy));
  }
  r.error = err / ref;
  r.max_lateral = s.u.rightCols(2).cwiseAbs().maxCoeff();
  return r;
}

TEST(BarOracle, ErrorFallsWithRefinementAsTheReference) {
  const BarResult coarse = run_bar(50, 0.9);
  const BarResult fine = run_bar(200, 0.9);
  // Reference values, given to two digits: 4.0 % and 1.4 %.
  EXPECT_NEAR(coarse.error, 0.040, 0.0005);
  EXPECT_NEAR(fine.error, 0.014, 0.0005);
  EXPECT_GT(coarse.error / fine.error, 2.5);
  EXPECT_LT(coarse.max_lateral, 1e-12 * amplitude); // ν = 0: the 3D mesh stays a 1D bar
  EXPECT_LT(coarse.energy_residual, 1e-9);
  EXPECT_LT(fine.energy_residual, 1e-9);
}

TEST(BarOracle, CourantOneOnAUniformMeshIsExact) {
  const BarResult r = run_bar(50, 1.0);
  EXPECT_LT(r.error, 1e-9);
}

} // namespace
} // namespace fdem
