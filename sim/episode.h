#pragma once
// Episodes and rollouts: the three-step deployment (observe, choose a start configuration, plan to it,
// execute the path, run the skill, judge) and the training rollouts that label start configurations.
//
// Methods differ only in how they choose the start configuration (a StartSelector): Naive (here) takes a
// random viewing configuration that is collision-free in the PERCEIVED world; the learned method (Ours,
// methods/ours.h) plugs in the same way. Everything a method sees is the Observation (head + wrist clouds,
// cuboids, OcTree); the true scene is used only to execute and judge.
//
// Seeds. Evaluation and training scenes are keyed from disjoint spaces: EvalSceneSeed sets bit 63,
// TrainSceneSeed clears it, so no evaluation scene can be a training scene whatever the seeds. An episode's
// every random draw is keyed by (seed, env, task, episode index, purpose): results do not depend on the
// thread count or the split of the work.
#include <cstdint>
#include <functional>
#include <initializer_list>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "geometry/scene.h"
#include "perception/observation.h"
#include "planning/planner.h"
#include "robot/collision.h"
#include "robot/robot_model.h"
#include "robot/viewing.h"
#include "sim/dataset.h"
#include "sim/execution.h"
#include "sim/scene_validation.h"
#include "sim/skill.h"

namespace wts {

uint64_t TrainSceneSeed(uint64_t seed, int env, Task task, int scene_index);          // bit 63 clear
uint64_t EvalSceneSeed(uint64_t seed, int env, Task task, int episode, int attempt);  // bit 63 set

struct EpisodeOptions {
  EnvSpec env;  // type and task (+ clutter ranges)
  ExecutionOptions execution;
  ScriptedSkillOptions skill;  // held_bounds_T is filled from the held object for place
  // The skill every rollout and episode runs: empty = the task's scripted skill (MakeScriptedSkill); else
  // called once per rollout or episode, from any thread, e.g. a behaviour-cloned policy (methods/
  // policy_skill.h). `skill_name` names it in collection settings and results ("" = scripted).
  std::function<std::unique_ptr<Skill>(const RobotModel&, const EpisodeOptions&, const HeldObject&)>
      skill_factory;
  std::string skill_name;
  ObserveOptions observe;  // noise: the paper's (kinect) by default, see DefaultEpisodeOptions
  int head_width = 424, head_height = 240;  // observation cameras (the skill's own stream is execution.wrist)
  int wrist_width = 424, wrist_height = 240;
  ViewingOptions viewing;  // the start-configuration sampler (and the initial view)
  PlanOptions plan;
  ValidateOptions oracle;       // evaluation scenes must pass ValidateScene
  bool validate_scenes = true;  // evaluation only
  int max_scene_attempts = 40;  // scenes generated per episode until one validates
  // Evaluation scenes keep everything this far (m) from the robot at home (with the held object for place):
  // the planner's margin (1 cm) plus two 1 cm OcTree voxels. Closer, the perceived world cannot tell the
  // parked arm from the furniture, and the plan from home starts in collision (plan_failed:invalid_start).
  double home_clearance = 0.03;
  int select_attempts = 4;  // Naive: viewing configurations tried (each must also be free in
                            // the perceived world)
  // Starts (Naive's and Ours's drawn ones, and Ours's optimised one) keep the robot's link pairs that are
  // three or more actuated joints apart this far (m) apart (CollisionOptions::self_margin): a start that
  // grazes the robot's own head leaves the skill's first steps no room (docs/measurements.md, "A self margin
  // for starts"). 0 = touching only (the training rollouts' rule).
  double start_self_margin = 0.0;
  bool IsValid(std::string* why) const;
};
// Kinect-style depth noise with segmentation distortion (the paper's) on every camera, 1 cm OcTree.
EpisodeOptions DefaultEpisodeOptions(int env, Task task);

// The initial observation of a scene: the head camera plus the wrist camera at an initial viewing
// configuration (sampled on the true world: the robot is put there, as in the paper's data collection),
// fused, segmented, noisy. ok = false (with reason "target_not_visible") if the head camera sees no target
// or no viewing configuration exists.
struct InitialObservation {
  bool ok = false;
  std::string reason;
  Observation observation;
  Eigen::VectorXd q_view;  // where the wrist camera looked from (empty if none)
  double ms = 0.0;
};
InitialObservation ObserveScene(const RobotModel& model, const TrueWorld& world,
                                const EpisodeOptions& options, bool build_occupancy, uint64_t key);

// The points of `cloud` whose label is one of `roles`, in cloud order.
std::vector<Eigen::Vector3f> PointsOf(const SegmentedCloud& cloud, std::initializer_list<Role> roles);
// The mean of `points` (3); the zero vector for none.
Vec3 Centroid(const std::vector<Eigen::Vector3f>& points);

// ---- methods ---------------------------------------------------------------------------------------------
struct MethodInput {
  const RobotModel& model;
  const Observation& observation;
  const CollisionWorld& perceived;  // cuboids + OcTree
  const Eigen::VectorXd& q_home;
  const EpisodeOptions& options;
  uint64_t key;  // the method's own random stream
};
struct StartChoice {
  bool ok = false;
  std::string reason;  // e.g. "no_start_found"
  Eigen::VectorXd q;
  std::string detail_json;  // "" or one JSON object: what the method did (e.g. Ours' solver
                            // status, logit, constraint violation), copied into the episode
};
using StartSelector = std::function<StartChoice(const MethodInput&)>;
// How a start is checked against the perceived world, by both methods: the planner's margin to the world
// and the start self margin (EpisodeOptions::start_self_margin).
CollisionOptions StartCollisionOptions(const EpisodeOptions& options);
// `count` configurations whose wrist camera sees target_W past the observation's cuboids, free in the
// perceived world under StartCollisionOptions (the viewing sampler, drawn from the stream (in.key, purpose)).
std::vector<Eigen::VectorXd> SampleViewingStarts(const MethodInput& in,
                                                 const std::vector<Eigen::Vector3f>& target_W, int count,
                                                 uint64_t purpose);
struct EpisodeResult {
  std::string method;
  int env = 1;
  Task task = Task::Grasp;
  int episode = 0;
  uint64_t scene_seed = 0;
  int scene_attempts = 0;   // scenes generated until one validated
  std::string target_kind;  // the target's ObjectKind name ("mug", "bowl", ...)
  bool success = false;
  std::string reason;  // "success" or the failure: "no_valid_scene", "target_not_visible",
                       // "no_start_found", "plan_failed:<status>",
                       // "path_collision:<link>:<object>", "skill_collision:<link>:<object>",
                       // "grasp_slipped", "empty_grasp", "missed_container", ...
  Eigen::VectorXd q_start;
  std::string method_detail;  // StartChoice::detail_json ("" for Naive: no method_detail field)
  std::string judge_detail;   // StageResult::judge_detail: the Bullet judge's final state ("" if none ran)
  std::string plan_detail;    // PlanResult::reason when the plan failed (e.g. "start in collision:
                              // right_l5 with structure_7"), else ""
  int skill_steps = 0;
  long path_waypoints = 0;
  double validate_ms = 0, observe_ms = 0, select_ms = 0, plan_ms = 0, path_ms = 0, skill_ms = 0, judge_ms = 0,
         total_ms = 0;
  std::string ToJson() const;  // one line
};

// What one episode saw and did that its EpisodeResult does not carry (for `wts demo` and `wts view`: images,
// cloud, path, the skill's motion), filled by RunEpisode as far as the episode got when a trace is given.
// Only copies: the episode is the same with or without it.
struct EpisodeTrace {
  bool has_scene = false;  // scene and segments: the validated scene (the last attempt's if none)
  Scene scene;
  std::vector<SegmentInfo> segments;  // its segment table: segment id s (> 0) is segments[s - 1]
  bool observed = false;              // the initial observation (also when it failed: target not visible)
  std::vector<CameraView> views;      // head first, then the wrist at q_view when there was one
  SegmentedCloud cloud;               // fused, down-sampled: what the method saw
  std::vector<Cuboid> cuboids;
  std::shared_ptr<const octomap::OcTree> occupancy;  // a copy of the observation's OcTree (null if none)
  Eigen::VectorXd q_view;                            // the initial wrist view (empty if none)
  Eigen::VectorXd q_home;                            // (nq) where the plan starts
  bool planned = false;                              // plan: home -> the chosen start, in the perceived world
  PlanResult plan;

