// Scene validation by the oracles (see scene_validation.h).
#include "sim/scene_validation.h"

#include <utility>

#include "robot/collision.h"

namespace wts {
namespace {

constexpr uint64_t kPurposeOracle = 0x0AC1E5u;
constexpr uint64_t kPurposeTableGrasps = 0x0B1EC76A5Fu;

}  // namespace

OracleResult ValidateScene(const Scene& scene, const RobotModel& model, const ValidateOptions& options) {
  OracleResult result;
  const CollisionWorld world = CollisionWorld::FromScene(scene);
  Rng rng({scene.seed, options.seed, kPurposeOracle, static_cast<uint64_t>(scene.spec.task)});
  if (scene.spec.task == Task::Place) {
    result.place_plan = PlacePose(scene, scene.target, model, world, options.place, options.arm, rng);
    result.feasible = result.place_plan.ok;
    result.reason = result.place_plan.reason;
    return result;
  }
  const std::vector<Grasp> grasps = FindAntipodalGrasps(scene, scene.target, model, options.grasp, rng);
  result.grasps_found = static_cast<int>(grasps.size());
  if (grasps.empty()) {
    result.reason = "no_antipodal_grasp";
    return result;
  }
  // The first plan found wins, unless its lift is a fallback (shorter or backing out): then up to
  // full_lift_tries more grasps (within the first K) are tried for a plan with the full straight lift.
  int extra_tries = -1;  // >= 0 once a fallback-lift plan is held
  for (const Grasp& g : grasps) {
    if (result.grasps_tried >= options.max_grasps_tried || extra_tries >= options.full_lift_tries) break;
    ++result.grasps_tried;
    if (extra_tries >= 0) ++extra_tries;
    ArmGraspPlan plan = PlanGraspWithArm(scene, scene.target, model, world, g, options.arm, rng);
    if (plan.ok) {
      const bool full = plan.lift == LiftKind::Up;
      if (full || extra_tries < 0) {
        result.feasible = true;
        result.reason.clear();
        result.grasp_plan = std::move(plan);
      }
      if (full) return result;
      if (extra_tries < 0) extra_tries = 0;
      continue;
    }
    result.failures.push_back(plan.stage + "/" + plan.reason);
    if (result.reason.empty() && !result.feasible) result.reason = plan.reason;  // the best grasp's failure
  }
  return result;
}

int CountTableGrasps(const ObjectModel& object, const RobotModel& model, uint64_t key,
                     const GraspOracleOptions& options) {
  const Scene scene = ObjectOnTable(object, "object", Task::Grasp);
  Rng rng({kPurposeTableGrasps, key});
  return static_cast<int>(FindAntipodalGrasps(scene, scene.target, model, options, rng).size());
}

}  // namespace wts
