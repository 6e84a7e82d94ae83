// Ipopt TNLP for the start-configuration problem (see ipopt_solver.h).
#include "optimize/ipopt_solver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <vector>

#include <IpIpoptApplication.hpp>
#include <IpTNLP.hpp>

#include "core/error.h"

namespace wts {
namespace {

using Clock = std::chrono::steady_clock;
using Ipopt::Index;
using Ipopt::Number;

constexpr double kIpoptInfinity = 2e19;  // > nlp_upper_bound_inf (1e19): "no upper bound"

double MsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

const char* IpoptStatusName(Ipopt::ApplicationReturnStatus s) {
  switch (s) {
    case Ipopt::Solve_Succeeded:
      return "Solve_Succeeded";
    case Ipopt::Solved_To_Acceptable_Level:
      return "Solved_To_Acceptable_Level";
    case Ipopt::Infeasible_Problem_Detected:
      return "Infeasible_Problem_Detected";
    case Ipopt::Search_Direction_Becomes_Too_Small:
      return "Search_Direction_Becomes_Too_Small";
    case Ipopt::Diverging_Iterates:
      return "Diverging_Iterates";
    case Ipopt::User_Requested_Stop:
      return "User_Requested_Stop";
    case Ipopt::Feasible_Point_Found:
      return "Feasible_Point_Found";
    case Ipopt::Maximum_Iterations_Exceeded:
      return "Maximum_Iterations_Exceeded";
    case Ipopt::Restoration_Failed:
      return "Restoration_Failed";
    case Ipopt::Error_In_Step_Computation:
      return "Error_In_Step_Computation";
    case Ipopt::Maximum_CpuTime_Exceeded:
      return "Maximum_CpuTime_Exceeded";
    case Ipopt::Not_Enough_Degrees_Of_Freedom:
      return "Not_Enough_Degrees_Of_Freedom";
    case Ipopt::Invalid_Problem_Definition:
      return "Invalid_Problem_Definition";
    case Ipopt::Invalid_Option:
      return "Invalid_Option";
    case Ipopt::Invalid_Number_Detected:
      return "Invalid_Number_Detected";
    case Ipopt::Unrecoverable_Exception:
      return "Unrecoverable_Exception";
    case Ipopt::NonIpopt_Exception_Thrown:
      return "NonIpopt_Exception_Thrown";
    case Ipopt::Insufficient_Memory:
      return "Insufficient_Memory";
    case Ipopt::Internal_Error:
      return "Internal_Error";
  }
  return "unknown";
}

// minimise f(q) = -s(q) s.t. lower <= q <= upper, 0 <= c(q) (< inf). Evaluations are cached per x: Ipopt
// announces a new point with new_x, and asks for f, grad f, c and dc/dq at it in any order.
class StartTnlp final : public Ipopt::TNLP {
 public:
  StartTnlp(const StartProblem& problem, StartProblemData* data, const Eigen::VectorXd& q0,
            Clock::time_point deadline, const IpoptStartOptions& options)
      : problem_(problem),
        data_(data),
        q0_(q0),
        x_(q0),
        best_x_(q0),
        deadline_(deadline),
        options_(options),
        best_feasible_x_(q0) {
    problem_.StartBounds(q0_, &lower_, &upper_);
  }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override {
    n = problem_.nq();
    m = problem_.num_constraints();
    nnz_jac_g = n * m;  // dense (m, nq), row-major
    nnz_h_lag = 0;      // limited-memory Hessian
    index_style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l, Number* g_u) override {
    for (Index i = 0; i < n; ++i) x_l[i] = lower_[i], x_u[i] = upper_[i];
    for (Index i = 0; i < m; ++i) g_l[i] = 0.0, g_u[i] = kIpoptInfinity;
    return true;
  }

  bool get_starting_point(Index n, bool init_x, Number* x, bool init_z, Number*, Number*, Index,
                          bool init_lambda, Number*) override {
    if (!init_x || init_z || init_lambda) return false;  // only x is warm-started
    for (Index i = 0; i < n; ++i) x[i] = q0_[i];
    return true;
  }

