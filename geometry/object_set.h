#pragma once
// Object sets: real object meshes (YCB, scanned objects, a lab's own) from a folder, as ObjectModels that the
// scene generator draws targets and obstacles from (EnvSpec::objects) instead of the procedural kinds.
// docs/architecture.md "Object sets" has the why; docs/cli.md `--objects` and `wts objects` the use.
//
// The folder DIR holds one object per entry, named by its entry name (the file name with its extension, or
// the sub-folder's name):
//   <name>.stl|.obj|.ply|.off  a mesh file (read by CGAL's IO, geometry/mesh_io.h): the object's mesh; its
//                              convex hull is its one convex part
//   <name>/                    a sub-folder of convex parts (e.g. V-HACD's output): every mesh file in it is
//   a
//                              part, and `mesh.<ext>`, when present, is the object's mesh (else the parts
//                              together: their surfaces side by side, as the procedural objects are built)
//   objects.json               optional, {"scale": S, "objects": {"<name>": {"scale": S, "role": R}, ...}}:
//                              a default and per-object scale (the per-object one wins) and a role R, one of
//                              "any" (the default: every role the object qualifies for), "target" (a grasp
//                              target only), "container" (a place target only), "obstacle" (an obstacle only)
//   train.txt, eval.txt        optional, one name per line ('#' comments): the split (below)
// Hidden entries and files of other extensions are ignored. Units are metres (times the scale); every object
// is re-framed to rest on z = 0 (ObjectFromMesh), a container centred on its opening. An object that does not
// rest stably on its lowest face (a capsule on its side stands on an edge) is turned onto the face of its
// hull it rests on most stably (`reposed`).
//
// Split: without list files an object is held out for evaluation when the 64-bit FNV-1a hash of its name's
// bytes is 0 modulo 5 (1 in 5; HeldOutForEvaluation); with eval.txt the names listed there are held out, with
// train.txt the names listed there are not, with both every name is in exactly one of them.
//
// Roles (what the generator may draw an object for), each also requiring that the object rests stably upright
// (its centre of mass over its base, >= 1 mm inside its edges):
//   grasp target  some horizontal width within the gripper's stroke, and (with a grasp check, as every
//                 command loads sets) at least min_grasps collision-free antipodal grasps standing alone on
//                 the table (sim/scene_validation.h CountTableGrasps); footprint radius <= 0.15 m, height <=
//                 0.3 m
//   place target  a container: an open top (FindContainerOpening) over the convex parts, >= 4.5 cm from its
//                 centre to its inner walls and >= 2 cm deep; radius <= 0.35 m, height <= 0.3 m
//   obstacle      footprint radius <= 0.12 m, height <= 0.3 m (the procedural obstacles' range)
//
// Fingerprint: a content hash (Mix64 chained over the values, sizes included: sim/content_hash.h's scheme) of
// the split and of every used object's name, scale, role and files (relative path and bytes), so equal sets
// give equal fingerprints wherever their folder is.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "geometry/objects.h"
#include "geometry/scene.h"

