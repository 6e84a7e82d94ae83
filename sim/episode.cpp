// Episodes (observe, select, plan, execute, skill, judge) and training rollouts (see episode.h).
// This file instantiates OctoMap's writeBinaryData, whose header prints progress to stderr unless NDEBUG
// or OCTOMAP_NODEBUGOUT is defined (perception/CMakeLists.txt defines it for the occupancy writer): stderr
// is for errors, in the debug-sanitize build too.
#define OCTOMAP_NODEBUGOUT
#include "sim/episode.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <span>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "core/error.h"
#include "core/json_writer.h"
#include "core/rng.h"
#include "core/stopwatch.h"
#include "robot/kinematics.h"

namespace wts {
namespace {

constexpr uint64_t kPurposeTrainScene = 0x7A11u, kPurposeEvalScene = 0xE7A1u, kPurposeObserve = 0x0B5Eu,
                   kPurposeView = 0x71E3u, kPurposeSelect = 0x5E1Eu, kPurposePlan = 0x91A2u,
                   kPurposeSkill = 0x5C11u, kPurposeStarts = 0x57A2u, kPurposeAway = 0xA3A1u;
constexpr uint64_t kBit63 = 1ull << 63;

constexpr JsonNumberFormat kFixed4{true, 4};  // "%.4f": result lines and collection settings

}  // namespace

std::unique_ptr<Skill> MakeScriptedSkill(const RobotModel& model, const EpisodeOptions& options,
                                         const HeldObject& held) {
  ScriptedSkillOptions s = WithRobotGripper(model, options.skill);
  if (options.env.task == Task::Grasp) return MakeScriptedGraspSkill(s);
  s.held_bounds_T = HeldBoundsT(held);
  return MakeScriptedPlaceSkill(s);
}

std::unique_ptr<Skill> MakeEpisodeSkill(const RobotModel& model, const EpisodeOptions& options,
                                        const HeldObject& held) {
  if (!options.skill_factory) return MakeScriptedSkill(model, options, held);
  std::unique_ptr<Skill> skill = options.skill_factory(model, options, held);
  if (!skill) throw InputError("skill " + options.skill_name + ": the factory made no skill");
  return skill;
}

RobotModel TaskModel(const RobotModel& model, Task task, const HeldObject& held) {
  RobotModel m = model;
  if (task == Task::Place) m.SetFingerOpening(std::min(held.width, m.max_finger_opening()));
  return m;
}

RobotModel PlanningModel(const RobotModel& model, Task task, const HeldObject& held) {
  RobotModel m = TaskModel(model, task, held);
  if (task != Task::Place) return m;
  const Eigen::AlignedBox3d box = HeldBoundsT(held);  // in the tool frame = the tool link's frame
  LinkShape shape;
  shape.type = ShapeType::Box;
  shape.size = box.sizes();
  shape.X_LS = Isometry3::Identity();
  shape.X_LS.translation() = box.center();
  m.AttachShape(m.tool_link(), shape, m.gripper_links());
  return m;
}

bool HomeIsClear(const RobotModel& model, const Scene& scene, double clearance) {
  const CollisionWorld world = CollisionWorld::FromScene(scene);
  CollisionOptions c;
  c.margin = clearance;
  c.self_collision = false;
  RobotCollider collider(model, world, c);
  RobotData data(model);
  return !collider.InCollision(&data, model.Home());
}

int ClearUnseenAroundRobot(const RobotModel& model, const Eigen::VectorXd& q, double margin,
                           std::vector<Cuboid>* cuboids) {
  constexpr double kStep = 0.01;
  CollisionOptions c;
  c.margin = margin + kStep;
  c.self_collision = false;
  RobotData data(model);
  ForwardKinematics(model, &data, q);
  const Vec3 base = model.X_WB.translation();
  auto hits = [&](const Cuboid& box) {
    const CollisionWorld world = CollisionWorld::FromObservation({box}, nullptr);
    RobotCollider collider(model, world, c);
    return collider.InCollision(data);
  };
  int changed = 0;
  std::vector<Cuboid> kept;
  kept.reserve(cuboids->size());
  for (Cuboid& box : *cuboids) {
    if (box.segment != 0 || !hits(box)) {
      kept.push_back(box);
      continue;
    }
    ++changed;
    // The footprint axis most along the direction from the robot to the region; its face on the robot's side.
    const Eigen::Vector2d to = (box.X_WB.translation() - base).head<2>();
    int k = 0;
    double best = -1;
    for (int a = 0; a < 2; ++a) {
      const double along = std::abs(box.X_WB.linear().col(a).head<2>().dot(to));
      if (along > best) best = along, k = a;
    }
    const Vec3 away =
        box.X_WB.linear().col(k) * (box.X_WB.linear().col(k).head<2>().dot(to) >= 0 ? 1.0 : -1.0);
    bool clear = false;
    while (box.half_extents[k] > kStep) {
      box.half_extents[k] -= 0.5 * kStep;
      box.X_WB.translation() += 0.5 * kStep * away;
      if (!hits(box)) {
        clear = true;
        break;
      }
    }
    if (clear) kept.push_back(box);
  }
  *cuboids = std::move(kept);
  return changed;
}

std::vector<Eigen::Vector3f> PointsOf(const SegmentedCloud& cloud, std::initializer_list<Role> roles) {
  std::vector<Eigen::Vector3f> out;
  for (size_t i = 0; i < cloud.Size(); ++i)
    if (std::find(roles.begin(), roles.end(), cloud.labels[i]) != roles.end()) out.push_back(cloud.points[i]);
  return out;
}

Vec3 Centroid(const std::vector<Eigen::Vector3f>& points) {
  Vec3 c = Vec3::Zero();
  for (const auto& p : points) c += p.cast<double>();
  return points.empty() ? c : Vec3(c / static_cast<double>(points.size()));
}

uint64_t TrainSceneSeed(uint64_t seed, int env, Task task, int scene_index) {
  return StreamKey({seed, kPurposeTrainScene, static_cast<uint64_t>(env), static_cast<uint64_t>(task),
                    static_cast<uint64_t>(scene_index)}) &
         ~kBit63;
}

uint64_t EvalSceneSeed(uint64_t seed, int env, Task task, int episode, int attempt) {
  return StreamKey({seed, kPurposeEvalScene, static_cast<uint64_t>(env), static_cast<uint64_t>(task),
                    static_cast<uint64_t>(episode), static_cast<uint64_t>(attempt)}) |
         kBit63;
}

bool EpisodeOptions::IsValid(std::string* why) const {
  std::string k;
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!env.IsValid(&k)) return fail("env: " + k);
  if (!execution.IsValid(&k)) return fail("execution: " + k);
  if (!skill.IsValid(&k)) return fail("skill: " + k);
  if (!viewing.IsValid(&k)) return fail("viewing: " + k);
  if (!plan.IsValid(&k)) return fail("plan: " + k);
  if (head_width < 8 || head_height < 8 || wrist_width < 8 || wrist_height < 8)
    return fail("camera resolutions must be at least 8 x 8");
  if (max_scene_attempts < 1) return fail("max_scene_attempts must be >= 1");
  if (!(home_clearance >= 0.0) || !std::isfinite(home_clearance))
    return fail("home_clearance must be >= 0 and finite");
  if (!(start_self_margin >= 0.0 && start_self_margin <= 0.2))
    return fail("start_self_margin must be in [0, 0.2] m");
  if (select_attempts < 1) return fail("select_attempts must be >= 1");
  return true;
}

