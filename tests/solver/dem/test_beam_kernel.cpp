// The beam kernel of shared/dem against physics: objectivity under rigid motions of any
// size, the textbook 12-dof frame element in the small-displacement limit, its own exact
// tangent (finite differences), energy consistency and momentum balance.
#include "shared/dem/beam_assembly.hpp"
#include "shared/dem/beam_kernel.hpp"

#include "shared/util/error.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

using namespace fdem;

namespace {

const BeamMaterial kMaterial{7.0e10, 0.25, 0.6};

struct Config {
  Vec3 x_i, x_j;
  Quat q_i, q_j;
};

Vec3 random_unit(std::mt19937& rng) {
  std::normal_distribution<double> g;
  return Vec3(g(rng), g(rng), g(rng)).normalized();
}

Quat random_rotation(std::mt19937& rng, double max_angle) {
  std::uniform_real_distribution<double> a(0.0, max_angle);
  return quat_from_rotation_vector(a(rng) * random_unit(rng));
}

// (−F_i, −T_i, −F_j, −T_j): the beam's resisting forces in the dof order of the tangent.
Eigen::Matrix<double, 12, 1> resisting(const BeamResponse& r) {
  Eigen::Matrix<double, 12, 1> v;
  v << -r.force_i, -r.torque_i, r.force_i, -r.torque_j;
  return v;
}

// Perturb dof a (u_i, θ_i, u_j, θ_j) by h; rotations are spatial: q → exp(h e)·q.
Config perturbed(const Config& c, int a, double h) {
  Config p = c;
  const Vec3 e = Vec3::Unit(a % 3) * h;
  switch (a / 3) {
  case 0:
    p.x_i += e;
    break;
  case 1:
    p.q_i = quat_from_rotation_vector(e) * c.q_i;
    break;
  case 2:
    p.x_j += e;
    break;
  default:
    p.q_j = quat_from_rotation_vector(e) * c.q_j;
    break;
  }
  return p;
}

BeamResponse respond(const BeamStiffness& k, const BeamEnds& ends, const Config& c) {
  return beam_response(k, ends, c.x_i, c.q_i, c.x_j, c.q_j);
}

// Textbook 12×12 frame element in local axes (Przemieniecki), dofs (u, v, w, θx, θy, θz)
// at end 1 then end 2.
Matrix12d textbook_local(const BeamSection& s) {
  const double l = s.length, ea = s.young * s.area / l, gj = s.shear * s.polar / l;
  const double b12 = 12 * s.young * s.inertia / (l * l * l), b6 = 6 * s.young * s.inertia / (l * l);
  const double b4 = 4 * s.young * s.inertia / l, b2 = 2 * s.young * s.inertia / l;
  Matrix12d k = Matrix12d::Zero();
  auto set = [&](int r, int c, double v) { k(r, c) = k(c, r) = v; };
  set(0, 0, ea), set(0, 6, -ea), set(6, 6, ea);
  set(3, 3, gj), set(3, 9, -gj), set(9, 9, gj);
  // v–θz plane
  set(1, 1, b12), set(1, 5, b6), set(1, 7, -b12), set(1, 11, b6);
  set(5, 5, b4), set(5, 7, -b6), set(5, 11, b2);
  set(7, 7, b12), set(7, 11, -b6), set(11, 11, b4);
  // w–θy plane
  set(2, 2, b12), set(2, 4, -b6), set(2, 8, -b12), set(2, 10, -b6);
  set(4, 4, b4), set(4, 8, b6), set(4, 10, b2);
  set(8, 8, b12), set(8, 10, b6), set(10, 10, b4);
  return k;
}

struct Beam {
  BeamSection section;
  BeamStiffness k;
  BeamEnds ends;
  Config bonded;
};

// A beam bonded along a skew direction with the two DEs at arbitrary orientations.
Beam skew_beam(std::mt19937& rng) {
  Beam b;
  const double r_i = 1.1e-3, r_j = 0.9e-3;
  b.bonded.x_i = Vec3(0.3, -0.2, 0.5);
  b.bonded.x_j = b.bonded.x_i + (r_i + r_j) * random_unit(rng);
  b.bonded.q_i = random_rotation(rng, std::numbers::pi);
  b.bonded.q_j = random_rotation(rng, std::numbers::pi);
  b.section = make_beam_section(kMaterial, r_i, r_j, (b.bonded.x_j - b.bonded.x_i).norm());
  b.k = beam_stiffness(b.section);
  b.ends = bond_beam(b.bonded.x_i, b.bonded.q_i, b.bonded.x_j, b.bonded.q_j);
  return b;
}

// A generic loaded state: stretched ~1 %, end rotations ~0.05 rad, a transverse offset.
Config deformed(const Beam& b, std::mt19937& rng) {
  Config c = b.bonded;
  const double l = b.section.length;
  c.x_j += 0.01 * l * random_unit(rng) + 0.01 * (c.x_j - c.x_i);
  c.q_i = quat_from_rotation_vector(0.05 * random_unit(rng)) * c.q_i;
  c.q_j = quat_from_rotation_vector(0.04 * random_unit(rng)) * c.q_j;
  return c;
}

double force_scale(const Beam& b) {
  return b.k.axial * b.section.length;
}

// The kernel's derivative at the beam's bonding (relaxed) state.
Matrix12d tangent_at_bonding(const Beam& b) {
  return beam_tangent(b.k, b.ends, b.bonded.x_i, b.bonded.q_i, b.bonded.x_j, b.bonded.q_j);
}

// Units differ by rows (N/m, N, N m): each 3×3 block of `got` against its own scale in
// `expected`, to `rel`.
void expect_blockwise_near(const Matrix12d& got, const Matrix12d& expected, double rel) {
  const double scale = expected.cwiseAbs().maxCoeff();
  for (int rb = 0; rb < 4; ++rb)
    for (int cb = 0; cb < 4; ++cb) {
      const auto e = expected.block<3, 3>(3 * rb, 3 * cb);
      const double s = std::max(e.cwiseAbs().maxCoeff(), 1e-30 * scale);
      EXPECT_LT((got.block<3, 3>(3 * rb, 3 * cb) - e).cwiseAbs().maxCoeff(), rel * s)
          << rb << "," << cb;
    }
}

} // namespace

