// wts score --model M.wtsm --scene DIR --q q0,...,q6 [--q ... --seed S --double]
// Scores start configurations in a scene written by `wts scene`: the scene is observed exactly as at the
// start of an episode (head + wrist cameras, the paper's noise and segmentation distortion; sim/episode.h
// ObserveScene with DefaultEpisodeOptions of the scene's env and task, noise keyed by --seed, default the
// scene's seed), down-sampled like a training dataset, encoded once, and every --q scored (--q may be
// repeated; write --q=-0.3,... when the first value is negative).
// stdout, one line per --q in order: {"logit", "p", "dlogit_dq": [nq], "target_points", "obstacle_points",
// "robot", "architecture"}, with d logit / d q = J_K(q)^T d logit / d K + the direct q term (geometry's key
// point Jacobians), computed by the optimiser's objective (optimize/affordance_objective.h). --double
// evaluates the checkpoint's (float32) parameters in double precision.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/rng.h"
#include "experiments/commands.h"
#include "learning/model.h"
#include "methods/learning_data.h"
#include "optimize/affordance_objective.h"

namespace wts::cli {
namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

namespace {

struct ScoreArgs {
  std::string model;
  std::string scene;
  std::vector<std::string> q;
  std::string seed;  // empty = the scene's seed
  bool use_double = false;
};

constexpr uint64_t kPurposeScoreObserve = 0x5C0BE;

Eigen::VectorXd ParseQ(const std::string& text, int nq) {
  std::vector<double> values;
  size_t start = 0;
  for (;;) {
    const size_t comma = text.find(',', start);
    const std::string item =
        text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    double x = 0;
    try {
      size_t used = 0;
      x = std::stod(item, &used);
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      throw InputError("--q " + text + ": '" + item + "' is not a number");
    }
    if (!std::isfinite(x)) throw InputError("--q " + text + ": '" + item + "' is not finite");
    values.push_back(x);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  if (static_cast<int>(values.size()) != nq)
    throw InputError("--q: expected " + std::to_string(nq) + " joint values, got " +
                     std::to_string(values.size()));
  return Eigen::Map<const Eigen::VectorXd>(values.data(), static_cast<Eigen::Index>(values.size()));
}

// How far --q may lie outside a joint's limits (rad or m): rounding in a value printed from a limit.
constexpr double kLimitTolerance = 1e-6;

// A configuration the robot cannot take is refused, naming --q and the joint: the model would score it
// (1e308 gives a finite logit) but no start is there.
void CheckWithinLimits(const RobotModel& robot, const Eigen::VectorXd& q, const std::string& text) {
  for (Eigen::Index i = 0; i < q.size(); ++i) {
    if (q[i] >= robot.lower()[i] - kLimitTolerance && q[i] <= robot.upper()[i] + kLimitTolerance) continue;
    char buf[160];
    std::snprintf(buf, sizeof buf, "%g is outside its limits [%g, %g]", q[i], robot.lower()[i],
                  robot.upper()[i]);
    throw InputError("--q " + text + ": joint " + robot.joint_names()[static_cast<size_t>(i)] + ": " + buf);
  }
}

// Encodes the scene once and prints one line per configuration.
template <typename T>
void ScoreAll(const learning::AffordanceModel<T>& model, const learning::SceneClouds<T>& clouds,
              const RobotModel& model_B, const std::vector<Eigen::VectorXd>& qs, const ScoreArgs& a,
              const std::string& robot) {
  const std::unique_ptr<learning::Workspace<T>> ws = model.MakeWorkspace();
  const std::unique_ptr<learning::SceneEncoding<T>> encoding = model.Encode(clouds, *ws);
  const AffordanceObjective<T> objective(model_B, model, *encoding);  // the optimiser's s(q) and ds/dq
  Eigen::VectorXd dlogit_dq;                                          // (nq)
  for (const Eigen::VectorXd& q : qs) {
    const double logit = objective.Evaluate(q, &dlogit_dq);
    if (!std::isfinite(logit) || !dlogit_dq.allFinite())
      throw InputError(a.model + ": non-finite logit or gradient");
    Json j{{"logit", logit}, {"p", 1.0 / (1.0 + std::exp(-logit))}};
    j["dlogit_dq"] = std::vector<double>(dlogit_dq.data(), dlogit_dq.data() + dlogit_dq.size());
    j["target_points"] = clouds.target.rows();
    j["obstacle_points"] = clouds.obstacle.rows();
    j["robot"] = robot;
    j["architecture"] = model.config().architecture;
    std::printf("%s\n", j.dump().c_str());
  }
  std::fflush(stdout);
}

void RunScore(const ScoreArgs& a) {
  ModelFile file = LoadModelFile(a.model);
  const fs::path dir(a.scene);
  if (!fs::is_directory(dir)) throw InputError("--scene " + a.scene + ": no such folder");
  const std::unique_ptr<learning::AffordanceModel<float>> model = std::move(file.model);
  const std::string robot = file.Field("robot").empty() ? std::string("sawyer") : file.Field("robot");
  const RobotModel model_B = LearningRobot(robot, file.KeypointOptions());
  CheckModelFitsRobot(a.model, *model, model_B);
  std::vector<Eigen::VectorXd> qs;
  for (const std::string& text : a.q) {
    qs.push_back(ParseQ(text, model_B.nq()));
    CheckWithinLimits(model_B, qs.back(), text);
  }

  const Scene scene = LoadScene(dir);  // InputError naming scene.json
  uint64_t seed = scene.seed;
  if (!a.seed.empty()) {
    try {
      size_t used = 0;
      seed = std::stoull(a.seed, &used);
      if (used != a.seed.size()) throw std::invalid_argument(a.seed);
    } catch (const std::exception&) {
      throw InputError("--seed " + a.seed + ": expected a non-negative integer");
    }
  }
  learning::SceneClouds<float> clouds;
  try {
    clouds = ObserveSceneClouds(scene, robot, StreamKey({seed, kPurposeScoreObserve}));
  } catch (const InputError& e) {
    throw InputError("--scene " + a.scene + ": " + e.what());
  }
  if (a.use_double) {
    const std::unique_ptr<learning::AffordanceModel<double>> model_d =
        learning::MakeModel<double>(model->config(), 0);
    model_d->parameters() = model->parameters().cast<double>();
    learning::SceneClouds<double> clouds_d;
    clouds_d.target = clouds.target.cast<double>();
    clouds_d.obstacle = clouds.obstacle.cast<double>();
    ScoreAll<double>(*model_d, clouds_d, model_B, qs, a, robot);
  } else {
    ScoreAll<float>(*model, clouds, model_B, qs, a, robot);
  }
}

}  // namespace

Runner AddScoreCommand(CLI::App& app) {
  auto a = std::make_shared<ScoreArgs>();
  CLI::App* cmd =
      app.add_subcommand("score", "score a start configuration in a scene folder (wts scene) with a model");
  cmd->add_option("--model", a->model, "checkpoint (wts train)")->required();
  cmd->add_option("--scene", a->scene, "scene folder written by wts scene")->required();
  cmd->add_option("--q", a->q, "joint values, comma-separated (rad); repeat for more configurations")
      ->required()
      ->take_all()
      ->expected(1)
      ->allow_extra_args(false);
  cmd->add_option("--seed", a->seed, "observation noise seed (default: the scene's seed)");
  cmd->add_flag("--double", a->use_double, "evaluate in double precision (the parameters are float32)");
  return [a] { RunScore(*a); };
}

}  // namespace wts::cli
