#pragma once
// A rigid impactor: a sphere, a cylinder or a half-space with a mass and a velocity,
// pressed on the body by penalty contact with every active FE node and every DE.
//
// GAP. g(x) is the distance of a point outside the impactor to its surface (negative
// inside), n(x) the impactor's outward normal there: a sphere |x − c| − R, a cylinder the
// distance to its axis less R (an end cap where the axis coordinate passes ±L/2; L = 0 is
// an infinite cylinder), a half-space (x − c)·a with a the normal pointing out of it. A
// DE touches when g(x_p) < r_p.
//
// FORCE. A point of mass m that penetrates by δ = −g (DE: r_p − g) gets f = m (κ/Δt₀)² δ n
// and the impactor −f, with Δt₀ the first step of the run. The stiffness is in proportion
// to the point's mass, so each contact oscillates at κ/Δt₀: with κ = 0.5 it adds at most
// κ² = 0.25 to the (ω Δt)² of a stable step (at most (2 × safety)² = 1 at the default
// safety) while Δt ≤ Δt₀, and the explicit scheme stays stable whatever the mass or size
// of the parts that touch. Δt₀ stays fixed: scaled to the current step, the stiffness
// jumped where an event shortened it, and with it the force at a given penetration. The
// penetration under a force F is F (Δt₀/κ)² / m.
//
// TIME. The impactor is integrated with the parts, velocity Verlet: v^{n+½} = v^n +
// (Δt/2) F^n/M, x^{n+1} = x^n + Δt v^{n+½}, the parts' forces at t^{n+1} from x^{n+1},
// v^{n+1} = v^{n+½} + (Δt/2) F^{n+1}/M. The force on the impactor is minus the very
// forces the parts receive, at the same times and with the same kicks, so the momentum
// of body and impactor together is conserved to round-off (docs/loads.md). With `imposed`
// motion the impactor keeps its velocity whatever the force (an infinite mass).

#include "shared/geometry/types.hpp"

#include <string>

namespace fdem {

struct Impactor {
  enum class Shape { sphere, cylinder, half_space };
  std::string name;
  Shape shape = Shape::sphere;
  Vec3 position = Vec3::Zero(); // centre (sphere, cylinder) or a point of the plane (m)
  Vec3 axis = Vec3::UnitZ();    // cylinder axis, or the half-space's outward normal (unit)
  double radius = 0.0;          // sphere, cylinder (m)
  double length = 0.0;          // cylinder; 0: infinite (m)
  double mass = 0.0;            // kg (free motion)
  bool imposed = false;         // keeps `velocity` whatever the force
  double kappa = 0.5;           // contact frequency × Δt
  Vec3 velocity = Vec3::Zero(); // m/s
  Vec3 force = Vec3::Zero();    // the body's force on the impactor, at the current time (N)
  // What each part's last force evaluation pushed back on it (minus the forces it applied),
  // so the step reads them instead of testing every node and DE again.
  Vec3 from_fe = Vec3::Zero(), from_de = Vec3::Zero();
  double dt = 0.0;        // Δt₀, the step the penalty is scaled to (the first one)
  double last_step = 0.0; // the step being taken (set by predict)

  // Signed distance of x to the surface and the outward normal there.
  double gap(const Vec3& x, Vec3& normal) const;
  // The force on a point of mass m, radius r (0 for an FE node) at x: zero unless it
  // penetrates. Needs dt > 0.
  Vec3 contact_force(const Vec3& x, double r, double m) const;

  void predict(double step); // v^{n+½}, x^{n+1}; remembers the step
  void correct();            // v^{n+1} from `force` at t^{n+1}
};

} // namespace fdem
