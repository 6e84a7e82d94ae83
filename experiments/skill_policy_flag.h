#pragma once
// --skill-policy scripted|P.wtsp (collect, eval, demo): which skill runs from the chosen start, the task's
// scripted skill (the default) or a behaviour-cloned policy (methods/policy_skill.h, trained by
// `wts train-policy`). Datasets and results record a policy's path ("skill_policy" in their settings).
#include <filesystem>
#include <string>

#include <CLI/CLI.hpp>

#include "core/error.h"
#include "methods/policy_skill.h"

namespace wts::cli {

inline void AddSkillPolicyOption(CLI::App* cmd, std::string* value) {
  cmd->add_option("--skill-policy", *value,
                  "the skill: scripted, or a behaviour-cloned policy checkpoint (.wtsp, wts train-policy)")
      ->capture_default_str();
}

// Loads the policy into options->skill_factory; errors name the flag.
inline void UseSkillPolicyFlag(const std::string& value, EpisodeOptions* options) {
  if (!std::filesystem::is_regular_file(value))
    throw InputError("--skill-policy " + value + ": not 'scripted' and no such file");
  try {
    UsePolicySkill(value, options);
  } catch (const InputError& e) {
    throw InputError("--skill-policy " + value + ": " + e.what());
  } catch (const IoError& e) {
    throw IoError("--skill-policy " + value + ": " + e.what());
  }
}

}  // namespace wts::cli
