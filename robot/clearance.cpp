// Sphere covers of link primitives and the differentiable link-cuboid clearance (see clearance.h).
#include "robot/clearance.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "core/error.h"

namespace wts {
namespace {

// Largest half spacing h of sphere centres along an axis of radius r such that sqrt(r^2 + h^2) - r <= o.
double MaxHalfSpacing(double r, double o) {
  return std::sqrt((r + o) * (r + o) - r * r);
}

// Number of equal intervals of length <= 2 h covering a length L (at least 1).
int Intervals(double L, double h) {
  return std::max(1, static_cast<int>(std::ceil(L / (2.0 * h) - 1e-12)));
}

void AddSphere(int link, const Isometry3& X_LS, const Vec3& p_S, double radius,
               std::vector<LinkSphere>* model) {
  model->push_back(LinkSphere{link, X_LS * p_S, radius});
}

// ---- convex hulls: a k-d subdivision of the hull, each cell's part of it in one sphere -------------------
// A convex polytope as its face polygons (each a convex ring of vertices), in the shape frame S.
using Polygon3 = std::vector<Vec3>;
using Polytope = std::vector<Polygon3>;

constexpr double kOnPlane = 1e-12;     // m: a vertex this near a cutting plane is on it (kept by both sides)
constexpr double kFlat = 1e-10;        // m: a piece thinner than this along an axis has no volume
constexpr int kMaxDepth = 60;          // subdivision levels (never reached: a piece's radius <= o suffices)
constexpr double kRefineWithin = 3.0;  // a piece whose bound is within this factor of o searches a centre ...
constexpr int kRefineSteps = 30;       // ... for at most this many steps

Polytope HullPolytope(const TriMesh& hull) {
  Polytope faces;
  faces.reserve(static_cast<size_t>(hull.NumFaces()));
  for (int f = 0; f < hull.NumFaces(); ++f)
    faces.push_back({FaceVertex(hull, f, 0), FaceVertex(hull, f, 1), FaceVertex(hull, f, 2)});
  return faces;
}

// The part of `piece` where side * (x[axis] - t) <= 0, closed by its cut face (Sutherland-Hodgman on every
// face; the cut face is the ring of the points on the plane, ordered by angle about their mean).
Polytope Clip(const Polytope& piece, int axis, double t, double side) {
  Polytope out;
  Polygon3 cut;
  for (const Polygon3& face : piece) {
    Polygon3 kept;
    for (size_t i = 0; i < face.size(); ++i) {
      const Vec3& a = face[i];
      const Vec3& b = face[(i + 1) % face.size()];
      const double sa = side * (a[axis] - t), sb = side * (b[axis] - t);
      if (sa <= kOnPlane) {
        kept.push_back(a);
        if (sa >= -kOnPlane) cut.push_back(a);
      }
      if ((sa < -kOnPlane && sb > kOnPlane) || (sa > kOnPlane && sb < -kOnPlane)) {
        Vec3 x = a + (sa / (sa - sb)) * (b - a);
        x[axis] = t;
        kept.push_back(x);
        cut.push_back(x);
      }
    }
    if (kept.size() >= 3) out.push_back(std::move(kept));
  }
  if (cut.size() >= 3) {
    Vec3 mean = Vec3::Zero();
    for (const Vec3& p : cut) mean += p;
    mean /= static_cast<double>(cut.size());
    const int u = (axis + 1) % 3, v = (axis + 2) % 3;
    const auto angle = [&](const Vec3& p) { return std::atan2(p[v] - mean[v], p[u] - mean[u]); };
    std::sort(cut.begin(), cut.end(), [&](const Vec3& p, const Vec3& q) { return angle(p) < angle(q); });
    Polygon3 ring;
    for (const Vec3& p : cut)
      if (ring.empty() || (p - ring.back()).norm() > kOnPlane) ring.push_back(p);
    while (ring.size() > 1 && (ring.back() - ring.front()).norm() <= kOnPlane) ring.pop_back();
    if (ring.size() >= 3) out.push_back(std::move(ring));
  }
  return out;
}

// Covers `piece` (a part of the hull, `depth` cuts deep): one sphere around a centre c inside the hull with
// the radius R of the farthest vertex, when R - depth_in_hull(c) <= o; else the two halves across the middle
// of the piece's longest bounding-box edge.
void CoverHullPiece(const ConvexPart& hull, const Polytope& piece, double o, int depth, int link,
                    const Isometry3& X, std::vector<LinkSphere>* model) {
  Eigen::AlignedBox3d box;
  Vec3 sum = Vec3::Zero();
  int n = 0;
  for (const Polygon3& face : piece) {
    for (const Vec3& p : face) {
      box.extend(p);
      sum += p;
      ++n;
    }
  }
  if (n == 0) return;
  // A piece without volume lies in the plane of its last cut, and the other side's piece holds it.
  if (depth > 0 && box.sizes().minCoeff() <= kFlat) return;
  // The sphere about c through the farthest vertex, and its bound: the ball of radius depth_in(c) about c is
  // inside the hull, so every point of the sphere is within R - depth_in of the hull (none for c outside).
  const auto candidate = [&](const Vec3& c, double* radius) {
    double r2 = 0.0;
    for (const Polygon3& face : piece)
      for (const Vec3& p : face) r2 = std::max(r2, (p - c).squaredNorm());
    *radius = std::sqrt(r2);
    const double depth_in = -hull.PlaneDistance(c);
    return depth_in >= -kOnPlane ? *radius - std::max(depth_in, 0.0)
                                 : std::numeric_limits<double>::infinity();
  };
  // Two centres: the vertices' mean (inside the piece, so inside the hull) and the box centre.
  Vec3 best_centre = sum / n;
  double best_radius = 0.0, box_radius = 0.0;
  double best_bound = candidate(best_centre, &best_radius);
  const double box_bound = candidate(box.center(), &box_radius);
  if (box_bound < best_bound) {
    best_centre = box.center();
    best_radius = box_radius;
    best_bound = box_bound;
  }
  // Near the threshold a better centre may save the split: R(c) - depth_in(c) is convex in c (a maximum of
  // distances minus a minimum of affine functions), searched over the 26 neighbours of c with a halving step.
  if (best_bound > o && best_bound <= kRefineWithin * o) {
    double step = 0.25 * box.sizes().maxCoeff();
    for (int iteration = 0; iteration < kRefineSteps && best_bound > o && step > 0.01 * o; ++iteration) {
      bool moved = false;
      for (int k = 0; k < 27; ++k) {
        if (k == 13) continue;  // (0, 0, 0)
        const Vec3 c = best_centre + step * Vec3(k % 3 - 1, k / 3 % 3 - 1, k / 9 - 1).normalized();
        double radius = 0.0;
        const double bound = candidate(c, &radius);
        if (bound < best_bound) {
          best_centre = c;
          best_radius = radius;
          best_bound = bound;
          moved = true;
        }
      }
      if (!moved) step *= 0.5;
    }
  }
  if (best_bound <= o || depth >= kMaxDepth) {
    AddSphere(link, X, best_centre, best_radius, model);
    return;
  }
  int axis = 0;
  box.sizes().maxCoeff(&axis);
  const double t = box.center()[axis];
  CoverHullPiece(hull, Clip(piece, axis, t, 1.0), o, depth + 1, link, X, model);
  CoverHullPiece(hull, Clip(piece, axis, t, -1.0), o, depth + 1, link, X, model);
}

void CheckOvershoot(double max_overshoot) {
  if (!(max_overshoot > 0.0) || !std::isfinite(max_overshoot)) {
    throw InputError("sphere cover: max_overshoot must be finite and > 0, got " +
                     std::to_string(max_overshoot));
  }
}

}  // namespace

void AppendShapeSpheres(const LinkShape& shape, int link, double max_overshoot,
                        std::vector<LinkSphere>* model) {
  CheckOvershoot(max_overshoot);
  const double o = max_overshoot;
  const Isometry3& X = shape.X_LS;
  switch (shape.type) {
    case ShapeType::Sphere:
      AddSphere(link, X, Vec3::Zero(), shape.size.x(), model);
      return;
    case ShapeType::Cylinder: {
      // k sub-cylinders of half length h; the sphere at each centre reaches its rim: R = sqrt(r^2 + h^2).
      const double r = shape.size.x(), L = shape.size.y();
      const int k = Intervals(L, MaxHalfSpacing(r, o));
      const double h = L / (2.0 * k);
      for (int i = 0; i < k; ++i)
        AddSphere(link, X, Vec3(0, 0, -L / 2 + (2 * i + 1) * h), std::hypot(r, h), model);
      return;
    }
    case ShapeType::Capsule: {
      // k + 1 centres on the segment, both ends included, spacing 2h: a point within r of the axis is within
      // sqrt(r^2 + h^2) of the nearest centre (and within r of an end centre beyond the ends).
      const double r = shape.size.x(), L = shape.size.y();
      if (L <= 0.0) {
        AddSphere(link, X, Vec3::Zero(), r, model);
        return;
      }
      const int k = Intervals(L, MaxHalfSpacing(r, o));
      const double h = L / (2.0 * k);
      for (int i = 0; i <= k; ++i)
        AddSphere(link, X, Vec3(0, 0, -L / 2 + 2 * i * h), std::hypot(r, h), model);
      return;
    }
    case ShapeType::Box: {
      // A grid of n_x * n_y * n_z sub-boxes, each in its circumscribed sphere (radius = half diagonal). Split
      // the longest sub-box edge until the spheres stick out of the faces by at most o:
      // |half sub-box| - min half edge <= o.
      const Vec3 size = shape.size;
      Eigen::Vector3i n(1, 1, 1);
      constexpr int kMaxPerAxis = 64;
      for (;;) {
        const Vec3 half = 0.5 * size.cwiseQuotient(n.cast<double>());
        if (half.norm() - half.minCoeff() <= o) break;
        int axis = 0;
        half.maxCoeff(&axis);
        if (n[axis] >= kMaxPerAxis) break;
        ++n[axis];
      }
      const Vec3 half = 0.5 * size.cwiseQuotient(n.cast<double>());
      const double radius = half.norm();
      for (int i = 0; i < n.x(); ++i) {
        for (int j = 0; j < n.y(); ++j) {
          for (int l = 0; l < n.z(); ++l) {
            const Vec3 centre = -0.5 * size + Vec3(2 * i + 1, 2 * j + 1, 2 * l + 1).cwiseProduct(half);
            AddSphere(link, X, centre, radius, model);
          }
        }
      }
      return;
    }
    case ShapeType::Convex: {
      if (!shape.hull) throw InputError("sphere cover: convex link shape without a hull");
      CoverHullPiece(*shape.hull, HullPolytope(shape.hull->hull), o, 0, link, X, model);
      return;
    }
  }
}

namespace {
SphereModel CoverLinks(const RobotModel& model, double max_overshoot, bool fixed_links) {
  CheckOvershoot(max_overshoot);
  SphereModel out;
  const auto& links = model.links();
  for (int l = 0; l < static_cast<int>(links.size()); ++l) {
    if ((!fixed_links && !links[l].moves) || links[l].shapes.empty()) continue;
    const int first = static_cast<int>(out.spheres.size());
    for (const LinkShape& shape : links[l].shapes) AppendShapeSpheres(shape, l, max_overshoot, &out.spheres);
    out.links.push_back(l);
    out.first.push_back(first);
    out.count.push_back(static_cast<int>(out.spheres.size()) - first);
  }
  return out;
}
}  // namespace

SphereModel ApproximateWithSpheres(const RobotModel& model, double max_overshoot) {
  return CoverLinks(model, max_overshoot, false);  // fixed links: clearance to the world independent of q
}

SphereModel ApproximateAllLinksWithSpheres(const RobotModel& model, double max_overshoot) {
  return CoverLinks(model, max_overshoot, true);
}

double CuboidSignedDistance(const Cuboid& cuboid, const Vec3& p_W, Vec3* gradient_W) {
  const Mat3 R_WB = cuboid.X_WB.linear();
  const Vec3 p_B = R_WB.transpose() * (p_W - cuboid.X_WB.translation());
  const Vec3 s = p_B.unaryExpr([](double v) { return v < 0.0 ? -1.0 : 1.0; });  // side of each face pair
  const Vec3 q = p_B.cwiseAbs() - cuboid.half_extents;  // per-axis excess over the faces
  const Vec3 outside = q.cwiseMax(0.0);
  const double out_norm = outside.norm();
  if (out_norm > 0.0) {
    // Outside: distance to the nearest box point; d/dp = the normalised excess, signed by side.
    if (gradient_W != nullptr) *gradient_W = R_WB * s.cwiseProduct(outside / out_norm);
    return out_norm;
  }
  // Inside (or on the surface): minus the distance to the nearest face, d/dp = that face's outward normal.
  int axis = 0;
  const double d = q.maxCoeff(&axis);
  if (gradient_W != nullptr) *gradient_W = R_WB.col(axis) * s[axis];
  return d;
}

void ComputeClearance(const RobotModel& model, const RobotData& data, const SphereModel& spheres,
                      const std::vector<Cuboid>& cuboids, bool with_gradient, ClearanceResult* result,
                      Eigen::Matrix<double, 6, Eigen::Dynamic>* jacobian_scratch) {
  const int n_links = static_cast<int>(spheres.links.size());
  const int n_cuboids = static_cast<int>(cuboids.size());
  const int rows = n_links * n_cuboids;
  // Eigen's resize is a no-op when the size is the same: no allocation on repeated calls.
  result->g.resize(rows);
  result->sphere.resize(rows);
  if (with_gradient) result->dg_dq.resize(rows, model.nq());
  for (int k = 0; k < n_links; ++k) {
    const int link = spheres.links[k];
    const Isometry3& X_WL = data.X_WL[link];
    for (int j = 0; j < n_cuboids; ++j) {
      const int row = k * n_cuboids + j;
      double best = std::numeric_limits<double>::infinity();
      int best_sphere = -1;
      Vec3 best_gradient = Vec3::Zero(), gradient;
      for (int s = spheres.first[k]; s < spheres.first[k] + spheres.count[k]; ++s) {
        const LinkSphere& sphere = spheres.spheres[s];
        const double g = CuboidSignedDistance(cuboids[j], X_WL * sphere.centre_L, &gradient) - sphere.radius;
        if (g < best) {
          best = g;
          best_sphere = s;
          best_gradient = gradient;
        }
      }
      result->g[row] = best;
      result->sphere[row] = best_sphere;
      if (!with_gradient) continue;
      if (best_sphere < 0) {
        result->dg_dq.row(row).setZero();
        continue;
      }
      // dg/dq = grad SDF(c)^T * dc/dq, dc/dq = the linear rows of the point Jacobian of the centre.
      PointJacobian(model, data, link, spheres.spheres[best_sphere].centre_L, jacobian_scratch);
      result->dg_dq.row(row).noalias() = best_gradient.transpose() * jacobian_scratch->topRows<3>();
    }
  }
}

}  // namespace wts
