#pragma once
// Multi-start: one local solve from each of up to max_starts starts supplied by the caller (sim passes
// viewing configurations from the viewing sampler: in distribution for the model, as in the paper), keeping
// the feasible result with the highest score. Every outcome is a status with a reason: no
// starts, or none feasible, is a value, not an exception. The starts run one after another in the given
// order with one solver, so the outcome depends only on the inputs (not on threads); ties in score keep the
// earlier start. Time limits (the solvers' max_time_s) are the only source of run-to-run variation.
#include <memory>
#include <string>
#include <vector>

#include "optimize/ceres_solver.h"
#include "optimize/ipopt_solver.h"
#include "optimize/start_problem.h"
#include "optimize/start_solver.h"

namespace wts {

enum class StartSolverType { Ipopt, Ceres };
const char* ToString(StartSolverType type);
// "ipopt" | "ceres"; throws InputError naming the value otherwise.
StartSolverType ParseStartSolverType(const std::string& name);

struct StartOptimizerOptions {
  StartSolverType solver = StartSolverType::Ipopt;  // the paper's
  int max_starts = 3;  // starts used (the first max_starts given); the paper uses 3
  IpoptStartOptions ipopt;
  CeresStartOptions ceres;
  bool IsValid(std::string* why) const;
};

struct StartOptimizerSummary {
  StartStatus status = StartStatus::Error;
  std::string reason;             // why no start was chosen, or the chosen run's message
  std::vector<StartResult> runs;  // one per start tried, in order
  int best = -1;                  // index into runs of the chosen result, -1 if none was feasible
  int feasible_runs = 0;
  double ms = 0.0;                  // wall time of all solves
  std::string BriefReport() const;  // one line
};

class StartOptimizer {
 public:
  // Throws InputError for invalid options. The problem must outlive the optimizer; one optimizer per thread.
  StartOptimizer(const StartProblem& problem, const StartOptimizerOptions& options = {});
  ~StartOptimizer();
  StartOptimizer(const StartOptimizer&) = delete;
  StartOptimizer& operator=(const StartOptimizer&) = delete;

  // The best feasible result; without one, the result with the smallest violation (status Infeasible or
  // the run's own) or, without any start, an Error result. Throws InputError for a start of the wrong size
  // or with a non-finite value (naming its index).
  StartResult Optimize(const std::vector<Eigen::VectorXd>& starts, StartOptimizerSummary* summary = nullptr);

 private:
  const StartProblem& problem_;
  StartOptimizerOptions options_;
  std::unique_ptr<StartSolver> solver_;
  StartProblemData data_;
};

}  // namespace wts
