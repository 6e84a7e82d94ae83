#pragma once
// Ipopt (3.11, interior point) on the start-configuration problem: a TNLP with exact first derivatives
// (objective gradient and the dense (m, nq) constraint Jacobian of StartProblem) and a limited-memory
// (L-BFGS) Hessian of the Lagrangian; joint limits are variable bounds, every constraint c_i(q) >= 0.
// Ipopt's banner and output are silenced (print_level 0, sb yes). Ipopt's headers stay in the .cpp.
#include <memory>
#include <string>

#include "optimize/start_problem.h"
#include "optimize/start_solver.h"

namespace wts {

struct IpoptStartOptions {
  int max_iterations = 100;  // Ipopt max_iter
  double max_time_s = 0.5;   // Ipopt max_cpu_time, and the same wall-clock cap checked every iteration
  double tolerance = 1e-6;   // Ipopt tol (scaled NLP error)
  double acceptable_tolerance = 1e-4;  // Ipopt acceptable_tol (after acceptable_iter = 5 such iterations)
  int lbfgs_history = 6;               // limited_memory_max_history
  // Constraint violation Ipopt accepts at convergence (constr_viol_tol); the problem's
  // feasibility_tolerance decides feasible/infeasible afterwards.
  double constraint_tolerance = 1e-5;
  int print_level = 0;  // Ipopt's own log to stdout (0 = silent; 5 = per-iteration table, debugging)
  // eval_f also computes ds/dq (one forward + backward of the network) and keeps it for eval_grad_f at the
  // same x: Ipopt accepts most trial points and then asks for the gradient there, which otherwise costs a
  // second forward pass. false: value-only eval_f (cheaper when many trial points are rejected).
  bool gradient_with_value = true;
  // Stall stop: end the solve (status Converged, message "stalled") once a feasible iterate has been seen
  // (every c_i >= -feasibility_tolerance, as FinishStartResult judges) and stall_iterations feasible
  // iterates in a row (infeasible ones skipped) gained < stall_tolerance; the result is the best feasible
  // iterate (also after an iteration or time limit). The learned logit is flat in the arm's null space, so
  // Ipopt's own tests (tol on the scaled KKT error) rarely fire before the iteration or time cap. The
  // tolerance is in the objective's units, so it is the caller's to choose: off by default (0), on in sim's
  // OursOptions (5 iterations, 1e-3 logit: 1e-3 logit moves the success probability by < 3e-4).
  int stall_iterations = 0;
  double stall_tolerance = 1e-3;  // objective units (logit for the affordance)
  bool IsValid(std::string* why) const;
};

class IpoptStartSolver final : public StartSolver {
 public:
  // Throws InputError for invalid options (naming the field) or InternalError if Ipopt fails to start.
  explicit IpoptStartSolver(const IpoptStartOptions& options = {});
  ~IpoptStartSolver() override;
  const char* name() const override { return "ipopt"; }
  StartResult Solve(const StartProblem& problem, const Eigen::VectorXd& q_start,
                    StartProblemData* data) override;

 private:
  struct Impl;
  IpoptStartOptions options_;
  std::unique_ptr<Impl> impl_;  // the IpoptApplication, initialised once and reused across solves
};

}  // namespace wts