TEST(BeamKernel, SectionFollowsTheDocumentedFormulas) {
  const BeamSection s = make_beam_section(kMaterial, 2e-3, 1e-3, 2.9e-3);
  const double rb = 0.6 * 1.5e-3;
  EXPECT_DOUBLE_EQ(s.radius, rb);
  EXPECT_DOUBLE_EQ(s.area, std::numbers::pi * rb * rb);
  EXPECT_DOUBLE_EQ(s.inertia, std::numbers::pi * std::pow(rb, 4) / 4);
  EXPECT_DOUBLE_EQ(s.polar, 2 * s.inertia);
  EXPECT_DOUBLE_EQ(s.shear, 7.0e10 / 2.5);
  const BeamStiffness k = beam_stiffness(s);
  EXPECT_DOUBLE_EQ(k.axial, s.young * s.area / s.length);
  EXPECT_DOUBLE_EQ(k.bending, 2 * s.young * s.inertia / s.length);
  EXPECT_DOUBLE_EQ(k.torsion, s.shear * s.polar / s.length);
}

TEST(BeamKernel, BadSectionInputThrows) {
  EXPECT_THROW(make_beam_section({-1.0, 0.3, 0.5}, 1e-3, 1e-3, 2e-3), InputError);
  EXPECT_THROW(make_beam_section({1e9, 0.5, 0.5}, 1e-3, 1e-3, 2e-3), InputError);
  EXPECT_THROW(make_beam_section({1e9, 0.3, 0.0}, 1e-3, 1e-3, 2e-3), InputError);
  EXPECT_THROW(make_beam_section(kMaterial, 0.0, 1e-3, 2e-3), InputError);
  EXPECT_THROW(make_beam_section(kMaterial, 1e-3, 1e-3, 0.0), InputError);
  EXPECT_THROW(bond_beam(Vec3::Zero(), Quat::Identity(), Vec3::Zero(), Quat::Identity()),
               InputError);
}