EpisodeOptions DefaultEpisodeOptions(int env, Task task) {
  EpisodeOptions o;
  o.env.type = env;
  o.env.task = task;
  o.observe.noise.model = NoiseModel::Kinect;
  o.execution.noise.model = NoiseModel::Kinect;
  o.observe.threads = 1;      // parallelism is over episodes
  if (task == Task::Place) {  // the held box reaches ~10 cm ahead of the fingers: view from further back
    o.viewing.min_distance = 0.35;
    o.viewing.max_distance = 0.55;
  }
  return o;
}

InitialObservation ObserveScene(const RobotModel& model, const TrueWorld& world,
                                const EpisodeOptions& options, bool build_occupancy, uint64_t key) {
  const auto t0 = std::chrono::steady_clock::now();
  InitialObservation out;
  const DepthCamera head = RobotHeadCamera(model, options.head_width, options.head_height);
  ObserveOptions first = options.observe;
  first.build_occupancy = false;
  const Observation head_only = Observe(world.raycaster(), {head}, first, StreamKey({key, 1}));
  const std::vector<Eigen::Vector3f> target = head_only.cloud.Points(Role::Target);
  if (!target.empty()) {
    RobotCollider collider(model, world.collision());
    Rng rng({key, kPurposeView});
    ViewingOptions viewing = options.viewing;
    viewing.wrist_width = options.wrist_width;
    viewing.wrist_height = options.wrist_height;
    viewing.occluders = head_only.cuboids;
    const auto views = SampleViewingConfigurations(model, collider, target, 1, rng, viewing);
    if (!views.empty()) out.q_view = views.front();
  }
  std::vector<DepthCamera> cameras = {head};
  if (out.q_view.size() > 0) {
    RobotData data(model);
    ForwardKinematics(model, &data, out.q_view);
    cameras.push_back(RobotWristCamera(model, data, options.wrist_width, options.wrist_height));
  }
  ObserveOptions observe = options.observe;
  observe.build_occupancy = build_occupancy;
  out.observation = Observe(world.raycaster(), cameras, observe, StreamKey({key, 2}));
  const size_t seen = out.observation.cloud.Count(Role::Target);
  out.ok = seen > 0;
  if (!out.ok) out.reason = "target_not_visible";
  out.ms = MsSince(t0);
  return out;
}

