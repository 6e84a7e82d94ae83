#include "methods/ours.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>
#include <utility>
#include <vector>

#include "core/error.h"
#include "core/json_writer.h"
#include "core/rng.h"
#include "core/stopwatch.h"
#include "optimize/affordance_objective.h"
#include "optimize/start_problem.h"
#include "perception/point_cloud.h"
#include "robot/collision.h"
#include "robot/kinematics.h"
#include "robot/viewing.h"

namespace wts {
namespace {

constexpr uint64_t kPurposeOursStarts = 0x0525u;  // sub-stream of MethodInput::key for the starts

// Ipopt's linear solver (MUMPS, sequential build) keeps Fortran module state: one Ipopt solve at a time in
// this process. Each solve depends only on its inputs, so results stay independent of the thread count.
std::mutex& IpoptMutex() {
  static std::mutex m;
  return m;
}

}  // namespace

learning::MatrixX3<float> ToBaseFrame(const std::vector<Eigen::Vector3f>& p_W, const Isometry3& X_WB) {
  const Isometry3 X_BW = X_WB.inverse();
  const Eigen::Matrix3d R_BW = X_BW.linear();
  const Eigen::Vector3d p_BW = X_BW.translation();
  learning::MatrixX3<float> p_B(static_cast<Eigen::Index>(p_W.size()), 3);  // (N, 3)
  for (size_t i = 0; i < p_W.size(); ++i) {
    if (!p_W[i].allFinite()) throw InputError("point " + std::to_string(i) + " of the cloud is not finite");
    p_B.row(static_cast<Eigen::Index>(i)) = (R_BW * p_W[i].cast<double>() + p_BW).cast<float>().transpose();
  }
  return p_B;
}

learning::SceneClouds<float> ModelClouds(const MethodInput& in) {
  SegmentedCloud stored;
  VoxelDownsample(in.observation.cloud, CollectOptions{}.dataset_voxel, &stored);
  learning::SceneClouds<float> clouds;
  clouds.target = ToBaseFrame(PointsOf(stored, {Role::Target}), in.model.X_WB);  // (N_t, 3)
  clouds.obstacle =
      ToBaseFrame(PointsOf(stored, {Role::Obstacle, Role::Structure}), in.model.X_WB);  // (N_o, 3)
  return clouds;
}

StartOptimizerOptions OursOptimizerDefaults() {
  StartOptimizerOptions o;
  o.ipopt.stall_iterations = 5;
  o.ipopt.stall_tolerance = 1e-3;  // logit
  return o;
}

bool OursOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& s) {
    if (why) *why = s;
    return false;
  };
  if (starts < 1 || starts > 1000) return fail("starts must be in 1..1000, got " + std::to_string(starts));
  StartProblemOptions problem;  // start_radius is the problem's option: its rule
  problem.start_radius = start_radius;
  std::string problem_why;
  if (!problem.IsValid(&problem_why)) return fail(problem_why + ", got " + std::to_string(start_radius));
  if (candidates < starts || candidates > 10000)
    return fail("candidates must be in starts.." + std::to_string(10000) + ", got " +
                std::to_string(candidates));
  StartOptimizerOptions o = optimizer;
  o.max_starts = starts;
  std::string inner;
  if (!o.IsValid(&inner)) return fail("optimizer: " + inner);
  return true;
}

