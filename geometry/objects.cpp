// Procedural everyday objects: mesh, convex parts, mass, container opening. No CGAL here: hulls come
// through mesh_io.h (cgal_mesh.cpp).
//
// Random dimensions (uniform, centimetres unless stated; R radius, H height, t wall, tb floor thickness):
//   kind        dimensions                                              density kg/m^3   parts
//   Box         x 4-12, y 4-7.5 (fits the stroke), z 4-12                500 (packaging)  1
//   Can         R 2.5-3.75, H 7-15                                      1000 (full)      1
//   Bottle      R 2.5-3.7, H 15-26, neck r 1.0-1.5 x 2-4, shoulder 2-5  1000 (full)      3 stacked
//   Mug         R 3.2-3.75, H 8-11, t 0.4-0.8, handle reach 2.2-3.2     1800 (ceramic)   floor + sectors + 3
//   Bowl        R 6-10, H 4-8, base r 0.45-0.6 R, t 0.4-0.8             1800 (ceramic)   floor + 3 x sectors
//   Cup         rim R 3-3.75, base 0.7-0.85 R, H 8-12, t 0.4-0.6        1000 (plastic)   floor + sectors
//   ConvexBlob  semi-axes a 2-5, b 2-3.6, c 3-5; 20-40 points             900              1
//   Cylinder    R 2-6, H 5-25                                            700 (wood)       1
//   Cone        R 3-7, H 6-20                                            700              1
//   Frustum     R 3-7, top 0.3-0.8 R, H 5-20                             700              1
//   Capsule     R 2-4, length 4-15 between cap centres, lying along x    700              1
//   Pan         R 9-13, base 0.85-0.92 R, H 4-7, t 0.4-0.6, handle 14-20 2700 (aluminium) floor + sectors + 1
//   Bin         20-30 x 15-25 x 12-22, t 0.4-0.8                         950 (plastic)    5 boxes
//   Basket      22-32 x 15-24 x 8-14, t 0.4-0.8, 2 bars across           600 (wicker)     7 boxes
// Graspable kinds keep some horizontal width <= 7.5 cm (the Robotiq 2F-85 opens 85 mm): hence the Mug, Cup
// and Can radii capped at 3.75 cm (real mugs reach 4.5; those would be rim or handle grasps, which the grasp
// skill does not model). Bowls are 12-20 cm wide: containers, not grasp targets.
// Round things use 24, 28 or 32 segments; shells are cut into segments / 2 angular sectors (two segments
// each) so that the hollow of a bowl, mug or cup is outside every convex part.
#include "geometry/objects.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/error.h"
#include "geometry/mesh_io.h"
#include "geometry/shapes.h"