CollisionOptions StartCollisionOptions(const EpisodeOptions& options) {
  CollisionOptions c;
  c.margin = options.plan.margin;
  c.self_margin = options.start_self_margin;
  return c;
}

std::vector<Eigen::VectorXd> SampleViewingStarts(const MethodInput& in,
                                                 const std::vector<Eigen::Vector3f>& target_W, int count,
                                                 uint64_t purpose) {
  RobotCollider collider(in.model, in.perceived, StartCollisionOptions(in.options));
  Rng rng({in.key, purpose});
  ViewingOptions viewing = in.options.viewing;
  viewing.occluders = in.observation.cuboids;  // the camera must see the target past the known obstacles
  return SampleViewingConfigurations(in.model, collider, target_W, count, rng, viewing);
}

std::string EpisodeResult::ToJson() const {
  JsonObjectWriter json;
  json.String("method", method)
      .Integer("env", env)
      .String("task", ToString(task))
      .Integer("episode", episode);
  json.Integer("scene_seed", scene_seed)
      .Integer("scene_attempts", scene_attempts)
      .String("target_kind", target_kind);
  json.Bool("success", success).String("reason", reason);
  json.Numbers("q_start", std::span<const double>(q_start.data(), static_cast<size_t>(q_start.size())),
               kFixed4);
  if (!method_detail.empty()) json.Raw("method_detail", method_detail);
  if (!judge_detail.empty()) json.Raw("judge", judge_detail);
  if (!plan_detail.empty()) json.String("plan_detail", plan_detail);
  json.Integer("skill_steps", skill_steps).Integer("path_waypoints", path_waypoints);
  JsonObjectWriter ms;
  ms.Number("validate", validate_ms, kFixed4).Number("observe", observe_ms, kFixed4);
  ms.Number("select", select_ms, kFixed4).Number("plan", plan_ms, kFixed4).Number("path", path_ms, kFixed4);
  ms.Number("skill", skill_ms, kFixed4).Number("judge", judge_ms, kFixed4).Number("total", total_ms, kFixed4);
  return json.Raw("ms", ms.Finish()).Finish();
}

