#pragma once
// Ceres (2.1) penalty formulation of the start-configuration problem:
//     minimise_q  1/2 r0^2 + 1/2 sum_i r_i^2,   lower <= q <= upper (parameter bounds)
//     r0  = sqrt(2 softplus(-s(q)))        so 1/2 r0^2 = softplus(-s): minimising it maximises s
//     r_i = sqrt(w) max(0, -c_i(q))        one per constraint c_i >= 0 (margins folded into c_i)
// with the weight on a schedule: solve, w *= weight_factor, re-solve from the last q, until the worst
// violation is within the problem's feasibility_tolerance or w passes max_weight. Levenberg-Marquardt with
// dense QR on analytic Jacobians (StartCostFunction, checked by ceres::GradientChecker in the tests).
#include <string>

#include <ceres/cost_function.h>

#include "optimize/start_problem.h"
#include "optimize/start_solver.h"

namespace wts {

struct CeresStartOptions {
  int max_iterations = 500;     // Levenberg-Marquardt iterations, summed over the penalty rounds
  double max_time_s = 0.5;      // wall-clock cap over all rounds
  double initial_weight = 1e4;  // w of the first round (residual units: m or rad): 1 cm costs 0.5, like
                                //  the objective; 1e2 first let the arm sink in and end in a worse optimum
  double weight_factor = 10.0;  // w *= this after a round that leaves a violation
  double max_weight = 1e8;      // last round's w
  double function_tolerance = 1e-7;  // Ceres' convergence tests (per round); 1e-10 ran out of iterations
                                     //  in round 2 on real scenes (docs/optimize.md)
  double gradient_tolerance = 1e-12;
  double parameter_tolerance = 1e-10;
  bool dogleg = false;  // Powell's dogleg instead of Levenberg-Marquardt (see docs/optimize.md)
  // A residual-only evaluation (Ceres' trial point) also computes the Jacobians and keeps them for a
  // Jacobian request at that point. Off: measured, Ceres 2.1 (bounded LM) never asks for the Jacobian at a
  // point it evaluated residual-only, so this only adds backward passes (bench_optimize: x1.09-1.16 time).
  bool gradient_with_value = false;
  bool IsValid(std::string* why) const;
};

// Residuals (1 + m): r0 = sqrt(2 softplus(-s)), then sqrt(w) max(0, -c_i); one parameter block q (nq).
// Evaluate returns false (Ceres then shrinks the step, or fails at the start) when s, ds/dq or a constraint
// is not finite. Holds a pointer to `data`: one cost function per thread.
class StartCostFunction final : public ceres::CostFunction {
 public:
  // The Jacobians of the last point evaluated with them are kept and reused when Ceres asks for them at
  // exactly that point again; gradient_with_value: see CeresStartOptions.
  StartCostFunction(const StartProblem& problem, StartProblemData* data, bool gradient_with_value = false);
  void set_weight(double w) { sqrt_weight_ = std::sqrt(w); }
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;
  int evaluations() const { return evaluations_; }                    // calls that evaluated the problem
  int gradient_evaluations() const { return gradient_evaluations_; }  // of those, with Jacobians
  int reused() const { return reused_; }                              // Jacobian calls served from the cache
  bool saw_non_finite() const { return non_finite_; }

 private:
  const StartProblem& problem_;
  StartProblemData* data_;
  bool gradient_with_value_ = false;
  double sqrt_weight_ = 1.0;
  // The last evaluation with Jacobians (sized once): q (nq), s, ds/dq (nq), c (m), dc/dq (m, nq).
  mutable bool cache_valid_ = false;
  mutable Eigen::VectorXd cache_q_, cache_grad_, cache_c_;
  mutable Eigen::MatrixXd cache_dc_dq_;
  mutable double cache_s_ = 0.0;
  mutable int evaluations_ = 0, gradient_evaluations_ = 0, reused_ = 0;
  mutable bool non_finite_ = false;
};

class CeresStartSolver final : public StartSolver {
 public:
  // Throws InputError for invalid options (naming the field).
  explicit CeresStartSolver(const CeresStartOptions& options = {});
  const char* name() const override { return "ceres"; }
  StartResult Solve(const StartProblem& problem, const Eigen::VectorXd& q_start,
                    StartProblemData* data) override;

 private:
  CeresStartOptions options_;
};

}  // namespace wts
