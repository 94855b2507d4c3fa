#include "solver/common/time_function.hpp"

#include "shared/util/error.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace fdem {

TimeFunction TimeFunction::constant(double v) {
  TimeFunction f;
  f.kind_ = Kind::constant;
  f.p_ = {v};
  return f;
}

TimeFunction TimeFunction::ramp(double t0, double t1, double v0, double v1) {
  if (!(t1 > t0)) throw_input("ramp: end time ", t1, " must be after start time ", t0);
  TimeFunction f;
  f.kind_ = Kind::ramp;
  f.p_ = {t0, t1, v0, v1};
  return f;
}

TimeFunction TimeFunction::sinusoid(double amplitude, double period, double phase, double offset) {
  if (!(period > 0.0)) throw_input("sinusoid: period ", period, " must be > 0");
  TimeFunction f;
  f.kind_ = Kind::sinusoid;
  f.p_ = {amplitude, period, phase, offset};
  return f;
}

TimeFunction TimeFunction::table(std::vector<double> t, std::vector<double> v) {
  if (t.empty() || t.size() != v.size())
    throw_input("table: needs as many values as times and at least one point (got ", t.size(),
                " times, ", v.size(), " values)");
  for (std::size_t k = 1; k < t.size(); ++k)
    if (!(t[k] > t[k - 1]))
      throw_input("table: times must increase strictly (t[", k, "] = ", t[k], " after ", t[k - 1],
                  ")");
  TimeFunction f;
  f.kind_ = Kind::table;
  f.t_ = std::move(t);
  f.v_ = std::move(v);
  return f;
}

double TimeFunction::value(double t) const {
  switch (kind_) {
  case Kind::constant:
    return p_[0];
  case Kind::ramp: {
    const double s = std::clamp((t - p_[0]) / (p_[1] - p_[0]), 0.0, 1.0);
    return p_[2] + s * (p_[3] - p_[2]);
  }
  case Kind::sinusoid:
    return p_[3] + p_[0] * std::sin(2.0 * std::numbers::pi * t / p_[1] + p_[2]);
  case Kind::table: {
    if (t <= t_.front()) return v_.front();
    if (t >= t_.back()) return v_.back();
    const auto k = static_cast<std::size_t>(std::upper_bound(t_.begin(), t_.end(), t) - t_.begin());
    const double s = (t - t_[k - 1]) / (t_[k] - t_[k - 1]);
    return v_[k - 1] + s * (v_[k] - v_[k - 1]);
  }
  }
  return 0.0;
}

double TimeFunction::derivative(double t) const {
  switch (kind_) {
  case Kind::constant:
    return 0.0;
  case Kind::ramp:
    return (t > p_[0] && t < p_[1]) ? (p_[3] - p_[2]) / (p_[1] - p_[0]) : 0.0;
  case Kind::sinusoid: {
    const double w = 2.0 * std::numbers::pi / p_[1];
    return p_[0] * w * std::cos(w * t + p_[2]);
  }
  case Kind::table: {
    if (t <= t_.front() || t >= t_.back()) return 0.0;
    const auto k = static_cast<std::size_t>(std::upper_bound(t_.begin(), t_.end(), t) - t_.begin());
    return (v_[k] - v_[k - 1]) / (t_[k] - t_[k - 1]);
  }
  }
  return 0.0;
}

std::string TimeFunction::describe() const {
  switch (kind_) {
  case Kind::constant:
    return cat("constant ", p_[0]);
  case Kind::ramp:
    return cat("ramp ", p_[2], " at t=", p_[0], " to ", p_[3], " at t=", p_[1]);
  case Kind::sinusoid:
    return cat("sinusoid ", p_[3], " + ", p_[0], " sin(2π t/", p_[1], " + ", p_[2], ")");
  case Kind::table:
    return cat("table of ", t_.size(), " points");
  }
  return "?";
}

} // namespace fdem
