#include "shared/dem/beam_kernel.hpp"

#include "shared/util/error.hpp"

#include <unsupported/Eigen/AutoDiff>

#include <cmath>
#include <numbers>

namespace fdem {

BeamSection make_beam_section(const BeamMaterial& material, double radius_i, double radius_j,
                              double length) {
  if (!(material.young > 0.0) || !std::isfinite(material.young))
    throw_input("beam Young's modulus E_mu = ", material.young, " Pa: allowed > 0");
  if (!(material.poisson > -1.0 && material.poisson < 0.5))
    throw_input("beam Poisson's ratio nu_mu = ", material.poisson, ": allowed in (-1, 0.5)");
  if (!(material.radius_ratio > 0.0) || !std::isfinite(material.radius_ratio))
    throw_input("beam radius ratio r_mu = ", material.radius_ratio, ": allowed > 0");
  if (!(radius_i > 0.0) || !(radius_j > 0.0) || !std::isfinite(radius_i + radius_j))
    throw_input("beam between spheres of radii ", radius_i, " and ", radius_j,
                " m: radii must be > 0");
  if (!(length > 0.0) || !std::isfinite(length))
    throw_input("beam length ", length, " m: the two centres must be distinct (length > 0)");
  BeamSection s;
  s.length = length;
  s.radius = material.radius_ratio * 0.5 * (radius_i + radius_j);
  s.area = std::numbers::pi * s.radius * s.radius;
  s.inertia = 0.25 * std::numbers::pi * std::pow(s.radius, 4);
  s.polar = 2.0 * s.inertia;
  s.young = material.young;
  s.shear = material.young / (2.0 * (1.0 + material.poisson));
  return s;
}

BeamStiffness beam_stiffness(const BeamSection& s) {
  BeamStiffness k;
  k.length = s.length;
  k.axial = s.young * s.area / s.length;
  k.bending = 2.0 * s.young * s.inertia / s.length;
  k.torsion = s.shear * s.polar / s.length;
  return k;
}

BeamEnds bond_beam(const Vec3& x_i, const Quat& q_i, const Vec3& x_j, const Quat& q_j) {
  const Vec3 d = x_j - x_i;
  const double l = d.norm();
  if (!(l > 0.0)) throw_input("cannot bond two spheres with coincident centres");
  const Vec3 axis = d / l;
  Eigen::Index least = 0;
  axis.cwiseAbs().minCoeff(&least);
  const Vec3 perp = axis.cross(Vec3::Unit(least)).normalized();
  BeamEnds e;
  e.axis_i = q_i.conjugate() * axis;
  e.perp_i = q_i.conjugate() * perp;
  e.axis_j = q_j.conjugate() * axis;
  e.perp_j = q_j.conjugate() * perp;
  return e;
}

BeamResponse beam_response(const BeamStiffness& k, const BeamEnds& ends, const Vec3& x_i,
                           const Quat& q_i, const Vec3& x_j, const Quat& q_j) {
  const Mat3 r_i = q_i.toRotationMatrix();
  const Mat3 r_j = q_j.toRotationMatrix();
  return beam_response_world<double>(k, Vec3(x_j - x_i), Vec3(r_i * ends.axis_i),
                                     Vec3(r_i * ends.perp_i), Vec3(r_j * ends.axis_j),
                                     Vec3(r_j * ends.perp_j));
}

namespace {

using Derivatives = Eigen::Matrix<double, 12, 1>;
using Dual = Eigen::AutoDiffScalar<Derivatives>;
using DualVec = Vec3T<Dual>;

// A world vector v with derivative seeds in dofs [first, first+3).
DualVec seeded(const Vec3& v, int first) {
  DualVec out;
  for (int c = 0; c < 3; ++c) out[c] = Dual(v[c], 12, first + c);
  return out;
}

DualVec constant(const Vec3& v) {
  DualVec out;
  for (int c = 0; c < 3; ++c) out[c] = Dual(v[c], Derivatives::Zero());
  return out;
}

// v rotated by the spatial increment θ (first order suffices for a derivative at θ = 0):
// v + θ × v, with θ seeded in dofs [first, first+3).
DualVec rotated(const Vec3& v, int first) {
  const DualVec theta = seeded(Vec3::Zero(), first);
  return constant(v) + theta.cross(constant(v));
}

} // namespace

Matrix12d beam_tangent(const BeamStiffness& k, const BeamEnds& ends, const Vec3& x_i,
                       const Quat& q_i, const Vec3& x_j, const Quat& q_j) {
  const Mat3 r_i = q_i.toRotationMatrix();
  const Mat3 r_j = q_j.toRotationMatrix();
  // d depends on u_i (dofs 0-2, with a minus sign) and u_j (dofs 6-8).
  const DualVec d = seeded(x_j, 6) - seeded(x_i, 0);
  const DualVec n_i = rotated(r_i * ends.axis_i, 3);
  const DualVec p_i = rotated(r_i * ends.perp_i, 3);
  const DualVec n_j = rotated(r_j * ends.axis_j, 9);
  const DualVec p_j = rotated(r_j * ends.perp_j, 9);
  const BeamResponseT<Dual> r = beam_response_world<Dual>(k, d, n_i, p_i, n_j, p_j);

  Matrix12d tangent;
  for (int c = 0; c < 3; ++c) {
    // Resisting forces are the negatives of what the beam exerts on the DEs.
    tangent.row(c) = -r.force_i[c].derivatives().transpose();
    tangent.row(3 + c) = -r.torque_i[c].derivatives().transpose();
    tangent.row(6 + c) = r.force_i[c].derivatives().transpose();
    tangent.row(9 + c) = -r.torque_j[c].derivatives().transpose();
  }
  return tangent;
}

Matrix12d beam_reference_tangent(const BeamStiffness& k, const Vec3& d) {
  // The textbook element (beam_kernel.hpp, "SIGNS OF EQ. 10") in world axes: with the
  // circular section the bending blocks are isotropic about X, so only X enters.
  const Vec3 x = d.normalized();
  const Mat3 xx = x * x.transpose();
  const Mat3 perp = Mat3::Identity() - xx;
  const Mat3 s = skew(x);
  const double l = k.length;
  const Mat3 uu = k.axial * xx + (6.0 * k.bending / (l * l)) * perp; // ES/l, 12EI/l³
  const Mat3 ut = (3.0 * k.bending / l) * s;                         // 6EI/l² [X]×
  const Mat3 tt_same = k.torsion * xx + 2.0 * k.bending * perp;      // G I_O/l, 4EI/l
  const Mat3 tt_other = -k.torsion * xx + k.bending * perp;          // 2EI/l
  Matrix12d t;
  t << uu, -ut, -uu, -ut,         //
      ut, tt_same, -ut, tt_other, //
      -uu, ut, uu, ut,            //
      ut, tt_other, -ut, tt_same;
  return t;
}

} // namespace fdem
