// wts start --observation DIR --model M.wtsm --out plan.json [--skill grasp|place] [--q Q|home] [--seed S]
//           [--method-key K] [--solver ... --starts ... (as wts eval --method ours)] [--start-self-margin M]
//           [--robot NAME | --urdf FILE]
// The paper's method on a recorded observation (perception/recorded.h, docs/observations.md): the images
// become the segmented cloud, cuboids and occupancy exactly as in simulation (perception/observation.h
// ObserveImages), the start is chosen by Ours (methods/ours.h SelectOursDetailed) with `wts eval`'s defaults,
// and RRT-Connect plans from the current q (--q, else the observation's "q", else home) to it in the
// perceived world. plan.json (written atomically, never over an existing file) holds q*, its logit and p,
// the solver's summary, the path, and every pose it used, each naming its frame.
//
// The method's random stream (which viewing configurations are drawn) is keyed by --seed; --method-key K
// gives the key itself, so that the choice of a `wts demo` episode is reproduced from its exported
// observation (its start.json "method_key").
//
// No start is a result, not an error: plan.json says "ok": false and why ("target_not_visible",
// "optimizer:infeasible", "plan_failed:timeout", ...), exit 0. Bad input is one line, exit 2.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/file_io.h"
#include "core/rng.h"
#include "core/stopwatch.h"
#include "experiments/commands.h"
#include "experiments/flag_checks.h"
#include "experiments/joint_values.h"
#include "experiments/json_values.h"
#include "experiments/ours_defaults.h"
#include "experiments/robot_args.h"
#include "geometry/json_io.h"
#include "methods/learning_data.h"
#include "methods/ours.h"
#include "perception/observation_io.h"
#include "perception/recorded.h"
#include "planning/planner.h"
#include "robot/collision.h"
#include "robot/kinematics.h"
#include "robot/viewing.h"
#include "sim/episode.h"
#include "sim/execution.h"

