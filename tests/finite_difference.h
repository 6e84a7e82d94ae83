#pragma once
// Central finite differences for the tests that check analytic gradients and Jacobians. The step for
// coordinate x is cbrt(eps) * max(|x|, 1) (Drake's choice): it balances the O(h^2) truncation error against
// the O(eps / h) rounding error of the difference quotient.
#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>

#include <Eigen/Core>

namespace wts {

inline double CentralDifferenceStep(double x) {
  return std::cbrt(std::numeric_limits<double>::epsilon()) * std::max(std::abs(x), 1.0);
}

namespace finite_difference_detail {
template <typename T, bool = std::is_arithmetic_v<T>>
struct Plain {
  using Type = T;
};
template <typename T>
struct Plain<T, false> {
  using Type = typename T::PlainObject;  // an Eigen expression's evaluated type
};
}  // namespace finite_difference_detail

// d f / d x_i at x by central differences. f maps a vector (a concrete Eigen vector type) to a scalar or to
// an Eigen vector (or expression); the result is a double or the evaluated vector.
template <typename F, typename Vector>
auto CentralDifference(const F& f, const Vector& x, Eigen::Index i) {
  using Result = typename finite_difference_detail::Plain<std::decay_t<decltype(f(x))>>::Type;
  const double h = CentralDifferenceStep(x[i]);
  Vector xp = x, xm = x;
  xp[i] += h;
  xm[i] -= h;
  const Result derivative = (f(xp) - f(xm)) / (2 * h);
  return derivative;
}

// (m, n) Jacobian of a vector function f at x (n values).
template <typename F>
Eigen::MatrixXd NumericalJacobian(const F& f, const Eigen::VectorXd& x) {
  const Eigen::VectorXd f0 = f(x);
  Eigen::MatrixXd J(f0.size(), x.size());
  for (Eigen::Index i = 0; i < x.size(); ++i) J.col(i) = CentralDifference(f, x, i);
  return J;
}

// Gradient (n) of a scalar function f at x (n values).
template <typename F>
Eigen::VectorXd NumericalGradient(const F& f, const Eigen::VectorXd& x) {
  Eigen::VectorXd g(x.size());
  for (Eigen::Index i = 0; i < x.size(); ++i) g[i] = CentralDifference(f, x, i);
  return g;
}

}  // namespace wts
