// RRT-Connect (OMPL 1.5.2) in joint space against the perceived world, our own shortcutting, interpolation
// to max_step, a final validity pass, and a time parameterisation at the joint velocity limits.
//
// Determinism: OMPL seeds every ompl::RNG from a process-wide generator, so nothing here draws from one.
//   - states are sampled by WtsStateSampler (wts::Rng keyed by (seed, allocation index in this call));
//   - the trees use NearestNeighborsLinear: the default GNAT picks its pivots with GreedyKCenters' own
//     process-seeded RNG (its queries are exact, but ties and rebuilds then depend on the process history);
//   - RRTConnect's own rng_ is constructed but never drawn from in 1.5.2 (checked in libompl.so's solve);
//   - OMPL's PathSimplifier is not used (its rng_ is process-seeded): Shortcut() below uses wts::Rng.
// RRT-Connect stops at its first exact solution, so the path does not depend on timing either.
#include "planning/planner.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include <ompl/base/DiscreteMotionValidator.h>
#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/StateSampler.h>
#include <ompl/base/StateValidityChecker.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/datastructures/NearestNeighborsLinear.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>

#include "core/error.h"
#include "core/rng.h"
#include "robot/kinematics.h"

namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace wts {

const char* ToString(PlanStatus status) {
  switch (status) {
    case PlanStatus::Solved:
      return "solved";
    case PlanStatus::InvalidStart:
      return "invalid_start";
    case PlanStatus::InvalidGoal:
      return "invalid_goal";
    case PlanStatus::Timeout:
      return "timeout";
    case PlanStatus::Failed:
      return "failed";
  }
  return "unknown";
}

bool PlanOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& message) {
    if (why) *why = message;
    return false;
  };
  if (!(std::isfinite(timeout) && timeout > 0))
    return fail("timeout must be > 0 s, got " + std::to_string(timeout));
  if (max_checks <= 0) return fail("max_checks must be > 0, got " + std::to_string(max_checks));
  if (!(std::isfinite(margin) && margin >= 0))
    return fail("margin must be >= 0 m, got " + std::to_string(margin));
  if (!(resolution > 0 && resolution <= 1))
    return fail("resolution must be in (0, 1], got " + std::to_string(resolution));
  if (!(std::isfinite(range) && range >= 0)) return fail("range must be >= 0, got " + std::to_string(range));
  if (!(std::isfinite(max_step) && max_step > 0))
    return fail("max_step must be > 0 rad, got " + std::to_string(max_step));
  if (!(std::isfinite(verify_step) && verify_step >= 0))
    return fail("verify_step must be >= 0 rad, got " + std::to_string(verify_step));
  if (shortcut_attempts < 0)
    return fail("shortcut_attempts must be >= 0, got " + std::to_string(shortcut_attempts));
  if (resolution_retries < 0)
    return fail("resolution_retries must be >= 0, got " + std::to_string(resolution_retries));
  return true;
}

namespace {

constexpr uint64_t kPurposePlanSampler = 0x91A7;
constexpr uint64_t kPurposeShortcut = 0x5C07;

double MsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

std::string FormatNumber(double x) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.4g", x);
  return buffer;
}

// Validity of configurations against one world: FK + RobotCollider, counted. Thread-safe: each caller
// leases a (RobotData, RobotCollider) workspace from a small pool guarded by a mutex (RRT-Connect uses one,
// callers running several checks in parallel get one each).
class ConfigurationChecker {
 public:
  ConfigurationChecker(const RobotModel& model, const CollisionWorld& world, double margin)
      : model_(model), world_(world) {
    options_.margin = margin;
  }

  // Fills *contact (if given) on collision.
  bool Valid(const double* q, Contact* contact = nullptr) {
    Lease lease(this);
    Workspace& w = *lease.workspace;
    for (int j = 0; j < model_.nq(); ++j) w.q[j] = q[j];
    ++checks_;
    return !w.collider.InCollision(&w.data, w.q, contact);
  }
  bool Valid(const Eigen::VectorXd& q, Contact* contact = nullptr) { return Valid(q.data(), contact); }

  long checks() const { return checks_.load(); }
  const RobotModel& model() const { return model_; }