OursDetail SelectOursDetailed(const MethodInput& in, const learning::AffordanceModel<float>& model,
                              const OursOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("ours options: " + why);
  OursDetail d;
  d.start_logit = std::numeric_limits<double>::quiet_NaN();
  StartChoice& choice = d.choice;
  const std::vector<Eigen::Vector3f> target_W = in.observation.cloud.Points(Role::Target);
  if (target_W.empty()) {
    choice.reason = "target_not_visible";
    return d;
  }

  // 1. The model's view of the scene, as in the training data (CollectScene): down-sampled, base frame.
  const auto te = std::chrono::steady_clock::now();
  const learning::SceneClouds<float> clouds = ModelClouds(in);
  if (clouds.target.rows() == 0) {
    choice.reason = "target_not_visible";
    return d;
  }
  const std::unique_ptr<learning::Workspace<float>> ws = model.MakeWorkspace();
  const std::unique_ptr<learning::SceneEncoding<float>> encoding = model.Encode(clouds, *ws);
  d.encode_ms = MsSince(te);

  // 2. Starts: viewing configurations free in the perceived world (planner margin), as Naive draws them;
  //    the `starts` best-scoring of `candidates` (ties: the earlier drawn) are optimised from.
  const AffordanceObjective<float> objective(in.model, model, *encoding);
  std::vector<Eigen::VectorXd> drawn =
      SampleViewingStarts(in, target_W, options.candidates, kPurposeOursStarts);
  d.candidates_drawn = static_cast<int>(drawn.size());
  if (drawn.empty()) {
    choice.reason = "no_start_found";
    return d;
  }
  std::vector<double> drawn_logits(drawn.size());
  for (size_t i = 0; i < drawn.size(); ++i) drawn_logits[i] = objective.Evaluate(drawn[i], nullptr);
  std::vector<int> rank(drawn.size());
  for (size_t i = 0; i < rank.size(); ++i) rank[i] = static_cast<int>(i);
  std::stable_sort(rank.begin(), rank.end(), [&](int a, int b) { return drawn_logits[a] > drawn_logits[b]; });
  const size_t kept = std::min(drawn.size(), static_cast<size_t>(options.starts));
  for (size_t i = 0; i < kept; ++i) {
    d.starts.push_back(drawn[static_cast<size_t>(rank[i])]);
    d.start_logits.push_back(drawn_logits[static_cast<size_t>(rank[i])]);
  }
  const std::vector<Eigen::VectorXd>& starts = d.starts;
  d.starts_drawn = static_cast<int>(starts.size());
  // The best drawn start itself: without optimisation, or when no optimised start is usable.
  auto take_best_drawn = [&] {
    choice.ok = true;
    choice.q = starts.front();
    d.start_logit = d.start_logits.front();
  };
  auto fall_back = [&](const std::string& reason) {
    if (!options.fallback_to_start) {
      choice.reason = reason;
      return;
    }
    d.fallback = true;
    d.fallback_reason = reason;
    take_best_drawn();
  };

  if (!options.optimize) {  // ranking only
    d.optimized = false;
    take_best_drawn();
    return d;
  }

  // 3. Maximise the logit from each start (the objective throws InputError for a model of another robot).
  StartProblemOptions po = StartProblemOptions::WithViewing(in.options.viewing);
  po.start_radius = options.start_radius;
  const StartProblem problem(in.model, objective, in.observation.cuboids, Centroid(target_W), po);
  StartOptimizerOptions so = options.optimizer;
  so.max_starts = options.starts;
  StartOptimizer optimizer(problem, so);
  {
    std::unique_lock<std::mutex> lock(IpoptMutex(), std::defer_lock);
    if (so.solver == StartSolverType::Ipopt) lock.lock();
    optimizer.Optimize(starts, &d.summary);
  }

  // 4. The feasible optima, best logit first (ties: the earlier start), checked against the perceived world
  //    (OcTree, self-collision, planner margin) and the view (occlusion, in-image), which the problem omits.
  std::vector<int> order;
  for (int i = 0; i < static_cast<int>(d.summary.runs.size()); ++i)
    if (d.summary.runs[i].feasible) order.push_back(i);
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return d.summary.runs[a].score > d.summary.runs[b].score; });
  RobotCollider collider(in.model, in.perceived, StartCollisionOptions(in.options));
  ViewingOptions viewing = in.options.viewing;
  viewing.occluders = in.observation.cuboids;
  RobotData data(in.model);
  bool any_free = false;
  std::string first_contact;  // of the best optimum in collision: "link:object"
  for (int i : order) {
    const Eigen::VectorXd& q = d.summary.runs[i].q;
    Contact contact;
    if (collider.InCollision(&data, q, &contact)) {  // runs ForwardKinematics at q
      if (first_contact.empty()) first_contact = contact.link + ":" + contact.object;
      continue;
    }
    any_free = true;
    if (!EvaluateView(in.model, data, target_W, viewing).ok) continue;
    d.chosen_run = i;
    d.return_fraction = 1.0;
    choice.ok = true;
    choice.q = q;
    d.start_logit = d.start_logits[static_cast<size_t>(i)];
    return d;
  }
  const std::string reason = d.summary.best < 0 ? std::string("optimizer:") + ToString(d.summary.status)
                             : any_free         ? "optimizer:target_not_in_view"
                                                : "optimizer:perceived_collision";

  // 5. No optimum is usable. Every run began at a start that is free in the perceived world and views the
  //    target, so walk each run back along the straight joint-space segment to its start and keep the point
  //    nearest the optimum that passes the check of step 4 (t = 1 - k / kReturnSteps, k = 1..kReturnSteps;
  //    t = 0 is the start); the best logit over the runs is the start (ties: the earlier run).
  constexpr int kReturnSteps = 8;
  double best_logit = -std::numeric_limits<double>::infinity();
  for (int i = 0; i < static_cast<int>(d.summary.runs.size()); ++i) {
    const Eigen::VectorXd& q_end = d.summary.runs[static_cast<size_t>(i)].q;
    const Eigen::VectorXd& q_start = starts[static_cast<size_t>(i)];
    if (q_end.size() != q_start.size() || !q_end.allFinite()) continue;
    for (int k = 1; k <= kReturnSteps; ++k) {
      const double t = 1.0 - static_cast<double>(k) / kReturnSteps;
      const Eigen::VectorXd q = q_start + t * (q_end - q_start);
      if (collider.InCollision(&data, q)) continue;
      if (!EvaluateView(in.model, data, target_W, viewing).ok) continue;
      const double logit = objective.Evaluate(q, nullptr);
      if (logit > best_logit) {
        best_logit = logit;
        d.chosen_run = i;
        d.return_fraction = t;
        choice.q = q;
        d.start_logit = d.start_logits[static_cast<size_t>(i)];
      }
      break;
    }
  }
  if (d.chosen_run >= 0) {
    choice.ok = true;
    d.returned_reason = reason == "optimizer:perceived_collision" ? reason + ":" + first_contact : reason;
    d.returned_logit = best_logit;
    return d;
  }
  fall_back(reason);
  return d;
}

