#pragma once
// Internal to the arm oracles (grasp plan, place oracle): IK for a tool pose whose solution must pass a
// configuration check, and the collision checks built on RobotCollider. Not part of the sim interface.
#include <functional>
#include <initializer_list>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/rng.h"
#include "robot/collision.h"
#include "robot/ik.h"
#include "robot/kinematics.h"
#include "robot/robot_model.h"
#include "sim/grasp_plan.h"

namespace wts::oracle {

// Returns "" if q is acceptable, else why not.
using ConfigCheck = std::function<std::string(const Eigen::VectorXd& q)>;

// A collision reason for q against the colliders (first hit: "self_collision:<link>:<object>" or
// "arm_collision:<link>:<object>"), or "" if free.
std::string CollisionReason(RobotData* data, const Eigen::VectorXd& q,
                            std::initializer_list<RobotCollider*> colliders);

// IK for the tool at X_WT whose solution passes `check`: the first attempt from `seed`, then one from each
// posture seed (ArmOracleOptions::posture_seeds, the first joint turned by the azimuth of X_WT about the
// base's z axis), then ik_attempts - 1 more alternately from the home configuration perturbed and from
// uniform random configurations. On failure *reason is "ik_failed:<stage>" if no attempt converged, else the
// last check's.
bool SolveToolIk(const RobotModel& model, RobotData* data, const Isometry3& X_WT, const Eigen::VectorXd& seed,
                 const ArmOracleOptions& options, const ConfigCheck& check, const std::string& stage,
                 Rng& rng, Eigen::VectorXd* q, std::string* reason);

// The names of the model's links with these indices.
std::vector<std::string> LinkNames(const RobotModel& model, const std::vector<int>& links);

}  // namespace wts::oracle
