#pragma once
// Internal to the oracles (antipodal grasps, grasp plan, place oracle): the scene's convex parts and the
// floating gripper as FCL objects, and the object-index check they share. Not part of the sim interface.
#include <memory>
#include <string>
#include <vector>

#include <fcl/narrowphase/collision_object.h>

#include "geometry/scene.h"
#include "robot/robot_model.h"
#include "sim/antipodal_grasps.h"

namespace wts::oracle {

using FclObjects = std::vector<std::unique_ptr<fcl::CollisionObjectd>>;

// One FCL object per convex part, at the identity pose (placed by the caller).
FclObjects ConvexPartObjects(const std::vector<ConvexPart>& parts);

// Every convex part of every scene object as an FCL object in W.
struct WorldParts {
  FclObjects parts;
  std::vector<int> owner;  // scene object index per part

  explicit WorldParts(const Scene& scene);
  // First scene object (index) any of `movers` (AABBs computed) intersects, skipping `skip`; -1 if none.
  int FirstHit(const FclObjects& movers, int skip = -1) const;
};

// Links rigidly attached to the tool: the highest link reached from the tool link through fixed joints and
// all its descendants through fixed joints.
std::vector<int> GripperLinks(const RobotModel& model);

// The gripper links' shapes in the tool frame T, the finger shapes movable along y_T.
class FloatingGripper {
 public:
  FloatingGripper(const RobotModel& model, const GraspOracleOptions& options);
  // Places the shapes at X_WT with the pads `opening` apart.
  const FclObjects& At(const Isometry3& X_WT, double opening);

 private:
  struct Shape {
    LinkShape shape;
    Isometry3 X_TS;        // at the model's current finger opening
    double outward = 0.0;  // finger shapes: sign of the tool-frame y they move along when opening; 0 = rigid
  };
  double current_opening_;
  std::vector<Shape> shapes_;
  FclObjects objects_;
};

// Throws InputError unless 0 <= index < the number of scene objects.
void CheckTargetIndex(const Scene& scene, int index);

}  // namespace wts::oracle
