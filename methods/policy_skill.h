#pragma once
// Behaviour-cloned skills (paper, Appendix A): a policy network (learning/policy_model.h) trained on expert
// demonstrations (sim/demos.h) run as a Skill wherever the scripted skills run (EpisodeOptions::
// skill_factory): wts collect, eval and demo take `--skill-policy P.wtsp`.
//
// Each control step: the wrist camera's segmented target points in the tool frame, down-sampled as the
// demonstrations were recorded (ToolFrameCloud) and, when the view is empty, the last view carried by the
// robot's motion (CloudMemory, the same rule as training); the policy's next relative transform a_eef = (t,
// R) is time-scaled into the tool twist v = R_WT t / dt, w = R_WT log(R) / dt (dt = 1 / control rate), scaled
// down as a whole to the speed caps; a gripper logit above the threshold ends the loop with the skill's
// gripper action (close for grasp, open for place). The LSTM state is reset with the skill.
#include <memory>
#include <string>

#include "learning/policy_model.h"
#include "sim/demos.h"
#include "sim/episode.h"
#include "sim/skill.h"

namespace wts {

struct PolicySkillOptions {
  double control_rate = 30.0;      // Hz (the demonstrations' ExecutionOptions::control_rate)
  double max_speed = 0.20;         // m/s, the scripted skills' caps
  double max_angular_speed = 1.2;  // rad/s
  double gripper_threshold = 0.0;  // logit: sigmoid > 1/2
  double cloud_voxel = 0.005;      // as DemoOptions (the policy's inputs are the demonstrations')
  int max_points = 512;
  int min_points = 15;          // CloudMemory's
  double max_blind_time = 0.3;  // s without a first view -> give up ("target_not_visible"), as scripted
  bool IsValid(std::string* why) const;
};

// A skill of `task` running `policy` (shared read-only: one skill per thread, each with its own state).
std::unique_ptr<Skill> MakePolicySkill(std::shared_ptr<const learning::PolicyNetwork<float>> policy,
                                       Task task, const PolicySkillOptions& options = {});

// EpisodeOptions::skill_factory for the policy checkpoint at `path` (loaded once, here: InputError/IoError
// naming the file), with `name` = the path for the settings.
void UsePolicySkill(const std::string& path, EpisodeOptions* options, const PolicySkillOptions& skill = {});

}  // namespace wts