  // The arm at every control step of the skill, its start first (empty if the skill never ran).
  std::vector<Eigen::VectorXd> skill_q;
  Contact contact;  // the offending pair when a collision ended the path or the skill (else empty names)
};

// The scripted skill of the episode's task with its options completed: the gripper's points from `model`,
// and for place the held object's bounds.
std::unique_ptr<Skill> MakeScriptedSkill(const RobotModel& model, const EpisodeOptions& options,
                                         const HeldObject& held);
// The episode's skill: options.skill_factory's, else MakeScriptedSkill.
std::unique_ptr<Skill> MakeEpisodeSkill(const RobotModel& model, const EpisodeOptions& options,
                                        const HeldObject& held);

// The robot as the task has it: fingers closed on the held object for place (the executor's and the skill's).
RobotModel TaskModel(const RobotModel& model, Task task, const HeldObject& held);

// The robot as the planner knows it: TaskModel's, with, for place, the held object's bounding box attached to
// the tool link (allowed to touch the gripper links). Selection (Naive's sampler, Ours's problem and checks)
// and the plan from home use it; the executor and the skill keep the held object separately (its true mesh,
// named "held" in failures).
RobotModel PlanningModel(const RobotModel& model, Task task, const HeldObject& held);

// True when `model` at home is at least `clearance` (m) from every object of `scene` (self-collision not
// checked): the scene condition of EpisodeOptions::home_clearance.
bool HomeIsClear(const RobotModel& model, const Scene& scene, double clearance);

// The robot standing at q is where it is: known free space, whatever the head camera could not see. Every
// unseen region (a cuboid with segment 0, perception/observation.h UnseenAbove) that `model` at q overlaps
// with `margin` is cut back from the robot's side (its footprint face nearest the robot moves away in 1 cm
// steps) until the robot is `margin` + 1 cm clear of it; a region cut to nothing is dropped. Without this,
// a shelf whose front the parked forearm reaches into (home_clearance keeps it 3 cm from the real boards)
// made the plan's start invalid. Other cuboids are untouched; returns the number of regions changed.
int ClearUnseenAroundRobot(const RobotModel& model, const Eigen::VectorXd& q, double margin,
                           std::vector<Cuboid>* cuboids);

// RunEpisode's stages before the method chooses: the episode's evaluation scene (attempts until one is
// valid), its initial observation with the unseen regions around the parked robot cleared, and the perceived
// world that selection and planning use. `wts ceiling` (sim/ceiling.h) starts from exactly what `wts eval`
// episode k sees through it. Movable: the scene and the worlds are on the heap (the true world refers to the
// scene). Throws InputError for invalid options or a negative episode index, as RunEpisode.
struct PreparedEpisode {
  uint64_t key = 0;  // the episode's stream key: its later draws (selection, plan, skill) are keyed from it
  uint64_t scene_seed = 0;
  int scene_attempts = 0;  // scenes generated until one validated
  std::string target_kind;
  double validate_ms = 0, observe_ms = 0;
  bool valid = false;  // a scene validated (else reason is "no_valid_scene" and nothing was observed)
  std::string reason;  // "" when the episode goes on to selection, else why it ends here
  std::unique_ptr<Scene> scene;               // the validated scene (the last attempt's when none validated)
  std::unique_ptr<TrueWorld> world;           // on *scene, when valid
  InitialObservation init;                    // when valid
  std::unique_ptr<CollisionWorld> perceived;  // when reason is "": cuboids + OcTree leaf boxes
};
PreparedEpisode PrepareEpisode(const RobotModel& model, const EpisodeOptions& options, uint64_t seed,
                               int episode);
// The streams an episode's later stages draw from, keyed by PreparedEpisode::key: the planner's seed, and the
// skill's wrist noise; salt 0 is the episode's own noise, another salt other noise for the same scene,
// observation and start (as `wts collect --skill-noise-salt`: how repeatable an outcome is).
uint64_t EpisodePlanSeed(uint64_t episode_key);
uint64_t EpisodeSkillKey(uint64_t episode_key, uint64_t salt = 0);

// Generates scene attempts until one is valid: the robot at home is home_clearance from everything in it and
// the oracle validates it (or max_scene_attempts), observes it, selects,
// plans from q_home = model.Home(), executes, runs the scripted skill, judges. model.X_WB must be
// RobotBasePose(). Deterministic in (options, seed, episode).
EpisodeResult RunEpisode(const std::string& method, const StartSelector& select, const RobotModel& model,
                         const EpisodeOptions& options, uint64_t seed, int episode,
                         EpisodeTrace* trace = nullptr);

// ---- rollouts ------------------------------------------------------------------------------------------
struct CollectOptions {
  EpisodeOptions episode;      // env, skill, observation, viewing sampler, execution
  int configs_per_scene = 10;  // paper: 10 per scene
  // Extra negatives (paper, Appendix B.2): this fraction of each scene's samples are collision-free
  // configurations whose wrist camera faces away from the target (optical axis > away_angle_deg off the
  // direction to it), labelled 0 with reason "facing_away" without a rollout.
  double extra_negative_fraction = 0.2;
  double away_angle_deg = 60.0;
  double dataset_voxel = 0.01;  // stored clouds down-sampled to this (m)
  // 0: the skill's wrist noise of every dataset. Another value draws other wrist noise for the SAME scenes,
  // observations and starts, so that two collections differ only in it: how repeatable a label is
  // (`wts collect --skill-noise-salt`, docs/measurements.md).
  uint64_t skill_noise_salt = 0;
  bool IsValid(std::string* why) const;
};

// One training scene: generate (TrainSceneSeed; no oracle filter), observe, sample configs_per_scene starts
// (viewing configurations on the true world, the robot collision-free), roll the skill out from each, label.
// Scenes where the head camera sees no target get an observation of what was seen and only extra negatives.
// Deterministic in (options, seed, scene_index).
SceneRecord CollectScene(const RobotModel& model, const CollectOptions& options, uint64_t seed,
                         int scene_index);

// The collection settings as canonical JSON (the dataset header's settings_json).
std::string CollectSettingsJson(const CollectOptions& options, uint64_t seed, int scenes);

}  // namespace wts
