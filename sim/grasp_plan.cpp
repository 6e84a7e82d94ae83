// The arm's plan for an antipodal grasp (see grasp_plan.h).
#include "sim/grasp_plan.h"

#include <algorithm>
#include <string>
#include <utility>
#include <vector>

#include "sim/oracle_collision.h"
#include "sim/tool_ik.h"

namespace wts {
namespace {

using oracle::ConfigCheck;

struct LiftCandidate {
  Isometry3 X_WT;
  LiftKind kind;
};

// The lifts tried after closing, in order: straight up lift_height; straight up by lower heights (steps of
// lift_step down to min_lift_height) for a target under a drawer top or the next shelf board; then backing
// out along the reverse approach (horizontal part) by retreat_distance while rising min_lift_height.
std::vector<LiftCandidate> LiftCandidates(const Grasp& grasp, const ArmOracleOptions& o) {
  std::vector<LiftCandidate> out;
  out.push_back({MakePose(Vec3(0, 0, o.lift_height)) * grasp.X_WT, LiftKind::Up});
  if (o.min_lift_height > 0 && o.min_lift_height < o.lift_height) {
    if (o.lift_step > 0)
      for (double h = o.lift_height - o.lift_step; h > o.min_lift_height + 1e-9; h -= o.lift_step)
        out.push_back({MakePose(Vec3(0, 0, h)) * grasp.X_WT, LiftKind::ShortUp});
    out.push_back({MakePose(Vec3(0, 0, o.min_lift_height)) * grasp.X_WT, LiftKind::ShortUp});
  }
  if (o.retreat_distance > 0) {
    Vec3 back = -grasp.X_WT.linear().col(2);
    back.z() = 0.0;
    if (back.norm() > 0.2) {  // not for near-vertical approaches (the straight lift is the retreat)
      const Vec3 d = o.retreat_distance * back.normalized() + Vec3(0, 0, std::max(o.min_lift_height, 0.0));
      out.push_back({MakePose(d) * grasp.X_WT, LiftKind::Retreat});
    }
  }
  return out;
}

CollisionOptions AllOptions(const ArmOracleOptions& options) {
  CollisionOptions c;
  c.margin = options.margin;
  return c;
}

CollisionOptions NoTargetOptions(const ArmOracleOptions& options, const std::string& target_name) {
  CollisionOptions c = AllOptions(options);
  c.ignore_objects = {target_name};
  return c;
}

CollisionOptions ArmOnlyOptions(const RobotModel& model, const ArmOracleOptions& options) {
  CollisionOptions c = AllOptions(options);
  c.ignore_links = oracle::LinkNames(model, oracle::GripperLinks(model));
  c.self_collision = false;
  return c;
}

// What the steps of one grasp plan share: the colliders (everything; the world without the target; the arm
// without the gripper links) and the configuration checks built on them.
class ArmPlanner {
 public:
  ArmPlanner(const Scene& scene, int target_index, const RobotModel& model, const CollisionWorld& world,
             const ArmOracleOptions& options, Rng& rng)
      : scene(scene),
        target_index(target_index),
        model(model),
        options(options),
        rng(rng),
        all_(model, world, AllOptions(options)),
        no_target_(model, world, NoTargetOptions(options, scene.objects[target_index].name)),
        arm_only_(model, world, ArmOnlyOptions(model, options)),
        data(model) {}
  ArmPlanner(const ArmPlanner&) = delete;
  ArmPlanner& operator=(const ArmPlanner&) = delete;

