// Sphere covers of link primitives and the differentiable link-cuboid clearance (see clearance.h).
#include "robot/clearance.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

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