 private:
  struct Workspace {
    Workspace(const RobotModel& model, const CollisionWorld& world, const CollisionOptions& options)
        : q(Eigen::VectorXd::Zero(model.nq())), data(model), collider(model, world, options) {}
    Eigen::VectorXd q;
    RobotData data;
    RobotCollider collider;
  };
  struct Lease {
    explicit Lease(ConfigurationChecker* owner) : owner(owner) {
      {
        std::lock_guard<std::mutex> lock(owner->mutex_);
        if (!owner->pool_.empty()) {
          workspace = std::move(owner->pool_.back());
          owner->pool_.pop_back();
        }
      }
      if (!workspace) workspace = std::make_unique<Workspace>(owner->model_, owner->world_, owner->options_);
    }
    ~Lease() {
      std::lock_guard<std::mutex> lock(owner->mutex_);
      owner->pool_.push_back(std::move(workspace));
    }
    ConfigurationChecker* owner;
    std::unique_ptr<Workspace> workspace;
  };

  const RobotModel& model_;
  const CollisionWorld& world_;
  CollisionOptions options_;
  std::mutex mutex_;
  std::vector<std::unique_ptr<Workspace>> pool_;
  std::atomic<long> checks_{0};
};

class OmplValidityChecker : public ob::StateValidityChecker {
 public:
  OmplValidityChecker(const ob::SpaceInformationPtr& si, ConfigurationChecker* checker)
      : ob::StateValidityChecker(si), checker_(checker) {}
  bool isValid(const ob::State* state) const override {
    return checker_->Valid(state->as<ob::RealVectorStateSpace::StateType>()->values);
  }

 private:
  ConfigurationChecker* checker_;
};

// Uniform / near / Gaussian sampling in the joint box from a wts::Rng stream (never OMPL's RNG).
class WtsStateSampler : public ob::StateSampler {
 public:
  WtsStateSampler(const ob::StateSpace* space, uint64_t key)
      : ob::StateSampler(space), bounds_(space->as<ob::RealVectorStateSpace>()->getBounds()), stream_(key) {}

  void sampleUniform(ob::State* state) override {
    double* x = Values(state);
    for (size_t j = 0; j < bounds_.low.size(); ++j) x[j] = stream_.Uniform(bounds_.low[j], bounds_.high[j]);
  }
  void sampleUniformNear(ob::State* state, const ob::State* near, double distance) override {
    double* x = Values(state);
    const double* c = Values(near);
    for (size_t j = 0; j < bounds_.low.size(); ++j)
      x[j] = stream_.Uniform(std::max(bounds_.low[j], c[j] - distance),
                             std::min(bounds_.high[j], c[j] + distance));
  }
  void sampleGaussian(ob::State* state, const ob::State* mean, double std_dev) override {
    double* x = Values(state);
    const double* m = Values(mean);
    for (size_t j = 0; j < bounds_.low.size(); ++j)
      x[j] = std::clamp(m[j] + std_dev * stream_.Normal(), bounds_.low[j], bounds_.high[j]);
  }

 private:
  static double* Values(ob::State* s) { return s->as<ob::RealVectorStateSpace::StateType>()->values; }
  static const double* Values(const ob::State* s) {
    return s->as<ob::RealVectorStateSpace::StateType>()->values;
  }
  ob::RealVectorBounds bounds_;
  Rng stream_;
};

// Straight-segment validity at `step` (L2, rad), endpoints assumed valid. Bisection order (as OMPL's
// DiscreteMotionValidator) so that a collision in the middle is found early.
bool SegmentValid(ConfigurationChecker& checker, const Eigen::VectorXd& a, const Eigen::VectorXd& b,
                  double step, Eigen::VectorXd* scratch) {
  const int n = static_cast<int>(std::ceil((b - a).norm() / step));
  if (n < 2) return true;
  std::vector<std::pair<int, int>> queue{{1, n - 1}};
  for (size_t head = 0; head < queue.size(); ++head) {
    const auto [lo, hi] = queue[head];
    const int mid = (lo + hi) / 2;
    *scratch = a + (b - a) * (static_cast<double>(mid) / n);
    if (!checker.Valid(*scratch)) return false;
    if (lo < mid) queue.emplace_back(lo, mid - 1);
    if (mid < hi) queue.emplace_back(mid + 1, hi);
  }
  return true;
}

