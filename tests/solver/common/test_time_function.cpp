#include "solver/common/time_function.hpp"

#include "shared/util/error.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

using fdem::TimeFunction;

namespace {
// Central difference of value(): derivative() must be its exact slope.
double numeric_slope(const TimeFunction& f, double t, double h = 1e-7) {
  return (f.value(t + h) - f.value(t - h)) / (2 * h);
}
} // namespace

TEST(TimeFunction, RampHoldsOutsideItsInterval) {
  const auto f = TimeFunction::ramp(1.0, 3.0, 2.0, 6.0);
  EXPECT_EQ(f.value(0.0), 2.0);
  EXPECT_EQ(f.value(2.0), 4.0);
  EXPECT_EQ(f.value(5.0), 6.0);
  EXPECT_EQ(f.derivative(2.0), 2.0);
  EXPECT_EQ(f.derivative(4.0), 0.0);
}

TEST(TimeFunction, SinusoidDerivativeIsConsistent) {
  const auto f = TimeFunction::sinusoid(1e-5, 2e-5, 0.3, 1e-6);
  for (double t : {0.0, 3e-6, 1.1e-5, 4e-5}) {
    EXPECT_NEAR(f.derivative(t), numeric_slope(f, t, 1e-10),
                1e-6 * std::abs(2 * std::numbers::pi / 2e-5 * 1e-5));
  }
  EXPECT_NEAR(f.value(0.5e-5 - 0.3 * 2e-5 / (2 * std::numbers::pi)), 1e-6 + 1e-5, 1e-18);
}

TEST(TimeFunction, TableInterpolatesLinearly) {
  const auto f = TimeFunction::table({0.0, 1.0, 3.0}, {0.0, 2.0, -2.0});
  EXPECT_EQ(f.value(0.5), 1.0);
  EXPECT_EQ(f.value(2.0), 0.0);
  EXPECT_EQ(f.value(10.0), -2.0);
  EXPECT_EQ(f.derivative(2.0), -2.0);
}

TEST(TimeFunction, BadDefinitionsAreInputErrors) {
  EXPECT_THROW(TimeFunction::ramp(1.0, 1.0, 0.0, 1.0), fdem::InputError);
  EXPECT_THROW(TimeFunction::sinusoid(1.0, 0.0), fdem::InputError);
  EXPECT_THROW(TimeFunction::table({0.0, 0.0}, {1.0, 2.0}), fdem::InputError);
  EXPECT_THROW(TimeFunction::table({}, {}), fdem::InputError);
}