  // Free of everything (the pre-grasp).
  ConfigCheck FreeOfAll() {
    return [this](const Eigen::VectorXd& q) { return oracle::CollisionReason(&data, q, {&all_}); };
  }
  // Holding the target: the gripper links ignore it, the other links do not.
  ConfigCheck FreeHolding() {
    return [this](const Eigen::VectorXd& q) {
      return oracle::CollisionReason(&data, q, {&no_target_, &arm_only_});
    };
  }
  // Joint-space segment checks: interpolation_checks + 1 configurations from (excluding) q_from to q_to.
  std::string SegmentFree(const Eigen::VectorXd& q_from, const Eigen::VectorXd& q_to,
                          const ConfigCheck& check) const {
    for (int k = 1; k <= options.interpolation_checks + 1; ++k) {
      const double s = static_cast<double>(k) / (options.interpolation_checks + 1);
      if (std::string r = check((1.0 - s) * q_from + s * q_to); !r.empty()) return r;
    }
    return std::string();
  }
  // A straight tool motion from q_from (at X_from) to X_to, orientation kept, in options.track_steps steps:
  // each step's IK from the previous step's solution, without restarts (the same IK branch), each joint-space
  // segment checked with `check`. Fills *path with the configurations (q_from first); false on failure.
  bool Track(const Eigen::VectorXd& q_from, const Isometry3& X_from, const Isometry3& X_to,
             const ConfigCheck& check, std::vector<Eigen::VectorXd>* path, std::string* reason) {
    IkOptions local_ik = options.ik;
    local_ik.restarts = 0;
    path->assign(1, q_from);
    const int steps = std::max(1, options.track_steps);
    for (int k = 1; k <= steps; ++k) {
      Isometry3 X = X_to;
      X.translation() = X_from.translation() + (X_to.translation() - X_from.translation()) * k / steps;
      const IkResult r =
          SolveIk(model, &data, model.tool_link(), Isometry3::Identity(), X, path->back(), rng, local_ik);
      if (r.status != IkStatus::Converged || !model.WithinLimits(r.q)) {
        *reason = "ik_failed:track";
        return false;
      }
      if (std::string why = SegmentFree(path->back(), r.q, check); !why.empty()) {
        *reason = std::move(why);
        return false;
      }
      path->push_back(r.q);
    }
    return true;
  }
  bool SolveToolIk(const Isometry3& X_WT, const Eigen::VectorXd& seed, const ConfigCheck& check,
                   const std::string& stage, Eigen::VectorXd* q, std::string* reason) {
    return oracle::SolveToolIk(model, &data, X_WT, seed, options, check, stage, rng, q, reason);
  }

  const Scene& scene;
  const int target_index;
  const RobotModel& model;
  const ArmOracleOptions& options;
  Rng& rng;

 private:
  RobotCollider all_, no_target_, arm_only_;

 public:
  RobotData data;
};

// The pre-grasp configuration, then the approach: tracked along the straight line; else any grasp
// configuration whose joint-space segment from the pre-grasp one is free. False (plan stage and reason set)
// on failure.
bool PlanApproach(ArmPlanner& arm, ArmGraspPlan* plan) {
  const Grasp& grasp = plan->grasp;
  plan->stage = "pregrasp";
  if (!arm.SolveToolIk(grasp.X_WT_pregrasp, arm.model.Home(), arm.FreeOfAll(), "pregrasp", &plan->q_pregrasp,
                       &plan->reason))
    return false;
  plan->stage = "grasp";
  const ConfigCheck free_holding = arm.FreeHolding();
  if (arm.options.track_steps > 0 && arm.Track(plan->q_pregrasp, grasp.X_WT_pregrasp, grasp.X_WT,
                                               free_holding, &plan->approach_path, &plan->reason)) {
    plan->q_grasp = plan->approach_path.back();
    return true;
  }
  const ConfigCheck grasp_reached = [&](const Eigen::VectorXd& q) {
    return arm.SegmentFree(plan->q_pregrasp, q, free_holding);
  };
  if (!arm.SolveToolIk(grasp.X_WT, plan->q_pregrasp, grasp_reached, "grasp", &plan->q_grasp, &plan->reason))
    return false;
  plan->approach_path = {plan->q_pregrasp, plan->q_grasp};
  return true;
}

// The target carried rigidly by the tool after closing, checked against the other objects.
class CarriedTarget {
 public:
  CarriedTarget(const ArmPlanner& arm, const Grasp& grasp, const oracle::WorldParts& parts)
      : arm_(arm),
        parts_(parts),
        X_TO_(grasp.X_WT.inverse() * arm.scene.objects[arm.target_index].X_WO),
        held_(oracle::ConvexPartObjects(arm.scene.objects[arm.target_index].model.parts)),
        z_grasp_(grasp.X_WT.translation().z()) {}
  // At tool pose X_WT: the first other object it intersects ("held_collision:<name>"), "" if none. Skipped
  // while the tool has risen less than 5 mm (the target still touches its support).
  std::string Hit(const Isometry3& X_WT) {
    if (!arm_.options.check_held || X_WT.translation().z() - z_grasp_ < 0.005) return "";
    for (auto& h : held_) {
      h->setTransform(X_WT * X_TO_);
      h->computeAABB();
    }
    const int hit = parts_.FirstHit(held_, arm_.target_index);
    return hit >= 0 ? "held_collision:" + arm_.scene.objects[hit].name : "";
  }