// Objectivity: a rigid motion of the relaxed beam, by any angle, loads nothing; the
// response to a deformed state rotates with the body (covariance).
TEST(BeamKernel, RigidMotionsOfAnySizeGiveZeroForce) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    const Beam b = skew_beam(rng);
    for (double angle :
         {0.5 * std::numbers::pi, 170.0 / 180.0 * std::numbers::pi, std::numbers::pi}) {
      const Quat rot = quat_from_rotation_vector(angle * random_unit(rng));
      const Vec3 shift(0.7, -3.0, 12.0);
      Config c;
      c.x_i = rot * b.bonded.x_i + shift;
      c.x_j = rot * b.bonded.x_j + shift;
      c.q_i = rot * b.bonded.q_i;
      c.q_j = rot * b.bonded.q_j;
      const BeamResponse r = respond(b.k, b.ends, c);
      // Round-off relative to the force a 1e-12 strain would give.
      const double f = force_scale(b), m = f * b.section.length;
      EXPECT_LT(r.force_i.norm(), 1e-12 * f) << angle;
      EXPECT_LT(r.torque_i.norm(), 1e-12 * m) << angle;
      EXPECT_LT(r.torque_j.norm(), 1e-12 * m) << angle;
      EXPECT_LT(std::abs(r.energy), 1e-24 * f * b.section.length);
    }
  }
}

TEST(BeamKernel, ResponseRotatesWithTheBody) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    const Beam b = skew_beam(rng);
    const Config c = deformed(b, rng);
    const BeamResponse r0 = respond(b.k, b.ends, c);
    const Quat rot = quat_from_rotation_vector(170.0 / 180.0 * std::numbers::pi * random_unit(rng));
    const Vec3 shift(-4.0, 1.0, 2.5);
    const Config moved{rot * c.x_i + shift, rot * c.x_j + shift, rot * c.q_i, rot * c.q_j};
    const BeamResponse r1 = respond(b.k, b.ends, moved);
    const double f = force_scale(b), m = f * b.section.length;
    EXPECT_LT((r1.force_i - rot * r0.force_i).norm(), 1e-12 * f);
    EXPECT_LT((r1.torque_i - rot * r0.torque_i).norm(), 1e-12 * m);
    EXPECT_LT((r1.torque_j - rot * r0.torque_j).norm(), 1e-12 * m);
    EXPECT_NEAR(r1.energy, r0.energy, 1e-12 * f * b.section.length);
  }
}

// Linear and angular momentum balance of the pair at a large deformation.
TEST(BeamKernel, ForcesAndMomentsBalance) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 20; ++trial) {
    const Beam b = skew_beam(rng);
    Config c = deformed(b, rng);
    c.q_i = quat_from_rotation_vector(0.4 * random_unit(rng)) * c.q_i; // large bending/twist
    const BeamResponse r = respond(b.k, b.ends, c);
    const Vec3 moment =
        c.x_i.cross(r.force_i) + c.x_j.cross(Vec3(-r.force_i)) + r.torque_i + r.torque_j;
    const double scale = r.torque_i.norm() + r.force_i.norm() * (c.x_i.norm() + c.x_j.norm());
    EXPECT_LT(moment.norm(), 1e-14 * scale);
  }
}

// The small-displacement limit is the textbook frame element, term by term.
TEST(BeamKernel, ReferenceTangentIsTheTextbookFrameElement) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 10; ++trial) {
    const Beam b = skew_beam(rng);
    const Matrix12d k = tangent_at_bonding(b);
    // Local axes: X along the beam, Y, Z any right-handed completion (circular section).
    const Vec3 x = (b.bonded.x_j - b.bonded.x_i).normalized();
    const Vec3 y = x.unitOrthogonal(), z = x.cross(y);
    Mat3 lambda;
    lambda << x, y, z;
    Matrix12d t = Matrix12d::Zero();
    for (int blk = 0; blk < 4; ++blk) t.block<3, 3>(3 * blk, 3 * blk) = lambda;
    const Matrix12d expected = t * textbook_local(b.section) * t.transpose();
    expect_blockwise_near(k, expected, 1e-12);
    EXPECT_LT((k - k.transpose()).cwiseAbs().maxCoeff(), 1e-12 * expected.cwiseAbs().maxCoeff());
  }
}

