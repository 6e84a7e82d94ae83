// Robot collision checking with FCL (see collision.h).
//
// World side: one fcl::CollisionObjectd per convex part / cuboid / OcTree, registered once in a
// DynamicAABBTreeCollisionManager and set up. It is never mutated afterwards: every query goes through the
// manager's const collide/distance (manager-vs-manager traversal reads both trees; the callbacks call the
// const narrow phase), so any number of RobotColliders on other threads can share it.
//
// Robot side (per collider): one object per link primitive, inflated by the margin, in its own
// DynamicAABBTree manager that is refitted per query. Self-collision uses separate, un-inflated objects
// (the margin is a safety distance to uncertain obstacles; the robot's own geometry is exact) over the
// precomputed list of link-pair shape pairs that are not allowed to touch, with a link-AABB pre-test (pairs
// under a self margin: a distance query instead of a collision query).
// This file instantiates OctoMap's writeBinaryData, whose header prints progress to stderr unless NDEBUG
// or OCTOMAP_NODEBUGOUT is defined (perception/CMakeLists.txt defines it for the occupancy writer): stderr
// is for errors, in the debug-sanitize build too.
#define OCTOMAP_NODEBUGOUT
#include "robot/collision.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include <fcl/broadphase/broadphase_dynamic_AABB_tree.h>
#include <fcl/geometry/octree/octree.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/collision_object.h>
#include <fcl/narrowphase/distance.h>

#include "core/error.h"
#include "robot/fcl_shapes.h"

namespace wts {
namespace {

// What an FCL object stands for (its user data). World objects: index = world object (several convex
// parts share one). Robot objects: index = the collider's shape index.
struct Tag {
  bool robot = false;
  int index = -1;
};

const Tag& TagOf(const fcl::CollisionObjectd* o) {
  return *static_cast<const Tag*>(o->getUserData());
}

}  // namespace

// ---- world --------------------------------------------------------------------------------------------
struct CollisionWorld::Impl {
  std::vector<std::string> names;                               // (NumObjects)
  std::vector<Tag> tags;                                        // (n_fcl_objects); addresses are user data
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> objects;  // (n_fcl_objects)
  std::unique_ptr<fcl::DynamicAABBTreeCollisionManagerd> manager;

  Impl() : manager(std::make_unique<fcl::DynamicAABBTreeCollisionManagerd>()) { manager->setup(); }

