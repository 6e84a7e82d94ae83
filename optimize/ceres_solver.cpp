// Ceres penalty formulation of the start-configuration problem (see ceres_solver.h).
#include "optimize/ceres_solver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include <ceres/problem.h>
#include <ceres/solver.h>

#include "core/error.h"

namespace wts {
namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// softplus(x) = log(1 + e^x), stable for any x.
double Softplus(double x) {
  return std::max(x, 0.0) + std::log1p(std::exp(-std::abs(x)));
}
// sigmoid(x) = 1 / (1 + e^-x), stable for any x.
double Sigmoid(double x) {
  if (x >= 0) return 1.0 / (1.0 + std::exp(-x));
  const double e = std::exp(x);
  return e / (1.0 + e);
}

}  // namespace

bool CeresStartOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (max_iterations < 1) return fail("max_iterations must be >= 1");
  if (!(max_time_s > 0 && std::isfinite(max_time_s))) return fail("max_time_s must be finite and > 0");
  if (!(initial_weight > 0 && std::isfinite(initial_weight)))
    return fail("initial_weight must be finite and > 0");
  if (!(weight_factor > 1 && std::isfinite(weight_factor)))
    return fail("weight_factor must be finite and > 1");
  if (!(max_weight >= initial_weight && std::isfinite(max_weight)))
    return fail("max_weight must be finite and >= initial_weight");
  if (!(function_tolerance >= 0 && gradient_tolerance >= 0 && parameter_tolerance >= 0))
    return fail("function/gradient/parameter tolerances must be >= 0");
  return true;
}

StartCostFunction::StartCostFunction(const StartProblem& problem, StartProblemData* data,
                                     bool gradient_with_value)
    : problem_(problem),
      data_(data),
      gradient_with_value_(gradient_with_value),
      cache_q_(problem.nq()),
      cache_grad_(problem.nq()),
      cache_c_(problem.num_constraints()),
      cache_dc_dq_(problem.num_constraints(), problem.nq()) {
  set_num_residuals(1 + problem.num_constraints());
  mutable_parameter_block_sizes()->push_back(problem.nq());
}

bool StartCostFunction::Evaluate(double const* const* parameters, double* residuals,
                                 double** jacobians) const {
  const int nq = problem_.nq(), m = problem_.num_constraints();
  const Eigen::Map<const Eigen::VectorXd> q(parameters[0], nq);  // (nq)
  const bool want_jacobian = jacobians != nullptr && jacobians[0] != nullptr;
  // Served from the cache: Jacobians asked for at exactly the last point evaluated with them.
  const bool hit = want_jacobian && cache_valid_ && q == cache_q_;
  double s = cache_s_;
  const Eigen::VectorXd* c = &cache_c_;          // (m)
  const Eigen::VectorXd* grad = &cache_grad_;    // (nq)
  const Eigen::MatrixXd* dc_dq = &cache_dc_dq_;  // (m, nq)
  if (hit) {
    ++reused_;
  } else {
    const bool with_jacobian = want_jacobian || gradient_with_value_;
    data_->q = q;  // (nq), no allocation
    ++evaluations_;
    s = problem_.Score(data_->q, with_jacobian, data_);
    problem_.EvaluateConstraints(data_->q, with_jacobian, data_);
    if (!std::isfinite(s) || !data_->c.allFinite() ||
        (with_jacobian && (!data_->score_grad.allFinite() || !data_->dc_dq.allFinite()))) {
      non_finite_ = true;
      cache_valid_ = false;
      return false;
    }
    c = &data_->c, grad = &data_->score_grad, dc_dq = &data_->dc_dq;
    if (with_jacobian) {
      ++gradient_evaluations_;
      // Kept for a Jacobian call at this point (Ceres asks again at an accepted trial point, and at the
      // start of each penalty round); copies into buffers sized once: no allocation.
      cache_q_ = q, cache_s_ = s, cache_grad_ = data_->score_grad, cache_c_ = data_->c,
      cache_dc_dq_ = data_->dc_dq;
      cache_valid_ = true;
    }
  }
  // r0 = sqrt(2 softplus(-s)) > 0; r0^2 = 2 softplus(-s)  =>  r0 dr0 = -sigmoid(-s) ds
  //   =>  dr0/dq = -sigmoid(-s) / r0 * ds/dq  (0 once softplus underflows: s > ~745, nothing left to gain).
  const double r0 = std::sqrt(2.0 * Softplus(-s));
  residuals[0] = r0;
  // r_i = sqrt(w) max(0, -c_i)  =>  dr_i/dq = -sqrt(w) dc_i/dq where c_i < 0, else 0.
  for (int i = 0; i < m; ++i) residuals[1 + i] = sqrt_weight_ * std::max(0.0, -(*c)[i]);
  if (!want_jacobian) return true;
  Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> J(jacobians[0], 1 + m,
                                                                                       nq);  // (1 + m, nq)
  const double scale = r0 > 0.0 ? -Sigmoid(-s) / r0 : 0.0;
  J.row(0) = scale * grad->transpose();
  for (int i = 0; i < m; ++i) {
    if ((*c)[i] < 0.0) {
      J.row(1 + i) = -sqrt_weight_ * dc_dq->row(i);
    } else {
      J.row(1 + i).setZero();
    }
  }
  return true;
}

