#pragma once
// Scalar functions of time for boundary conditions and loads: constant, ramp,
// sinusoid (the paper's Figure 16 end displacement), piecewise-linear table.
// value(t) and derivative(t) are consistent, so an imposed displacement can be
// enforced through its velocity in the central-difference scheme.

#include <string>
#include <vector>

namespace fdem {

class TimeFunction {
public:
  enum class Kind { constant, ramp, sinusoid, table };

  // f(t) = v.
  static TimeFunction constant(double v);
  // f = v0 for t ≤ t0, linear to v1 at t1, v1 after; t1 > t0.
  static TimeFunction ramp(double t0, double t1, double v0, double v1);
  // f(t) = offset + amplitude · sin(2π t / period + phase); period > 0.
  static TimeFunction sinusoid(double amplitude, double period, double phase = 0.0,
                               double offset = 0.0);
  // Piecewise linear through (t_k, v_k), t strictly increasing, held constant
  // outside [t_0, t_last]; at least one point.
  static TimeFunction table(std::vector<double> t, std::vector<double> v);

  double value(double t) const;
  double derivative(double t) const;
  Kind kind() const { return kind_; }
  std::string describe() const;

private:
  Kind kind_ = Kind::constant;
  std::vector<double> p_; // parameters per kind
  std::vector<double> t_, v_;
};

} // namespace fdem