namespace {

// PrepareEpisode with the planning model given (RunEpisode has it already); options and episode checked.
PreparedEpisode Prepare(const RobotModel& model, const RobotModel& plan_model, const EpisodeOptions& options,
                        uint64_t seed, int episode) {
  PreparedEpisode p;
  // 1. An oracle-validated evaluation scene.
  p.scene = std::make_unique<Scene>();
  Scene& scene = *p.scene;
  const auto tv = std::chrono::steady_clock::now();
  for (int attempt = 0; attempt < options.max_scene_attempts && !p.valid; ++attempt) {
    p.scene_attempts = attempt + 1;
    p.scene_seed = EvalSceneSeed(seed, options.env.type, options.env.task, episode, attempt);
    scene = GenerateScene(options.env, p.scene_seed);
    if (!options.validate_scenes) {
      p.valid = true;
      break;
    }
    // The robot stands at home in the real scene: a scene whose furniture overlaps it cannot exist, and one
    // within the planner's margin of it cannot be planned in (EpisodeOptions::home_clearance).
    if (!HomeIsClear(plan_model, scene, options.home_clearance)) continue;
    p.valid = ValidateScene(scene, model, options.oracle).feasible;
  }
  p.validate_ms = MsSince(tv);
  p.target_kind = scene.Target().kind;
  p.key = StreamKey({seed, static_cast<uint64_t>(options.env.type), static_cast<uint64_t>(options.env.task),
                     static_cast<uint64_t>(episode)});
  if (!p.valid) {
    p.reason = "no_valid_scene";
    return p;
  }

  // 2. Observe (head + wrist at an initial view); the parked robot's surroundings are known free space.
  p.world = std::make_unique<TrueWorld>(scene);
  p.init = ObserveScene(model, *p.world, options, true, StreamKey({p.key, kPurposeObserve}));
  ClearUnseenAroundRobot(plan_model, model.Home(), options.plan.margin, &p.init.observation.cuboids);
  p.observe_ms = p.init.ms;
  if (!p.init.ok) {
    p.reason = p.init.reason;
    return p;
  }
  p.perceived = std::make_unique<CollisionWorld>(CollisionWorld::FromObservation(
      p.init.observation.cuboids, p.init.observation.occupancy.get(), CollisionWorld::Occupancy::LeafBoxes));
  return p;
}

void CheckEpisode(const EpisodeOptions& options, int episode) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("episode options: " + why);
  if (episode < 0) throw InputError("episode index " + std::to_string(episode) + " is negative");
}

}  // namespace

PreparedEpisode PrepareEpisode(const RobotModel& model, const EpisodeOptions& options, uint64_t seed,
                               int episode) {
  CheckEpisode(options, episode);
  return Prepare(model, PlanningModel(model, options.env.task, DefaultHeld()), options, seed, episode);
}

uint64_t EpisodePlanSeed(uint64_t episode_key) {
  return StreamKey({episode_key, kPurposePlan});
}

uint64_t EpisodeSkillKey(uint64_t episode_key, uint64_t salt) {
  return salt == 0 ? StreamKey({episode_key, kPurposeSkill}) : StreamKey({episode_key, kPurposeSkill, salt});
}