CeresStartSolver::CeresStartSolver(const CeresStartOptions& options) : options_(options) {
  std::string why;
  if (!options_.IsValid(&why)) throw InputError("ceres options: " + why);
}

StartResult CeresStartSolver::Solve(const StartProblem& problem, const Eigen::VectorXd& q_start,
                                    StartProblemData* data) {
  problem.CheckStart(q_start);
  problem.BeginRun(q_start, data);  // the self rows relative to this start
  const Clock::time_point t0 = Clock::now();
  Eigen::VectorXd q = problem.Clamp(q_start);  // (nq) the parameter block Ceres updates in place
  StartCostFunction cost(problem, data, options_.gradient_with_value);
  ceres::Problem::Options problem_options;
  problem_options.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem ceres_problem(problem_options);
  ceres_problem.AddResidualBlock(&cost, nullptr, q.data());
  Eigen::VectorXd lower, upper;  // (nq)
  problem.StartBounds(q, &lower, &upper);
  for (int i = 0; i < problem.nq(); ++i) {
    ceres_problem.SetParameterLowerBound(q.data(), i, lower[i]);
    ceres_problem.SetParameterUpperBound(q.data(), i, upper[i]);
  }
  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::DENSE_QR;
  // Levenberg damping (J^T J + mu I), not Marquardt's mu diag(J^T J), and no Jacobi column scaling: the
  // objective is ONE residual, so J^T J has rank 1 away from active penalties, and Marquardt's diagonal
  // then turns the step into delta_i ~ 1/J_i (each joint moved in inverse proportion to its gradient),
  // which stalled on the toy quadratic (cost 29 -> 24 in 30 iterations). With I the step is along the
  // gradient with the Gauss-Newton length r0 / |J0|: the quadratic is solved in one step.
  solver_options.jacobi_scaling = false;
  if (options_.dogleg) solver_options.trust_region_strategy_type = ceres::DOGLEG;
  solver_options.min_lm_diagonal = 1.0;
  solver_options.max_lm_diagonal = 1.0;
  solver_options.num_threads = 1;
  solver_options.logging_type = ceres::SILENT;
  solver_options.minimizer_progress_to_stdout = false;
  solver_options.function_tolerance = options_.function_tolerance;
  solver_options.gradient_tolerance = options_.gradient_tolerance;
  solver_options.parameter_tolerance = options_.parameter_tolerance;

  StartResult result;
  const double tolerance = problem.options().feasibility_tolerance;
  double w = options_.initial_weight;
  int rounds = 0;
  std::string termination;
  for (;;) {
    cost.set_weight(w);
    solver_options.max_num_iterations = std::max(1, options_.max_iterations - result.iterations);
    solver_options.max_solver_time_in_seconds = std::max(1e-3, options_.max_time_s - SecondsSince(t0));
    ceres::Solver::Summary summary;
    ceres::Solve(solver_options, &ceres_problem, &summary);
    ++rounds;
    result.iterations += summary.num_successful_steps + summary.num_unsuccessful_steps;
    termination = summary.message;
    if (summary.termination_type == ceres::FAILURE || summary.termination_type == ceres::USER_FAILURE) {
      result.status = StartStatus::Error;
      break;
    }
    problem.EvaluateConstraints(q, false, data);
    const double violation = problem.MaxViolation(q, *data);
    if (violation <= tolerance) {
      result.status = summary.termination_type == ceres::NO_CONVERGENCE
                          ? (SecondsSince(t0) >= options_.max_time_s ? StartStatus::TimeLimit
                                                                     : StartStatus::IterationLimit)
                          : StartStatus::Converged;
      break;
    }
    if (result.iterations >= options_.max_iterations) {
      result.status = StartStatus::IterationLimit;
      break;
    }
    if (SecondsSince(t0) >= options_.max_time_s) {
      result.status = StartStatus::TimeLimit;
      break;
    }
    if (w >= options_.max_weight) {
      result.status = StartStatus::Infeasible;
      break;
    }
    w = std::min(w * options_.weight_factor, options_.max_weight);
  }
  const StartStatus status = result.status;
  std::ostringstream message;
  message << "ceres: " << rounds << " penalty rounds, last weight " << w << ": " << termination;
  if (cost.saw_non_finite()) message << "; objective or constraints not finite at some evaluated q";
  result.message = message.str();
  result.evaluations = cost.evaluations();
  result.gradient_evaluations = cost.gradient_evaluations();
  FinishStartResult(problem, q, data, &result);
  if (!std::isfinite(result.score) || !std::isfinite(result.max_violation)) {
    result.status = StartStatus::Error;  // FinishStartResult named the non-finite value
  } else {
    result.status = status;
    if (status == StartStatus::Converged && !result.feasible) result.status = StartStatus::Infeasible;
  }
  result.ms = SecondsSince(t0) * 1e3;
  return result;
}

}  // namespace wts