namespace wts {
namespace {

constexpr double kCm = 0.01;

using Vec2 = Eigen::Vector2d;

// An object under construction in frame O (before the final shift that puts min z at exactly 0).
struct Build {
  TriMesh mesh;
  std::vector<TriMesh> hulls;  // closed convex meshes, one per part
  std::optional<ContainerOpening> opening;
};

double Cm(Rng& rng, double lo, double hi) {
  return kCm * rng.Uniform(lo, hi);
}
int RoundSegments(Rng& rng) {
  return 24 + 4 * rng.UniformInt(0, 2);
}  // 24, 28 or 32

// Adds a closed convex mesh as both a mesh component and its own convex part.
void AddConvex(Build* b, const TriMesh& convex) {
  b->mesh.Append(convex);
  b->hulls.push_back(convex);
}

// A box given by its size and centre in O, as a component and a part.
void AddBox(Build* b, const Vec3& size, const Vec3& centre) {
  AddConvex(b, MakeBox(size).Transformed(MakePose(centre)));
}

// Convex parts of revolved solids are built directly rather than with ConvexHull: CGAL's hull of these
// point sets (rings, many exactly coplanar and cocircular points) falls back on exact arithmetic and costs
// 0.1-1 ms each, and a bowl needs ~40 of them.
//
// A convex profile piece `rz` (counter-clockwise, with an edge on the axis) revolved all around is convex,
// and its MakeRevolved mesh is its own hull, with exactly the vertices the object's mesh has there.
TriMesh AxialPart(const std::vector<Vec2>& rz, int segments) {
  return MakeRevolved(rz, segments);
}

// Convex cell covering a profile piece `rz` (convex, counter-clockwise, all r > 0) revolved over the `m`
// segments from angle k0: in the sector frame (u along the bisector, w across, z) the cell is the wedge
// |w| <= tan(half) u intersected with the prism over P = conv(rz, rz scaled by cos(half) in r), half = the
// sector's half angle. Every revolved point of the piece at the sector's angles (phi from the bisector,
// |phi| <= half) is (r cos phi, r sin phi, z): inside the wedge, and r cos phi lies in [r cos(half), r] so
// inside P. The cell reaches r (1 / cos(half) - 1) beyond the mesh at the sector's edges (2-3.5% of r for
// 2 of 24-32 segments), and no further into the hollow than the chord between the inner vertices.
TriMesh SectorPart(const std::vector<Vec2>& rz, int k0, int m, int segments) {
  const double half = std::numbers::pi * m / segments;
  const double c = std::cos(half), t = std::tan(half);
  // P by Andrew's monotone chain, counter-clockwise in (u, z), collinear points dropped.
  std::vector<Vec2> pts;
  for (const Vec2& p : rz) {
    pts.push_back(p);
    pts.emplace_back(c * p.x(), p.y());
  }
  std::sort(pts.begin(), pts.end(),
            [](const Vec2& a, const Vec2& b) { return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y()); });
  auto cross = [](const Vec2& o, const Vec2& a, const Vec2& b) {
    return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
  };
  std::vector<Vec2> P(2 * pts.size());
  size_t n = 0;
  for (size_t i = 0; i < pts.size(); ++i) {  // lower chain
    while (n >= 2 && cross(P[n - 2], P[n - 1], pts[i]) <= 0.0) --n;
    P[n++] = pts[i];
  }
  for (size_t i = pts.size() - 1, lower = n + 1; i-- > 0;) {  // upper chain
    while (n >= lower && cross(P[n - 2], P[n - 1], pts[i]) <= 0.0) --n;
    P[n++] = pts[i];
  }
  P.resize(n - 1);  // the last point repeats the first
  const int np = static_cast<int>(P.size());

