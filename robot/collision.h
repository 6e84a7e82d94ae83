#pragma once
// Robot collision checking with FCL (Model/Data split: a CollisionWorld is built once and shared read-only
// across threads; a RobotCollider is the per-thread workspace holding the robot's FCL objects).
//
// Two kinds of world, never mixed up:
//   - the TRUE world (CollisionWorld::FromScene): every object's convex parts; used to execute and judge
//     skills and to sample collision-free viewing configurations for rollouts;
//   - the PERCEIVED world (CollisionWorld::FromObservation): the observation's cuboids and OcTree; the only
//     thing the planner and the optimiser may use.
#include <memory>
#include <string>
#include <vector>

#include <octomap/OcTree.h>

#include "geometry/scene.h"
#include "perception/cuboid.h"
#include "robot/kinematics.h"
#include "robot/robot_model.h"

namespace wts {

class CollisionWorld {
 public:
  static CollisionWorld FromScene(const Scene& scene);
  // How the occupancy map enters FCL: as an fcl::OcTree (the map itself, traversed per robot shape), or as
  // one box per occupied leaf in the broadphase manager (same occupied volume; ~10x faster queries on the
  // maps we build, see docs/benchmarks.md). Both name the object "octree".
  enum class Occupancy { OcTree, LeafBoxes };
  // `tree` may be null (cuboids only); it is copied into the world (OcTree) or converted (LeafBoxes).
  static CollisionWorld FromObservation(const std::vector<Cuboid>& cuboids, const octomap::OcTree* tree,
                                        Occupancy occupancy = Occupancy::OcTree);
  CollisionWorld();
  ~CollisionWorld();
  CollisionWorld(const CollisionWorld&);  // cheap: shares the immutable FCL data
  CollisionWorld& operator=(const CollisionWorld&);

  int NumObjects() const;                         // scene objects, or cuboids (+1 for the OcTree)
  const std::string& ObjectName(int i) const;     // "table", "obstacle_3", "structure_5", "octree"
  int FindObject(const std::string& name) const;  // -1 if absent

  struct Impl;
  const Impl& impl() const { return *impl_; }

 private:
  std::shared_ptr<const Impl> impl_;
};

struct CollisionOptions {
  double margin = 0.0;         // robot shapes inflated by this much (m) against the WORLD: the planner's
                               // safety margin (self-collision uses the exact shapes)
  bool self_collision = true;  // check link pairs not in RobotModel::allowed_collisions()
  double self_margin = 0.0;    // m: of those, pairs with at least three actuated joints between them
                               // (e.g. the arm's elbow and forearm against the head, the pedestal or
                               // the shoulder) count as colliding when closer than this. Nearer pairs
                               // sit within a few mm by design (right_l5 / right_hand at 5 mm). 0 =
                               // touching only
  bool world = true;           // check against the world (InCollision; MinDistance always does)
  std::vector<std::string> ignore_objects;  // world objects never reported (e.g. the held object); names
                                            // absent from the world are fine
  std::vector<std::string> ignore_links;    // robot links never checked (e.g. the fingers while grasping);
                                            // an unknown link name throws InputError
};

// The number of actuated joints on the tree path between links a and b (0: rigidly attached). Self pairs
// three or more apart take CollisionOptions::self_margin; the start problem's self-clearance rows use them.
int ActuatedJointsBetween(const RobotModel& model, int a, int b);

struct Contact {
  std::string link;    // robot link
  std::string object;  // world object name, or the other link for self-collision
  bool self = false;
};

// The robot's shapes (and the finger opening) are taken from `model` at construction; `model` must outlive
// the collider (the world is shared). Queries allocate nothing (unless a Contact's strings grow).
class RobotCollider {
 public:
  RobotCollider(const RobotModel& model, const CollisionWorld& world, const CollisionOptions& options = {});
  ~RobotCollider();
  RobotCollider(const RobotCollider&) = delete;
  RobotCollider& operator=(const RobotCollider&) = delete;

  // After ForwardKinematics(model, data, q). Stops at the first contact; fills *contact if given.
  bool InCollision(const RobotData& data, Contact* contact = nullptr);
  // Convenience: FK + InCollision.
  bool InCollision(RobotData* data, const Eigen::VectorXd& q, Contact* contact = nullptr);
  // Minimum distance between the robot (inflated by the margin) and the world; <= 0 when in collision
  // (FCL's penetration estimate of the first intersecting pair found, or -1), +inf for an empty world.
  // Fills the closest link and object names if given. World objects only (no self-distance).
  double MinDistance(const RobotData& data, Contact* closest = nullptr);

  const CollisionOptions& options() const { return options_; }

  struct Impl;

 private:
  const RobotModel& model_;
  CollisionWorld world_;
  CollisionOptions options_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace wts
