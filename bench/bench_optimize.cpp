// Start-configuration optimisation: wall time of the 3-start problem (paper eq. 1) on real env-4 / env-6
// observations, Ipopt vs Ceres, per clearance aggregation. A measurement, not a test.
//   ./build/<dir>/bench/bench_optimize                         # env 4 and 6, 10 scenes each, field objective
//   ./build/<dir>/bench/bench_optimize --scenes=20 --objective=graph --verbose
//   ./build/<dir>/bench/bench_optimize --solver=ceres --aggregation=per_pair --ceres-w0=1e6
//   --ceres-iters=1000 (also --env=N, --ceres-ftol=, --ipopt-iters=, --time=SECONDS for both solvers' time
//   caps)
//   --variant=both (default) | baseline | fast: per scene, back to back in the same process (the machine's
//   load cancels in the ratio), `baseline` = value-only objective evaluations and no stall stop (the plain
//   solvers), `fast` = sim's OursOptimizerDefaults() (the gradient computed with every value
//   and kept, Ipopt's stall stop); with both, a `ratio` row gives the median per-scene time ratio fast /
//   baseline and the mean score difference; --variant=self compares `noself` (fast, without the start
//   problem's self-clearance rows) with `self` (fast, with them: the default problem) the same way;
//   --self-single-row makes them one row (StartProblemOptions::self_single_row).
// Per scene: the noisy segmented observation (head + wrist at an initial view, sim's ObserveScene), the
// perceived cuboids as obstacles, 3 viewing configurations as starts (the sampler of the training rollouts),
// and a smooth objective: `field` (KeypointFieldObjective over the observed target and obstacle points, exact
// gradients) or `graph` (the small graph network with random weights through AffordanceObjective<float>;
// only when optimize/ is built with wts::learning). Reported per (env, solver, aggregation): median and p90
// wall time of StartOptimizer::Optimize over the scenes, feasible fraction, mean best score, mean solver
// iterations per start, the number of constraints, and the cost of one objective / constraint evaluation.
// Single thread.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "core/rng.h"
#include "geometry/scene.h"
#include "methods/ours.h"
#include "optimize/affordance_objective.h"
#include "optimize/multi_start.h"
#include "optimize/synthetic_objectives.h"
#include "robot/collision.h"
#include "robot/viewing.h"
#include "sim/episode.h"

namespace {

using Clock = std::chrono::steady_clock;

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(p * (v.size() - 1) + 0.5))];
}