 private:
  const ArmPlanner& arm_;
  const oracle::WorldParts& parts_;
  const Isometry3 X_TO_;
  oracle::FclObjects held_;
  const double z_grasp_;
};

// The lift, with the target carried rigidly by the tool: tried in LiftCandidates' order, each pre-checked
// cheaply (the floating gripper and the carried target at the end pose), then tracked (else IK from the
// grasp configuration), the arm checked along the joint-space segments, the carried target at the tool pose
// of each checked configuration. False (reason: the full straight lift's failure) if none works.
bool PlanLift(ArmPlanner& arm, ArmGraspPlan* plan) {
  const Grasp& grasp = plan->grasp;
  plan->stage = "lift";
  const oracle::WorldParts parts(arm.scene);
  CarriedTarget carried(arm, grasp, parts);
  const ConfigCheck free_holding = arm.FreeHolding();
  const ConfigCheck carrying = [&](const Eigen::VectorXd& q) {
    if (std::string r = free_holding(q); !r.empty()) return r;
    ForwardKinematics(arm.model, &arm.data, q);
    return carried.Hit(ToolPose(arm.model, arm.data));
  };
  const ConfigCheck lifted = [&](const Eigen::VectorXd& q) {
    return arm.SegmentFree(plan->q_grasp, q, carrying);
  };
  oracle::FloatingGripper gripper(arm.model, GraspOracleOptions{});
  std::string first_reason;
  for (const LiftCandidate& c : LiftCandidates(grasp, arm.options)) {
    std::string reason;
    bool ok = false;
    if (const int hit = parts.FirstHit(gripper.At(c.X_WT, grasp.width), arm.target_index); hit >= 0) {
      reason = "gripper_collision:" + arm.scene.objects[hit].name;
    } else if (std::string h = carried.Hit(c.X_WT); !h.empty()) {
      reason = std::move(h);
    } else if (arm.options.track_steps > 0 &&
               arm.Track(plan->q_grasp, grasp.X_WT, c.X_WT, carrying, &plan->lift_path, &reason)) {
      ok = true;
      plan->q_lift = plan->lift_path.back();
    } else if (arm.SolveToolIk(c.X_WT, plan->q_grasp, lifted, "lift", &plan->q_lift, &reason)) {
      ok = true;
      plan->lift_path = {plan->q_grasp, plan->q_lift};
    }
    if (ok) {
      plan->lift = c.kind;
      plan->X_WT_lift = c.X_WT;
      return true;
    }
    if (first_reason.empty()) first_reason = reason;  // the full straight lift's failure
  }
  plan->lift_path.clear();
  plan->reason = first_reason.empty() ? "ik_failed:lift" : first_reason;
  return false;
}

// PlanGraspWithArm for the grasp's own pre-grasp pose.
ArmGraspPlan PlanGraspOnce(const Scene& scene, int target_index, const RobotModel& model,
                           const CollisionWorld& world, const Grasp& grasp, const ArmOracleOptions& options,
                           Rng& rng) {
  ArmGraspPlan plan;
  plan.grasp = grasp;
  ArmPlanner arm(scene, target_index, model, world, options, rng);
  if (!PlanApproach(arm, &plan) || !PlanLift(arm, &plan)) return plan;
  plan.ok = true;
  plan.reason.clear();
  plan.stage.clear();
  return plan;
}

}  // namespace

ArmGraspPlan PlanGraspWithArm(const Scene& scene, int target_index, const RobotModel& model,
                              const CollisionWorld& world, const Grasp& grasp,
                              const ArmOracleOptions& options, Rng& rng) {
  oracle::CheckTargetIndex(scene, target_index);
  ArmGraspPlan first = PlanGraspOnce(scene, target_index, model, world, grasp, options, rng);
  const double distance = (grasp.X_WT.translation() - grasp.X_WT_pregrasp.translation()).norm();
  if (first.ok || first.stage == "lift" || !(options.short_pregrasp_distance > 0) ||
      options.short_pregrasp_distance >= distance - 1e-9)
    return first;
  // The pre-grasp pose or the approach failed with the arm: the shorter approach (a part of the one the
  // floating gripper was checked along).
  Grasp closer = grasp;
  closer.X_WT_pregrasp = grasp.X_WT * MakePose(Vec3(0, 0, -options.short_pregrasp_distance));
  ArmGraspPlan second = PlanGraspOnce(scene, target_index, model, world, closer, options, rng);
  return second.ok ? second : first;
}

}  // namespace wts