  // Vertices: L_i = (u, -t u, z) at the sector's start angle, U_i = (u, t u, z) at its end; then rotated to
  // the bisector. Faces as in MakeRevolved (L -> U is increasing angle), plus the two fanned end caps.
  const Mat3 R_OS =
      Eigen::AngleAxisd(2.0 * std::numbers::pi * (k0 + 0.5 * m) / segments, Vec3::UnitZ()).toRotationMatrix();
  TriMesh cell;
  cell.V.resize(3, 2 * np);
  for (int i = 0; i < np; ++i) {
    cell.V.col(i) = R_OS * Vec3(P[i].x(), -t * P[i].x(), P[i].y());
    cell.V.col(np + i) = R_OS * Vec3(P[i].x(), t * P[i].x(), P[i].y());
  }
  cell.F.resize(3, 2 * np + 2 * (np - 2));
  int f = 0;
  for (int i = 0; i < np; ++i) {
    const int j = (i + 1) % np;
    cell.F.col(f++) << i, np + i, j;
    cell.F.col(f++) << np + i, np + j, j;
  }
  for (int i = 1; i + 1 < np; ++i) {
    cell.F.col(f++) << 0, i, i + 1;             // start cap, normal towards decreasing angle
    cell.F.col(f++) << np, np + i + 1, np + i;  // end cap, normal towards increasing angle
  }
  return cell;
}

// A shell of revolution: outer surface `outer` (bottom to rim, outer[0] at z = 0 on the base), inner surface
// `inner` (inner floor to rim, same count), floor under inner[0]. Profile (r, z), counter-clockwise:
//   (0,0) -> outer[0] .. outer[m] -> inner[m] .. inner[0] -> (0, inner[0].z)
// Parts: the floor disk (one convex piece of revolution) and, for each of `groups` runs of wall quads
// (outer[j], outer[j+1], inner[j+1], inner[j]), one hull per angular sector of two segments.
void AddShell(Build* b, const std::vector<Vec2>& outer, const std::vector<Vec2>& inner, int groups,
              int segments) {
  const double floor_z = inner.front().y();
  std::vector<Vec2> profile{{0.0, 0.0}};
  profile.insert(profile.end(), outer.begin(), outer.end());
  profile.insert(profile.end(), inner.rbegin(), inner.rend());
  profile.emplace_back(0.0, floor_z);
  b->mesh.Append(MakeRevolved(profile, segments));

  b->hulls.push_back(AxialPart({{0.0, 0.0}, outer.front(), inner.front(), {0.0, floor_z}}, segments));
  const int m = static_cast<int>(outer.size()) - 1;  // wall quads
  const int per_group = (m + groups - 1) / groups;
  for (int a = 0; a < m; a += per_group) {
    const int last = std::min(m, a + per_group);
    // Outer points bottom to rim, then inner rim to bottom: counter-clockwise like the profile.
    std::vector<Vec2> piece(outer.begin() + a, outer.begin() + last + 1);
    piece.insert(piece.end(), inner.rend() - last - 1, inner.rend() - a);
    for (int k = 0; k < segments; k += 2) b->hulls.push_back(SectorPart(piece, k, 2, segments));
  }
}

// A straight-walled (possibly tapered) open shell with a floor: base radius r_base, rim radius r_rim, wall
// t measured horizontally, floor tb. Returns the opening.
ContainerOpening AddTaperedShell(Build* b, double r_base, double r_rim, double height, double t, double tb,
                                 int segments) {
  AddShell(b, {{r_base, 0.0}, {r_rim, height}},
           {{r_base - t + (r_rim - r_base) * tb / height, tb}, {r_rim - t, height}}, 1, segments);
  ContainerOpening opening;
  opening.rim_height = height;
  opening.floor_height = tb;
  opening.half_extents = Vec2::Constant(r_rim - t);
  opening.round = true;
  return opening;
}

// A rectangular open box with walls and floor as boxes; returns the opening. Footprint L x W centred at O.
ContainerOpening AddRectangularShell(Build* b, double L, double W, double H, double t, double tb) {
  for (double side : {-1.0, 1.0}) {
    AddBox(b, Vec3(L, t, H), Vec3(0.0, side * (0.5 * W - 0.5 * t), 0.5 * H));      // long walls
    AddBox(b, Vec3(t, W - t, H), Vec3(side * (0.5 * L - 0.5 * t), 0.0, 0.5 * H));  // short walls (overlap)
  }
  AddBox(b, Vec3(L - t, W - t, tb), Vec3(0.0, 0.0, 0.5 * tb));  // floor, reaching into the walls
  ContainerOpening opening;
  opening.rim_height = H;
  opening.floor_height = tb;
  opening.half_extents = Vec2(0.5 * L - t, 0.5 * W - t);
  opening.round = false;
  return opening;
}

Build MakeBoxObject(Rng& rng) {
  Build b;
  const Vec3 size(Cm(rng, 4, 12), Cm(rng, 4, 7.5), Cm(rng, 4, 12));
  AddBox(&b, size, Vec3(0.0, 0.0, 0.5 * size.z()));
  return b;
}

Build MakeCanObject(Rng& rng) {
  Build b;
  const double r = Cm(rng, 2.5, 3.75), h = Cm(rng, 7, 15);
  AddConvex(&b, MakeCylinder(r, h, RoundSegments(rng)).Transformed(MakePose(Vec3(0, 0, 0.5 * h))));
  return b;
}

Build MakeBottleObject(Rng& rng) {
  Build b;
  const double R = Cm(rng, 2.5, 3.7), H = Cm(rng, 15, 26);
  const double r_neck = Cm(rng, 1.0, 1.5), neck = Cm(rng, 2, 4), shoulder = Cm(rng, 2, 5);
  const int segments = RoundSegments(rng);
  const double z_body = H - neck - shoulder, z_mid = z_body + 0.5 * shoulder, z_neck = H - neck;
  // Rounded shoulder: the middle point bulges out of the straight cone (r(z) concave, so convex).
  const double r_mid = r_neck + 0.7 * (R - r_neck);
  b.mesh = MakeRevolved({{0, 0}, {R, 0}, {R, z_body}, {r_mid, z_mid}, {r_neck, z_neck}, {r_neck, H}, {0, H}},
                        segments);
  b.hulls.push_back(AxialPart({{0, 0}, {R, 0}, {R, z_body}, {0, z_body}}, segments));
  b.hulls.push_back(
      AxialPart({{0, z_body}, {R, z_body}, {r_mid, z_mid}, {r_neck, z_neck}, {0, z_neck}}, segments));
  b.hulls.push_back(AxialPart({{0, z_neck}, {r_neck, z_neck}, {r_neck, H}, {0, H}}, segments));
  return b;
}

Build MakeMugObject(Rng& rng) {
  Build b;
  const double R = Cm(rng, 3.2, 3.75), H = Cm(rng, 8, 11), t = Cm(rng, 0.4, 0.8), tb = Cm(rng, 0.4, 0.8);
  AddTaperedShell(&b, R, R, H, t, tb, RoundSegments(rng));
  // Handle in the xz half-plane x > 0: two horizontal bars from inside the wall out to the reach, and an
  // outer vertical bar; bars overlap at the corners. Bar cross-section: thickness `bar` by width `w` (y).
  const double reach = Cm(rng, 2.2, 3.2), bar = Cm(rng, 0.7, 1.0), w = Cm(rng, 1.0, 1.5);
  const double z0 = H * rng.Uniform(0.15, 0.25), z1 = H * rng.Uniform(0.8, 0.9);
  const double x_in = R - 0.5 * t, x_out = R + reach;
  for (double z : {z0 + 0.5 * bar, z1 - 0.5 * bar}) {
    AddBox(&b, Vec3(x_out - x_in, w, bar), Vec3(0.5 * (x_in + x_out), 0.0, z));
  }
  AddBox(&b, Vec3(bar, w, z1 - z0), Vec3(x_out - 0.5 * bar, 0.0, 0.5 * (z0 + z1)));
  return b;
}

// Quarter-ellipse wall from (r0, z0) (horizontal tangent) to (r1, z1) (vertical tangent), n + 1 points.
std::vector<Vec2> EllipticArc(double r0, double z0, double r1, double z1, int n) {
  std::vector<Vec2> arc;
  for (int j = 0; j <= n; ++j) {
    const double phi = 0.5 * std::numbers::pi * j / n;
    arc.emplace_back(r0 + (r1 - r0) * std::sin(phi), z1 - (z1 - z0) * std::cos(phi));
  }
  arc.back() = Vec2(r1, z1);  // exact rim
  return arc;
}

Build MakeBowlObject(Rng& rng) {
  Build b;
  const double R = Cm(rng, 6, 10), H = Cm(rng, 4, 8), t = Cm(rng, 0.4, 0.8), tb = Cm(rng, 0.4, 0.8);
  const double r_base = R * rng.Uniform(0.45, 0.6);
  // Inner arc: the outer one moved in by t at the rim and at the base, starting on the inner floor. At every
  // height the inner radius is at most the outer minus t (the inner arc's parameter lags the outer's).
  constexpr int kArc = 6;
  AddShell(&b, EllipticArc(r_base, 0.0, R, H, kArc), EllipticArc(r_base - t, tb, R - t, H, kArc), 3,
           RoundSegments(rng));
  b.opening = ContainerOpening{H, tb, Vec2::Constant(R - t), true};
  return b;
}

Build MakeCupObject(Rng& rng) {
  Build b;
  const double R = Cm(rng, 3, 3.75), H = Cm(rng, 8, 12), t = Cm(rng, 0.4, 0.6), tb = Cm(rng, 0.4, 0.6);
  AddTaperedShell(&b, R * rng.Uniform(0.7, 0.85), R, H, t, tb, RoundSegments(rng));
  return b;
}

Build MakeConvexBlobObject(Rng& rng) {
  Build b;
  const Vec3 semi(Cm(rng, 2, 5), Cm(rng, 2, 3.6), Cm(rng, 3, 5));
  const int n = rng.UniformInt(20, 40);
  // Points near the surface of an ellipsoid centred at z = 0.5 c, then every point below z = 0 moved onto
  // it: the cut gives a flat resting face. Four points on the cut ellipse guarantee that face exists, and
  // a point near the top guarantees the height (>= 1.4 c >= 4.2 cm, graspable).
  Eigen::Matrix3Xd points(3, n + 5);
  for (int i = 0; i < n; ++i) {
    // z, y, x: sequenced, in the order GCC evaluated Vec3(rng.Normal(), ...) (argument order is unspecified).
    const double nz = rng.Normal();
    const double ny = rng.Normal();
    const double nx = rng.Normal();
    const Vec3 dir = Vec3(nx, ny, nz).normalized();
    points.col(i) = rng.Uniform(0.8, 1.0) * semi.cwiseProduct(dir) + Vec3(0, 0, 0.5 * semi.z());
    points(2, i) = std::max(points(2, i), 0.0);
  }
  const double cut = std::sqrt(0.75);  // ellipse at z = -c/2 relative to the centre: radius sqrt(1 - 1/4)
  const double phase = rng.Uniform(0.0, 2.0 * std::numbers::pi);
  for (int i = 0; i < 4; ++i) {
    const double a = phase + 0.5 * std::numbers::pi * i;
    points.col(n + i) << cut * semi.x() * std::cos(a), cut * semi.y() * std::sin(a), 0.0;
  }
  points.col(n + 4) << rng.Uniform(-0.2, 0.2) * semi.x(), rng.Uniform(-0.2, 0.2) * semi.y(),
      rng.Uniform(1.4, 1.5) * semi.z();
  // Origin at the centre of the resting face (the bounding box of the points on the cut).
  Eigen::AlignedBox2d base;
  for (Eigen::Index i = 0; i < points.cols(); ++i) {
    if (points(2, i) == 0.0) base.extend(points.col(i).head<2>());
  }
  points.topRows<2>().colwise() -= base.center();
  AddConvex(&b, ConvexHull(points));
  return b;
}

Build MakePrimitive(ObjectKind kind, Rng& rng) {
  Build b;
  const int segments = RoundSegments(rng);
  switch (kind) {
    case ObjectKind::Cylinder: {
      const double r = Cm(rng, 2, 6), h = Cm(rng, 5, 25);
      AddConvex(&b, MakeCylinder(r, h, segments).Transformed(MakePose(Vec3(0, 0, 0.5 * h))));
      break;
    }
    case ObjectKind::Cone: {
      const double r = Cm(rng, 3, 7), h = Cm(rng, 6, 20);
      AddConvex(&b, MakeCone(r, h, segments));
      break;
    }
    case ObjectKind::Frustum: {
      const double r = Cm(rng, 3, 7), h = Cm(rng, 5, 20);
      AddConvex(&b, MakeFrustum(r, r * rng.Uniform(0.3, 0.8), h, segments));
      break;
    }
    case ObjectKind::Capsule: {
      // Lying on its side: axis along x, resting on the cylinder's bottom line at z = 0.
      const double r = Cm(rng, 2, 4), length = Cm(rng, 4, 15);
      const Mat3 R_OC = Eigen::AngleAxisd(0.5 * std::numbers::pi, Vec3::UnitY()).toRotationMatrix();
      AddConvex(&b, MakeCapsule(r, length, segments).Transformed(MakePose(Vec3(0, 0, r), R_OC)));
      break;
    }
    default:
      throw InputError(std::string("MakePrimitive: not a primitive kind: ") + ToString(kind));
  }
  return b;
}

Build MakePanObject(Rng& rng) {
  Build b;
  const double R = Cm(rng, 9, 13), H = Cm(rng, 4, 7), t = Cm(rng, 0.4, 0.6), tb = Cm(rng, 0.4, 0.6);
  b.opening = AddTaperedShell(&b, R * rng.Uniform(0.85, 0.92), R, H, t, tb, RoundSegments(rng));
  // Handle along +x, its top flush with the rim, starting inside the wall.
  const double length = Cm(rng, 14, 20), w = Cm(rng, 2.5, 3.5), th = Cm(rng, 1.0, 1.5);
  const double x_in = R - t;
  AddBox(&b, Vec3(length + t, w, th), Vec3(x_in + 0.5 * (length + t), 0.0, H - 0.5 * th));
  return b;
}

Build MakeBinObject(Rng& rng) {
  Build b;
  const double L = Cm(rng, 20, 30);
  const double W = std::min(L, Cm(rng, 15, 25));
  b.opening = AddRectangularShell(&b, L, W, Cm(rng, 12, 22), Cm(rng, 0.4, 0.8), Cm(rng, 0.4, 0.8));
  return b;
}

Build MakeBasketObject(Rng& rng) {
  Build b;
  const double L = Cm(rng, 22, 32);
  const double W = std::min(L, Cm(rng, 15, 24)), H = Cm(rng, 8, 14);
  b.opening = AddRectangularShell(&b, L, W, H, Cm(rng, 0.4, 0.8), Cm(rng, 0.4, 0.8));
  // Two bars across (along y) resting on the long walls' rims, sunk 2 mm into them, at x = +-0.3 L: the
  // middle of the opening stays free for placing.
  const double bar_w = Cm(rng, 1.2, 2.0), bar_h = Cm(rng, 1.0, 1.5);
  for (double side : {-1.0, 1.0}) {
    AddBox(&b, Vec3(bar_w, W, bar_h), Vec3(side * 0.3 * L, 0.0, H + 0.5 * bar_h - 0.002));
  }
  return b;
}

double DensityOf(ObjectKind kind) {
  switch (kind) {
    case ObjectKind::Box:
      return 500.0;
    case ObjectKind::Can:
      return 1000.0;
    case ObjectKind::Bottle:
      return 1000.0;
    case ObjectKind::Mug:
      return 1800.0;
    case ObjectKind::Bowl:
      return 1800.0;
    case ObjectKind::Cup:
      return 1000.0;
    case ObjectKind::ConvexBlob:
      return 900.0;
    case ObjectKind::Cylinder:
    case ObjectKind::Cone:
    case ObjectKind::Frustum:
    case ObjectKind::Capsule:
      return 700.0;
    case ObjectKind::Pan:
      return 2700.0;
    case ObjectKind::Bin:
      return 950.0;
    case ObjectKind::Basket:
      return 600.0;
    case ObjectKind::Mesh:
      return 500.0;
  }
  return 1000.0;
}

// Shifts everything so that the mesh's min z is exactly 0 (v - min is exact for v == min), makes the parts.
ObjectModel Finish(ObjectKind kind, Build&& b, double density) {
  const double dz = -b.mesh.V.row(2).minCoeff();
  ObjectModel model;
  model.kind = kind;
  model.mesh = std::move(b.mesh);
  model.mesh.V.row(2).array() += dz;
  model.parts.reserve(b.hulls.size());
  for (TriMesh& hull : b.hulls) {
    hull.V.row(2).array() += dz;
    model.parts.push_back(ConvexPart::FromHull(std::move(hull)));
  }
  model.mass = std::abs(SignedVolume(model.mesh)) * density;
  model.opening = b.opening;
  if (model.opening) {
    model.opening->rim_height += dz;
    model.opening->floor_height += dz;
  }
  return model;
}

struct KindName {
  ObjectKind kind;
  const char* name;
};
constexpr KindName kKindNames[] = {
    {ObjectKind::Box, "box"},
    {ObjectKind::Can, "can"},
    {ObjectKind::Bottle, "bottle"},
    {ObjectKind::Mug, "mug"},
    {ObjectKind::Bowl, "bowl"},
    {ObjectKind::Cup, "cup"},
    {ObjectKind::ConvexBlob, "convex_blob"},
    {ObjectKind::Cylinder, "cylinder"},
    {ObjectKind::Cone, "cone"},
    {ObjectKind::Frustum, "frustum"},
    {ObjectKind::Capsule, "capsule"},
    {ObjectKind::Pan, "pan"},
    {ObjectKind::Bin, "bin"},
    {ObjectKind::Basket, "basket"},
    {ObjectKind::Mesh, "mesh"},
};

}  // namespace