  void Add(std::shared_ptr<fcl::CollisionGeometryd> geometry, const Isometry3& X_WO, int object) {
    objects.push_back(std::make_unique<fcl::CollisionObjectd>(std::move(geometry), X_WO));
    tags.push_back(Tag{false, object});
  }
  // After every Add: tags no longer move, so their addresses can become user data.
  void Finish() {
    std::vector<fcl::CollisionObjectd*> raw;
    raw.reserve(objects.size());
    for (size_t i = 0; i < objects.size(); ++i) {
      objects[i]->setUserData(&tags[i]);
      objects[i]->computeAABB();
      raw.push_back(objects[i].get());
    }
    manager->registerObjects(raw);
    manager->setup();
  }
};

CollisionWorld::CollisionWorld() : impl_(std::make_shared<const Impl>()) {}
CollisionWorld::~CollisionWorld() = default;
CollisionWorld::CollisionWorld(const CollisionWorld&) = default;
CollisionWorld& CollisionWorld::operator=(const CollisionWorld&) = default;

CollisionWorld CollisionWorld::FromScene(const Scene& scene) {
  auto impl = std::make_shared<Impl>();
  for (size_t i = 0; i < scene.objects.size(); ++i) {
    const SceneObject& object = scene.objects[i];
    impl->names.push_back(object.name);
    for (const ConvexPart& part : object.model.parts) {
      if (part.hull.Empty()) continue;
      impl->Add(MakeFclConvex(part.hull), object.X_WO, static_cast<int>(i));
    }
  }
  impl->Finish();
  CollisionWorld world;
  world.impl_ = std::move(impl);
  return world;
}

CollisionWorld CollisionWorld::FromObservation(const std::vector<Cuboid>& cuboids,
                                               const octomap::OcTree* tree, Occupancy occupancy) {
  auto impl = std::make_shared<Impl>();
  std::unordered_map<std::string, int> uses;  // names stay unique even if two cuboids share a label/segment
  for (size_t i = 0; i < cuboids.size(); ++i) {
    const Cuboid& c = cuboids[i];
    if (!(c.half_extents.array() >= 0.0).all() || !c.half_extents.allFinite()) {
      throw InputError("cuboid " + std::to_string(i) + ": half extents must be finite and >= 0");
    }
    // Segment 0: an unseen region (perception/observation.h UnseenAbove), not a segment's box.
    std::string name = c.label == Role::Table ? std::string("table")
                       : c.segment == 0       ? std::string("unseen_") + ToString(c.label)
                                        : std::string(ToString(c.label)) + "_" + std::to_string(c.segment);
    const int n = uses[name]++;
    if (n > 0) name += "_" + std::to_string(n);
    impl->names.push_back(name);
    const Vec3 size = 2.0 * c.half_extents;
    impl->Add(std::make_shared<fcl::Boxd>(size.x(), size.y(), size.z()), c.X_WB, static_cast<int>(i));
  }
  if (tree != nullptr && occupancy == Occupancy::OcTree) {
    auto copy = std::make_shared<const octomap::OcTree>(*tree);
    impl->names.push_back("octree");
    impl->Add(std::make_shared<fcl::OcTreed>(copy), Isometry3::Identity(),
              static_cast<int>(impl->names.size()) - 1);
  } else if (tree != nullptr) {
    // One axis-aligned box per occupied leaf, sharing one geometry per leaf size (leaves merge when pruned).
    impl->names.push_back("octree");
    const int object = static_cast<int>(impl->names.size()) - 1;
    std::map<double, std::shared_ptr<fcl::CollisionGeometryd>> boxes;
    for (auto it = tree->begin_leafs(), end = tree->end_leafs(); it != end; ++it) {
      if (!tree->isNodeOccupied(*it)) continue;
      const double size = it.getSize();
      auto& box = boxes[size];
      if (!box) box = std::make_shared<fcl::Boxd>(size, size, size);
      impl->Add(box, MakePose(Vec3(it.getX(), it.getY(), it.getZ())), object);
    }
  }
  impl->Finish();
  CollisionWorld world;
  world.impl_ = std::move(impl);
  return world;
}

int CollisionWorld::NumObjects() const {
  return static_cast<int>(impl_->names.size());
}

const std::string& CollisionWorld::ObjectName(int i) const {
  if (i < 0 || i >= NumObjects()) {
    throw InputError("collision world: object index " + std::to_string(i) + " out of range (" +
                     std::to_string(NumObjects()) + " objects)");
  }
  return impl_->names[i];
}

int CollisionWorld::FindObject(const std::string& name) const {
  const auto& names = impl_->names;
  const auto it = std::find(names.begin(), names.end(), name);
  return it == names.end() ? -1 : static_cast<int>(it - names.begin());
}

// ---- robot --------------------------------------------------------------------------------------------
struct RobotCollider::Impl {
  struct Shape {
    int link = -1;
    Isometry3 X_LS = Isometry3::Identity();
    std::unique_ptr<fcl::CollisionObjectd> world_object;  // inflated by the margin
    std::unique_ptr<fcl::CollisionObjectd> self_object;   // exact; null when margin == 0 (world_object used)
    fcl::CollisionObjectd* SelfObject() const { return self_object ? self_object.get() : world_object.get(); }
  };
  struct SelfPair {
    int link_a = -1, link_b = -1;
    std::vector<std::pair<int, int>> shapes;  // shape index pairs
    double margin = 0.0;                      // CollisionOptions::self_margin where it applies, else 0
  };

  std::vector<Shape> shapes;
  std::vector<Tag> tags;                    // (n_shapes), user data of the world objects
  std::vector<int> links;                   // links with shapes, not ignored
  std::vector<int> link_first, link_count;  // (n_links) their range in `shapes` (grouped by link)
  std::vector<fcl::AABBd> link_aabb;        // (n_links) union of the exact shapes' AABBs, per query
  std::vector<SelfPair> self_pairs;
  std::vector<char> ignored_object;               // (world NumObjects)
  fcl::DynamicAABBTreeCollisionManagerd manager;  // the inflated shapes
  bool manager_registered = false;

  // Callback state (reused: no allocation per query).
  fcl::CollisionRequestd collision_request;
  fcl::CollisionResultd collision_result;
  fcl::DistanceRequestd distance_request;
  fcl::DistanceResultd distance_result;
  bool hit = false;
  int hit_shape = -1, hit_object = -1;
  double min_distance = 0;

  void Update(const RobotData& data) {
    for (Shape& s : shapes) {
      const Isometry3 X_WS = data.X_WL[s.link] * s.X_LS;
      s.world_object->setTransform(X_WS);
      s.world_object->computeAABB();
      if (s.self_object) {
        s.self_object->setTransform(X_WS);
        s.self_object->computeAABB();
      }
    }
    if (manager_registered) manager.update();
  }

  // World object o_world vs robot object o_robot, whichever order FCL hands them in.
  static bool Order(fcl::CollisionObjectd* o1, fcl::CollisionObjectd* o2, fcl::CollisionObjectd** world,
                    fcl::CollisionObjectd** robot) {
    const bool first_is_robot = TagOf(o1).robot;
    *robot = first_is_robot ? o1 : o2;
    *world = first_is_robot ? o2 : o1;
    return TagOf(*robot).robot && !TagOf(*world).robot;
  }