// The closed-form frame element is the kernel's derivative at the relaxed state, and the
// assembly takes the closed form only there: at a loaded state it keeps the geometric terms.
TEST(BeamKernel, ClosedFormTangentIsTheKernelsAtTheRelaxedStateOnly) {
  std::mt19937 rng(9);
  for (int trial = 0; trial < 10; ++trial) {
    const Beam b = skew_beam(rng);
    const Matrix12d ad = tangent_at_bonding(b);
    const Matrix12d closed = beam_reference_tangent(b.k, b.bonded.x_j - b.bonded.x_i);
    expect_blockwise_near(closed, ad, 1e-12);
    // Assembled on two DEs: relaxed gives the closed form, loaded the kernel's derivative.
    const MatX2i pairs = (MatX2i(1, 2) << 0, 1).finished();
    for (const bool loaded : {false, true}) {
      const Config c = loaded ? deformed(b, rng) : b.bonded;
      MatX3d x(2, 3);
      x.row(0) = c.x_i.transpose();
      x.row(1) = c.x_j.transpose();
      const Eigen::MatrixXd k =
          Eigen::MatrixXd(assemble_beam_tangent(x, {c.q_i, c.q_j}, pairs, {b.k}, {b.ends}));
      const Matrix12d expected = beam_tangent(b.k, b.ends, c.x_i, c.q_i, c.x_j, c.q_j);
      EXPECT_LT((k - expected).cwiseAbs().maxCoeff(), 1e-12 * expected.cwiseAbs().maxCoeff());
      if (loaded) {
        const Matrix12d linear = beam_reference_tangent(b.k, c.x_j - c.x_i);
        EXPECT_GT((expected - linear).cwiseAbs().maxCoeff(), 1e-4 * expected.cwiseAbs().maxCoeff());
      }
    }
  }
}

// The same limit read as eq. 10's components with the textbook signs (see the kernel header
// for where they differ from the printed eq. 10).
TEST(BeamKernel, SmallRotationsGiveEq10ComponentsWithTextbookSigns) {
  const double r = 1e-3, l = 2e-3;
  const BeamSection s = make_beam_section(kMaterial, r, r, l);
  const BeamStiffness k = beam_stiffness(s);
  const Vec3 x_i(0, 0, 0), x_j(l, 0, 0); // local axes = world axes
  const BeamEnds ends = bond_beam(x_i, Quat::Identity(), x_j, Quat::Identity());
  const Vec3 th_i(1.0e-7, 2.0e-7, -3.0e-7), th_j(-4.0e-7, 5.0e-7, 6.0e-7);
  const double dl = 3e-10;
  const BeamResponse got =
      beam_response(k, ends, x_i, quat_from_rotation_vector(th_i), Vec3(x_j + Vec3(dl, 0, 0)),
                    quat_from_rotation_vector(th_j));
  const double ei = s.young * s.inertia, gio = s.shear * s.polar, es = s.young * s.area;
  const Vec3 f_i(es * dl / l, -6 * ei / (l * l) * (th_i.z() + th_j.z()),
                 +6 * ei / (l * l) * (th_i.y() + th_j.y()));
  const Vec3 t_i(gio / l * (th_j.x() - th_i.x()), -2 * ei / l * (2 * th_i.y() + th_j.y()),
                 -2 * ei / l * (2 * th_i.z() + th_j.z()));
  const Vec3 t_j(-gio / l * (th_j.x() - th_i.x()), -2 * ei / l * (th_i.y() + 2 * th_j.y()),
                 -2 * ei / l * (th_i.z() + 2 * th_j.z()));
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(got.force_i[c], f_i[c], 1e-6 * f_i.cwiseAbs().maxCoeff()) << c;
    EXPECT_NEAR(got.torque_i[c], t_i[c], 1e-6 * t_i.cwiseAbs().maxCoeff()) << c;
    EXPECT_NEAR(got.torque_j[c], t_j[c], 1e-6 * t_j.cwiseAbs().maxCoeff()) << c;
  }
}

