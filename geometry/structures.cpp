#include "geometry/structures.h"

#include <algorithm>
#include <cmath>

#include "geometry/mesh_io.h"
#include "geometry/shapes.h"

namespace wts {
namespace {

constexpr double kBoardDensity = 650.0;  // kg/m^3, plywood / MDF

// Adds one board (a box of `size` centred at `centre` in D) to the structure as a mesh component and a part.
void AddBoard(StructureModel* s, const Vec3& size, const Vec3& centre) {
  const TriMesh box = MakeBox(size);
  const Isometry3 X_DB = MakePose(centre);
  s->model.mesh.Append(box, X_DB);
  s->model.parts.push_back(ConvexPart::FromHull(box.Transformed(X_DB)));
  s->model.mass += size.prod() * kBoardDensity;
}

Support MakeSupport(const Vec3& centre_D, double half_x, double half_y, double clear_height, int part) {
  Support s;
  s.X_WS = MakePose(centre_D);  // X_DS until the structure is placed
  s.half_extents = Eigen::Vector2d(half_x, half_y);
  s.clear_height = clear_height;
  s.part = part;
  return s;
}

StructureModel Begin(ObjectKind kind_for_mass_only) {
  StructureModel s;
  s.model.kind = kind_for_mass_only;
  s.model.mass = 0.0;
  return s;
}

}  // namespace

// Drawer-like cabinet: floor, top, two side walls and a back wall around an interior of
//   depth 0.24-0.34 m (x), width 0.30-0.44 m (y), height 0.20-0.30 m (z), boards 12-20 mm thick,
// each range widened if needed so the target (radius fit_radius, height fit_height + headroom) fits.
StructureModel MakeDrawer(Rng& rng, double fit_radius, double fit_height, double headroom) {
  const double t = rng.Uniform(0.012, 0.020);
  const double depth_in = std::max(rng.Uniform(0.24, 0.34), 2.0 * fit_radius + 0.08);
  const double width_in = std::max(rng.Uniform(0.30, 0.44), 2.0 * fit_radius + 0.16);
  const double height_in = std::max(rng.Uniform(0.20, 0.30), fit_height + headroom);
  const double dx = depth_in + t, wy = width_in + 2 * t, hz = height_in + 2 * t;

  StructureModel s = Begin(ObjectKind::Box);
  AddBoard(&s, Vec3(dx, wy, t), Vec3(0, 0, t / 2));                                    // 0 floor
  AddBoard(&s, Vec3(dx, wy, t), Vec3(0, 0, hz - t / 2));                               // 1 top
  AddBoard(&s, Vec3(dx, t, height_in), Vec3(0, wy / 2 - t / 2, t + height_in / 2));    // 2 left wall
  AddBoard(&s, Vec3(dx, t, height_in), Vec3(0, -wy / 2 + t / 2, t + height_in / 2));   // 3 right wall
  AddBoard(&s, Vec3(t, width_in, height_in), Vec3(dx / 2 - t / 2, 0, t + height_in / 2));  // 4 back
  s.supports.push_back(MakeSupport(Vec3(-t / 2, 0, t), depth_in / 2, width_in / 2, height_in, 0));
  s.supports.push_back(MakeSupport(Vec3(0, 0, hz), dx / 2, wy / 2, 1.0, 1));
  s.interior = {0};
  s.footprint_half = Eigen::Vector2d(dx / 2, wy / 2);
  return s;
}

// Shelf unit: 2-3 compartments of height 0.20-0.30 m (widened to fit the target), inner width 0.45-0.75 m,
// depth 0.24-0.34 m, boards 15-22 mm, two side panels and a thin back panel.
StructureModel MakeShelf(Rng& rng, double fit_radius, double fit_height, double headroom) {
  const double t = rng.Uniform(0.015, 0.022);
  const double back = 0.008;
  const double depth = std::max(rng.Uniform(0.24, 0.34), 2.0 * fit_radius + 0.06 + back);
  const double width_in = std::max(rng.Uniform(0.45, 0.75), 2.0 * fit_radius + 0.20);
  const int compartments = rng.UniformInt(2, 3);
  std::vector<double> heights(compartments);
  for (double& h : heights) h = std::max(rng.Uniform(0.20, 0.30), fit_height + headroom);
  double total = t;
  for (double h : heights) total += h + t;
  const double wy = width_in + 2 * t;

  StructureModel s = Begin(ObjectKind::Box);
  double z = 0.0;
  for (int k = 0; k <= compartments; ++k) {  // boards 0..compartments, bottom to top
    AddBoard(&s, Vec3(depth - back, width_in, t), Vec3(-back / 2, 0, z + t / 2));
    const double clear = k < compartments ? heights[k] : 1.0;
    s.supports.push_back(MakeSupport(Vec3(-back / 2, 0, z + t), (depth - back) / 2, width_in / 2, clear, k));
    if (k < compartments) s.interior.push_back(k);
    z += t + (k < compartments ? heights[k] : 0.0);
  }
  AddBoard(&s, Vec3(depth, t, total), Vec3(0, wy / 2 - t / 2, total / 2));    // side panels
  AddBoard(&s, Vec3(depth, t, total), Vec3(0, -wy / 2 + t / 2, total / 2));
  AddBoard(&s, Vec3(back, width_in, total), Vec3(depth / 2 - back / 2, 0, total / 2));  // back panel
  s.footprint_half = Eigen::Vector2d(depth / 2, wy / 2);
  return s;
}

}  // namespace wts