  bool eval_f(Index n, const Number* x, bool new_x, Number& obj_value) override {
    Update(n, x, new_x);
    if (!score_ready_) {
      // With gradient_with_value the gradient comes along (kept for eval_grad_f at this x).
      score_ = problem_.Score(x_, options_.gradient_with_value, data_);
      ++evaluations_;
      score_ready_ = true;
      grad_ready_ = options_.gradient_with_value;
      if (grad_ready_) ++gradient_evaluations_;
    }
    if (!std::isfinite(score_)) return Bad("objective");
    obj_value = -score_;
    return true;
  }

  bool eval_grad_f(Index n, const Number* x, bool new_x, Number* grad_f) override {
    Update(n, x, new_x);
    if (!grad_ready_) {
      score_ = problem_.Score(x_, true, data_);  // d(-s)/dq = -ds/dq
      ++evaluations_;
      ++gradient_evaluations_;
      score_ready_ = grad_ready_ = true;
    }
    if (!std::isfinite(score_) || !data_->score_grad.allFinite()) return Bad("objective gradient");
    for (Index i = 0; i < n; ++i) grad_f[i] = -data_->score_grad[i];
    return true;
  }

  bool eval_g(Index n, const Number* x, bool new_x, Index m, Number* g) override {
    Update(n, x, new_x);
    if (!c_ready_) {
      problem_.EvaluateConstraints(x_, false, data_);
      ++constraint_evaluations_;
      c_ready_ = true;
    }
    if (!data_->c.allFinite()) return Bad("constraints");
    for (Index i = 0; i < m; ++i) g[i] = data_->c[i];
    return true;
  }

  bool eval_jac_g(Index n, const Number* x, bool new_x, Index m, Index, Index* iRow, Index* jCol,
                  Number* values) override {
    if (values == nullptr) {  // structure: dense, row-major
      for (Index r = 0, k = 0; r < m; ++r)
        for (Index col = 0; col < n; ++col, ++k) iRow[k] = r, jCol[k] = col;
      return true;
    }
    Update(n, x, new_x);
    if (!jac_ready_) {
      problem_.EvaluateConstraints(x_, true, data_);
      ++constraint_evaluations_;
      c_ready_ = jac_ready_ = true;
    }
    if (!data_->dc_dq.allFinite()) return Bad("constraint Jacobian");
    for (Index r = 0, k = 0; r < m; ++r)
      for (Index col = 0; col < n; ++col, ++k) values[k] = data_->dc_dq(r, col);
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn, Index n, const Number* x, const Number*, const Number*, Index,
                         const Number*, const Number*, Number, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    best_x_ = Eigen::Map<const Eigen::VectorXd>(x, n);
    finalized_ = true;
  }

  bool intermediate_callback(Ipopt::AlgorithmMode mode, Index iter, Number, Number, Number, Number, Number,
                             Number, Number, Number, Index, const Ipopt::IpoptData*,
                             Ipopt::IpoptCalculatedQuantities*) override {
    iterations_ = iter;
    if (Clock::now() > deadline_) {
      timed_out_ = true;
      return false;  // -> User_Requested_Stop
    }
    // Stall test on the accepted iterates of the regular mode. At this callback Ipopt has evaluated f, c and
    // their derivatives at the current iterate (its convergence test needs them), so the cached x_, score_
    // and data_->c are the iterate's; feasibility is judged as FinishStartResult will judge it (Ipopt's
    // inf_pr measures |c - slack|, which shrinks only with full steps, so it is not used). The best feasible
    // iterate is kept; the run stops after stall_iterations feasible iterates none of which gained
    // stall_tolerance over the last significant gain (infeasible iterates in between do not count: an
    // interior-point path through infeasible iterates is often where the gain is).
    const int k = options_.stall_iterations;
    if (k <= 0) return true;
    const bool feasible = mode == Ipopt::RegularMode && have_x_ && score_ready_ &&
                          (c_ready_ || problem_.num_constraints() == 0) &&  // m = 0: Ipopt never calls eval_g
                          std::isfinite(score_) &&
                          problem_.MaxViolation(x_, *data_) <= problem_.options().feasibility_tolerance;
    if (!feasible) return true;  // infeasible iterates neither count towards the stall nor reset it
    if (!have_feasible_ || score_ >= anchor_score_ + options_.stall_tolerance) {
      anchor_score_ = score_;  // a significant gain restarts the stall count
      stall_count_ = 0;
    } else {
      ++stall_count_;
    }
    if (!have_feasible_ || score_ > best_feasible_score_) {
      have_feasible_ = true;
      best_feasible_score_ = score_;
      best_feasible_x_ = x_;  // same size: no allocation
    }
    if (stall_count_ >= k) {
      stalled_ = true;
      return false;  // -> User_Requested_Stop; the result is the best feasible iterate
    }
    return true;
  }

