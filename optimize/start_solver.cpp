#include "optimize/start_solver.h"

#include <cmath>
#include <cstdio>
#include <limits>

#include "optimize/start_problem.h"

namespace wts {
namespace {

void AppendMessage(StartResult* result, const std::string& text) {
  result->message += (result->message.empty() ? "" : "; ") + text;
}

}  // namespace

const char* ToString(StartStatus status) {
  switch (status) {
    case StartStatus::Converged:
      return "converged";
    case StartStatus::Infeasible:
      return "infeasible";
    case StartStatus::IterationLimit:
      return "iteration_limit";
    case StartStatus::TimeLimit:
      return "time_limit";
    case StartStatus::Error:
      return "error";
  }
  return "unknown";
}

std::string StartResult::BriefReport() const {
  char buf[256];
  std::snprintf(buf, sizeof(buf),
                "%s: score %.6g, max violation %.3g%s%s, %d iterations, %d evaluations, %.2f ms",
                ToString(status), score, max_violation, worst_constraint.empty() ? "" : " at ",
                worst_constraint.c_str(), iterations, evaluations, ms);
  return std::string(buf) + (message.empty() ? "" : " (" + message + ")");
}

void FinishStartResult(const StartProblem& problem, const Eigen::VectorXd& q, StartProblemData* data,
                       StartResult* result) {
  result->q = q;
  result->feasible = false;
  result->worst_constraint.clear();
  if (!q.allFinite()) {
    result->status = StartStatus::Error;
    AppendMessage(result, "the solver returned a non-finite configuration");
    result->score = result->objective = std::nan("");
    result->max_violation = std::numeric_limits<double>::infinity();
    return;
  }
  result->score = problem.Score(q, false, data);
  result->objective = -result->score;
  problem.EvaluateConstraints(q, false, data);
  int worst = -1;
  result->max_violation = problem.MaxViolation(q, *data, &worst);
  if (result->max_violation > 0.0) result->worst_constraint = problem.ConstraintName(worst);
  if (!std::isfinite(result->score)) {
    result->status = StartStatus::Error;
    AppendMessage(result, "objective is " + std::to_string(result->score) + " at the result");
    return;
  }
  if (!std::isfinite(result->max_violation)) {
    result->status = StartStatus::Error;
    AppendMessage(result, "constraint " + result->worst_constraint + " is not finite at the result");
    return;
  }
  result->feasible = result->max_violation <= problem.options().feasibility_tolerance;
}

}  // namespace wts