namespace wts {

enum class ObjectRole : uint8_t { Any = 0, Target = 1, Obstacle = 2, Container = 3 };
const char* ToString(ObjectRole role);

enum class ObjectSplit : uint8_t { All = 0, Train = 1, Eval = 2 };
const char* ToString(ObjectSplit split);
// "all", "train" or "eval"; else InputError("split '<name>': expected train, eval or all").
ObjectSplit ParseObjectSplit(const std::string& name);

// The split rule without list files: FNV-1a (64 bit) of the name's bytes, modulo 5, is 0.
bool HeldOutForEvaluation(const std::string& name);

// How an object rests on the convex hull of its convex parts.
struct RestingPoses {
  int faces = 0;                      // faces of the hull (coplanar triangles merged)
  int stable = 0;                     // of them, those it rests stably on
  bool upright = false;               // stable on its base, the hull face at z = 0 (scenes place objects so)
  double upright_margin = 0.0;        // m the centre of mass projects inside the base's edges (< 0: outside;
                                      // -inf: no base face, it stands on an edge or a point)
  Vec3 best_normal = -Vec3::UnitZ();  // outward normal of the face with the largest margin
  double best_margin = 0.0;           // that margin (m)
};
// The centre of mass of `model` (uniform density): of its mesh when `mesh_closed`, else of its parts.
Vec3 CentreOfMass(const ObjectModel& model, bool mesh_closed);
// Stable faces: the centre of mass projected onto the face lies >= 1 mm inside every edge.
RestingPoses FindRestingPoses(const ObjectModel& model, const Vec3& com);

// The open top of a container, from a height map of its convex parts (what collision and physics see), seen
// from above on a grid of <= 2 mm: the deepest enclosed region (walls all round), its rim the lowest wall top
// around it, its floor the lowest point inside; the opening is the larger of the circle and the axis-aligned
// rectangle inscribed about the region's centroid, returned in frame O with its centre in *centre_O. Empty
// (and *why says why) when there is no enclosed region >= 2 cm deep, or it is < 4.5 cm from centre to wall.
std::optional<ContainerOpening> FindContainerOpening(const ObjectModel& model, Eigen::Vector2d* centre_O,
                                                     std::string* why);

// The smallest width of the object's footprint over horizontal directions (every 1 degree), m.
double MinHorizontalWidth(const ObjectModel& model);

struct ObjectSetEntry {
  std::string name;                // entry name in the folder
  std::vector<std::string> files;  // relative paths of the files read (the mesh first, then the parts)
  double scale = 1.0;
  ObjectRole role = ObjectRole::Any;  // as declared
  bool eval = false;                  // held out for evaluation by the split
  ObjectModel model;                  // kind Mesh, frame O (rests on z = 0)
  bool closed = false;                // the mesh is watertight
  double volume = 0.0;                // m^3 (the mesh's when closed, else its parts')
  Vec3 com = Vec3::Zero();            // centre of mass in O
  RestingPoses resting;
  bool reposed = false;       // turned onto its most stable face (it was not stable on its lowest one)
  double min_width = 0.0;     // MinHorizontalWidth
  int antipodal_grasps = -1;  // from the grasp check; -1 = no check ran
  bool grasp_target = false, place_target = false, obstacle = false;  // usable for the role
  std::vector<std::string> notes;  // why a role is not usable, e.g. "not stable upright"
  uint64_t content = 0;            // hash of its files (names and bytes)
};

struct ObjectSet {
  std::string dir;  // as given
  ObjectSplit split = ObjectSplit::All;
  int total = 0;                                             // objects in the folder, both splits
  std::vector<ObjectSetEntry> objects;                       // the split's, sorted by name
  std::vector<int> grasp_targets, place_targets, obstacles;  // indices into objects, by role
  uint64_t fingerprint = 0;

  const std::vector<int>& Targets(Task task) const {
    return task == Task::Grasp ? grasp_targets : place_targets;
  }
  std::string FingerprintHex() const;  // 16 hex digits
};

struct ObjectSetOptions {
  ObjectSplit split = ObjectSplit::All;
  double scale = 1.0;              // multiplies every object's scale (objects.json's, else 1)
  double max_grasp_width = 0.075;  // m: the gripper's stroke less its clearance (2F-85: 85 - 2 x 5 mm)
  // Collision-free antipodal grasps of an object standing alone on the table (sim/scene_validation.h
  // CountTableGrasps), called with the object and a key from its content; empty = the width test only.
  std::function<int(const ObjectModel&, uint64_t key)> grasp_check = nullptr;
  int min_grasps = 1;
  int threads = 0;  // objects loaded in parallel (0 = every core); the set does not depend on it
};

// Reads the set. Throws InputError, one line naming the file (or folder) and the problem, for a missing or
// empty folder, an unreadable, empty or non-finite mesh, a mesh too small (largest side < 2 cm, or a side
// < 2 mm) or too large (a side > 0.6 m) for the table, a bad objects.json or list file, or an empty split.
ObjectSet LoadObjectSet(const std::filesystem::path& dir, const ObjectSetOptions& options = {});

// Writes `count` procedural objects (the kinds in turn, Mesh aside; dimensions from the stream (seed, i))
// into `dir` as an object set: "<i>_<kind><extension>" for an object of one convex part, a sub-folder
// "<i>_<kind>/" with mesh<extension> and part_<k><extension> for one of several. `dir` is created and must
// not hold anything yet. `extension` is ".off" or ".stl". Returns the entry names written, in order.
std::vector<std::string> ExportProceduralObjects(const std::filesystem::path& dir, int count, uint64_t seed,
                                                 const std::string& extension = ".off");

}  // namespace wts
