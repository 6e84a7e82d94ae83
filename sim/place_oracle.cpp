// The place oracle (see place_oracle.h).
#include "sim/place_oracle.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "geometry/shapes.h"
#include "sim/oracle_collision.h"
#include "sim/tool_ik.h"

namespace wts {

ObjectModel DefaultHeldObject() {
  return ObjectFromMesh(MakeBox(Vec3(0.05, 0.05, 0.08)));
}

namespace {
// Tool frame closing along y_H with approach z_T, `below_top` under the held object's top.
Isometry3 HoldPose(const ObjectModel& held, const Vec3& z_T, double below_top) {
  const Eigen::AlignedBox3d b = held.mesh.Bounds();
  Mat3 R;
  R.col(1) = Vec3::UnitY();
  R.col(2) = z_T;
  R.col(0) = R.col(1).cross(z_T);
  return MakePose(Vec3(b.center().x(), b.center().y(), b.max().z() - below_top), R);
}
}  // namespace

Isometry3 TopDownHoldPose(const ObjectModel& held) {
  return HoldPose(held, -Vec3::UnitZ(), 0.02);
}
Isometry3 SideHoldPose(const ObjectModel& held) {
  return HoldPose(held, Vec3::UnitX(), 0.025);
}

PlacePlan PlacePose(const Scene& scene, int container_index, const RobotModel& model,
                    const CollisionWorld& world, const PlaceOracleOptions& options,
                    const ArmOracleOptions& arm_options, Rng& rng) {
  oracle::CheckTargetIndex(scene, container_index);
  PlacePlan plan;
  const SceneObject& container = scene.objects[container_index];
  if (!container.model.opening) {
    plan.reason = "not_a_container";
    return plan;
  }
  const ObjectModel held = options.held ? *options.held : DefaultHeldObject();
  const std::vector<Isometry3> holds =
      options.X_HT ? std::vector<Isometry3>{*options.X_HT}
                   : std::vector<Isometry3>{TopDownHoldPose(held), SideHoldPose(held)};
  oracle::FclObjects held_parts = oracle::ConvexPartObjects(held.parts);
  const oracle::WorldParts parts(scene);
  CollisionOptions collision;
  collision.margin = arm_options.margin;
  RobotCollider collider(model, world, collision);
  RobotData data(model);

  const Vec3 p_W_rim = container.X_WO * Vec3(0, 0, container.model.opening->rim_height);
  const Vec3 away = p_W_rim - RobotBasePose().translation();
  const double away_yaw = std::atan2(away.y(), away.x());
  const int num_yaws = std::max(1, options.num_yaws);
  plan.reason = "no_yaw_tried";
  for (int i = 0; i < num_yaws * static_cast<int>(holds.size()); ++i) {
    const Isometry3& X_HT = holds[i / num_yaws];
    const int k = i % num_yaws;  // 0, +1, -1, +2, -2, ... steps of 2 pi / num_yaws
    const int step = (k + 1) / 2 * (k % 2 == 1 ? 1 : -1);
    const double yaw = away_yaw + 2.0 * std::numbers::pi * step / num_yaws;
    const Isometry3 X_WH = YawPose(p_W_rim.x(), p_W_rim.y(), p_W_rim.z() + options.drop_height, yaw);
    for (auto& h : held_parts) {
      h->setTransform(X_WH);
      h->computeAABB();
    }
    if (const int hit = parts.FirstHit(held_parts); hit >= 0) {
      plan.reason = "held_collision:" + scene.objects[hit].name;
      continue;
    }
    const Isometry3 X_WT = X_WH * X_HT;
    Eigen::VectorXd q;
    const oracle::ConfigCheck free = [&](const Eigen::VectorXd& c) {
      return oracle::CollisionReason(&data, c, {&collider});
    };
    if (!oracle::SolveToolIk(model, &data, X_WT, model.Home(), arm_options, free, "place", rng, &q,
                             &plan.reason))
      continue;
    plan.ok = true;
    plan.reason.clear();
    plan.X_WT = X_WT;
    plan.X_WH = X_WH;
    plan.q = q;
    return plan;
  }
  return plan;
}

}  // namespace wts
