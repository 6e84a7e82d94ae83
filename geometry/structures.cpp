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

// An open drawer pulled out of a cabinet (the paper's "drawers"; docs/architecture.md): the drawer is an
// open-topped box (floor, front, back and two side walls 0.10-0.16 m high; interior depth 0.26-0.36 m, width
// 0.32-0.46 m, boards 12-20 mm), pulled 50-80 % of its length out toward the robot from a cabinet carcass
// 0.30-0.50 m tall (two side panels, back, top and a front panel over the drawer's slot, standing for the
// closed drawers above; with an overhang, its top reaches forward over part of the pulled-out drawer, as a
// desk top over an open drawer). The target stands on the drawer floor, mostly in the exposed part, reached
// from above and in front past the drawer's walls, the cabinet's front overhanging the part still inside.
// Widths are widened if needed so the target (radius fit_radius) fits; fit_height and headroom do not bound
// an open drawer.
StructureModel MakeDrawer(Rng& rng, double fit_radius, double side_room, double covered_reach,
                          double overhang_min, double overhang_max) {
  const double t = rng.Uniform(0.012, 0.020);
  const double depth_in = std::max(rng.Uniform(0.26, 0.36), 2.0 * fit_radius + 0.10);
  const double width_in = std::max(rng.Uniform(0.32, 0.46), 2.0 * fit_radius + side_room);
  const double wall = rng.Uniform(0.10, 0.16);
  const double pulled_draw = rng.Uniform(0.50, 0.80);
  const double cabinet_h = rng.Uniform(0.30, 0.50);
  const double gap = 0.005;                  // drawer to carcass, each side and above
  const double drawer_x = depth_in + 2 * t;  // drawer box outer length (x)
  const double drawer_y = width_in + 2 * t;
  const double drawer_z = wall + t;             // floor + walls
  const double carcass_x = drawer_x + t + gap;  // back panel + the drawer's length
  const double carcass_y = drawer_y + 2 * gap + 2 * t;
  const double pulled =
      std::max(pulled_draw, std::min(0.95, (2.0 * fit_radius + 0.06 + t) / drawer_x));  // room for the target
  const double exposed = pulled * drawer_x;  // how far the drawer sticks out of the carcass front
  // Along x (D): the drawer's front face at x0, the carcass front at x0 + exposed, its back at x1.
  const double total_x = exposed + carcass_x;
  const double x0 = -total_x / 2, xc = x0 + exposed, x1 = total_x / 2;
  const double dx0 = x0;                   // drawer front face
  const double dmid = dx0 + drawer_x / 2;  // drawer centre x

  StructureModel s = Begin(ObjectKind::Box);
  // The boards in DrawerBoard order (structures.h): drawer floor, front, back, left, right.
  AddBoard(&s, Vec3(drawer_x, drawer_y, t), Vec3(dmid, 0, t / 2));
  AddBoard(&s, Vec3(t, drawer_y, wall), Vec3(dx0 + t / 2, 0, t + wall / 2));
  AddBoard(&s, Vec3(t, drawer_y, wall), Vec3(dx0 + drawer_x - t / 2, 0, t + wall / 2));
  AddBoard(&s, Vec3(drawer_x - 2 * t, t, wall), Vec3(dmid, drawer_y / 2 - t / 2, t + wall / 2));
  AddBoard(&s, Vec3(drawer_x - 2 * t, t, wall), Vec3(dmid, -drawer_y / 2 + t / 2, t + wall / 2));
  // Carcass: left side, right side, back, top, front panel above the drawer's slot.
  const double cx = (xc + x1) / 2;
  AddBoard(&s, Vec3(carcass_x, t, cabinet_h), Vec3(cx, carcass_y / 2 - t / 2, cabinet_h / 2));
  AddBoard(&s, Vec3(carcass_x, t, cabinet_h), Vec3(cx, -carcass_y / 2 + t / 2, cabinet_h / 2));
  AddBoard(&s, Vec3(t, carcass_y - 2 * t, cabinet_h - t), Vec3(x1 - t / 2, 0, (cabinet_h - t) / 2));
  // The top, overhanging the exposed drawer by a drawn fraction of it (none by default; a desk top over an
  // open drawer). Drawn only when asked for, so that drawers without an overhang keep their random stream.
  const double overhang = overhang_max > 0 ? rng.Uniform(overhang_min, overhang_max) * exposed : 0.0;
  const double top_x = carcass_x + overhang, top_cx = cx - overhang / 2;
  AddBoard(&s, Vec3(top_x, carcass_y, t), Vec3(top_cx, 0, cabinet_h - t / 2));
  const double slot_top = drawer_z + gap;
  AddBoard(&s, Vec3(t, carcass_y - 2 * t, cabinet_h - t - slot_top),
           Vec3(xc + t / 2, 0, slot_top + (cabinet_h - t - slot_top) / 2));
  // Supports: the drawer floor inside its walls, from the front wall to covered_reach of the way from the
  // carcass front to the back wall (objects may stand partly under the carcass front panel when they are
  // lower than the slot: the scene generator's clearance test decides), and the cabinet top.
  const double back_in = dx0 + drawer_x - t;
  const double fx0 = dx0 + t, fx1 = std::min(back_in, xc + covered_reach * std::max(0.0, back_in - xc));
  s.supports.push_back(
      MakeSupport(Vec3((fx0 + fx1) / 2, 0, t), (fx1 - fx0) / 2, width_in / 2, 1.0, kDrawerFloor));
  s.supports.push_back(MakeSupport(Vec3(top_cx, 0, cabinet_h), top_x / 2, carcass_y / 2, 1.0, kCabinetTop));
  s.interior = {0};
  s.footprint_half = Eigen::Vector2d(total_x / 2, carcass_y / 2);
  return s;
}

// Shelf unit: 2-3 compartments of height 0.30-0.40 m (raised to fit the target and its headroom), inner width
// 0.45-0.75 m, depth 0.24-0.34 m, boards 15-22 mm, two side panels and a thin back panel.
StructureModel MakeShelf(Rng& rng, double fit_radius, double fit_height, double headroom) {
  const double t = rng.Uniform(0.015, 0.022);
  const double back = 0.008;
  const double depth = std::max(rng.Uniform(0.24, 0.34), 2.0 * fit_radius + 0.06 + back);
  const double width_in = std::max(rng.Uniform(0.45, 0.75), 2.0 * fit_radius + 0.20);
  const int compartments = rng.UniformInt(2, 3);
  std::vector<double> heights(compartments);
  for (double& h : heights) h = std::max(rng.Uniform(0.30, 0.40), fit_height + headroom);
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
  AddBoard(&s, Vec3(depth, t, total), Vec3(0, wy / 2 - t / 2, total / 2));  // side panels
  AddBoard(&s, Vec3(depth, t, total), Vec3(0, -wy / 2 + t / 2, total / 2));
  AddBoard(&s, Vec3(back, width_in, total), Vec3(depth / 2 - back / 2, 0, total / 2));  // back panel
  s.footprint_half = Eigen::Vector2d(depth / 2, wy / 2);
  return s;
}

}  // namespace wts