namespace wts::cli {
namespace fs = std::filesystem;

namespace {

// The method's and the planner's streams under --seed (apart from every episode's: those are keyed by
// scene seeds through StreamKey with other purposes).
constexpr uint64_t kPurposeStartCommand = 0x57A27u, kPurposeStartPlan = 0x9A27u;

struct StartArgs {
  RobotArgs robot;
  std::string observation, model, out, skill, q;
  uint64_t seed = 0;
  std::string method_key;  // "" = from --seed
  OursFlags ours = DefaultOursFlags();
  double start_self_margin = EpisodeOptions{}.start_self_margin;
};

uint64_t ParseKey(const std::string& text) {
  if (text.empty() || text.size() > 20 || text.find_first_not_of("0123456789") != std::string::npos)
    throw InputError("--method-key '" + text + "': expected a decimal unsigned 64-bit number");
  try {
    size_t used = 0;
    const unsigned long long k = std::stoull(text, &used);
    if (used != text.size()) throw std::invalid_argument(text);
    return static_cast<uint64_t>(k);
  } catch (const std::exception&) {
    throw InputError("--method-key '" + text + "': expected a decimal unsigned 64-bit number");
  }
}

// The skill: --skill, else the observation's "task", else the checkpoint's.
std::string SkillOf(const StartArgs& a, const RecordedObservation& rec) {
  if (!a.skill.empty()) {
    if (rec.task && ToString(*rec.task) != a.skill)
      throw InputError("--skill " + a.skill + ": the observation's task is " + ToString(*rec.task));
    return a.skill;
  }
  if (rec.task) return ToString(*rec.task);
  const std::string from_model = LoadModelFile(a.model).Field("skill");
  return from_model.empty() ? "grasp" : from_model;
}

Json CuboidsJsonValue(const std::vector<Cuboid>& cuboids) {
  return Json::parse(CuboidsJson(cuboids)).at("cuboids");
}

void RunStart(const StartArgs& a) {
  const auto t0 = std::chrono::steady_clock::now();
  CheckFileNameText(a.out, "--out");
  if (fs::exists(a.out)) throw InputError("--out " + a.out + ": exists (plan files are never replaced)");
  const RecordedObservation rec = ReadRecordedObservation(a.observation);
  const std::string skill = SkillOf(a, rec);
  const Task task = ParseTask(skill);
  MethodModel method = LoadMethodModel(a.model, skill, a.robot);
  RobotModel robot = std::move(method.robot);
  robot.X_WB = rec.X_FB;  // every pose of the run is in the observation's frame F
  if (!rec.robot.empty() && rec.robot != robot.name())
    throw InputError(a.observation + ": the observation is of robot '" + rec.robot + "', the run's is '" +
                     robot.name() + "' (--robot / --urdf)");
  Eigen::VectorXd q_now;
  if (!a.q.empty()) {
    q_now = ParseQ(robot, a.q, "--q");
  } else if (rec.q.size() > 0) {
    try {
      robot.CheckConfiguration(rec.q);
    } catch (const InputError& e) {
      throw InputError(a.observation + "/observation.json: $.q: " + e.what());
    }
    q_now = rec.q;
  } else {
    q_now = robot.Home();
  }
  if (!robot.WithinLimits(q_now, 1e-9)) throw InputError("the current q is outside the joint limits");
  const OursOptions ours = OursOptionsOf(a.ours);
  EpisodeOptions options = DefaultEpisodeOptions(1, task);
  options.start_self_margin = a.start_self_margin;
  std::string why;
  if (!options.IsValid(&why)) throw InputError("--start-self-margin: " + why);
  const double read_ms = MsSince(t0);

  // The observation as the method sees it in an episode (sim/episode.cpp RunEpisode).
  const auto t1 = std::chrono::steady_clock::now();
  ObserveOptions observe = options.observe;
  observe.build_occupancy = true;
  Observation obs = ObserveImages(rec.views, rec.segments, observe);
  const HeldObject held = DefaultHeld();
  const RobotModel plan_model = PlanningModel(robot, task, held);
  ClearUnseenAroundRobot(plan_model, q_now, options.plan.margin, &obs.cuboids);
  const CollisionWorld perceived =
      CollisionWorld::FromObservation(obs.cuboids, obs.occupancy.get(), CollisionWorld::Occupancy::LeafBoxes);
  const double observe_ms = MsSince(t1);

  const uint64_t key =
      a.method_key.empty() ? StreamKey({a.seed, kPurposeStartCommand}) : ParseKey(a.method_key);
  const auto t2 = std::chrono::steady_clock::now();
  OursDetail detail;
  const size_t target_points = obs.cloud.Count(Role::Target);
  if (target_points == 0) {
    detail.choice.reason = "target_not_visible";
  } else {
    detail =
        SelectOursDetailed(MethodInput{plan_model, obs, perceived, q_now, options, key}, *method.model, ours);
  }
  const double select_ms = MsSince(t2);

  const auto t3 = std::chrono::steady_clock::now();
  PlanResult planned;
  bool has_plan = false;
  if (detail.choice.ok) {
    PlanOptions plan = options.plan;
    plan.seed = StreamKey({key, kPurposeStartPlan});
    planned = PlanPath(plan_model, perceived, q_now, detail.choice.q, plan);
    has_plan = true;
  }
  const double plan_ms = MsSince(t3);
  const bool ok = detail.choice.ok && planned.status == PlanStatus::Solved;
  std::string reason = detail.choice.ok ? "" : detail.choice.reason;
  if (detail.choice.ok && !ok) reason = std::string("plan_failed:") + ToString(planned.status);

  const double nan = std::numeric_limits<double>::quiet_NaN();
  const StartResult* run =
      detail.chosen_run >= 0 ? &detail.summary.runs[static_cast<size_t>(detail.chosen_run)] : nullptr;
  const double logit = run ? run->score : (detail.fallback ? detail.start_logit : nan);
  Json out{{"format", "wts-plan-1"},
           {"ok", ok},
           {"reason", reason},
           {"observation", a.observation},
           {"model", a.model},
           {"robot", robot.name()},
           {"skill", skill},
           {"frame", rec.frame},
           {"joint_names", robot.joint_names()},
           {"q_current", VectorOrNulls(q_now)},
           {"q_start", detail.choice.ok ? VectorOrNulls(detail.choice.q) : Json(nullptr)},
           {"logit", NumberOrNull(logit)},
           {"p", NumberOrNull(detail.choice.ok ? Sigmoid(logit) : nan)},
           {"fallback", detail.fallback},
           {"method_key", std::to_string(key)}};
  out["solver"] = target_points > 0 ? Json::parse(detail.ToJson(ours.optimizer.solver)) : Json(nullptr);
  Json path = Json::array();
  for (const Eigen::VectorXd& q : planned.path) path.push_back(VectorOrNulls(q));
  out["plan"] = Json{{"status", has_plan ? ToString(planned.status) : "not_planned"},
                     {"reason", planned.reason},
                     {"waypoints", path}};
  // Poses, each in F: the base, and at q* the tool frame and the wrist camera's optical frame.
  Json poses{{"frame", rec.frame}, {"base", PoseJson(robot.X_WB)}};
  if (detail.choice.ok) {
    RobotData data(robot);
    ForwardKinematics(robot, &data, detail.choice.q);
    poses["tool_at_start"] = PoseJson(data.X_WL[static_cast<size_t>(robot.tool_link())]);
    poses["wrist_camera_at_start"] = PoseJson(WristCameraPose(robot, data));
  }
  out["poses"] = poses;
  out["perceived"] = Json{{"frame", rec.frame},
                          {"points", obs.cloud.Size()},
                          {"target_points", target_points},
                          {"cuboids", CuboidsJsonValue(obs.cuboids)}};
  out["ms"] = Json{{"read", read_ms},
                   {"observe", observe_ms},
                   {"select", select_ms},
                   {"plan", plan_ms},
                   {"total", MsSince(t0)}};
  WriteFileAtomicNew(a.out, out.dump(1) + "\n");
  Json line{{"out", a.out},
            {"ok", ok},
            {"reason", reason},
            {"q_start", out["q_start"]},
            {"logit", out["logit"]},
            {"waypoints", planned.path.size()},
            {"seconds", MsSince(t0) / 1000.0}};
  std::printf("%s\n", line.dump().c_str());
  std::fflush(stdout);
}

}  // namespace

Runner AddStartCommand(CLI::App& app) {
  auto a = std::make_shared<StartArgs>();
  CLI::App* cmd = app.add_subcommand(
      "start", "the paper's method on a recorded observation: choose the start and plan to it -> plan.json");
  cmd->add_option("--observation", a->observation,
                  "recorded observation folder (observation.json and its images; docs/observations.md)")
      ->required();
  cmd->add_option("--model", a->model, "affordance checkpoint (.wtsm from wts train) of the skill and robot")
      ->required();
  cmd->add_option("--out", a->out, "plan file (JSON); must not exist")->required();
  cmd->add_option("--skill", a->skill, "grasp or place (default: the observation's task, else the model's)")
      ->check(CLI::IsMember({"grasp", "place"}));
  cmd->add_option("--q", a->q,
                  "the robot's current joint values or home (default: the observation's q, "
                  "else home): the plan starts there");
  cmd->add_option("--seed", a->seed, "the method's random stream")->capture_default_str();
  cmd->add_option("--method-key", a->method_key,
                  "the method's stream key itself (a wts demo start.json's method_key; overrides --seed)");
  AddOursFlags(cmd, &a->ours);
  cmd->add_option("--start-self-margin", a->start_self_margin,
                  "m: the start keeps the robot's distant links this far apart (0 = touching only)")
      ->capture_default_str();
  AddRobotOptions(cmd, &a->robot);
  return [a] { RunStart(*a); };
}

}  // namespace wts::cli