  static bool CollideCallback(fcl::CollisionObjectd* o1, fcl::CollisionObjectd* o2, void* cdata) {
    auto* self = static_cast<Impl*>(cdata);
    fcl::CollisionObjectd *world = nullptr, *robot = nullptr;
    if (!Order(o1, o2, &world, &robot)) return false;
    const int object = TagOf(world).index;
    if (self->ignored_object[object]) return false;
    self->collision_result.clear();
    if (fcl::collide(world, robot, self->collision_request, self->collision_result) == 0) return false;
    self->hit = true;
    self->hit_shape = TagOf(robot).index;
    self->hit_object = object;
    return true;  // early exit
  }

  static bool DistanceCallback(fcl::CollisionObjectd* o1, fcl::CollisionObjectd* o2, void* cdata,
                               double& dist) {
    auto* self = static_cast<Impl*>(cdata);
    fcl::CollisionObjectd *world = nullptr, *robot = nullptr;
    if (!Order(o1, o2, &world, &robot)) return false;
    const int object = TagOf(world).index;
    if (self->ignored_object[object]) return false;
    self->distance_result.clear();
    const double d = fcl::distance(world, robot, self->distance_request, self->distance_result);
    if (d < self->min_distance) {
      self->min_distance = d;
      self->hit_shape = TagOf(robot).index;
      self->hit_object = object;
    }
    dist = self->min_distance;         // lets the traversal prune farther pairs
    return self->min_distance <= 0.0;  // in collision: stop
  }