// The analytic (automatic-differentiation) tangent is the derivative of the force kernel:
// central differences at a loaded, large-rotation state.
TEST(BeamKernel, TangentMatchesFiniteDifferencesOfTheKernel) {
  std::mt19937 rng(13);
  for (int trial = 0; trial < 10; ++trial) {
    const Beam b = skew_beam(rng);
    const Config c = deformed(b, rng);
    const Matrix12d k = beam_tangent(b.k, b.ends, c.x_i, c.q_i, c.x_j, c.q_j);
    const double l = b.section.length;
    Matrix12d fd;
    for (int a = 0; a < 12; ++a) {
      const double h = (a / 3) % 2 == 0 ? 1e-6 * l : 1e-6; // m or rad
      fd.col(a) = (resisting(respond(b.k, b.ends, perturbed(c, a, h))) -
                   resisting(respond(b.k, b.ends, perturbed(c, a, -h)))) /
                  (2 * h);
    }
    for (int rb = 0; rb < 4; ++rb) {
      for (int cb = 0; cb < 4; ++cb) {
        const auto g = k.block<3, 3>(3 * rb, 3 * cb);
        const auto e = fd.block<3, 3>(3 * rb, 3 * cb);
        // Each block against the scale of its row-and-column units.
        const double s = (rb % 2 == 0 ? 1.0 : l) * (cb % 2 == 0 ? 1.0 : l) * b.k.axial;
        EXPECT_LT((g - e).cwiseAbs().maxCoeff(), 1e-7 * s) << rb << "," << cb;
      }
    }
  }
}

// Forces are the exact gradient of the stored energy (the kernel is conservative).
TEST(BeamKernel, ForcesAreTheGradientOfTheEnergy) {
  std::mt19937 rng(17);
  for (int trial = 0; trial < 10; ++trial) {
    const Beam b = skew_beam(rng);
    const Config c = deformed(b, rng);
    const auto r = resisting(respond(b.k, b.ends, c));
    const double l = b.section.length;
    for (int a = 0; a < 12; ++a) {
      const double h = (a / 3) % 2 == 0 ? 1e-6 * l : 1e-6;
      const double de = (respond(b.k, b.ends, perturbed(c, a, h)).energy -
                         respond(b.k, b.ends, perturbed(c, a, -h)).energy) /
                        (2 * h);
      const double s = ((a / 3) % 2 == 0 ? 1.0 : l) * b.k.axial * l;
      EXPECT_NEAR(de, r[a], 1e-7 * s) << a;
    }
  }
}

// Pure modes: axial, torsion and the two bending end moments of the frame element.
TEST(BeamKernel, PureModesGiveTheirStiffness) {
  const double r = 1e-3, l = 2e-3;
  const BeamSection s = make_beam_section(kMaterial, r, r, l);
  const BeamStiffness k = beam_stiffness(s);
  const Vec3 x_i = Vec3::Zero(), x_j(0, 0, l);
  const BeamEnds ends = bond_beam(x_i, Quat::Identity(), x_j, Quat::Identity());
  const double phi = 1e-4;
  const BeamResponse tw = beam_response(k, ends, x_i, Quat::Identity(), x_j,
                                        quat_from_rotation_vector(Vec3(0, 0, phi)));
  // τ = sin φ, so the torque is −(G I_O/l) sin φ cos φ = −dE/dφ.
  EXPECT_NEAR(tw.torque_j.z(), -s.shear * s.polar / l * std::sin(phi) * std::cos(phi),
              1e-12 * tw.torque_j.norm());
  EXPECT_NEAR(tw.torque_i.z(), -tw.torque_j.z(), 1e-12 * tw.torque_j.norm());
  EXPECT_NEAR(tw.energy, 0.5 * s.shear * s.polar / l * std::pow(std::sin(phi), 2),
              1e-10 * tw.energy);
  // A rotation of end j alone about Y: moment 4EI/l at j, 2EI/l carried over to i.
  const BeamResponse bj = beam_response(k, ends, x_i, Quat::Identity(), x_j,
                                        quat_from_rotation_vector(Vec3(0, phi, 0)));
  const double ei = s.young * s.inertia;
  EXPECT_NEAR(bj.torque_j.y(), -4 * ei / l * phi, 1e-4 * 4 * ei / l * phi);
  EXPECT_NEAR(bj.torque_i.y(), -2 * ei / l * phi, 1e-4 * 2 * ei / l * phi);
  EXPECT_NEAR(bj.moment_j.norm(), 4 * ei / l * std::sin(phi), 1e-12 * bj.moment_j.norm());
}
