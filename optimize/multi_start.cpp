#include "optimize/multi_start.h"

#include <chrono>
#include <cstdio>
#include <limits>

#include "core/error.h"

namespace wts {

const char* ToString(StartSolverType type) {
  return type == StartSolverType::Ipopt ? "ipopt" : "ceres";
}

StartSolverType ParseStartSolverType(const std::string& name) {
  if (name == "ipopt") return StartSolverType::Ipopt;
  if (name == "ceres") return StartSolverType::Ceres;
  throw InputError("solver: expected ipopt or ceres, got '" + name + "'");
}

bool StartOptimizerOptions::IsValid(std::string* why) const {
  if (max_starts < 1) {
    if (why) *why = "max_starts must be >= 1";
    return false;
  }
  std::string inner;
  if (!ipopt.IsValid(&inner)) {
    if (why) *why = "ipopt: " + inner;
    return false;
  }
  if (!ceres.IsValid(&inner)) {
    if (why) *why = "ceres: " + inner;
    return false;
  }
  return true;
}

std::string StartOptimizerSummary::BriefReport() const {
  char buf[160];
  std::snprintf(buf, sizeof(buf), "%s: %d of %zu starts feasible, best %d, %.2f ms", ToString(status),
                feasible_runs, runs.size(), best, ms);
  std::string out = buf;
  if (best >= 0) {
    std::snprintf(buf, sizeof(buf), ", score %.6g", runs[best].score);
    out += buf;
  }
  return out + (reason.empty() ? "" : " (" + reason + ")");
}

StartOptimizer::StartOptimizer(const StartProblem& problem, const StartOptimizerOptions& options)
    : problem_(problem), options_(options), data_(problem) {
  std::string why;
  if (!options_.IsValid(&why)) throw InputError("start optimizer options: " + why);
  if (options_.solver == StartSolverType::Ipopt) {
    solver_ = std::make_unique<IpoptStartSolver>(options_.ipopt);
  } else {
    solver_ = std::make_unique<CeresStartSolver>(options_.ceres);
  }
}

StartOptimizer::~StartOptimizer() = default;

StartResult StartOptimizer::Optimize(const std::vector<Eigen::VectorXd>& starts,
                                     StartOptimizerSummary* summary) {
  StartOptimizerSummary local;
  StartOptimizerSummary& s = summary ? *summary : local;
  s = StartOptimizerSummary();
  const int n = std::min<int>(options_.max_starts, static_cast<int>(starts.size()));
  for (int i = 0; i < n; ++i) problem_.CheckStart(starts[i], "start " + std::to_string(i));
  const auto t0 = std::chrono::steady_clock::now();
  if (n == 0) {
    s.status = StartStatus::Error;
    s.reason = "no start configurations given";
    StartResult none;
    none.status = StartStatus::Error;
    none.message = s.reason;
    return none;
  }
  for (int i = 0; i < n; ++i) s.runs.push_back(solver_->Solve(problem_, starts[i], &data_));
  s.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();

  auto usable = [](const StartResult& r) {
    return r.feasible && (r.status == StartStatus::Converged || r.status == StartStatus::IterationLimit ||
                          r.status == StartStatus::TimeLimit);
  };
  for (int i = 0; i < n; ++i) {
    if (!usable(s.runs[i])) continue;
    ++s.feasible_runs;
    if (s.best < 0 || s.runs[i].score > s.runs[s.best].score) s.best = i;  // ties keep the earlier start
  }
  if (s.best >= 0) {
    s.status = s.runs[s.best].status;
    s.reason = s.runs[s.best].message;
    return s.runs[s.best];
  }
  // None feasible: report the least violating non-error run as Infeasible (all errors: the first error).
  int least = -1;
  for (int i = 0; i < n; ++i) {
    if (s.runs[i].status == StartStatus::Error) continue;
    if (least < 0 || s.runs[i].max_violation < s.runs[least].max_violation) least = i;
  }
  if (least < 0) {
    s.status = StartStatus::Error;
    s.reason = "every start failed; first: " + s.runs[0].message;
    return s.runs[0];
  }
  StartResult out = s.runs[least];
  s.status = StartStatus::Infeasible;
  char buf[96];
  std::snprintf(buf, sizeof(buf), "none of %d starts feasible; least violation %.3g", n, out.max_violation);
  s.reason = std::string(buf) + (out.worst_constraint.empty() ? "" : " at " + out.worst_constraint);
  out.status = StartStatus::Infeasible;
  out.message = s.reason + "; " + out.message;
  return out;
}

}  // namespace wts