std::string OursDetail::ToJson(StartSolverType solver) const {
  // The run to report: the chosen one, else the optimizer's pick (the least violating), else none.
  int shown = chosen_run >= 0 ? chosen_run : summary.best;
  if (shown < 0 && !summary.runs.empty()) {
    shown = 0;
    for (int i = 1; i < static_cast<int>(summary.runs.size()); ++i)
      if (summary.runs[i].max_violation < summary.runs[shown].max_violation) shown = i;
  }
  const StartResult* run = shown >= 0 ? &summary.runs[static_cast<size_t>(shown)] : nullptr;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  int iterations_total = 0;
  for (const StartResult& r : summary.runs) iterations_total += r.iterations;
  JsonObjectWriter json;
  json.String("solver", optimized ? wts::ToString(solver) : "none");
  json.String("status", starts_drawn == 0 ? "no_start"
                        : !optimized      ? "not_optimized"
                                          : wts::ToString(summary.status));
  json.String("reason", choice.ok ? summary.reason : choice.reason);
  json.Integer("starts", starts_drawn).Integer("feasible_runs", summary.feasible_runs);
  json.Integer("chosen_run", chosen_run);
  json.Number("logit",
              return_fraction < 1.0 ? returned_logit
              : run                 ? run->score
              : !optimized          ? start_logit
                                    : nan,
              kJsonRoundTrip);
  json.Number("start_logit", start_logit, kJsonRoundTrip);
  json.Number("max_violation", run ? run->max_violation : nan, kJsonRoundTrip);
  json.String("worst_constraint", run ? run->worst_constraint : "");
  json.Integer("iterations", run ? run->iterations : 0).Integer("iterations_total", iterations_total);
  json.Number("solve_ms", summary.ms, kJsonRoundTrip).Number("encode_ms", encode_ms, kJsonRoundTrip);
  json.Number("return_fraction", return_fraction, kJsonRoundTrip).String("returned_reason", returned_reason);
  json.Integer("candidates", candidates_drawn).Bool("fallback", fallback);
  json.String("fallback_reason", fallback_reason);
  return json.Finish();
}

StartSelector SelectOurs(std::shared_ptr<const learning::AffordanceModel<float>> model,
                         const OursOptions& options) {
  if (!model) throw InputError("ours: no affordance model given");
  std::string why;
  if (!options.IsValid(&why)) throw InputError("ours options: " + why);
  return [model = std::move(model), options](const MethodInput& in) {
    OursDetail detail = SelectOursDetailed(in, *model, options);
    detail.choice.detail_json = detail.ToJson(options.optimizer.solver);
    return detail.choice;
  };
}

}  // namespace wts