const char* ToString(ObjectKind kind) {
  for (const KindName& kn : kKindNames) {
    if (kn.kind == kind) return kn.name;
  }
  return "unknown";
}

ObjectKind ParseObjectKind(const std::string& name) {
  std::string valid;
  for (const KindName& kn : kKindNames) {
    if (name == kn.name) return kn.kind;
    valid += valid.empty() ? "" : ", ";
    valid += kn.name;
  }
  throw InputError("object kind \"" + name + "\": unknown (valid: " + valid + ")");
}

ObjectModel MakeObject(ObjectKind kind, Rng& rng) {
  Build b;
  switch (kind) {
    case ObjectKind::Box:
      b = MakeBoxObject(rng);
      break;
    case ObjectKind::Can:
      b = MakeCanObject(rng);
      break;
    case ObjectKind::Bottle:
      b = MakeBottleObject(rng);
      break;
    case ObjectKind::Mug:
      b = MakeMugObject(rng);
      break;
    case ObjectKind::Bowl:
      b = MakeBowlObject(rng);
      break;
    case ObjectKind::Cup:
      b = MakeCupObject(rng);
      break;
    case ObjectKind::ConvexBlob:
      b = MakeConvexBlobObject(rng);
      break;
    case ObjectKind::Cylinder:
    case ObjectKind::Cone:
    case ObjectKind::Frustum:
    case ObjectKind::Capsule:
      b = MakePrimitive(kind, rng);
      break;
    case ObjectKind::Pan:
      b = MakePanObject(rng);
      break;
    case ObjectKind::Bin:
      b = MakeBinObject(rng);
      break;
    case ObjectKind::Basket:
      b = MakeBasketObject(rng);
      break;
    case ObjectKind::Mesh:
      throw InputError("MakeObject: mesh objects come from files (geometry/object_set.h), not procedural");
    default:
      throw InputError("MakeObject: invalid object kind " + std::to_string(static_cast<int>(kind)));
  }
  return Finish(kind, std::move(b), DensityOf(kind));
}

