#pragma once
// Shape functions of the linear elements (sec. 2.2.1) and of their faces (sec. 4.2), in
// the manner of MFEM's CalcShape / CalcDShape: N_a at a reference point and ∂N_a/∂ξ_k.
// The FE kernels (element_kernels.cpp), the FE → DE transfer (eq. 26, field_transfer.cpp)
// and the coupling's face projection (eq. 24–25, face_projection.cpp) all evaluate these,
// the only definitions, so that no two of them can disagree on an interpolated value.
//
// NODE ORDERING: that of shared/mesh/volume_mesh.hpp (Gmsh/VTK).
//   H8  ξ = (ξ, η, ζ) ∈ [−1, 1]³, node a at h8_reference_nodes[a]: nodes 0–3 the face
//       ζ = −1 counter-clockwise seen from +ζ, nodes 4–7 above them.
//       N_a = ⅛ (1 + ξ_a ξ)(1 + η_a η)(1 + ζ_a ζ).
//   T4  ξ = (λ₁, λ₂, λ₃), the barycentric coordinates of nodes 1–3, node a at
//       t4_reference_nodes[a] (nodes 0, 1, 2 counter-clockwise seen from node 3);
//       N₀ = 1 − λ₁ − λ₂ − λ₃, N_a = λ_a.
//   Q4  ξ = (ξ, η) ∈ [−1, 1]², corners in the cyclic order of an h8_faces entry at
//       q4_reference_nodes; N_a = ¼ (1 + ξ_a ξ)(1 + η_a η). The trilinear H8 map restricted
//       to a face is this bilinear map of its corners.
//   T3  ξ = (λ₁, λ₂), corners in the order of a t4_faces entry at t3_reference_nodes;
//       N₀ = 1 − λ₁ − λ₂, N_a = λ_a. Likewise the restriction of the T4 map.
//
// LAYOUT: N[a] for node a; dN[a][k] = ∂N_a/∂ξ_k (node-major, like MFEM's dshape(a, k)).
//
// ROUNDING: each value is one fixed expression, evaluated left to right, e.g.
// N_a = ((0.125 · l₀) · l₁) · l₂ with l_k = 1 + ξ_a,k ξ_k. Callers whose results feed the
// simulation rely on this: do not refactor the arithmetic (not even into an equivalent
// algebraic form), or the simulation's results change in the last bits.
#include "shared/mesh/volume_mesh.hpp"

#include <algorithm>
#include <array>

namespace fdem {

// h8_reference_nodes (the corners (∓1, ∓1, ∓1)) is defined in shared/mesh/volume_mesh.hpp,
// which validates meshes with it.
inline constexpr std::array<std::array<double, 3>, 4> t4_reference_nodes{{
    {0, 0, 0},
    {1, 0, 0},
    {0, 1, 0},
    {0, 0, 1},
}};
inline constexpr std::array<std::array<double, 2>, 4> q4_reference_nodes{{
    {-1, -1},
    {1, -1},
    {1, 1},
    {-1, 1},
}};
inline constexpr std::array<std::array<double, 2>, 3> t3_reference_nodes{{
    {0, 0},
    {1, 0},
    {0, 1},
}};

inline void h8_shape(const std::array<double, 3>& xi, std::array<double, 8>& N) {
  for (int a = 0; a < 8; ++a) {
    const auto& r = h8_reference_nodes[a];
    const double l0 = 1.0 + r[0] * xi[0], l1 = 1.0 + r[1] * xi[1], l2 = 1.0 + r[2] * xi[2];
    N[a] = 0.125 * l0 * l1 * l2;
  }
}

inline void h8_shape_derivatives(const std::array<double, 3>& xi,
                                 std::array<std::array<double, 3>, 8>& dN) {
  for (int a = 0; a < 8; ++a) {
    const auto& r = h8_reference_nodes[a];
    const double l0 = 1.0 + r[0] * xi[0], l1 = 1.0 + r[1] * xi[1], l2 = 1.0 + r[2] * xi[2];
    dN[a][0] = 0.125 * r[0] * l1 * l2;
    dN[a][1] = 0.125 * l0 * r[1] * l2;
    dN[a][2] = 0.125 * l0 * l1 * r[2];
  }
}

inline void t4_shape(const std::array<double, 3>& xi, std::array<double, 4>& N) {
  N[0] = 1.0 - xi[0] - xi[1] - xi[2];
  N[1] = xi[0];
  N[2] = xi[1];
  N[3] = xi[2];
}

// Constant over the element.
inline void t4_shape_derivatives(std::array<std::array<double, 3>, 4>& dN) {
  dN[0] = {-1.0, -1.0, -1.0};
  dN[1] = {1.0, 0.0, 0.0};
  dN[2] = {0.0, 1.0, 0.0};
  dN[3] = {0.0, 0.0, 1.0};
}

inline void q4_shape(const std::array<double, 2>& xi, std::array<double, 4>& N) {
  for (int a = 0; a < 4; ++a) {
    const auto& r = q4_reference_nodes[a];
    N[a] = 0.25 * (1.0 + r[0] * xi[0]) * (1.0 + r[1] * xi[1]);
  }
}

inline void q4_shape_derivatives(const std::array<double, 2>& xi,
                                 std::array<std::array<double, 2>, 4>& dN) {
  for (int a = 0; a < 4; ++a) {
    const auto& r = q4_reference_nodes[a];
    dN[a][0] = 0.25 * r[0] * (1.0 + r[1] * xi[1]);
    dN[a][1] = 0.25 * (1.0 + r[0] * xi[0]) * r[1];
  }
}

inline void t3_shape(const std::array<double, 2>& xi, std::array<double, 3>& N) {
  N[0] = 1.0 - xi[0] - xi[1];
  N[1] = xi[0];
  N[2] = xi[1];
}

// Constant over the face.
inline void t3_shape_derivatives(std::array<std::array<double, 2>, 3>& dN) {
  dN[0] = {-1.0, -1.0};
  dN[1] = {1.0, 0.0};
  dN[2] = {0.0, 1.0};
}

// Either volume element of a mesh, padded to 8 nodes (T4: entries 4–7 are 0), for code that
// loops over nodes_per_element(type).
inline std::array<double, 8> shape_functions(ElementType type, const std::array<double, 3>& xi) {
  std::array<double, 8> n{};
  if (type == ElementType::H8) {
    h8_shape(xi, n);
  } else {
    std::array<double, 4> t;
    t4_shape(xi, t);
    std::copy(t.begin(), t.end(), n.begin());
  }
  return n;
}

inline std::array<std::array<double, 3>, 8> shape_derivatives(ElementType type,
                                                              const std::array<double, 3>& xi) {
  std::array<std::array<double, 3>, 8> d{};
  if (type == ElementType::H8) {
    h8_shape_derivatives(xi, d);
  } else {
    std::array<std::array<double, 3>, 4> t;
    t4_shape_derivatives(t);
    std::copy(t.begin(), t.end(), d.begin());
  }
  return d;
}

} // namespace fdem
