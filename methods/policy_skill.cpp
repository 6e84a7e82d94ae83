// Behaviour-cloned skills (see policy_skill.h).
#include "methods/policy_skill.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include <Eigen/Geometry>

#include "core/error.h"

namespace wts {
namespace {

class PolicySkill final : public Skill {
 public:
  PolicySkill(std::shared_ptr<const learning::PolicyNetwork<float>> policy, Task task,
              const PolicySkillOptions& o)
      : policy_(std::move(policy)),
        task_(task),
        o_(o),
        memory_(o.min_points),
        ws_(policy_->MakeWorkspace()) {}
  std::string Name() const override { return std::string("bc-") + ToString(task_); }
  void Reset() override {
    memory_.Reset();
    state_.Reset();
  }
  SkillAction Act(const SkillObservation& obs) override {
    SkillAction act;
    const std::vector<Eigen::Vector3f>& cloud = memory_.Update(
        ToolFrameCloud(*obs.target_points_W, obs.X_WT, o_.cloud_voxel, o_.max_points), obs.X_WT);
    if (cloud.empty()) {  // nothing seen yet: wait (the first views of a start may be partial), then give up
      if (obs.time >= o_.max_blind_time) act.give_up = true, act.reason = "target_not_visible";
      return act;
    }
    input_.resize(static_cast<Eigen::Index>(cloud.size()), 3);
    for (size_t i = 0; i < cloud.size(); ++i) input_.row(static_cast<Eigen::Index>(i)) = cloud[i].transpose();
    const learning::PolicyOutput<float> out = policy_->Act(input_, state_, *ws_);
    if (out.gripper_logit > o_.gripper_threshold) {
      act.gripper = task_ == Task::Grasp ? GripperCommand::Close : GripperCommand::Open;
      return act;
    }
    const Mat3 R_WT = obs.X_WT.linear();
    const Eigen::AngleAxisd aa(Mat3(out.rotation.cast<double>()));
    Vec3 v = R_WT * out.translation.cast<double>() * o_.control_rate;
    Vec3 w = R_WT * (aa.axis() * aa.angle()) * o_.control_rate;
    // Scaled as a whole (direction kept) to the caps.
    const double scale = std::min(
        {1.0, o_.max_speed / std::max(v.norm(), 1e-12), o_.max_angular_speed / std::max(w.norm(), 1e-12)});
    act.twist_W.head<3>() = v * scale;
    act.twist_W.tail<3>() = w * scale;
    if (!act.twist_W.allFinite()) act.give_up = true, act.reason = "policy_output_not_finite";
    return act;
  }

 private:
  std::shared_ptr<const learning::PolicyNetwork<float>> policy_;
  Task task_;
  PolicySkillOptions o_;
  CloudMemory memory_;
  std::unique_ptr<learning::PolicyWorkspace<float>> ws_;
  learning::PolicyState<float> state_;
  learning::MatrixN3<float> input_;
};

}  // namespace

bool PolicySkillOptions::IsValid(std::string* why) const {
  auto fail = [&](const char* m) {
    if (why) *why = m;
    return false;
  };
  if (!(control_rate > 0 && max_speed > 0 && max_angular_speed > 0))
    return fail("rates and speeds must be positive");
  if (!std::isfinite(gripper_threshold)) return fail("gripper_threshold must be finite");
  if (!(cloud_voxel >= 0 && cloud_voxel < 1)) return fail("cloud_voxel must be in [0, 1) m");
  if (max_points < 1 || min_points < 1) return fail("max_points and min_points must be >= 1");
  if (!(max_blind_time >= 0)) return fail("max_blind_time must be >= 0");
  return true;
}

std::unique_ptr<Skill> MakePolicySkill(std::shared_ptr<const learning::PolicyNetwork<float>> policy,
                                       Task task, const PolicySkillOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("policy skill options: " + why);
  if (!policy) throw InputError("policy skill: no policy");
  return std::make_unique<PolicySkill>(std::move(policy), task, options);
}

void UsePolicySkill(const std::string& path, EpisodeOptions* options, const PolicySkillOptions& skill) {
  std::string why;
  if (!skill.IsValid(&why)) throw InputError("policy skill options: " + why);
  std::shared_ptr<const learning::PolicyNetwork<float>> policy = learning::LoadPolicy(path);
  PolicySkillOptions o = skill;
  o.control_rate = options->execution.control_rate;
  options->skill_factory = [policy, o](const RobotModel&, const EpisodeOptions& e, const HeldObject&) {
    return MakePolicySkill(policy, e.env.task, o);
  };
  options->skill_name = path;
}

}  // namespace wts