// Random shortcuts between waypoints, then a pass dropping waypoints whose neighbours see each other.
// Never lengthens the path (triangle inequality).
void Shortcut(ConfigurationChecker& checker, double step, int attempts, Rng& rng,
              std::vector<Eigen::VectorXd>* path) {
  Eigen::VectorXd scratch(checker.model().nq());
  auto& p = *path;
  for (int attempt = 0; attempt < attempts && p.size() > 2; ++attempt) {
    int i = rng.UniformInt(0, static_cast<int>(p.size()) - 1);
    int j = rng.UniformInt(0, static_cast<int>(p.size()) - 1);
    if (i > j) std::swap(i, j);
    if (j - i < 2) continue;
    if (SegmentValid(checker, p[i], p[j], step, &scratch)) p.erase(p.begin() + i + 1, p.begin() + j);
  }
  for (size_t i = 1; i + 1 < p.size();) {
    if (SegmentValid(checker, p[i - 1], p[i + 1], step, &scratch))
      p.erase(p.begin() + static_cast<long>(i));
    else
      ++i;
  }
}

// Inserts waypoints so that no joint moves more than max_step between consecutive ones.
std::vector<Eigen::VectorXd> Interpolate(const std::vector<Eigen::VectorXd>& path, double max_step) {
  std::vector<Eigen::VectorXd> out;
  if (path.empty()) return out;
  out.push_back(path.front());
  for (size_t i = 1; i < path.size(); ++i) {
    const Eigen::VectorXd delta = path[i] - path[i - 1];
    const int n = std::max(1, static_cast<int>(std::ceil(delta.cwiseAbs().maxCoeff() / max_step - 1e-12)));
    for (int k = 1; k < n; ++k) out.push_back(path[i - 1] + delta * (static_cast<double>(k) / n));
    out.push_back(path[i]);
  }
  return out;
}

std::string ContactText(const Contact& c) {
  return c.link + " with " + c.object + (c.self ? " (self)" : "");
}

// Empty if q is within the limits, else "joint right_j3 = 3.2 outside [-3.04, 3.04]".
std::string LimitViolation(const RobotModel& model, const Eigen::VectorXd& q) {
  for (int j = 0; j < model.nq(); ++j) {
    if (q[j] < model.lower()[j] || q[j] > model.upper()[j])
      return "joint " + model.joint_names()[j] + " = " + FormatNumber(q[j]) + " outside [" +
             FormatNumber(model.lower()[j]) + ", " + FormatNumber(model.upper()[j]) + "]";
  }
  return {};
}

void CheckInput(const RobotModel& model, const Eigen::VectorXd& q, const char* which) {
  try {
    model.CheckConfiguration(q);
  } catch (const InputError& e) {
    throw InputError(std::string("PlanPath ") + which + ": " + e.what());
  }
}

