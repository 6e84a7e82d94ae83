// wts robot | plan | views: the robot on its own, planning in the perceived world, viewing configurations.
// Every command takes --urdf FILE (default: the shipped Sawyer; --robot panda picks the shipped Panda) and
// prints one JSON document on stdout.
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "core/bounds.h"
#include "core/error.h"
#include "experiments/commands.h"
#include "experiments/flag_checks.h"
#include "experiments/joint_values.h"
#include "experiments/robot_args.h"
#include "geometry/json_io.h"
#include "geometry/scene.h"
#include "perception/cloud_io.h"
#include "perception/observation_io.h"
#include "planning/planner.h"
#include "robot/collision.h"
#include "robot/kinematics.h"
#include "robot/robot_model.h"
#include "robot/viewing.h"
#include "sim/episode.h"

namespace wts::cli {
namespace fs = std::filesystem;

namespace {

// `wts views --count`: each configuration is sampled and stored, so the count bounds time and memory.
constexpr int kMaxViewCount = 10000;

Json VectorJson(const Eigen::VectorXd& v) {
  return Json(std::vector<double>(v.data(), v.data() + v.size()));
}

void Print(const Json& j) {
  std::printf("%s\n", j.dump(1).c_str());
}

// The perceived world `wts scene` wrote: cuboids.json + occupancy.bt. With a robot standing at *q: its unseen
// regions cut back from it, as episodes do (the robot is known free space; sim/episode.h).
CollisionWorld PerceivedWorld(const fs::path& dir, const RobotModel* model = nullptr,
                              const Eigen::VectorXd* q = nullptr, double margin = 0.0) {
  std::vector<Cuboid> cuboids = ReadCuboids(dir / "cuboids.json");
  if (model && q) ClearUnseenAroundRobot(*model, *q, margin, &cuboids);
  const auto tree = ReadOccupancy(dir / "occupancy.bt");
  return CollisionWorld::FromObservation(cuboids, tree.get());
}

// ---- wts robot --------------------------------------------------------------------------------------
struct RobotCommandArgs {
  RobotArgs robot;
  std::string q = "home";
  std::string scene;
};

void RunRobot(const RobotCommandArgs& a) {
  const RobotModel model = LoadRobot(a.robot);
  const Eigen::VectorXd q = ParseQ(model, a.q, "--q");
  RobotData data(model);
  ForwardKinematics(model, &data, q);
  Json frames = Json::object();
  for (size_t i = 0; i < model.links().size(); ++i) frames[model.links()[i].name] = PoseJson(data.X_WL[i]);
  Json keypoints = Json::array();
  for (size_t k = 0; k < model.keypoints().size(); ++k)
    keypoints.push_back({{"name", model.keypoints()[k].name},
                         {"xyz", {data.keypoints_W(0, k), data.keypoints_W(1, k), data.keypoints_W(2, k)}}});
  Json out{{"robot", model.name()},
           {"joints", model.joint_names()},
           {"q", VectorJson(q)},
           {"within_limits", model.WithinLimits(q)},
           {"wrist_camera", PoseJson(WristCameraPose(model, data))},
           {"tool", PoseJson(ToolPose(model, data))},
           {"keypoints", keypoints},
           {"frames", frames}};
  if (!a.scene.empty()) {
    const Scene scene = LoadScene(a.scene);
    RobotCollider collider(model, CollisionWorld::FromScene(scene));
    Contact contact;
    const bool hit = collider.InCollision(data, &contact);
    out["collides"] = hit;
    if (hit) out["contact"] = {{"link", contact.link}, {"object", contact.object}, {"self", contact.self}};
  }
  Print(out);
}

// ---- wts plan ---------------------------------------------------------------------------------------
struct PlanCommandArgs {
  RobotArgs robot;
  std::string scene, from = "home", to;
  PlanOptions options;
};

void RunPlan(const PlanCommandArgs& a) {
  const RobotModel model = LoadRobot(a.robot);
  const Eigen::VectorXd from = ParseQ(model, a.from, "--from");
  const Eigen::VectorXd to = ParseQ(model, a.to, "--to");
  std::string why;
  if (!a.options.IsValid(&why)) throw InputError(why);
  const PlanResult r =
      PlanPath(model, PerceivedWorld(a.scene, &model, &from, a.options.margin), from, to, a.options);
  Json path = Json::array();
  for (const Eigen::VectorXd& q : r.path) path.push_back(VectorJson(q));
  Print(Json{{"status", ToString(r.status)},
             {"reason", r.reason},
             {"path", path},
             {"plan_ms", r.plan_ms},
             {"simplify_ms", r.simplify_ms},
             {"validity_checks", r.validity_checks}});
}

// ---- wts views --------------------------------------------------------------------------------------
struct ViewsCommandArgs {
  RobotArgs robot;
  std::string scene;
  int count = 5;
  uint64_t seed = 0;
  std::string world = "true";
};

void RunViews(const ViewsCommandArgs& a) {
  const RobotModel model = LoadRobot(a.robot);
  const fs::path dir(a.scene);
  // The target as the robot sees it: the segmented target points of the scene's observation.
  const SegmentedCloud cloud = ReadCloudPly(dir / "cloud.ply");
  const std::vector<Eigen::Vector3f> target = cloud.Points(Role::Target);
  const CollisionWorld world =
      a.world == "true" ? CollisionWorld::FromScene(LoadScene(dir)) : PerceivedWorld(dir);
  // In the perceived world use the planner's safety margin, so a configuration found here is a valid goal.
  CollisionOptions collision;
  collision.margin = a.world == "perceived" ? PlanOptions{}.margin : 0.0;
  RobotCollider collider(model, world, collision);
  Rng rng({a.seed, 0x71E3});
  const auto configs = SampleViewingConfigurations(model, collider, target, a.count, rng);
  RobotData data(model);
  ViewingOptions options;
  Json list = Json::array();
  for (const Eigen::VectorXd& q : configs) {
    ForwardKinematics(model, &data, q);
    const ViewQuality v = EvaluateView(model, data, target, options);
    list.push_back({{"q", VectorJson(q)},
                    {"distance", v.distance},
                    {"axis_angle_deg", v.axis_angle_deg},
                    {"in_image", v.in_image}});
  }
  Print(Json{{"robot", model.name()},
             {"world", a.world},
             {"requested", a.count},
             {"found", configs.size()},
             {"configurations", list}});
}

}  // namespace

Runner AddRobotCommand(CLI::App& app) {
  auto a = std::make_shared<RobotCommandArgs>();
  CLI::App* cmd =
      app.add_subcommand("robot", "forward kinematics, key points, wrist camera pose, collision of q");
  AddRobotOptions(cmd, &a->robot);
  cmd->add_option("--q", a->q, "joint values q0,...,q6 or 'home'")->capture_default_str();
  cmd->add_option("--scene", a->scene, "scene folder: also report whether q collides with its true scene");
  return [a] { RunRobot(*a); };
}

Runner AddPlanCommand(CLI::App& app) {
  auto a = std::make_shared<PlanCommandArgs>();
  CLI::App* cmd = app.add_subcommand("plan", "RRT-Connect from --from to --to in a scene's perceived world");
  AddRobotOptions(cmd, &a->robot);
  cmd->add_option("--scene", a->scene,
                  "scene folder written by `wts scene` (uses cuboids.json, occupancy.bt)")
      ->required();
  cmd->add_option("--from", a->from, "start q0,...,q6 or 'home'")->capture_default_str();
  cmd->add_option("--to", a->to, "goal q0,...,q6 or 'home'")->required();
  cmd->add_option("--max-checks", a->options.max_checks,
                  "planning budget: validity checks per RRT-Connect run")
      ->capture_default_str();
  cmd->add_option("--timeout", a->options.timeout, "wall-clock safety limit per run (s)")
      ->capture_default_str();
  cmd->add_option("--margin", a->options.margin, "safety margin around the robot (m)")
      ->capture_default_str()
      ->check(RealIn(0.0, kMaxMargin, "[]"));
  cmd->add_option("--seed", a->options.seed, "planner seed")->capture_default_str();
  return [a] { RunPlan(*a); };
}

Runner AddViewsCommand(CLI::App& app) {
  auto a = std::make_shared<ViewsCommandArgs>();
  CLI::App* cmd = app.add_subcommand("views", "viewing configurations: the wrist camera looks at the target");
  AddRobotOptions(cmd, &a->robot);
  cmd->add_option("--scene", a->scene, "scene folder written by `wts scene`")->required();
  cmd->add_option("--count", a->count, "how many configurations")
      ->capture_default_str()
      ->check(CLI::Range(0, kMaxViewCount));
  cmd->add_option("--seed", a->seed, "sampling seed")->capture_default_str();
  cmd->add_option("--world", a->world, "collision world: true (the scene) or perceived (cuboids + OcTree)")
      ->capture_default_str()
      ->check(CLI::IsMember({"true", "perceived"}));
  return [a] { RunViews(*a); };
}

}  // namespace wts::cli
