// The oracles' FCL scene parts and floating gripper (see oracle_collision.h).
#include "sim/oracle_collision.h"

#include <algorithm>

#include <fcl/narrowphase/collision.h>

#include "core/error.h"
#include "robot/fcl_shapes.h"
#include "robot/kinematics.h"

namespace wts::oracle {
namespace {

bool AabbOverlap(const fcl::AABBd& a, const fcl::AABBd& b) {
  return a.overlap(b);
}

bool Collide(const fcl::CollisionObjectd& a, const fcl::CollisionObjectd& b) {
  fcl::CollisionRequestd request;
  fcl::CollisionResultd result;
  return fcl::collide(&a, &b, request, result) > 0;
}

}  // namespace

FclObjects ConvexPartObjects(const std::vector<ConvexPart>& parts) {
  FclObjects out;
  for (const ConvexPart& part : parts)
    out.push_back(std::make_unique<fcl::CollisionObjectd>(MakeFclConvex(part.hull), Isometry3::Identity()));
  return out;
}

WorldParts::WorldParts(const Scene& scene) {
  for (size_t i = 0; i < scene.objects.size(); ++i) {
    const SceneObject& o = scene.objects[i];
    for (const ConvexPart& part : o.model.parts) {
      auto obj = std::make_unique<fcl::CollisionObjectd>(MakeFclConvex(part.hull), o.X_WO);
      obj->computeAABB();
      parts.push_back(std::move(obj));
      owner.push_back(static_cast<int>(i));
    }
  }
}

int WorldParts::FirstHit(const FclObjects& movers, int skip) const {
  for (const auto& m : movers) {
    for (size_t k = 0; k < parts.size(); ++k) {
      if (owner[k] == skip || !AabbOverlap(m->getAABB(), parts[k]->getAABB())) continue;
      if (Collide(*m, *parts[k])) return owner[k];
    }
  }
  return -1;
}

std::vector<int> GripperLinks(const RobotModel& model) {
  const auto& links = model.links();
  const auto& joints = model.joints();
  auto fixed_parent = [&](int link) {
    const int j = links[link].parent_joint;
    return (j >= 0 && joints[j].type == JointType::Fixed) ? joints[j].parent_link : -1;
  };
  int top = model.tool_link();
  while (fixed_parent(top) >= 0) top = fixed_parent(top);
  std::vector<int> out;
  for (int l = 0; l < static_cast<int>(links.size()); ++l) {
    int cur = l;
    while (cur != top && fixed_parent(cur) >= 0) cur = fixed_parent(cur);
    if (cur == top) out.push_back(l);
  }
  return out;
}

FloatingGripper::FloatingGripper(const RobotModel& model, const GraspOracleOptions& options)
    : current_opening_(model.finger_opening()) {
  RobotData data(model);
  ForwardKinematics(model, &data, model.Home());
  const Isometry3 X_TW = ToolPose(model, data).inverse();
  for (int l : GripperLinks(model)) {
    const RobotLink& link = model.links()[l];
    const bool finger = std::find(options.finger_links.begin(), options.finger_links.end(), link.name) !=
                        options.finger_links.end();
    const Isometry3 X_TL = X_TW * data.X_WL[l];
    for (const LinkShape& s : link.shapes) {
      Shape g{s, X_TL * s.X_LS, 0.0};
      if (finger) g.outward = g.X_TS.translation().y() >= 0 ? 1.0 : -1.0;
      shapes_.push_back(g);
      objects_.push_back(std::make_unique<fcl::CollisionObjectd>(MakeFclShape(s, options.gripper_margin),
                                                                 Isometry3::Identity()));
    }
  }
}

const FclObjects& FloatingGripper::At(const Isometry3& X_WT, double opening) {
  for (size_t i = 0; i < shapes_.size(); ++i) {
    Isometry3 X_TS = shapes_[i].X_TS;
    X_TS.translation().y() -= shapes_[i].outward * 0.5 * (current_opening_ - opening);
    objects_[i]->setTransform(X_WT * X_TS);
    objects_[i]->computeAABB();
  }
  return objects_;
}

void CheckTargetIndex(const Scene& scene, int index) {
  if (index < 0 || index >= static_cast<int>(scene.objects.size()))
    throw InputError("grasp oracle: object index " + std::to_string(index) + " out of range (scene has " +
                     std::to_string(scene.objects.size()) + " objects)");
}

}  // namespace wts::oracle