// One RRT-Connect query at `resolution`; fills result->status / reason / path (raw tree path).
void RunRrtConnect(ConfigurationChecker& checker, const Eigen::VectorXd& from, const Eigen::VectorXd& to,
                   const PlanOptions& options, double resolution, uint64_t attempt, PlanResult* result,
                   double* longest_valid_segment) {
  const RobotModel& model = checker.model();
  const int nq = model.nq();
  auto space = std::make_shared<ob::RealVectorStateSpace>(nq);
  ob::RealVectorBounds bounds(nq);
  for (int j = 0; j < nq; ++j) {
    bounds.setLow(j, model.lower()[j]);
    bounds.setHigh(j, model.upper()[j]);
  }
  space->setBounds(bounds);
  // Sampler streams keyed by (seed, attempt, allocation index within this call): no process history.
  auto allocations = std::make_shared<std::atomic<uint64_t>>(0);
  const uint64_t seed = options.seed;
  space->setStateSamplerAllocator(
      [seed, attempt, allocations](const ob::StateSpace* s) -> ob::StateSamplerPtr {
        return std::make_shared<WtsStateSampler>(
            s, StreamKey({kPurposePlanSampler, seed, attempt, allocations->fetch_add(1)}));
      });

  auto si = std::make_shared<ob::SpaceInformation>(space);
  si->setStateValidityChecker(std::make_shared<OmplValidityChecker>(si, &checker));
  si->setMotionValidator(std::make_shared<ob::DiscreteMotionValidator>(si));
  si->setStateValidityCheckingResolution(resolution);
  si->setup();
  *longest_valid_segment = space->getLongestValidSegmentLength();

  ob::ScopedState<> start(space), goal(space);
  for (int j = 0; j < nq; ++j) {
    start[j] = from[j];
    goal[j] = to[j];
  }
  const auto t0 = std::chrono::steady_clock::now();
  if (si->checkMotion(start.get(), goal.get())) {  // the straight segment: no tree needed
    result->path = {from, to};
    result->status = PlanStatus::Solved;
    result->plan_ms += MsSince(t0);
    return;
  }
  auto pdef = std::make_shared<ob::ProblemDefinition>(si);
  pdef->setStartAndGoalStates(start, goal);

  auto planner = std::make_shared<og::RRTConnect>(si);
  planner->setProblemDefinition(pdef);
  if (options.range > 0) planner->setRange(options.range);
  planner->setNearestNeighbors<ompl::NearestNeighborsLinear>();  // also runs setup()

  // Deterministic budget first; the clock only as a safety net (checked in the same call, so the budget's
  // verdict never depends on how often OMPL evaluates the condition).
  const long checks_before = checker.checks();
  const auto deadline = t0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                 std::chrono::duration<double>(options.timeout));
  bool out_of_time = false;
  planner->solve(ob::PlannerTerminationCondition([&] {
    if (checker.checks() - checks_before >= options.max_checks) return true;
    out_of_time = std::chrono::steady_clock::now() >= deadline;
    return out_of_time;
  }));
  result->plan_ms += MsSince(t0);

  if (!pdef->hasExactSolution()) {
    result->status = PlanStatus::Timeout;
    result->reason = out_of_time
                         ? "no path found within the " + FormatNumber(options.timeout) +
                               " s safety limit (timing-dependent)"
                         : "no path found within " + std::to_string(options.max_checks) + " validity checks";
    return;
  }
  const auto& states = pdef->getSolutionPath()->as<og::PathGeometric>()->getStates();
  result->path.clear();
  for (const ob::State* s : states)
    result->path.push_back(
        Eigen::Map<const Eigen::VectorXd>(s->as<ob::RealVectorStateSpace::StateType>()->values, nq));
  result->status = PlanStatus::Solved;
}

// Empty if every waypoint of the interpolated path and every segment between them (at `step`) is valid,
// else what failed first.
std::string FirstInvalid(ConfigurationChecker& checker, const std::vector<Eigen::VectorXd>& path,
                         double step) {
  Eigen::VectorXd scratch(checker.model().nq());
  Contact contact;
  for (size_t i = 0; i < path.size(); ++i) {
    if (!checker.Valid(path[i], &contact))
      return "waypoint " + std::to_string(i) + " in collision: " + ContactText(contact);
    if (i > 0 && !SegmentValid(checker, path[i - 1], path[i], step, &scratch))
      return "segment " + std::to_string(i - 1) + "-" + std::to_string(i) + " in collision";
  }
  return {};
}

}  // namespace

