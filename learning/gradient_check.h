// Central finite differences on any flat buffer (every backward pass is checked this way): step h_i =
// cbrt(eps) * max(|x_i|, 1), numeric_i = (f(x + h_i e_i) - f(x - h_i e_i)) / (2 h_i), compared with an
// analytic gradient.
#pragma once

#include <cmath>
#include <functional>
#include <limits>
#include <sstream>
#include <string>

#include <Eigen/Core>

namespace wts::learning {

struct GradientCheckResult {
  double max_abs_error = 0;  // max_i |analytic_i - numeric_i|
  double max_rel_error = 0;  // max_i |a - n| / max(|a|, |n|, abs_floor)
  Eigen::Index worst = -1;   // the entry with the largest relative error
  double analytic_at_worst = 0, numeric_at_worst = 0;
  Eigen::Index checked = 0;
  std::string Report() const {
    std::ostringstream s;
    s << "checked " << checked << " entries, max abs error " << max_abs_error << ", max rel error "
      << max_rel_error << " at [" << worst << "] (analytic " << analytic_at_worst << ", numeric "
      << numeric_at_worst << ")";
    return s.str();
  }
};

// f evaluates the scalar at the CURRENT contents of x (x is perturbed in place and restored). Checks every
// entry, or `stride`-spaced entries starting at 0 (stride > 1 keeps big buffers fast).
inline GradientCheckResult CheckGradient(const std::function<double()>& f, Eigen::Ref<Eigen::VectorXd> x,
                                         const Eigen::Ref<const Eigen::VectorXd>& analytic,
                                         double abs_floor = 1e-6, Eigen::Index stride = 1) {
  GradientCheckResult r;
  const double root = std::cbrt(std::numeric_limits<double>::epsilon());
  for (Eigen::Index i = 0; i < x.size(); i += stride) {
    const double x0 = x[i];
    const double h = root * std::max(std::abs(x0), 1.0);
    x[i] = x0 + h;
    const double fp = f();
    x[i] = x0 - h;
    const double fm = f();
    x[i] = x0;
    const double num = (fp - fm) / (2 * h);
    const double a = analytic[i];
    const double abs_err = std::abs(a - num);
    const double rel = abs_err / std::max({std::abs(a), std::abs(num), abs_floor});
    r.max_abs_error = std::max(r.max_abs_error, abs_err);
    if (rel > r.max_rel_error || r.worst < 0) {
      r.max_rel_error = std::max(r.max_rel_error, rel);
      r.worst = i;
      r.analytic_at_worst = a;
      r.numeric_at_worst = num;
    }
    if (!std::isfinite(num) || !std::isfinite(a)) {
      r.max_rel_error = std::numeric_limits<double>::infinity();
      r.worst = i;
      r.analytic_at_worst = a;
      r.numeric_at_worst = num;
      break;
    }
    ++r.checked;
  }
  return r;
}

}  // namespace wts::learning
