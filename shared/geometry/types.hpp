#pragma once
// Geometry types and their conventions, used by every part of the toolchain.
//
// - Frame: right-handed Cartesian, SI units (m). Points and vectors are both
//   Eigen::Vector3d; the name says which is meant.
// - Orientation: a unit quaternion q (Eigen::Quaterniond) is the *active*
//   rotation taking body-frame vectors to the world frame: v_world = q * v_body.
//   Files store it as (w, x, y, z).
// - Rotation vectors: theta = angle * axis (right-hand rule). For small angles
//   it is the infinitesimal rotation theta = ½ ∇×u (the FE → DE transfer,
//   solver/remesh/field_transfer.hpp).
// - Point sets and index tables are row-major (n, 3) Eigen matrices so that
//   they map one-to-one onto the row-major HDF5 datasets (shared/io/h5.hpp).

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <limits>

namespace fdem {

using Index = std::int64_t;

using Vec3 = Eigen::Vector3d;
using Point3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;

using MatX3d = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
using MatX3i = Eigen::Matrix<Index, Eigen::Dynamic, 3, Eigen::RowMajor>;
using MatX2i = Eigen::Matrix<Index, Eigen::Dynamic, 2, Eigen::RowMajor>;
using MatXi = Eigen::Matrix<Index, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Axis-aligned box [lo, hi]; empty when any lo > hi.
struct Box3 {
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 hi = Vec3::Constant(-std::numeric_limits<double>::infinity());

  void extend(const Point3& p) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  bool empty() const { return (lo.array() > hi.array()).any(); }
  Vec3 size() const { return empty() ? Vec3::Zero() : Vec3(hi - lo); }
  bool contains(const Point3& p) const {
    return (p.array() >= lo.array()).all() && (p.array() <= hi.array()).all();
  }
};

// Exponential map: quaternion of the rotation by |theta| about theta/|theta|.
// Exact for any angle; smooth through theta = 0.
Quat quat_from_rotation_vector(const Vec3& theta);

// Logarithmic map, the inverse of quat_from_rotation_vector, with angle in
// [0, π] (q and -q give the same rotation vector).
Vec3 rotation_vector_from_quat(const Quat& q);

// Axial vector w of a skew matrix W (W v = w × v) from any 3×3 matrix's skew
// part: w = ½ (A32 − A23, A13 − A31, A21 − A12). For A = ∇u (A_ij = ∂u_i/∂x_j)
// this is the infinitesimal rotation θ = ½ ∇×u.
Vec3 axial_vector(const Mat3& a);

Mat3 skew(const Vec3& w);

} // namespace fdem