PlanResult PlanPath(const RobotModel& model, const CollisionWorld& perceived, const Eigen::VectorXd& from,
                    const Eigen::VectorXd& to, const PlanOptions& options) {
  static std::once_flag quiet;
  std::call_once(quiet, [] { ompl::msg::setLogLevel(ompl::msg::LOG_WARN); });
  std::string why;
  if (!options.IsValid(&why)) throw InputError("PlanOptions: " + why);
  CheckInput(model, from, "start");
  CheckInput(model, to, "goal");

  PlanResult result;
  ConfigurationChecker checker(model, perceived, options.margin);
  auto finish = [&](PlanStatus status, std::string reason) {
    result.status = status;
    result.reason = std::move(reason);
    result.validity_checks = checker.checks();
    if (status != PlanStatus::Solved) result.path.clear();
    return result;
  };

  // Start and goal first: a clear reason beats an OMPL INVALID_START.
  const std::pair<const Eigen::VectorXd*, PlanStatus> ends[] = {{&from, PlanStatus::InvalidStart},
                                                                {&to, PlanStatus::InvalidGoal}};
  for (const auto& [q, status] : ends) {
    const char* which = status == PlanStatus::InvalidStart ? "start" : "goal";
    const std::string limits = LimitViolation(model, *q);
    if (!limits.empty()) return finish(status, std::string(which) + ": " + limits);
    Contact contact;
    if (!checker.Valid(*q, &contact))
      return finish(status, std::string(which) + " in collision: " + ContactText(contact));
  }

  // A few attempts, each at half the previous resolution, in case the interpolated path fails the final check
  // (the tree's edges were checked at the coarser resolution).
  double resolution = options.resolution;
  for (int attempt = 0; attempt <= options.resolution_retries; ++attempt, resolution *= 0.5) {
    double segment = 0;
    result.attempts = attempt + 1;
    RunRrtConnect(checker, from, to, options, resolution, static_cast<uint64_t>(attempt), &result, &segment);
    if (result.status != PlanStatus::Solved) return finish(result.status, result.reason);

    const auto t0 = std::chrono::steady_clock::now();
    // Shortcuts are checked like the tree's edges; the returned path at the finer verify_step.
    if (options.simplify) {
      Rng rng({kPurposeShortcut, options.seed, static_cast<uint64_t>(attempt)});
      Shortcut(checker, segment, options.shortcut_attempts, rng, &result.path);
    }
    const double step = options.verify_step > 0 ? std::min(segment, options.verify_step) : segment;
    std::vector<Eigen::VectorXd> path = Interpolate(result.path, options.max_step);
    path.front() = from;  // exactly the inputs
    path.back() = to;
    const std::string invalid = FirstInvalid(checker, path, step);
    result.simplify_ms += MsSince(t0);
    if (invalid.empty()) {
      result.path = std::move(path);
      return finish(PlanStatus::Solved, "");
    }
    result.reason = "interpolated path invalid: " + invalid;
  }
  return finish(PlanStatus::Failed, result.reason + " (after " +
                                        std::to_string(options.resolution_retries + 1) +
                                        " attempts at finer resolutions)");
}

Trajectory TimeParameterize(const RobotModel& model, const std::vector<Eigen::VectorXd>& path,
                            double velocity_scale) {
  if (!(std::isfinite(velocity_scale) && velocity_scale > 0))
    throw InputError("TimeParameterize: velocity_scale must be > 0, got " + std::to_string(velocity_scale));
  const Eigen::VectorXd& vmax = model.velocity_limits();
  if ((vmax.array() <= 0).any())
    throw InputError("TimeParameterize: " + model.source() + ": a joint velocity limit is <= 0");
  Trajectory trajectory;
  for (size_t i = 0; i < path.size(); ++i) {
    try {
      model.CheckConfiguration(path[i]);
    } catch (const InputError& e) {
      throw InputError("TimeParameterize: waypoint " + std::to_string(i) + ": " + e.what());
    }
    double t = 0;
    if (i > 0) {
      // Slowest joint sets the segment time: max_j |dq_j| / (scale vmax_j).
      const double dt =
          ((path[i] - path[i - 1]).cwiseAbs().array() / (velocity_scale * vmax.array())).maxCoeff();
      t = trajectory.t.back() + dt;
    }
    trajectory.t.push_back(t);
    trajectory.q.push_back(path[i]);
  }
  return trajectory;
}

Eigen::VectorXd Trajectory::At(double time) const {
  if (q.empty()) throw InputError("Trajectory::At: empty trajectory");
  if (!(time > t.front())) return q.front();  // also NaN
  if (time >= t.back()) return q.back();
  const size_t i =
      static_cast<size_t>(std::upper_bound(t.begin(), t.end(), time) - t.begin());  // t[i-1] <= time < t[i]
  const double dt = t[i] - t[i - 1];
  const double s = dt > 0 ? (time - t[i - 1]) / dt : 1.0;
  return q[i - 1] + (q[i] - q[i - 1]) * s;
}

}  // namespace wts
