// Shape functions of H8, T4 and their faces Q4, T3: partition of unity, the Kronecker
// property at the nodes, linear completeness, derivatives against central differences,
// and the restriction of a volume element to a face being the face's own shape functions
// (field_transfer.cpp maps a face's closest point back into the element that way).

#include "solver/fem/shape_functions.hpp"

#include <gtest/gtest.h>

#include <random>

namespace fdem {
namespace {

constexpr int kSamples = 200;

std::array<double, 3> random_h8_point(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  return {u(rng), u(rng), u(rng)};
}

std::array<double, 3> random_t4_point(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (;;) {
    const std::array<double, 3> l{u(rng), u(rng), u(rng)};
    if (l[0] + l[1] + l[2] <= 1.0) return l;
  }
}

// N(ξ) and dN(ξ) of one element kind, so that each check is written once.
struct H8 {
  static constexpr int nodes = 8, dim = 3;
  using Point = std::array<double, 3>;
  static std::array<double, 8> shape(const Point& xi) {
    std::array<double, 8> n;
    h8_shape(xi, n);
    return n;
  }
  static std::array<std::array<double, 3>, 8> derivatives(const Point& xi) {
    std::array<std::array<double, 3>, 8> d;
    h8_shape_derivatives(xi, d);
    return d;
  }
  static Point node(int a) { return h8_reference_nodes[a]; }
  static Point random(std::mt19937& rng) { return random_h8_point(rng); }
};

struct T4 {
  static constexpr int nodes = 4, dim = 3;
  using Point = std::array<double, 3>;
  static std::array<double, 4> shape(const Point& xi) {
    std::array<double, 4> n;
    t4_shape(xi, n);
    return n;
  }
  static std::array<std::array<double, 3>, 4> derivatives(const Point&) {
    std::array<std::array<double, 3>, 4> d;
    t4_shape_derivatives(d);
    return d;
  }
  static Point node(int a) { return t4_reference_nodes[a]; }
  static Point random(std::mt19937& rng) { return random_t4_point(rng); }
};

struct Q4 {
  static constexpr int nodes = 4, dim = 2;
  using Point = std::array<double, 2>;
  static std::array<double, 4> shape(const Point& xi) {
    std::array<double, 4> n;
    q4_shape(xi, n);
    return n;
  }
  static std::array<std::array<double, 2>, 4> derivatives(const Point& xi) {
    std::array<std::array<double, 2>, 4> d;
    q4_shape_derivatives(xi, d);
    return d;
  }
  static Point node(int a) { return q4_reference_nodes[a]; }
  static Point random(std::mt19937& rng) {
    const auto p = random_h8_point(rng);
    return {p[0], p[1]};
  }
};

struct T3 {
  static constexpr int nodes = 3, dim = 2;
  using Point = std::array<double, 2>;
  static std::array<double, 3> shape(const Point& xi) {
    std::array<double, 3> n;
    t3_shape(xi, n);
    return n;
  }
  static std::array<std::array<double, 2>, 3> derivatives(const Point&) {
    std::array<std::array<double, 2>, 3> d;
    t3_shape_derivatives(d);
    return d;
  }
  static Point node(int a) { return t3_reference_nodes[a]; }
  static Point random(std::mt19937& rng) {
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (;;) {
      const Point l{u(rng), u(rng)};
      if (l[0] + l[1] <= 1.0) return l;
    }
  }
};

template <class E>
class ShapeFunctions : public ::testing::Test {};
using Elements = ::testing::Types<H8, T4, Q4, T3>;
TYPED_TEST_SUITE(ShapeFunctions, Elements);

TYPED_TEST(ShapeFunctions, PartitionOfUnity) {
  using E = TypeParam;
  std::mt19937 rng(1);
  for (int s = 0; s < kSamples; ++s) {
    const auto xi = E::random(rng);
    const auto n = E::shape(xi);
    const auto d = E::derivatives(xi);
    double sum = 0.0;
    for (int a = 0; a < E::nodes; ++a) sum += n[a];
    EXPECT_NEAR(sum, 1.0, 1e-14);
    for (int k = 0; k < E::dim; ++k) {
      double dsum = 0.0;
      for (int a = 0; a < E::nodes; ++a) dsum += d[a][k];
      EXPECT_NEAR(dsum, 0.0, 1e-14) << "k " << k;
    }
  }
}

TYPED_TEST(ShapeFunctions, KroneckerAtTheNodes) {
  using E = TypeParam;
  for (int b = 0; b < E::nodes; ++b) {
    const auto n = E::shape(E::node(b));
    for (int a = 0; a < E::nodes; ++a) EXPECT_EQ(n[a], a == b ? 1.0 : 0.0) << a << " at " << b;
  }
}

// Σ N_a ξ_a = ξ: the nodes sit where the reference coordinates say, in the documented order.
TYPED_TEST(ShapeFunctions, ReproduceTheReferenceCoordinates) {
  using E = TypeParam;
  std::mt19937 rng(2);
  for (int s = 0; s < kSamples; ++s) {
    const auto xi = E::random(rng);
    const auto n = E::shape(xi);
    for (int k = 0; k < E::dim; ++k) {
      double x = 0.0;
      for (int a = 0; a < E::nodes; ++a) x += n[a] * E::node(a)[k];
      EXPECT_NEAR(x, xi[k], 1e-14) << "k " << k;
    }
  }
}

TYPED_TEST(ShapeFunctions, DerivativesMatchCentralDifferences) {
  using E = TypeParam;
  // Each shape function is at most linear in each coordinate, so the central difference
  // is exact but for rounding, ~1e-16 / h.
  const double h = 1e-6;
  std::mt19937 rng(3);
  for (int s = 0; s < kSamples; ++s) {
    const auto xi = E::random(rng);
    const auto d = E::derivatives(xi);
    for (int k = 0; k < E::dim; ++k) {
      auto plus = xi, minus = xi;
      plus[k] += h;
      minus[k] -= h;
      const auto np = E::shape(plus), nm = E::shape(minus);
      for (int a = 0; a < E::nodes; ++a)
        EXPECT_NEAR(d[a][k], (np[a] - nm[a]) / (2 * h), 1e-9) << "a " << a << " k " << k;
    }
  }
}

// On each face of `faces` the volume's functions of the face's corners are the face
// element's functions, in its cyclic order, and the others vanish.
template <class Volume, class Face, class Faces>
void expect_restriction_is_the_face_element(const Faces& faces, unsigned seed) {
  std::mt19937 rng(seed);
  for (const auto& face : faces)
    for (int s = 0; s < 20; ++s) {
      const auto f = Face::shape(Face::random(rng));
      typename Volume::Point xi{};
      for (int c = 0; c < Face::nodes; ++c)
        for (int k = 0; k < 3; ++k) xi[k] += f[c] * Volume::node(face[c])[k];
      const auto n = Volume::shape(xi);
      std::array<double, Volume::nodes> expected{};
      for (int c = 0; c < Face::nodes; ++c) expected[face[c]] = f[c];
      for (int a = 0; a < Volume::nodes; ++a) EXPECT_NEAR(n[a], expected[a], 1e-14) << "node " << a;
    }
}

TEST(ShapeFunctions, H8RestrictedToAFaceIsQ4) {
  expect_restriction_is_the_face_element<H8, Q4>(h8_faces, 4);
}

TEST(ShapeFunctions, T4RestrictedToAFaceIsT3) {
  expect_restriction_is_the_face_element<T4, T3>(t4_faces, 5);
}

TEST(ShapeFunctions, ByElementTypePadsT4WithZeros) {
  const std::array<double, 3> xi{0.2, 0.3, 0.1};
  const auto n = shape_functions(ElementType::T4, xi);
  const auto d = shape_derivatives(ElementType::T4, xi);
  const auto n4 = T4::shape(xi);
  const auto d4 = T4::derivatives(xi);
  for (int a = 0; a < 8; ++a) {
    EXPECT_EQ(n[a], a < 4 ? n4[a] : 0.0) << a;
    for (int k = 0; k < 3; ++k) EXPECT_EQ(d[a][k], a < 4 ? d4[a][k] : 0.0) << a << " " << k;
  }
  const auto h = shape_functions(ElementType::H8, xi);
  const auto h8 = H8::shape(xi);
  for (int a = 0; a < 8; ++a) EXPECT_EQ(h[a], h8[a]) << a;
}

} // namespace
} // namespace fdem
