#pragma once
// Everyday-like procedural objects (ShapeNet cannot be downloaded here) and containers for placing,
// each a closed mesh plus a list of convex parts (for FCL and Bullet), with random dimensions within
// realistic ranges. Object frame O: origin at the centre of the resting face, z up; the object rests on
// z = 0 when placed upright.
#include <optional>
#include <string>
#include <vector>

#include "core/rng.h"
#include "geometry/mesh.h"

namespace wts {

enum class ObjectKind {
  // graspable targets and everyday obstacles
  Box,
  Can,
  Bottle,
  Mug,
  Bowl,
  Cup,
  ConvexBlob,
  // primitive obstacles
  Cylinder,
  Cone,
  Frustum,
  Capsule,
  // containers for placing
  Pan,
  Bin,
  Basket,
  // a mesh from a file (geometry/object_set.h), not procedural
  Mesh,
};

const char* ToString(ObjectKind kind);
ObjectKind ParseObjectKind(const std::string& name);  // throws InputError listing the valid names

// Open-topped interior volume of a container, in frame O (for the place skill and its judge).
struct ContainerOpening {
  double rim_height = 0.0;             // z of the rim
  double floor_height = 0.0;           // z of the inner floor
  Eigen::Vector2d half_extents{0, 0};  // inner half-size at the rim (x, y); a round one has equal halves
  bool round = true;
};

struct ObjectModel {
  ObjectKind kind = ObjectKind::Box;
  TriMesh mesh;                             // closed, outward normals, frame O
  std::vector<ConvexPart> parts;            // convex decomposition, frame O; their union covers the mesh
  double mass = 0.1;                        // kg (from volume and a material density)
  std::optional<ContainerOpening> opening;  // containers only
};

// Draws the dimensions of `kind` from realistic ranges (documented in objects.cpp) and builds the model.
ObjectModel MakeObject(ObjectKind kind, Rng& rng);

// The bounding circle radius of the object's footprint about its origin and its height (frame O), m.
double FootprintRadius(const ObjectModel& model);
double ObjectHeight(const ObjectModel& model);

// Kinds used by the scene generator for each role.
const std::vector<ObjectKind>& GraspableKinds();  // targets for the grasp skill (fit the 85 mm stroke)
const std::vector<ObjectKind>& ContainerKinds();  // targets for the place skill
const std::vector<ObjectKind>& ObstacleKinds();   // everyday objects and primitives

// A user mesh as an object: the mesh re-framed so it rests on z = 0 centred on its bounding box footprint,
// and its convex hull as a single convex part (a user who has a convex decomposition passes its parts).
ObjectModel ObjectFromMesh(TriMesh mesh, std::vector<TriMesh> parts = {}, double density = 500.0);

}  // namespace wts