double Ms(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

std::vector<wts::Vec3> ToVec3(const std::vector<Eigen::Vector3f>& points, size_t max_points) {
  std::vector<wts::Vec3> out;
  const size_t stride = std::max<size_t>(1, points.size() / std::max<size_t>(1, max_points));
  for (size_t i = 0; i < points.size(); i += stride) out.push_back(points[i].cast<double>());
  return out;
}

struct SceneCase {
  int env = 0;
  std::vector<wts::Cuboid> cuboids;
  std::vector<Eigen::Vector3f> target, obstacle;  // W
  wts::Vec3 centroid = wts::Vec3::Zero();
  std::vector<Eigen::VectorXd> starts;
};

struct Row {
  std::vector<double> ms, iterations, scores;  // per scene; scores NaN where no start was feasible
  int feasible = 0, runs = 0, constraints = 0;
  double score_sum = 0, evaluations = 0, gradient_evaluations = 0;  // evaluations: summed per start
  double eval_value_us = 0, eval_objective_us = 0, eval_constraints_us = 0;
};

// The plain solvers (value-only evaluations, no stall stop) and sim's defaults.
wts::StartOptimizerOptions BaselineOptions(wts::StartOptimizerOptions o) {
  o.ipopt.gradient_with_value = false;
  o.ipopt.stall_iterations = 0;
  o.ceres.gradient_with_value = false;
  return o;
}
wts::StartOptimizerOptions FastOptions(wts::StartOptimizerOptions o) {
  const wts::StartOptimizerOptions ours = wts::OursOptimizerDefaults();
  o.ipopt.gradient_with_value = ours.ipopt.gradient_with_value;
  o.ipopt.stall_iterations = ours.ipopt.stall_iterations;
  o.ipopt.stall_tolerance = ours.ipopt.stall_tolerance;
  o.ceres.gradient_with_value = ours.ceres.gradient_with_value;
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  int scenes = 10;
  std::string objective_name = "field";
  bool verbose = false;
  std::string only_solver, only_aggregation, variant = "both";
  bool self_single_row = false;  // --self-single-row: StartProblemOptions::self_single_row
  std::vector<int> envs = {4, 6};
  wts::StartOptimizerOptions base;  // defaults, with a few solver settings overridable for tuning
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--self-single-row") == 0)
      self_single_row = true;
    else if (std::strncmp(argv[i], "--scenes=", 9) == 0)
      scenes = std::atoi(argv[i] + 9);
    else if (std::strncmp(argv[i], "--objective=", 12) == 0)
      objective_name = argv[i] + 12;
    else if (std::strncmp(argv[i], "--env=", 6) == 0)
      envs = {std::atoi(argv[i] + 6)};
    else if (std::strcmp(argv[i], "--verbose") == 0)
      verbose = true;
    else if (std::strncmp(argv[i], "--ceres-w0=", 11) == 0)
      base.ceres.initial_weight = std::atof(argv[i] + 11);
    else if (std::strncmp(argv[i], "--ceres-iters=", 14) == 0)
      base.ceres.max_iterations = std::atoi(argv[i] + 14);
    else if (std::strncmp(argv[i], "--ceres-ftol=", 13) == 0)
      base.ceres.function_tolerance = std::atof(argv[i] + 13);
    else if (std::strcmp(argv[i], "--ceres-dogleg") == 0)
      base.ceres.dogleg = true;
    else if (std::strncmp(argv[i], "--ipopt-iters=", 14) == 0)
      base.ipopt.max_iterations = std::atoi(argv[i] + 14);
    else if (std::strncmp(argv[i], "--time=", 7) == 0)
      base.ipopt.max_time_s = base.ceres.max_time_s = std::atof(argv[i] + 7);
    else if (std::strncmp(argv[i], "--solver=", 9) == 0)
      only_solver = argv[i] + 9;
    else if (std::strncmp(argv[i], "--variant=", 10) == 0)
      variant = argv[i] + 10;
    else if (std::strncmp(argv[i], "--aggregation=", 14) == 0)
      only_aggregation = argv[i] + 14;
    else {
      std::fprintf(stderr, "bench_optimize: unknown argument %s\n", argv[i]);
      return 2;
    }
  }
  if (variant != "both" && variant != "baseline" && variant != "fast" && variant != "self") {
    std::fprintf(stderr, "bench_optimize: --variant must be both, baseline, fast or self\n");
    return 2;
  }
  std::vector<std::string> variants;
  if (variant == "self") {
    variants = {"noself", "self"};
  } else {
    if (variant != "fast") variants.push_back("baseline");
    if (variant != "baseline") variants.push_back("fast");
  }
  if (objective_name != "field" && objective_name != "graph") {
    std::fprintf(stderr, "bench_optimize: --objective must be field or graph\n");
    return 2;
  }
  wts::RobotModel model = wts::RobotModel::Shipped("sawyer");
  model.X_WB = wts::RobotBasePose();

  // ---- scenes: observation, cuboids, viewing starts ----
  std::vector<SceneCase> cases;
  for (int env : envs) {
    int made = 0;
    for (int s = 0; made < scenes && s < 4 * scenes; ++s) {
      const uint64_t seed = wts::TrainSceneSeed(1, env, wts::Task::Grasp, s);
      wts::Scene scene;
      try {
        scene = wts::GenerateScene(wts::EnvSpec{.type = env}, seed);
      } catch (const std::exception&) {
        continue;
      }
      const wts::TrueWorld world(scene);
      const wts::EpisodeOptions eo = wts::DefaultEpisodeOptions(env, wts::Task::Grasp);
      const wts::InitialObservation init =
          wts::ObserveScene(model, world, eo, false, wts::StreamKey({seed, 77}));
      if (!init.ok) continue;
      SceneCase c;
      c.env = env;
      c.cuboids = init.observation.cuboids;
      c.target = init.observation.cloud.Points(wts::Role::Target);
      c.obstacle = init.observation.cloud.Points(wts::Role::Obstacle);
      const auto structure = init.observation.cloud.Points(wts::Role::Structure);
      c.obstacle.insert(c.obstacle.end(), structure.begin(), structure.end());
      for (const auto& p : c.target) c.centroid += p.cast<double>();
      c.centroid /= static_cast<double>(c.target.size());
      const wts::CollisionWorld perceived = wts::CollisionWorld::FromObservation(c.cuboids, nullptr);
      wts::RobotCollider collider(model, perceived);
      wts::ViewingOptions viewing = eo.viewing;
      viewing.occluders = c.cuboids;
      wts::Rng rng({seed, 78});
      c.starts = wts::SampleViewingConfigurations(model, collider, c.target, 3, rng, viewing);
      if (c.starts.empty()) continue;
      cases.push_back(std::move(c));
      ++made;
    }
  }
  std::printf(
      "objective %s, %zu scenes over %zu env(s), 3 viewing starts each (fewer if the sampler found fewer), "
      "1 thread\n",
      objective_name.c_str(), cases.size(), envs.size());
  std::printf("%-4s %-6s %-19s %-8s %5s %10s %9s %9s %8s %8s %8s %8s %8s %8s %8s\n", "env", "solver",
              "aggregation", "variant", "m", "median_ms", "p90_ms", "feasible", "score", "iters/st",
              "evals/st", "grads/st", "fv_us", "f_us", "c_us");

  const wts::ViewingOptions viewing_defaults = wts::DefaultEpisodeOptions(4, wts::Task::Grasp).viewing;
  for (int env : envs) {
    for (const wts::StartSolverType solver : {wts::StartSolverType::Ipopt, wts::StartSolverType::Ceres}) {
      for (const wts::ClearanceAggregation aggregation :
           {wts::ClearanceAggregation::PerPair, wts::ClearanceAggregation::PerCuboidSoftMin}) {
        if (!only_solver.empty() && only_solver != wts::ToString(solver)) continue;
        if (!only_aggregation.empty() && only_aggregation != wts::ToString(aggregation)) continue;
        std::vector<Row> rows(variants.size());
        for (const SceneCase& c : cases) {
          if (c.env != env) continue;
          std::unique_ptr<wts::StartObjective> objective;
          std::unique_ptr<wts::learning::AffordanceModel<float>> network;
          std::unique_ptr<wts::learning::Workspace<float>> ws;
          std::unique_ptr<wts::learning::SceneEncoding<float>> encoding;
          if (objective_name == "graph") {
            wts::learning::ModelConfig config;
            config.dof = model.nq();
            config.num_keypoints = static_cast<int>(model.keypoints().size());
            network = wts::learning::MakeModel<float>(config, 7);
            ws = network->MakeWorkspace();
            const wts::Isometry3 X_BW = model.X_WB.inverse();  // the network sees the base frame
            wts::learning::SceneClouds<float> clouds;
            clouds.target.resize(c.target.size(), 3);
            for (size_t i = 0; i < c.target.size(); ++i)
              clouds.target.row(i) = (X_BW * c.target[i].cast<double>()).cast<float>().transpose();
            clouds.obstacle.resize(c.obstacle.size(), 3);
            for (size_t i = 0; i < c.obstacle.size(); ++i)
              clouds.obstacle.row(i) = (X_BW * c.obstacle[i].cast<double>()).cast<float>().transpose();
            encoding = network->Encode(clouds, *ws);
            objective = std::make_unique<wts::AffordanceObjective<float>>(model, *network, *encoding);
          }
          if (!objective) {
            objective = std::make_unique<wts::KeypointFieldObjective>(model, ToVec3(c.target, 256),
                                                                      ToVec3(c.obstacle, 1024),
                                                                      wts::KeypointFieldObjective::Weights{});
          }
          wts::StartProblemOptions options = wts::StartProblemOptions::WithViewing(viewing_defaults);
          options.aggregation = aggregation;
          options.self_single_row = self_single_row;
          const wts::StartProblem problem(model, *objective, c.cuboids, c.centroid, options);
          wts::StartProblemOptions no_self = options;
          no_self.self_clearance = false;
          const wts::StartProblem problem_no_self(model, *objective, c.cuboids, c.centroid, no_self);
          {  // evaluation costs at the first start (value only, with gradient, constraints with Jacobian)
            wts::StartProblemData data(problem);
            const int reps = objective_name == "graph" ? 20 : 200;
            auto t0 = Clock::now();
            for (int k = 0; k < reps; ++k) problem.Score(c.starts[0], false, &data);
            const double value_us = Ms(t0) * 1e3 / reps;
            t0 = Clock::now();
            for (int k = 0; k < reps; ++k) problem.Score(c.starts[0], true, &data);
            const double objective_us = Ms(t0) * 1e3 / reps;
            t0 = Clock::now();
            for (int k = 0; k < reps; ++k) problem.EvaluateConstraints(c.starts[0], true, &data);
            const double constraints_us = Ms(t0) * 1e3 / reps;
            for (Row& row : rows) {
              row.eval_value_us += value_us;
              row.eval_objective_us += objective_us;
              row.eval_constraints_us += constraints_us;
            }
          }
          if (verbose) {  // how many starts the problem's rows already reject (the sampler's are looser)
            wts::StartProblemData data(problem);
            for (size_t k = 0; k < c.starts.size(); ++k) {
              problem.EvaluateConstraints(c.starts[k], false, &data);
              int worst = -1;
              const double violation = problem.MaxViolation(c.starts[k], data, &worst);
              std::printf("  env %d start %zu: max violation %.4f at %s\n", env, k, violation,
                          problem.ConstraintName(worst).c_str());
            }
          }
          for (size_t v = 0; v < variants.size(); ++v) {
            Row& row = rows[v];
            const wts::StartProblem& p = variants[v] == "noself" ? problem_no_self : problem;
            row.constraints = std::max(row.constraints, p.num_constraints());
            wts::StartOptimizerOptions so =
                variants[v] == "baseline" ? BaselineOptions(base) : FastOptions(base);
            so.solver = solver;
            wts::StartOptimizer optimizer(p, so);
            wts::StartOptimizerSummary summary;
            const auto t0 = Clock::now();
            const wts::StartResult r = optimizer.Optimize(c.starts, &summary);
            row.ms.push_back(Ms(t0));
            ++row.runs;
            row.scores.push_back(summary.best >= 0 ? r.score : std::nan(""));
            if (summary.best >= 0) {
              ++row.feasible;
              row.score_sum += r.score;
            }
            double iterations = 0, evaluations = 0, gradients = 0;
            for (const auto& run : summary.runs) {
              iterations += run.iterations;
              evaluations += run.evaluations;
              gradients += run.gradient_evaluations;
            }
            const double n_runs = static_cast<double>(std::max<size_t>(1, summary.runs.size()));
            row.iterations.push_back(iterations / n_runs);
            row.evaluations += evaluations / n_runs;
            row.gradient_evaluations += gradients / n_runs;
            if (verbose)
              std::printf("  env %d %s %s %s: %s\n", env, wts::ToString(solver), wts::ToString(aggregation),
                          variants[v].c_str(), summary.BriefReport().c_str());
          }
        }
        for (size_t v = 0; v < variants.size(); ++v) {
          const Row& row = rows[v];
          if (row.runs == 0) continue;
          double it = 0;
          for (double x : row.iterations) it += x;
          std::printf(
              "%-4d %-6s %-19s %-8s %5d %10.2f %9.2f %8.0f%% %8.3f %8.1f %8.1f %8.1f %8.1f %8.1f %8.1f\n",
              env, wts::ToString(solver), wts::ToString(aggregation), variants[v].c_str(), row.constraints,
              Percentile(row.ms, 0.5), Percentile(row.ms, 0.9), 100.0 * row.feasible / row.runs,
              row.feasible ? row.score_sum / row.feasible : 0.0, it / row.runs, row.evaluations / row.runs,
              row.gradient_evaluations / row.runs, row.eval_value_us / row.runs,
              row.eval_objective_us / row.runs, row.eval_constraints_us / row.runs);
        }
        if (variants.size() == 2 && rows[0].runs > 0) {  // paired per scene: fast / baseline
          std::vector<double> ratio;
          double score_diff = 0;
          int both = 0;
          for (size_t k = 0; k < rows[0].ms.size(); ++k) {
            ratio.push_back(rows[1].ms[k] / rows[0].ms[k]);
            if (std::isfinite(rows[0].scores[k]) && std::isfinite(rows[1].scores[k])) {
              score_diff += rows[1].scores[k] - rows[0].scores[k];
              ++both;
            }
          }
          const char* a = variants[1].c_str();
          const char* b = variants[0].c_str();
          std::printf(
              "%-4d %-6s %-19s ratio    time %s/%s median %.3f p90 %.3f; score %s - %s "
              "mean %+.4f over %d scenes feasible in both\n",
              env, wts::ToString(solver), wts::ToString(aggregation), a, b, Percentile(ratio, 0.5),
              Percentile(ratio, 0.9), a, b, both ? score_diff / both : 0.0, both);
        }
      }
    }
  }
  return 0;
}