EpisodeResult RunEpisode(const std::string& method, const StartSelector& select, const RobotModel& model,
                         const EpisodeOptions& options, uint64_t seed, int episode, EpisodeTrace* trace) {
  CheckEpisode(options, episode);
  const auto t0 = std::chrono::steady_clock::now();
  EpisodeResult r;
  r.method = method;
  r.env = options.env.type;
  r.task = options.env.task;
  r.episode = episode;
  auto done = [&](bool ok, std::string reason) {
    r.success = ok;
    r.reason = std::move(reason);
    r.total_ms = MsSince(t0);
    return r;
  };
  const HeldObject held = DefaultHeld();
  const RobotModel task_model = TaskModel(model, options.env.task, held);
  const RobotModel plan_model = PlanningModel(model, options.env.task, held);

  // 1. An oracle-validated evaluation scene, 2. its initial observation (Prepare).
  const PreparedEpisode prepared = Prepare(model, plan_model, options, seed, episode);
  r.scene_attempts = prepared.scene_attempts;
  r.scene_seed = prepared.scene_seed;
  r.validate_ms = prepared.validate_ms;
  r.target_kind = prepared.target_kind;
  if (trace) {
    trace->has_scene = true;
    trace->scene = *prepared.scene;
  }
  if (!prepared.valid) return done(false, prepared.reason);
  const uint64_t key = prepared.key;
  const TrueWorld& world = *prepared.world;
  const InitialObservation& init = prepared.init;
  const Eigen::VectorXd q_home = model.Home();
  r.observe_ms = prepared.observe_ms;
  if (trace) {
    trace->segments = world.raycaster().Segments();
    trace->observed = true;
    trace->views = init.observation.views;
    trace->cloud = init.observation.cloud;
    trace->cuboids = init.observation.cuboids;
    if (init.observation.occupancy)
      trace->occupancy = std::make_shared<const octomap::OcTree>(*init.observation.occupancy);
    trace->q_view = init.q_view;
  }
  if (!init.ok) return done(false, init.reason);

  // 3. Choose where to start.
  const CollisionWorld& perceived = *prepared.perceived;
  const auto ts = std::chrono::steady_clock::now();
  const StartChoice choice = select(MethodInput{plan_model, init.observation, perceived, q_home, options,
                                                StreamKey({key, kPurposeSelect})});
  r.select_ms = MsSince(ts);
  r.method_detail = choice.detail_json;
  if (!choice.ok) return done(false, choice.reason.empty() ? "no_start_found" : choice.reason);
  r.q_start = choice.q;

  // 4. Plan home -> start in the perceived world (with the held object for place).
  PlanOptions plan = options.plan;
  plan.seed = EpisodePlanSeed(key);
  const PlanResult planned = PlanPath(plan_model, perceived, q_home, choice.q, plan);
  r.plan_ms = planned.plan_ms + planned.simplify_ms;
  if (trace) {
    trace->q_home = q_home;
    trace->planned = true;
    trace->plan = planned;
  }
  if (planned.status != PlanStatus::Solved) {
    r.plan_detail = planned.reason;
    return done(false, std::string("plan_failed:") + ToString(planned.status));
  }
  r.path_waypoints = static_cast<long>(planned.path.size());

  // 5. Execute the path and 6. the skill on the true world; the judges decide.
  Executor executor(task_model, world, options.env.task, options.env.task == Task::Place ? &held : nullptr,
                    options.execution);
  const StageResult path = executor.ExecutePath(planned.path);
  r.path_ms = path.ms;
  if (trace && !path.ok) trace->contact = path.contact;
  if (!path.ok) return done(false, path.reason);
  const std::unique_ptr<Skill> skill = MakeEpisodeSkill(model, options, held);
  const StageResult run =
      executor.RunSkill(*skill, path.q_final, EpisodeSkillKey(key), trace ? &trace->skill_q : nullptr);
  if (trace && !run.ok) trace->contact = run.contact;
  r.skill_ms = run.ms - run.judge_ms;
  r.judge_ms = run.judge_ms;
  r.judge_detail = run.judge_detail;
  r.skill_steps = run.steps;
  return done(run.ok, run.ok ? "success" : run.reason);
}

// ---- rollouts ------------------------------------------------------------------------------------------
bool CollectOptions::IsValid(std::string* why) const {
  if (!episode.IsValid(why)) return false;
  auto fail = [&](const char* m) {
    if (why) *why = m;
    return false;
  };
  if (configs_per_scene < 0) return fail("configs_per_scene must be >= 0");
  if (!(extra_negative_fraction >= 0 && extra_negative_fraction <= 10))
    return fail("extra_negative_fraction must be in [0, 10]");
  if (!(away_angle_deg > 0 && away_angle_deg < 180)) return fail("away_angle_deg must be in (0, 180)");
  if (!(dataset_voxel >= 0)) return fail("dataset_voxel must be >= 0");
  return true;
}