  // Ipopt's final iterate, or, when the stall stop or a limit ended the run, the best feasible iterate
  // seen (if any): Ipopt's last iterate may be a worse or infeasible one.
  const Eigen::VectorXd& result() const {
    return have_feasible_ && (stalled_ || timed_out_ || limit_) ? best_feasible_x_ : best_x_;
  }
  void set_limit_reached() { limit_ = true; }
  bool finalized() const { return finalized_; }
  bool timed_out() const { return timed_out_; }
  bool stalled() const { return stalled_; }
  int iterations() const { return iterations_; }
  int evaluations() const { return evaluations_; }
  int gradient_evaluations() const { return gradient_evaluations_; }
  int constraint_evaluations() const { return constraint_evaluations_; }
  const std::string& bad() const { return bad_; }

 private:
  void Update(Index n, const Number* x, bool new_x) {
    if (!new_x && have_x_) return;
    x_ = Eigen::Map<const Eigen::VectorXd>(x, n);  // same size: no allocation
    have_x_ = true;
    score_ready_ = grad_ready_ = c_ready_ = jac_ready_ = false;
  }
  bool Bad(const char* what) {
    if (bad_.empty()) {
      std::ostringstream s;
      s << what << " not finite at q = [" << x_.transpose() << "]";
      bad_ = s.str();
    }
    return false;  // Ipopt backtracks, or stops with Invalid_Number_Detected at the start
  }

  const StartProblem& problem_;
  StartProblemData* data_;
  Eigen::VectorXd q0_, x_, best_x_;
  Eigen::VectorXd lower_, upper_;  // (nq) the run's variable bounds (StartProblem::StartBounds)
  Clock::time_point deadline_;
  const IpoptStartOptions& options_;
  // Stall stop: the best feasible iterate (nq) and its score; the score and iteration of the last gain of
  // at least stall_tolerance.
  Eigen::VectorXd best_feasible_x_;
  bool have_feasible_ = false;
  double best_feasible_score_ = 0.0, anchor_score_ = 0.0;
  int stall_count_ = 0;  // feasible iterates since the last gain of stall_tolerance
  bool have_x_ = false, score_ready_ = false, grad_ready_ = false, c_ready_ = false, jac_ready_ = false;
  double score_ = 0.0;
  bool finalized_ = false, timed_out_ = false, stalled_ = false, limit_ = false;
  int iterations_ = 0, evaluations_ = 0, gradient_evaluations_ = 0, constraint_evaluations_ = 0;
  std::string bad_;
};

}  // namespace

struct IpoptStartSolver::Impl {
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app;
};

bool IpoptStartOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (max_iterations < 1) return fail("max_iterations must be >= 1");
  if (!(max_time_s > 0 && std::isfinite(max_time_s))) return fail("max_time_s must be finite and > 0");
  if (!(tolerance > 0)) return fail("tolerance must be > 0");
  if (!(acceptable_tolerance >= tolerance)) return fail("acceptable_tolerance must be >= tolerance");
  if (lbfgs_history < 1) return fail("lbfgs_history must be >= 1");
  if (stall_iterations < 0) return fail("stall_iterations must be >= 0");
  if (!(stall_tolerance >= 0 && std::isfinite(stall_tolerance)))
    return fail("stall_tolerance must be finite and >= 0");
  if (!(constraint_tolerance > 0)) return fail("constraint_tolerance must be > 0");
  if (print_level < 0 || print_level > 12) return fail("print_level must be in [0, 12]");
  return true;
}

