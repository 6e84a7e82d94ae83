// GenerateScene: the six environment types of the paper (Experimental Setup, Appendix C).
//
//   env 1  target on the open table           env 2  target + obstacles around it on the table
//   env 3  target inside a drawer-like cabinet env 4  env 3 + obstacles (inside, on top, around)
//   env 5  target on a board of a shelf unit   env 6  env 5 + obstacles (same board, other boards, table)
//
// Placement is rejection sampling on support rectangles: an object rests exactly on its support (its mesh's
// min z is the support height, its footprint inside the rectangle) and keeps GenerateOptions::clearance from
// every other object, checked with FCL's GJK distance on convex parts (not by luck). The target stays inside
// the robot's reach band and visible from the head camera (segments from the camera to points of the target
// are tested against the convex parts of every other object).
#include <algorithm>
#include <cmath>
#include <memory>
#include <numbers>
#include <string>

#include <fcl/geometry/shape/convex.h>
#include <fcl/narrowphase/collision_object.h>
#include <fcl/narrowphase/distance.h>

#include "core/error.h"
#include "geometry/camera.h"
#include "geometry/fcl_convex.h"
#include "geometry/object_set.h"
#include "geometry/scene.h"
#include "geometry/shapes.h"
#include "geometry/structures.h"

namespace wts {
namespace {

constexpr double kTableLength = 1.0;  // x, m
constexpr double kTableWidth = 1.4;   // y, m
constexpr double kTableThickness = 0.04;
constexpr double kTableMargin = 0.03;  // keep objects this far inside the table edges
constexpr double kTargetGap = 0.025;   // obstacles keep this far from the target (the gripper needs room)
constexpr double kStructureHeadroom = 0.08;       // room above a target on a shelf board (grasp)
constexpr double kStructureHeadroomPlace = 0.30;  // room above a container on a shelf board (place)
constexpr double kMinTargetVisibility = 0.4;      // of the target's sample points seen by the head camera
constexpr double kAdjacentFraction = 0.5;    // obstacles on the target's support drawn just around it ...
constexpr double kAdjacentBand = 0.08;       // ... within this of kTargetGap from its footprint (m)
constexpr double kDrawerCoveredReach = 0.2;  // the target may stand this far (fraction) into the covered part
constexpr double kDrawerOverhangPlace[2] = {0.3, 0.8};  // place: the cabinet top over this much of the
constexpr double kDrawerOverhangGrasp[2] = {0.0, 0.0};  // pulled-out drawer; grasp: flush (and no draw)
constexpr double kDrawerSideRoom = 0.16;                // drawer width beyond the target's diameter (grasp)
constexpr double kDrawerSideRoomPlace = 0.30;  // ... beyond the container's (place: obstacles beside it)
constexpr uint64_t kPurposeScene = 0x5C3E;

// Sawyer right_j1 (shoulder) axis position in the base frame (as in sawyer.urdf: j0 at z 0.08; j1 at
// (0.081, 0.05, 0.237) from l0): the reach band is measured horizontally from it.
Vec3 ShoulderW() {
  return RobotBasePose() * Vec3(0.081, 0.0, 0.317);
}

// ---- FCL geometry of a placed object ---------------------------------------------------------------
struct PartGeometry {
  std::shared_ptr<fcl::Convexd> shape;
  Eigen::AlignedBox3d aabb_W;
  Isometry3 X_WO;
};

std::vector<PartGeometry> BuildGeometry(const SceneObject& object) {
  std::vector<PartGeometry> out;
  out.reserve(object.model.parts.size());
  for (const ConvexPart& part : object.model.parts) {
    PartGeometry g;
    g.shape = MakeFclConvex(part.hull);
    g.aabb_W = part.hull.Transformed(object.X_WO).Bounds();
    g.X_WO = object.X_WO;
    out.push_back(std::move(g));
  }
  return out;
}

double AabbGap(const Eigen::AlignedBox3d& a, const Eigen::AlignedBox3d& b) {
  const Vec3 gap = (a.min() - b.max()).cwiseMax(b.min() - a.max()).cwiseMax(0.0);
  return gap.norm();
}

// Minimum distance between two parts lists; parts of `b` listed in `skip_b` are ignored. Pairs whose AABBs
// are farther apart than `stop_above` are not sent to FCL (the result is then only a lower bound above it).
double PartsDistance(const std::vector<PartGeometry>& a, const std::vector<PartGeometry>& b, int skip_b,
                     double stop_above) {
  double best = std::numeric_limits<double>::infinity();
  fcl::DistanceRequestd request;
  for (const PartGeometry& pa : a) {
    for (size_t j = 0; j < b.size(); ++j) {
      if (static_cast<int>(j) == skip_b) continue;
      const PartGeometry& pb = b[j];
      const double lower = AabbGap(pa.aabb_W, pb.aabb_W);
      if (lower > stop_above) {
        best = std::min(best, lower);
        continue;
      }
      fcl::DistanceResultd result;
      const double d = fcl::distance(pa.shape.get(), pa.X_WO, pb.shape.get(), pb.X_WO, request, result);
      best = std::min(best, d);  // FCL reports -1 for intersecting pairs
      if (best < 0) return best;
    }
  }
  return best;
}

// ---- scene building --------------------------------------------------------------------------------
struct Builder {
  const EnvSpec& spec;
  const GenerateOptions& options;
  Scene scene;
  std::vector<std::vector<PartGeometry>> geometry;  // parallel to scene.objects
  DepthCamera head = HeadCamera(160, 96);
  std::vector<Vec3> target_samples{};  // frame O of the target

