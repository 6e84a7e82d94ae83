// The ceiling of start selection (see ceiling.h).
#include "sim/ceiling.h"

#include <algorithm>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/json_writer.h"
#include "core/rng.h"
#include "planning/planner.h"
#include "sim/execution.h"

namespace wts {
namespace {

// The ceiling's own sub-streams of the episode's key: the starts' MethodInput key and the sampler's purpose.
constexpr uint64_t kPurposeCeiling = 0xCE11u, kPurposeCeilingStarts = 0xCE57u;

constexpr JsonNumberFormat kFixed4{true, 4};  // "%.4f", as the episode lines' q_start

}  // namespace

bool CeilingOptions::IsValid(std::string* why) const {
  if (!episode.IsValid(why)) return false;
  auto fail = [&](const char* m) {
    if (why) *why = m;
    return false;
  };
  if (starts < 1 || starts > 10000) return fail("starts must be in 1..10000");
  if (replays < 1 || replays > 1000) return fail("replays must be in 1..1000");
  return true;
}

ViewingOptions WideViewing(const ViewingOptions& viewing) {
  ViewingOptions wide = viewing;
  wide.min_distance = std::max(0.5 * viewing.min_distance, viewing.min_distance - 0.05);
  wide.max_distance = viewing.max_distance + 0.20;
  wide.max_axis_angle_deg = std::min(2.0 * viewing.max_axis_angle_deg, 45.0);
  return wide;
}

int CeilingThreshold(int replays) {
  return (4 * replays + 4) / 5;  // ceil(4 R / 5) in integers
}

int CeilingEpisode::Best() const {
  int best = 0;
  for (const CeilingStart& s : starts) best = std::max(best, s.successes);
  return best;
}

std::string CeilingEpisode::ToJson() const {
  JsonObjectWriter json;
  json.String("method", "ceiling")
      .Integer("env", env)
      .String("task", ToString(task))
      .Integer("episode", episode);
  json.Integer("scene_seed", scene_seed).Integer("scene_attempts", scene_attempts);
  json.String("target_kind", target_kind).String("status", status).Integer("replays", replays);
  json.Integer("starts_drawn", static_cast<long>(starts.size()));
  std::string list = "[";
  for (size_t j = 0; j < starts.size(); ++j) {
    const CeilingStart& s = starts[j];
    JsonObjectWriter reasons;
    for (const auto& [reason, n] : s.reasons) reasons.Integer(reason, n);  // std::map: sorted by reason
    JsonObjectWriter start;
    start.Numbers("q", std::span<const double>(s.q.data(), static_cast<size_t>(s.q.size())), kFixed4);
    start.Integer("successes", s.successes).Raw("reasons", reasons.Finish());
    list += (j ? "," : "") + start.Finish();
  }
  json.Raw("starts", list + "]");
  json.Integer("best", Best()).Bool("ceiling", Ceiling()).Bool("any_success", AnySuccess());
  return json.Finish();
}

CeilingEpisode RunCeilingEpisode(const RobotModel& model, const CeilingOptions& options, uint64_t seed,
                                 int episode) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("ceiling options: " + why);
  const EpisodeOptions& eo = options.episode;
  const Task task = eo.env.task;
  CeilingEpisode c;
  c.env = eo.env.type;
  c.task = task;
  c.episode = episode;
  c.replays = options.replays;

  // What `wts eval` episode k sees: its scene, observation and perceived world.
  const PreparedEpisode p = PrepareEpisode(model, eo, seed, episode);
  c.scene_seed = p.scene_seed;
  c.scene_attempts = p.scene_attempts;
  c.target_kind = p.target_kind;
  if (!p.reason.empty()) {
    c.status = p.reason;
    return c;
  }
  const HeldObject held = DefaultHeld();
  const RobotModel task_model = TaskModel(model, task, held);
  const RobotModel plan_model = PlanningModel(model, task, held);
  const Eigen::VectorXd q_home = model.Home();

  // N starts as Naive draws its one, from the ceiling's own stream (optionally from the wide sampler).
  EpisodeOptions sampling = eo;
  if (options.wide) sampling.viewing = WideViewing(eo.viewing);
  const uint64_t key = StreamKey({p.key, kPurposeCeiling});
  const MethodInput in{plan_model, p.init.observation, *p.perceived, q_home, sampling, key};
  const std::vector<Eigen::VectorXd> qs = SampleViewingStarts(
      in, p.init.observation.cloud.Points(Role::Target), options.starts, kPurposeCeilingStarts);
  if (qs.empty()) {
    c.status = "no_start_found";
    return c;
  }
  c.status = "ok";

  // Each start as the episode would go on from it, the skill replayed with other wrist noise.
  Executor executor(task_model, *p.world, task, task == Task::Place ? &held : nullptr, eo.execution);
  const std::unique_ptr<Skill> skill = MakeEpisodeSkill(model, eo, held);
  PlanOptions plan = eo.plan;
  plan.seed = EpisodePlanSeed(p.key);
  for (const Eigen::VectorXd& q : qs) {
    CeilingStart s;
    s.q = q;
    const PlanResult planned = PlanPath(plan_model, *p.perceived, q_home, q, plan);
    std::string fails;  // the reason every replay shares (plan or path), else ""
    StageResult path;
    if (planned.status != PlanStatus::Solved) {
      fails = std::string("plan_failed:") + ToString(planned.status);
    } else {
      path = executor.ExecutePath(planned.path);
      if (!path.ok) fails = path.reason;
    }
    if (!fails.empty()) {
      s.reasons[fails] = options.replays;
    } else {
      for (int r = 0; r < options.replays; ++r) {
        const StageResult run =
            executor.RunSkill(*skill, path.q_final, EpisodeSkillKey(p.key, static_cast<uint64_t>(r)));
        if (run.ok)
          ++s.successes;
        else
          ++s.reasons[run.reason];
      }
    }
    c.starts.push_back(std::move(s));
  }
  return c;
}

}  // namespace wts
