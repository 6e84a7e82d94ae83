#pragma once
// A start-configuration solver (Ipopt in ipopt_solver.h, Ceres in ceres_solver.h) and the outcome of one
// solve. Expected failures are values:
// a solve that does not converge, an infeasible problem or an objective that returns NaN is a status with a
// reason, never an exception.
#include <string>

#include <Eigen/Core>

namespace wts {

class StartProblem;
struct StartProblemData;

enum class StartStatus {
  Converged,       // the solver's convergence test passed and the result is feasible
  Infeasible,      // no feasible point found (the result violates a constraint by more than the tolerance)
  IterationLimit,  // stopped at the iteration cap (q may still be feasible: see max_violation)
  TimeLimit,       // stopped at the time cap (likewise)
  Error,           // non-finite objective/constraints, or the solver failed internally
};
const char* ToString(StartStatus status);

struct StartResult {
  StartStatus status = StartStatus::Error;
  std::string message;           // the reason, e.g. "ipopt: Solve_Succeeded" or "objective is nan at ..."
  Eigen::VectorXd q;             // (nq) the final configuration (the clamped start if the solver never moved)
  double score = 0.0;            // s(q) at the result, re-evaluated (the logit for the affordance)
  double objective = 0.0;        // the minimised -s(q)
  double max_violation = 0.0;    // max over constraints of max(0, -c_i) and the bound excess
  std::string worst_constraint;  // name of the most violated constraint ("" when none is violated)
  int iterations = 0;            // solver iterations (Ceres: summed over the penalty rounds)
  int evaluations = 0;           // objective evaluations (value, with or without the gradient)
  int gradient_evaluations = 0;  // of those, with the gradient ds/dq
  int constraint_evaluations = 0;   // constraint evaluations (values, with or without the Jacobian)
  double ms = 0.0;                  // wall time of the solve
  bool feasible = false;            // max_violation <= the problem's feasibility tolerance and q finite
  std::string BriefReport() const;  // one line
};

// Fills q, score, objective, max_violation, worst_constraint and feasible by re-evaluating the problem at q
// (status, message, iterations and ms are the caller's). A non-finite score or constraint makes the status
// Error and appends a reason naming it to the message.
void FinishStartResult(const StartProblem& problem, const Eigen::VectorXd& q, StartProblemData* data,
                       StartResult* result);

// One local solve from q_start (clamped into the bounds first). Expected failures come back as a status;
// a start of the wrong size or with a non-finite value is misuse: InputError naming it. A solver keeps
// its own buffers (and Ipopt's application), so use one per thread; `data` must belong to `problem`.
class StartSolver {
 public:
  virtual ~StartSolver() = default;
  StartSolver(const StartSolver&) = delete;
  StartSolver& operator=(const StartSolver&) = delete;
  virtual const char* name() const = 0;
  virtual StartResult Solve(const StartProblem& problem, const Eigen::VectorXd& q_start,
                            StartProblemData* data) = 0;

 protected:
  StartSolver() = default;
};

}  // namespace wts