  void Add(SceneObject object) {
    geometry.push_back(BuildGeometry(object));
    scene.objects.push_back(std::move(object));
  }

  // Smallest distance from a candidate to every placed object, except the support part it rests on.
  double Clearance(const std::vector<PartGeometry>& candidate, const Support& support, int ignore_object,
                   double* to_target) const {
    double best = std::numeric_limits<double>::infinity();
    *to_target = best;
    for (size_t i = 0; i < geometry.size(); ++i) {
      if (static_cast<int>(i) == ignore_object) continue;
      const bool is_support = static_cast<int>(i) == support.object;
      if (is_support && support.part < 0) continue;  // resting on a whole object (the table)
      const int skip = is_support ? support.part : -1;
      const double d = PartsDistance(candidate, geometry[i], skip, 0.05);
      if (static_cast<int>(i) == scene.target) *to_target = d;
      best = std::min(best, d);
      if (best < 0) return best;
    }
    return best;
  }

  // Fraction of sample points of the target that the head camera sees: inside the image and with the segment
  // from the camera centre to the point crossing no convex part of any other object.
  double TargetVisibility() const {
    const SceneObject& target = scene.objects[scene.target];
    const Vec3 eye = head.X_WC.translation();
    const Isometry3 X_CW = head.X_WC.inverse();
    int total = 0, seen = 0;
    for (const Vec3& p_O : target_samples) {
      ++total;
      const Vec3 p_W = target.X_WO * p_O;
      const Vec3 p_C = X_CW * p_W;
      if (p_C.z() <= head.min_depth) continue;
      const double u = head.K.fx * p_C.x() / p_C.z() + head.K.cx,
                   v = head.K.fy * p_C.y() / p_C.z() + head.K.cy;
      if (u < 0 || v < 0 || u >= head.K.width || v >= head.K.height) continue;
      // Shorten the segment by 3 mm so the target's own supporting surface does not count as occluding it.
      const Vec3 end = p_W + (eye - p_W).normalized() * 0.003;
      if (!SegmentBlocked(eye, end, scene.target)) ++seen;
    }
    return total ? static_cast<double>(seen) / total : 0.0;
  }

