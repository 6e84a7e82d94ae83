#pragma once
// Scenes: a table, a target, obstacles and structures (drawer, shelf), and the six environment types of the
// paper (Experimental Setup, Appendix C). A generated scene is a pure function of (EnvSpec, seed).
//
// World frame W (docs/architecture.md, "Frames"): origin at the centre of the table top, z up, x pointing
// away from the robot. The robot base (Sawyer right_arm_base_link) is at kX_WB, behind the near edge of the
// table.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "geometry/mesh.h"
#include "geometry/objects.h"
#include "geometry/transform.h"

namespace wts {

enum class Role : uint8_t { Table = 0, Target = 1, Obstacle = 2, Structure = 3 };
const char* ToString(Role role);

enum class Task : uint8_t { Grasp = 0, Place = 1 };  // grasp: target is an object; place: a container
const char* ToString(Task task);
Task ParseTask(const std::string& name);  // throws InputError

struct ObjectSet;  // geometry/object_set.h
// Which of a scene's objects an object set provides (the others stay procedural).
enum class ObjectSetUse : uint8_t { Both = 0, Targets = 1, Obstacles = 2 };
const char* ToString(ObjectSetUse use);
ObjectSetUse ParseObjectSetUse(const std::string& name);  // throws InputError

struct EnvSpec {
  int type = 1;  // 1 target only; 2 +obstacles; 3 drawer; 4 drawer+obstacles; 5 shelf; 6 shelf+obstacles
  Task task = Task::Grasp;
  int min_obstacles = 6;  // env 2, 4, 6 (inclusive range, drawn uniformly)
  int max_obstacles = 12;
  double near_radius = 0.25;  // obstacles are placed within this distance of the target (m)
  // Objects from mesh files (geometry/object_set.h), shared read-only: null = the procedural objects only
  // (and then every scene is what it always was). With a set, the targets and/or the obstacles
  // (`objects_use`) are drawn from its objects usable for that role instead of the procedural kinds.
  std::shared_ptr<const ObjectSet> objects = nullptr;
  ObjectSetUse objects_use = ObjectSetUse::Both;
  bool IsValid(std::string* why) const;  // with a set: it has an object for every role it provides here
  bool HasObstacles() const { return type == 2 || type == 4 || type == 6; }
  bool HasDrawer() const { return type == 3 || type == 4; }
  bool HasShelf() const { return type == 5 || type == 6; }
};

// An axis-aligned (in its own frame) horizontal rectangle that objects rest on: the table top, the drawer's
// floor, a shelf board. X_WS is at the rectangle's centre on the surface, z up.
struct Support {
  Isometry3 X_WS = Isometry3::Identity();
  Eigen::Vector2d half_extents{0, 0};
  double clear_height = 1.0;  // free height above the surface (up to the next board or the drawer top)
  int object = -1;            // index into Scene::objects of the object providing it
  int part = -1;              // its convex part index (-1 = the whole object)
};

struct SceneObject {
  std::string name;  // unique: "table", "target", "drawer", "shelf", "obstacle_3"
  Role role = Role::Obstacle;
  std::string kind;  // "mug", "drawer", "table", ... (ObjectKind names for objects)
  Isometry3 X_WO = Isometry3::Identity();
  ObjectModel model;  // mesh and convex parts in frame O
};

struct Scene {
  EnvSpec spec;
  uint64_t seed = 0;
  std::vector<SceneObject> objects;  // objects[0] is the table, objects[1] the target
  int target = 1;
  Support target_support;         // what the target rests on
  std::vector<Support> supports;  // every support surface of the scene (table, drawer floor, boards)

  const SceneObject& Target() const { return objects[target]; }
};

// Robot base pose in the world and the fixed head camera mount (see docs/architecture.md, "Frames").
Isometry3 RobotBasePose();  // X_WB
Vec3 TargetRegionCentre();  // where targets are centred on average (in W)
// Horizontal distance band from the robot's shoulder axis within which targets are placed (m).
inline constexpr double kMinReach = 0.45;
inline constexpr double kMaxReach = 0.85;

struct GenerateOptions {
  int max_attempts = 200;        // per placement
  double clearance = 0.004;      // minimum gap between objects (m), checked with FCL on convex parts
  bool check_visibility = true;  // require the target to be seen by the head camera
  int min_visible_pixels = 60;   // in a 160 x 96 head render
};

// Throws InputError for an invalid spec. Deterministic: same (spec, seed) -> identical scene. With an object
// set, a spec whose every draw fails (e.g. targets too large for the env's structures) is an InputError.
Scene GenerateScene(const EnvSpec& spec, uint64_t seed, const GenerateOptions& options = {});

// The table and `model` as the target (its SceneObject::kind `kind`), upright at the centre of the target
// region (TargetRegionCentre, in reach), nothing else: env 1 of `task` with a given target, for checking
// an object on its own (an object set's grasp check).
Scene ObjectOnTable(const ObjectModel& model, const std::string& kind, Task task);

// Minimum distance between the convex parts of two placed objects (FCL; negative = penetration depth
// estimate, 0 when touching). Exposed for tests and the generator.
double ObjectDistance(const SceneObject& a, const SceneObject& b);

// scene.json + meshes/<name>.off (+ meshes/<name>_part<k>.off). Atomic: files are written under temporary
// names and renamed; scene.json is written last. Throws IoError naming the file.
void SaveScene(const Scene& scene, const std::filesystem::path& dir);
// Throws InputError naming the file and field for a malformed scene.json or mesh.
Scene LoadScene(const std::filesystem::path& dir);
// The JSON text of scene.json (deterministic: byte-identical for identical scenes).
std::string SceneJson(const Scene& scene);

}  // namespace wts