  bool SelfCollision(const RobotData& data, int* shape_a, int* shape_b) {
    for (size_t k = 0; k < links.size(); ++k) {
      fcl::AABBd& box = link_aabb[k];
      box = shapes[link_first[k]].SelfObject()->getAABB();
      for (int i = 1; i < link_count[k]; ++i) box += shapes[link_first[k] + i].SelfObject()->getAABB();
    }
    // Boxes closer than m: the first grown by m (one side suffices) when there is a margin.
    auto within = [](const fcl::AABBd& x, const fcl::AABBd& y, double m) {
      if (m <= 0.0) return x.overlap(y);
      fcl::AABBd grown = x;
      grown.expand(fcl::Vector3d::Constant(m));
      return grown.overlap(y);
    };
    for (const SelfPair& pair : self_pairs) {
      const double m = pair.margin;
      if (!within(link_aabb[pair.link_a], link_aabb[pair.link_b], m)) continue;
      for (const auto& [a, b] : pair.shapes) {
        const fcl::CollisionObjectd* oa = shapes[a].SelfObject();
        const fcl::CollisionObjectd* ob = shapes[b].SelfObject();
        if (!within(oa->getAABB(), ob->getAABB(), m)) continue;
        bool hit = false;
        if (m > 0.0) {  // a distance query under a margin, a collision query without
          distance_result.clear();
          hit = fcl::distance(oa, ob, distance_request, distance_result) < m;
        } else {
          collision_result.clear();
          hit = fcl::collide(oa, ob, collision_request, collision_result) > 0;
        }
        if (hit) {
          *shape_a = a;
          *shape_b = b;
          return true;
        }
      }
    }
    return false;
  }
};

// Their support chains (root first) share a prefix, the joints above the common ancestor; the rest of each
// chain lies on the path.
int ActuatedJointsBetween(const RobotModel& model, int a, int b) {
  const std::vector<int>& sa = model.support_joints(a);
  const std::vector<int>& sb = model.support_joints(b);
  const auto common = std::mismatch(sa.begin(), sa.end(), sb.begin(), sb.end()).first - sa.begin();
  return static_cast<int>(sa.size() + sb.size()) - 2 * static_cast<int>(common);
}

RobotCollider::RobotCollider(const RobotModel& model, const CollisionWorld& world,
                             const CollisionOptions& options)
    : model_(model), world_(world), options_(options), impl_(std::make_unique<Impl>()) {
  Impl& im = *impl_;
  if (!(options.self_margin >= 0.0) || !std::isfinite(options.self_margin)) {
    throw InputError("collision self_margin must be finite and >= 0, got " +
                     std::to_string(options.self_margin));
  }
  const int n_links = static_cast<int>(model.links().size());
  std::vector<char> ignored_link(n_links, 0);
  for (const std::string& name : options.ignore_links) ignored_link[model.LinkIndex(name)] = 1;
  im.ignored_object.assign(world.NumObjects(), 0);
  for (const std::string& name : options.ignore_objects) {
    const int i = world.FindObject(name);
    if (i >= 0) im.ignored_object[i] = 1;  // absent names are fine (e.g. the target has no cuboid)
  }

  for (int l = 0; l < n_links; ++l) {
    if (ignored_link[l] || model.links()[l].shapes.empty()) continue;
    im.links.push_back(l);
    im.link_first.push_back(static_cast<int>(im.shapes.size()));
    im.link_count.push_back(static_cast<int>(model.links()[l].shapes.size()));
    for (const LinkShape& shape : model.links()[l].shapes) {
      Impl::Shape s;
      s.link = l;
      s.X_LS = shape.X_LS;
      s.world_object = std::make_unique<fcl::CollisionObjectd>(MakeFclShape(shape, options.margin));
      if (options.margin > 0.0)
        s.self_object = std::make_unique<fcl::CollisionObjectd>(MakeFclShape(shape, 0.0));
      im.shapes.push_back(std::move(s));
    }
  }
  im.link_aabb.resize(im.links.size());
  im.tags.resize(im.shapes.size());
  std::vector<fcl::CollisionObjectd*> raw;
  for (size_t i = 0; i < im.shapes.size(); ++i) {
    im.tags[i] = Tag{true, static_cast<int>(i)};
    im.shapes[i].world_object->setUserData(&im.tags[i]);
    raw.push_back(im.shapes[i].world_object.get());
  }
  if (!raw.empty()) {
    im.manager.registerObjects(raw);
    im.manager.setup();
    im.manager_registered = true;
  }

  if (options.self_collision) {
    std::vector<char> allowed(static_cast<size_t>(n_links) * n_links, 0);
    for (const auto& [a, b] : model.allowed_collisions()) {
      allowed[static_cast<size_t>(a) * n_links + b] = allowed[static_cast<size_t>(b) * n_links + a] = 1;
    }
    for (size_t ka = 0; ka < im.links.size(); ++ka) {
      for (size_t kb = ka + 1; kb < im.links.size(); ++kb) {
        const int la = im.links[ka], lb = im.links[kb];
        if (allowed[static_cast<size_t>(la) * n_links + lb]) continue;
        if (!model.links()[la].moves && !model.links()[lb].moves) continue;  // fixed relative pose
        Impl::SelfPair pair{static_cast<int>(ka),
                            static_cast<int>(kb),
                            {},
                            ActuatedJointsBetween(model, la, lb) >= 3 ? options.self_margin : 0.0};
        for (int i = 0; i < im.link_count[ka]; ++i) {
          for (int j = 0; j < im.link_count[kb]; ++j)
            pair.shapes.emplace_back(im.link_first[ka] + i, im.link_first[kb] + j);
        }
        im.self_pairs.push_back(std::move(pair));
      }
    }
  }

  im.collision_request.num_max_contacts = 1;
  im.collision_request.enable_contact = false;
  im.distance_request.enable_signed_distance = true;
  im.distance_request.enable_nearest_points = false;
}

RobotCollider::~RobotCollider() = default;

bool RobotCollider::InCollision(const RobotData& data, Contact* contact) {
  Impl& im = *impl_;
  im.Update(data);
  // Self-collision first: a few AABB tests and narrow phases, cheaper than the world (an OcTree especially).
  int a = -1, b = -1;
  if (options_.self_collision && im.SelfCollision(data, &a, &b)) {
    if (contact != nullptr) {
      contact->link = model_.links()[im.shapes[a].link].name;
      contact->object = model_.links()[im.shapes[b].link].name;
      contact->self = true;
    }
    return true;
  }
  if (options_.world && im.manager_registered) {
    im.hit = false;
    world_.impl().manager->collide(&im.manager, &im, &Impl::CollideCallback);
    if (im.hit) {
      if (contact != nullptr) {
        contact->link = model_.links()[im.shapes[im.hit_shape].link].name;
        contact->object = world_.ObjectName(im.hit_object);
        contact->self = false;
      }
      return true;
    }
  }
  return false;
}

bool RobotCollider::InCollision(RobotData* data, const Eigen::VectorXd& q, Contact* contact) {
  ForwardKinematics(model_, data, q);
  return InCollision(*data, contact);
}

double RobotCollider::MinDistance(const RobotData& data, Contact* closest) {
  Impl& im = *impl_;
  im.Update(data);
  im.min_distance = std::numeric_limits<double>::infinity();
  im.hit_shape = im.hit_object = -1;
  if (im.manager_registered) world_.impl().manager->distance(&im.manager, &im, &Impl::DistanceCallback);
  if (closest != nullptr) {
    const bool found = im.hit_shape >= 0;
    closest->link = found ? model_.links()[im.shapes[im.hit_shape].link].name : std::string();
    closest->object = found ? world_.ObjectName(im.hit_object) : std::string();
    closest->self = false;
  }
  return im.min_distance;
}

}  // namespace wts
