#pragma once
// The policy's training sequences from demonstration files (sim/demos.h -> learning/policy_trainer.h).
//
// One sequence per successful demonstration: its steps from the first whose cloud (CloudMemory, the rule the
// skill applies at deployment) is not empty, each with the expert's target RelativeAction(demo, t) and the
// gripper label (1 at the last step). Failed demonstration slots have no steps and are counted, not used.
#include <string>
#include <vector>

#include "learning/policy_trainer.h"
#include "sim/demos.h"

namespace wts {

struct PolicyData {
  std::string skill;  // of every file (they must agree)
  std::string robot;
  std::vector<learning::PolicySequence> sequences;
  int demonstrations = 0;     // slots read
  int without_success = 0;    // slots without a demonstration
  long skipped_steps = 0;     // leading steps before the first view
  long remembered_steps = 0;  // steps given the carried last view (an empty or sparse own view)
};

// Reads every file (InputError naming the file for a bad one, or for files of different skills or robots).
PolicyData LoadPolicyData(const std::vector<std::string>& files, int min_points = 15);

// The sequence of one demonstration (empty clouds and targets when it has no view at all).
learning::PolicySequence DemoSequence(const Demonstration& demo, int min_points, long* skipped = nullptr,
                                      long* remembered = nullptr);

}  // namespace wts