IpoptStartSolver::IpoptStartSolver(const IpoptStartOptions& options) : options_(options), impl_(new Impl) {
  std::string why;
  if (!options_.IsValid(&why)) throw InputError("ipopt options: " + why);
  impl_->app = IpoptApplicationFactory();
  Ipopt::OptionsList& o = *impl_->app->Options();
  o.SetIntegerValue("print_level", options_.print_level);
  o.SetStringValue("sb", "yes");  // no banner
  o.SetStringValue("hessian_approximation", "limited-memory");
  o.SetIntegerValue("limited_memory_max_history", options_.lbfgs_history);
  o.SetIntegerValue("max_iter", options_.max_iterations);
  o.SetNumericValue("max_cpu_time", options_.max_time_s);
  o.SetNumericValue("tol", options_.tolerance);
  o.SetNumericValue("acceptable_tol", options_.acceptable_tolerance);
  o.SetNumericValue("constr_viol_tol", options_.constraint_tolerance);
  o.SetNumericValue("acceptable_constr_viol_tol", options_.constraint_tolerance);
  o.SetStringValue("mu_strategy",
                   "monotone");  // adaptive mu stalled on the flat toy problems (docs/optimize.md)
  o.SetIntegerValue("mumps_mem_percent", 5);  // MUMPS' default 1000 % workspace costs page faults here
  const Ipopt::ApplicationReturnStatus status = impl_->app->Initialize();
  if (status != Ipopt::Solve_Succeeded)
    throw InternalError(std::string("ipopt: Initialize failed: ") + IpoptStatusName(status));
}

IpoptStartSolver::~IpoptStartSolver() = default;

StartResult IpoptStartSolver::Solve(const StartProblem& problem, const Eigen::VectorXd& q_start,
                                    StartProblemData* data) {
  problem.CheckStart(q_start);
  problem.BeginRun(q_start, data);  // the self rows relative to this start
  const Clock::time_point t0 = Clock::now();
  const auto deadline =
      t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(options_.max_time_s));
  Ipopt::SmartPtr<StartTnlp> nlp = new StartTnlp(problem, data, problem.Clamp(q_start), deadline, options_);
  const Ipopt::ApplicationReturnStatus status =
      impl_->app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(GetRawPtr(nlp)));

  StartResult result;
  if (status == Ipopt::Maximum_Iterations_Exceeded || status == Ipopt::Maximum_CpuTime_Exceeded)
    nlp->set_limit_reached();
  result.iterations = nlp->iterations();
  result.evaluations = nlp->evaluations();
  result.gradient_evaluations = nlp->gradient_evaluations();
  result.constraint_evaluations = nlp->constraint_evaluations();
  result.message = std::string("ipopt: ") +
                   (nlp->stalled() ? "stalled (logit gain below stall_tolerance)" : IpoptStatusName(status));
  if (!nlp->bad().empty()) result.message += "; " + nlp->bad();
  FinishStartResult(problem, nlp->finalized() ? nlp->result() : problem.Clamp(q_start), data, &result);
  result.ms = MsSince(t0);
  if (!std::isfinite(result.score) || !std::isfinite(result.max_violation)) {
    result.status = StartStatus::Error;  // FinishStartResult said why; keep Ipopt's status too
    return result;
  }
  switch (status) {
    case Ipopt::Solve_Succeeded:
    case Ipopt::Solved_To_Acceptable_Level:
    case Ipopt::Search_Direction_Becomes_Too_Small:  // a stationary point Ipopt cannot improve
    case Ipopt::Feasible_Point_Found:
      result.status = result.feasible ? StartStatus::Converged : StartStatus::Infeasible;
      break;
    case Ipopt::Infeasible_Problem_Detected:
    case Ipopt::Restoration_Failed:
      result.status = StartStatus::Infeasible;
      break;
    case Ipopt::Maximum_Iterations_Exceeded:
      result.status = StartStatus::IterationLimit;
      break;
    case Ipopt::Maximum_CpuTime_Exceeded:
      result.status = StartStatus::TimeLimit;
      break;
    case Ipopt::User_Requested_Stop:
      if (nlp->stalled()) {
        result.status = result.feasible ? StartStatus::Converged : StartStatus::Infeasible;
      } else {
        result.status = nlp->timed_out() ? StartStatus::TimeLimit : StartStatus::Error;
      }
      break;
    default:  // Invalid_Number_Detected, Error_In_Step_Computation, Diverging_Iterates, internal errors
      result.status = StartStatus::Error;
      break;
  }
  return result;
}

}  // namespace wts