  // Points spread over the target's surface (frame O): vertices and face centroids, about 128 of them.
  void SampleTarget() {
    const TriMesh& m = scene.objects[scene.target].model.mesh;
    target_samples.clear();
    const int n = m.NumVertices() + m.NumFaces();
    const int stride = std::max(1, n / 128);
    for (int i = 0; i < n; i += stride) {
      if (i < m.NumVertices()) {
        target_samples.push_back(m.V.col(i));
      } else {
        const int f = i - m.NumVertices();
        target_samples.push_back((m.V.col(m.F(0, f)) + m.V.col(m.F(1, f)) + m.V.col(m.F(2, f))) / 3.0);
      }
    }
  }

  bool SegmentBlocked(const Vec3& a, const Vec3& b, int ignore) const {
    Eigen::AlignedBox3d seg(a.cwiseMin(b), a.cwiseMax(b));
    for (size_t i = 0; i < scene.objects.size(); ++i) {
      if (static_cast<int>(i) == ignore) continue;
      const SceneObject& o = scene.objects[i];
      const Isometry3 X_OW = o.X_WO.inverse();
      const Vec3 a_O = X_OW * a, b_O = X_OW * b;
      for (size_t k = 0; k < o.model.parts.size(); ++k) {
        if (!geometry[i][k].aabb_W.intersects(seg)) continue;
        if (SegmentHitsConvex(o.model.parts[k], a_O, b_O)) return true;
      }
    }
    return false;
  }

  // Cyrus-Beck clipping of the segment against the part's half-spaces n.p + d <= 0.
  static bool SegmentHitsConvex(const ConvexPart& part, const Vec3& a, const Vec3& b) {
    double t0 = 0.0, t1 = 1.0;
    const Vec3 ab = b - a;
    for (int j = 0; j < part.planes.cols(); ++j) {
      const Vec3 n = part.planes.col(j).head<3>();
      const double num = n.dot(a) + part.planes(3, j), den = n.dot(ab);
      if (std::abs(den) < 1e-15) {
        if (num > 0) return false;
        continue;
      }
      const double t = -num / den;
      if (den < 0)
        t0 = std::max(t0, t);
      else
        t1 = std::min(t1, t);
      if (t0 > t1) return false;
    }
    return true;
  }
};

// True if the rotated footprint rectangle (half sizes `half`, yaw, centre xy) lies inside the support.
bool FootprintInside(const Support& s, const Eigen::Vector2d& centre_W, double radius) {
  const Vec3 p_S = s.X_WS.inverse() * Vec3(centre_W.x(), centre_W.y(), s.X_WS.translation().z());
  return std::abs(p_S.x()) + radius <= s.half_extents.x() && std::abs(p_S.y()) + radius <= s.half_extents.y();
}

Support PlaceSupport(const Support& s_D, const Isometry3& X_WD, int object) {
  Support s = s_D;
  s.X_WS = X_WD * s_D.X_WS;
  s.object = object;
  return s;
}

SceneObject MakeTable() {
  SceneObject table;
  table.name = "table";
  table.role = Role::Table;
  table.kind = "table";
  const TriMesh top = MakeBox(Vec3(kTableLength, kTableWidth, kTableThickness));
  const Isometry3 X_OT = MakePose(Vec3(0, 0, kTableThickness / 2));  // frame O at the bottom face centre
  table.model.kind = ObjectKind::Box;
  table.model.mesh = top.Transformed(X_OT);
  table.model.parts.push_back(ConvexPart::FromHull(table.model.mesh));
  table.model.mass = 30.0;
  table.X_WO = MakePose(Vec3(0, 0, -kTableThickness));  // top surface at z = 0
  return table;
}

Support TableSupport() {
  Support s;
  s.X_WS = Isometry3::Identity();
  s.half_extents = Eigen::Vector2d(kTableLength / 2 - kTableMargin, kTableWidth / 2 - kTableMargin);
  s.clear_height = 2.0;
  s.object = 0;
  s.part = -1;
  return s;
}

// A random point whose horizontal distance from the shoulder is in the reach band, within +-35 degrees of
// straight ahead.
Eigen::Vector2d SampleReachablePoint(Rng& rng) {
  const Vec3 s = ShoulderW();
  const double rho = rng.Uniform(kMinReach + 0.05, kMaxReach - 0.05);
  const double phi = rng.Uniform(-35.0, 35.0) * std::numbers::pi / 180.0;
  return Eigen::Vector2d(s.x() + rho * std::cos(phi), s.y() + rho * std::sin(phi));
}

double ReachDistance(const Vec3& p_W) {
  return (p_W - ShoulderW()).head<2>().norm();
}

}  // namespace

// ----------------------------------------------------------------------------------------------------
const char* ToString(Role role) {
  switch (role) {
    case Role::Table:
      return "table";
    case Role::Target:
      return "target";
    case Role::Obstacle:
      return "obstacle";
    case Role::Structure:
      return "structure";
  }
  return "?";
}
const char* ToString(Task task) {
  return task == Task::Grasp ? "grasp" : "place";
}
Task ParseTask(const std::string& name) {
  if (name == "grasp") return Task::Grasp;
  if (name == "place") return Task::Place;
  throw InputError("task '" + name + "': expected grasp or place");
}
const char* ToString(ObjectSetUse use) {
  switch (use) {
    case ObjectSetUse::Both:
      return "both";
    case ObjectSetUse::Targets:
      return "targets";
    case ObjectSetUse::Obstacles:
      return "obstacles";
  }
  return "?";
}
ObjectSetUse ParseObjectSetUse(const std::string& name) {
  for (ObjectSetUse use : {ObjectSetUse::Both, ObjectSetUse::Targets, ObjectSetUse::Obstacles})
    if (name == ToString(use)) return use;
  throw InputError("object set use '" + name + "': expected targets, obstacles or both");
}

bool EnvSpec::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (type < 1 || type > 6)
    return fail("env " + std::to_string(type) + ": expected an environment type 1..6");
  if (min_obstacles < 0 || max_obstacles < min_obstacles || max_obstacles > 30)
    return fail("obstacles " + std::to_string(min_obstacles) + ".." + std::to_string(max_obstacles) +
                ": expected 0 <= min <= max <= 30");
  if (!(near_radius > 0.05 && near_radius < 1.0))
    return fail("near_radius " + std::to_string(near_radius) + ": expected 0.05..1 m");
  if (objects) {
    const std::string split = std::string(" in the ") + ToString(objects->split) + " split (" +
                              std::to_string(objects->objects.size()) + " objects; wts objects check " +
                              objects->dir + " says why)";
    if (objects_use != ObjectSetUse::Obstacles && objects->Targets(task).empty())
      return fail(objects->dir + ": no object usable as a " +
                  (task == Task::Grasp ? "grasp target (graspable, resting stably upright)"
                                       : "place target (a container with an open top)") +
                  split);
    if (objects_use != ObjectSetUse::Targets && HasObstacles() && objects->obstacles.empty())
      return fail(objects->dir + ": no object usable as an obstacle" + split);
  }
  return true;
}