const std::vector<ObjectKind>& GraspableKinds() {
  static const std::vector<ObjectKind> kinds{ObjectKind::Box, ObjectKind::Can, ObjectKind::Bottle,
                                             ObjectKind::Mug, ObjectKind::Cup, ObjectKind::ConvexBlob};
  return kinds;
}

const std::vector<ObjectKind>& ContainerKinds() {
  static const std::vector<ObjectKind> kinds{ObjectKind::Bowl, ObjectKind::Pan, ObjectKind::Bin,
                                             ObjectKind::Basket};
  return kinds;
}

const std::vector<ObjectKind>& ObstacleKinds() {
  // Everyday objects and primitives; the large containers (pan, bin, basket) are place targets only.
  static const std::vector<ObjectKind> kinds{ObjectKind::Box,        ObjectKind::Can,      ObjectKind::Bottle,
                                             ObjectKind::Mug,        ObjectKind::Bowl,     ObjectKind::Cup,
                                             ObjectKind::ConvexBlob, ObjectKind::Cylinder, ObjectKind::Cone,
                                             ObjectKind::Frustum,    ObjectKind::Capsule};
  return kinds;
}

ObjectModel ObjectFromMesh(TriMesh mesh, std::vector<TriMesh> parts, double density) {
  CheckMeshValid(mesh, "ObjectFromMesh");
  if (!(density > 0.0) || !std::isfinite(density)) {
    throw InputError("ObjectFromMesh: density must be positive and finite, got " + std::to_string(density));
  }
  // Re-frame: footprint (bounding box in x y) centred at O, lowest point at z = 0.
  const Eigen::AlignedBox3d box = mesh.Bounds();
  const Vec3 shift(-box.center().x(), -box.center().y(), -box.min().z());
  const Isometry3 X_OM = MakePose(shift);
  Build b;
  b.mesh = mesh.Transformed(X_OM);
  if (parts.empty()) {
    b.hulls.push_back(ConvexHull(b.mesh.V));
  } else {
    for (size_t i = 0; i < parts.size(); ++i) {
      CheckMeshValid(parts[i], "ObjectFromMesh part " + std::to_string(i));
      b.hulls.push_back(ConvexHull(X_OM * parts[i].V));
    }
  }
  // A user mesh need not be closed: fall back on the parts' volume for the mass.
  const MeshReport report = InspectMesh(b.mesh);
  double volume = report.closed ? std::abs(report.volume) : 0.0;
  if (!report.closed) {
    for (const TriMesh& hull : b.hulls) volume += SignedVolume(hull);
  }
  ObjectModel model = Finish(ObjectKind::Box, std::move(b), density);
  model.mass = volume * density;
  return model;
}

double FootprintRadius(const ObjectModel& m) {
  double r = 0.0;
  for (int i = 0; i < m.mesh.NumVertices(); ++i) r = std::max(r, m.mesh.V.col(i).head<2>().norm());
  return r;
}

double ObjectHeight(const ObjectModel& m) {
  return m.mesh.V.row(2).maxCoeff();
}

}  // namespace wts