SceneRecord CollectScene(const RobotModel& model, const CollectOptions& options, uint64_t seed,
                         int scene_index) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("collect options: " + why);
  if (scene_index < 0) throw InputError("scene index " + std::to_string(scene_index) + " is negative");
  const EpisodeOptions& eo = options.episode;
  const Task task = eo.env.task;
  SceneRecord record;
  record.env = eo.env.type;
  record.task = task;
  record.scene_seed = TrainSceneSeed(seed, eo.env.type, task, scene_index);
  const Scene scene = GenerateScene(eo.env, record.scene_seed);
  const TrueWorld world(scene);
  const uint64_t key = StreamKey({record.scene_seed, kPurposeObserve});
  const HeldObject held = DefaultHeld();
  const RobotModel task_model = TaskModel(model, task, held);
  InitialObservation init = ObserveScene(task_model, world, eo, false, key);
  ClearUnseenAroundRobot(PlanningModel(model, task, held), model.Home(), eo.plan.margin,
                         &init.observation.cuboids);
  SegmentedCloud stored;
  VoxelDownsample(init.observation.cloud, options.dataset_voxel, &stored);
  record.target_points = PointsOf(stored, {Role::Target});
  record.obstacle_points = PointsOf(stored, {Role::Obstacle, Role::Structure});
  record.cuboids = init.observation.cuboids;

  // Rollouts from viewing configurations (collision-free in the true world), on the perceived target.
  RobotCollider collider(task_model, world.collision());
  Executor executor(task_model, world, task, task == Task::Place ? &held : nullptr, eo.execution);
  const std::unique_ptr<Skill> skill = MakeEpisodeSkill(model, eo, held);
  if (init.ok && options.configs_per_scene > 0) {
    Rng rng({key, kPurposeStarts});
    // The sampler checks the robot; the held object (place) is checked here: starts where it collides are
    // not starts (the robot would be in the scene), so twice as many are drawn and the first free ones kept.
    ViewingOptions viewing = eo.viewing;
    viewing.occluders = init.observation.cuboids;
    const auto candidates =
        SampleViewingConfigurations(task_model, collider, init.observation.cloud.Points(Role::Target),
                                    2 * options.configs_per_scene, rng, viewing);
    std::vector<Eigen::VectorXd> starts;
    for (const auto& q : candidates)
      if (static_cast<int>(starts.size()) < options.configs_per_scene && executor.Free(q, false))
        starts.push_back(q);
    for (size_t j = 0; j < starts.size(); ++j) {
      const uint64_t skill_key = options.skill_noise_salt == 0
                                     ? StreamKey({key, kPurposeSkill, j})
                                     : StreamKey({key, kPurposeSkill, j, options.skill_noise_salt});
      const StageResult run = executor.RunSkill(*skill, starts[j], skill_key);
      record.samples.push_back(Sample{starts[j], run.ok ? 1 : 0, run.ok ? "" : run.reason});
    }
  }
  // Extra negatives: collision-free configurations with the wrist camera facing away from the target.
  const int extra =
      static_cast<int>(std::lround(options.extra_negative_fraction * options.configs_per_scene));
  const Vec3 aim = record.target_points.empty() ? TargetRegionCentre() : Centroid(record.target_points);
  Rng away({key, kPurposeAway});
  RobotData data(task_model);
  const double cos_away = std::cos(options.away_angle_deg * std::numbers::pi / 180.0);
  for (int n = 0, tries = 0; n < extra && tries < 400 * std::max(extra, 1); ++tries) {
    Eigen::VectorXd q(task_model.nq());
    for (int i = 0; i < q.size(); ++i) q[i] = away.Uniform(task_model.lower()[i], task_model.upper()[i]);
    ForwardKinematics(task_model, &data, q);
    const Isometry3 X_WC = WristCameraPose(task_model, data);
    const Vec3 to = (aim - X_WC.translation()).normalized();
    if (to.dot(X_WC.linear().col(2)) > cos_away) continue;  // not facing away enough
    if (collider.InCollision(data)) continue;
    record.samples.push_back(Sample{q, 0, "facing_away"});
    ++n;
  }
  return record;
}

std::string CollectSettingsJson(const CollectOptions& o, uint64_t seed, int scenes) {
  const EpisodeOptions& e = o.episode;
  JsonObjectWriter json;
  json.Integer("seed", seed).Integer("env", e.env.type).String("task", ToString(e.env.task));
  json.Integer("scenes", scenes).Integer("configs_per_scene", o.configs_per_scene);
  json.Number("extra_negative_fraction", o.extra_negative_fraction, kFixed4);
  json.Number("away_angle_deg", o.away_angle_deg, kFixed4).Number("dataset_voxel", o.dataset_voxel, kFixed4);
  json.Integer("noise", static_cast<int>(e.observe.noise.model));
  json.Integer("skill_noise", static_cast<int>(e.execution.noise.model));
  json.Integers("head", {e.head_width, e.head_height}).Integers("wrist", {e.wrist_width, e.wrist_height});
  json.Integers("skill_wrist", {e.execution.wrist_width, e.execution.wrist_height});
  json.Number("control_rate", e.execution.control_rate, kFixed4);
  json.Number("check_resolution", e.execution.check_resolution, kFixed4);
  json.Integer("min_obstacles", e.env.min_obstacles).Integer("max_obstacles", e.env.max_obstacles);
  if (o.skill_noise_salt != 0) json.Integer("skill_noise_salt", o.skill_noise_salt);  // written only when set
  if (!e.skill_name.empty()) json.String("skill_policy", e.skill_name);  // written only for a learned skill
  return json.Finish();
}

}  // namespace wts