Isometry3 RobotBasePose() {
  return MakePose(Vec3(-0.75, 0.0, 0.0));
}
Vec3 TargetRegionCentre() {
  return Vec3(-0.05, 0.0, 0.0);
}

double ObjectDistance(const SceneObject& a, const SceneObject& b) {
  return PartsDistance(BuildGeometry(a), BuildGeometry(b), -1, std::numeric_limits<double>::infinity());
}

namespace {

// Places the target (and the structure around it for env 3-6). Returns false to ask for a new draw.
// One of the object set's objects usable for a role (`pool`: indices into the set), drawn uniformly.
const ObjectSetEntry& DrawFromSet(const ObjectSet& set, const std::vector<int>& pool, Rng& rng) {
  return set.objects[static_cast<size_t>(
      pool[static_cast<size_t>(rng.UniformInt(0, static_cast<int>(pool.size()) - 1))])];
}

// The SceneObject::kind of an object set's object.
std::string SetKind(const ObjectSetEntry& e) {
  return "set:" + e.name;
}

bool SetTargets(const EnvSpec& spec) {
  return spec.objects && spec.objects_use != ObjectSetUse::Obstacles;
}
bool SetObstacles(const EnvSpec& spec) {
  return spec.objects && spec.objects_use != ObjectSetUse::Targets;
}

bool PlaceTargetAndStructure(Builder& b, Rng& rng) {
  const EnvSpec& spec = b.spec;
  SceneObject target;
  target.name = "target";
  target.role = Role::Target;
  if (SetTargets(spec)) {
    const ObjectSetEntry& e = DrawFromSet(*spec.objects, spec.objects->Targets(spec.task), rng);
    target.kind = SetKind(e);
    target.model = e.model;
  } else {
    const auto& kinds = spec.task == Task::Grasp ? GraspableKinds() : ContainerKinds();
    const ObjectKind kind = kinds[rng.UniformInt(0, static_cast<int>(kinds.size()) - 1)];
    target.kind = ToString(kind);
    target.model = MakeObject(kind, rng);
  }
  const double radius = FootprintRadius(target.model), height = ObjectHeight(target.model);
  const double yaw = rng.Uniform(-std::numbers::pi, std::numbers::pi);
  const Eigen::Vector2d p = SampleReachablePoint(rng);

  if (!spec.HasDrawer() && !spec.HasShelf()) {
    const Support table = b.scene.supports[0];
    if (!FootprintInside(table, p, radius)) return false;
    target.X_WO = YawPose(p.x(), p.y(), 0.0, yaw);
    b.scene.target = static_cast<int>(b.scene.objects.size());
    b.scene.target_support = table;
    b.Add(std::move(target));
    return true;
  }

  // A structure that faces the robot (+-23 degrees), placed so that the target point p lies inside it.
  const double headroom = spec.task == Task::Grasp ? kStructureHeadroom : kStructureHeadroomPlace;
  const double side_room = spec.task == Task::Grasp ? kDrawerSideRoom : kDrawerSideRoomPlace;
  const double(&overhang)[2] = spec.task == Task::Grasp ? kDrawerOverhangGrasp : kDrawerOverhangPlace;
  StructureModel s = spec.HasDrawer()
                         ? MakeDrawer(rng, radius, side_room, kDrawerCoveredReach, overhang[0], overhang[1])
                         : MakeShelf(rng, radius, height, headroom);
  const Vec3 shoulder = ShoulderW();
  const double facing = std::atan2(p.y() - shoulder.y(), p.x() - shoulder.x());  // +x_D points away
  const double psi = facing + rng.Uniform(-0.4, 0.4);
  const int level = s.interior[rng.UniformInt(0, static_cast<int>(s.interior.size()) - 1)];
  const Support& in_D = s.supports[level];
  // Target offset inside the support: front 70 % of the depth, anywhere across, with margins.
  const double mx = in_D.half_extents.x() - radius - 0.01, my = in_D.half_extents.y() - radius - 0.02;
  if (mx <= 0 || my <= 0) return false;
  const double ox = rng.Uniform(-mx, -mx + 1.4 * mx), oy = rng.Uniform(-my, my);
  const Vec3 offset_D = in_D.X_WS * Vec3(ox, oy, 0.0);  // target position in D
  const Eigen::Rotation2Dd R(psi);
  const Eigen::Vector2d origin = p - R * offset_D.head<2>();
  const Isometry3 X_WD = YawPose(origin.x(), origin.y(), 0.0, psi);
  // The structure's footprint must be on the table.
  for (int sx = -1; sx <= 1; sx += 2)
    for (int sy = -1; sy <= 1; sy += 2) {
      const Vec3 corner = X_WD * Vec3(sx * s.footprint_half.x(), sy * s.footprint_half.y(), 0);
      if (!FootprintInside(b.scene.supports[0], corner.head<2>(), 0.0)) return false;
    }
  SceneObject structure;
  structure.name = spec.HasDrawer() ? "drawer" : "shelf";
  structure.kind = structure.name;
  structure.role = Role::Structure;
  structure.model = std::move(s.model);
  structure.X_WO = X_WD;
  const int structure_index = static_cast<int>(b.scene.objects.size());
  b.Add(std::move(structure));
  for (const Support& sd : s.supports) b.scene.supports.push_back(PlaceSupport(sd, X_WD, structure_index));
  const Support target_support = PlaceSupport(in_D, X_WD, structure_index);

  target.X_WO = YawPose(p.x(), p.y(), (X_WD * offset_D).z(), yaw);
  std::vector<PartGeometry> g = BuildGeometry(target);
  double to_target = 0;
  if (b.Clearance(g, target_support, -1, &to_target) < b.options.clearance) return false;
  b.scene.target = static_cast<int>(b.scene.objects.size());
  b.scene.target_support = target_support;
  b.Add(std::move(target));
  // The structure goes after the target in the object list (objects[1] is always the target).
  std::swap(b.scene.objects[structure_index], b.scene.objects[b.scene.target]);
  std::swap(b.geometry[structure_index], b.geometry[b.scene.target]);
  const int new_structure = b.scene.target;
  b.scene.target = structure_index;
  for (Support& sup : b.scene.supports)
    if (sup.object == structure_index) sup.object = new_structure;
  b.scene.target_support.object = new_structure;
  return true;
}

// Candidate supports for obstacles with their sampling weights: the target's own support (near the target),
// the other supports of the structure, and the table around the structure.
struct SupportChoice {
  int index;  // into scene.supports
  double weight;
  bool near_target;  // restrict to near_radius around the target
};

std::vector<SupportChoice> ObstacleSupports(const Scene& scene) {
  std::vector<SupportChoice> out;
  const Support& ts = scene.target_support;
  for (size_t i = 0; i < scene.supports.size(); ++i) {
    const Support& s = scene.supports[i];
    const bool same = s.object == ts.object && s.part == ts.part;
    if (same)
      out.push_back({static_cast<int>(i), 0.5, true});
    else if (s.object == 0)
      out.push_back({static_cast<int>(i), 0.3, false});  // the table, around the structure
    else
      out.push_back({static_cast<int>(i), 0.2 / std::max<size_t>(1, scene.supports.size() - 2), false});
  }
  return out;
}

void PlaceObstacles(Builder& b, Rng& rng) {
  const EnvSpec& spec = b.spec;
  const int count = rng.UniformInt(spec.min_obstacles, spec.max_obstacles);
  const std::vector<SupportChoice> choices = ObstacleSupports(b.scene);
  double total_weight = 0;
  for (const auto& c : choices) total_weight += c.weight;
  const Vec3 target_W = b.scene.Target().X_WO.translation();
  const double target_radius = FootprintRadius(b.scene.Target().model);
  const double min_visibility = 0.7 * b.TargetVisibility();
  int placed = 0;
  for (int n = 0; n < count; ++n) {
    std::string kind_name;
    ObjectModel model;
    if (SetObstacles(spec)) {
      const ObjectSetEntry& e = DrawFromSet(*spec.objects, spec.objects->obstacles, rng);
      kind_name = SetKind(e);
      model = e.model;
    } else {
      const auto& kinds = ObstacleKinds();
      const ObjectKind kind = kinds[rng.UniformInt(0, static_cast<int>(kinds.size()) - 1)];
      kind_name = ToString(kind);
      model = MakeObject(kind, rng);
    }
    const double radius = FootprintRadius(model), height = ObjectHeight(model);
    for (int attempt = 0; attempt < b.options.max_attempts; ++attempt) {
      double pick = rng.Uniform(0.0, total_weight);
      size_t c = 0;
      while (c + 1 < choices.size() && pick > choices[c].weight) pick -= choices[c++].weight;
      const Support& s = b.scene.supports[choices[c].index];
      if (height > s.clear_height - 0.01) continue;
      Vec3 p_W;
      if (choices[c].near_target && rng.Uniform(0.0, 1.0) < kAdjacentFraction) {
        // Surrounding the target: just outside its footprint, kTargetGap..+kAdjacentBand from it.
        const double phi = rng.Uniform(-std::numbers::pi, std::numbers::pi);
        const double d = target_radius + radius + rng.Uniform(kTargetGap, kTargetGap + kAdjacentBand);
        p_W = Vec3(target_W.x() + d * std::cos(phi), target_W.y() + d * std::sin(phi),
                   s.X_WS.translation().z());
      } else {
        // y, then x: sequenced, in the order GCC evaluated the constructor's arguments (unspecified order).
        const double y = rng.Uniform(-s.half_extents.y(), s.half_extents.y());
        const double x = rng.Uniform(-s.half_extents.x(), s.half_extents.x());
        const Vec3 p_S(x, y, 0.0);
        p_W = s.X_WS * p_S;
      }
      const double reach = choices[c].near_target ? spec.near_radius : spec.near_radius + 0.20;
      if ((p_W - target_W).head<2>().norm() > reach) continue;
      if (!FootprintInside(s, p_W.head<2>(), radius)) continue;
      SceneObject obstacle;
      obstacle.name = "obstacle_" + std::to_string(placed);
      obstacle.role = Role::Obstacle;
      obstacle.kind = kind_name;
      obstacle.model = model;
      obstacle.X_WO = YawPose(p_W.x(), p_W.y(), p_W.z(), rng.Uniform(-std::numbers::pi, std::numbers::pi));
      std::vector<PartGeometry> g = BuildGeometry(obstacle);
      double to_target = 0;
      const double gap = b.Clearance(g, s, -1, &to_target);
      if (gap < b.options.clearance || to_target < kTargetGap) continue;
      b.Add(std::move(obstacle));
      if (b.options.check_visibility && b.TargetVisibility() < min_visibility) {  // it hides the target
        b.scene.objects.pop_back();
        b.geometry.pop_back();
        continue;
      }
      ++placed;
      break;
    }
  }
}

}  // namespace

Scene GenerateScene(const EnvSpec& spec, uint64_t seed, const GenerateOptions& options) {
  std::string why;
  if (!spec.IsValid(&why)) throw InputError(why);
  for (int draw = 0; draw < options.max_attempts; ++draw) {
    Rng rng({kPurposeScene, seed, static_cast<uint64_t>(spec.type), static_cast<uint64_t>(spec.task),
             static_cast<uint64_t>(draw)});
    Builder b{spec, options, Scene{}, {}};
    b.scene.spec = spec;
    b.scene.seed = seed;
    b.Add(MakeTable());
    b.scene.supports.push_back(TableSupport());
    if (!PlaceTargetAndStructure(b, rng)) continue;
    if (ReachDistance(b.scene.Target().X_WO.translation()) > kMaxReach) continue;
    b.SampleTarget();
    if (options.check_visibility && b.TargetVisibility() < kMinTargetVisibility) continue;
    if (spec.HasObstacles()) PlaceObstacles(b, rng);
    return std::move(b.scene);
  }
  if (spec.objects)  // the set's objects, not the generator, are what cannot be placed
    throw InputError(spec.objects->dir + ": no valid env " + std::to_string(spec.type) + " scene (seed " +
                     std::to_string(seed) + ") in " + std::to_string(options.max_attempts) +
                     " draws with these objects: are its targets too large for the env's structures?");
  throw InternalError("GenerateScene(env " + std::to_string(spec.type) + ", seed " + std::to_string(seed) +
                      "): no valid scene in " + std::to_string(options.max_attempts) + " draws");
}

Scene ObjectOnTable(const ObjectModel& model, const std::string& kind, Task task) {
  Scene scene;
  scene.spec.type = 1;
  scene.spec.task = task;
  scene.objects.push_back(MakeTable());
  scene.supports.push_back(TableSupport());
  SceneObject target;
  target.name = "target";
  target.role = Role::Target;
  target.kind = kind;
  target.model = model;
  const Vec3 p = TargetRegionCentre();
  target.X_WO = YawPose(p.x(), p.y(), 0.0, 0.0);
  scene.objects.push_back(std::move(target));
  scene.target = 1;
  scene.target_support = scene.supports[0];
  return scene;
}

}  // namespace wts
