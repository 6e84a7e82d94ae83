#include "robot/clearance.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/rng.h"
#include "geometry/scene.h"
#include "tests/finite_difference.h"

namespace wts {
namespace {

Cuboid MakeCuboid(const Vec3& centre, double yaw, const Vec3& half) {
  Cuboid c;
  c.X_WB = YawPose(centre.x(), centre.y(), centre.z(), yaw);
  c.half_extents = half;
  return c;
}

Vec3 RandomVec(Rng& rng, double lo, double hi) {
  const double z = rng.Uniform(lo, hi);  // sequenced (z, y, x): the same draws under every compiler
  const double y = rng.Uniform(lo, hi);
  const double x = rng.Uniform(lo, hi);
  return Vec3(x, y, z);
}

Vec3 RandomUnit(Rng& rng) {
  for (;;) {
    const Vec3 v = RandomVec(rng, -1, 1);
    if (v.norm() > 0.1 && v.norm() <= 1.0) return v.normalized();
  }
}

// Distance from p_W to the solid box, independent of CuboidSignedDistance: |p - clamp(p)| in the box frame.
double DistanceToSolid(const Cuboid& c, const Vec3& p_W) {
  const Vec3 p = c.X_WB.inverse() * p_W;
  return (p - p.cwiseMax(-c.half_extents).cwiseMin(c.half_extents)).norm();
}

// The gradient check of the SDF tests: every component of `gradient` within 1e-7 of the central difference of
// CuboidSignedDistance at p; a failure names the worst axis.
::testing::AssertionResult SdfGradientMatches(const Cuboid& c, const Vec3& p, const Vec3& gradient) {
  const auto sdf = [&](const Vec3& x) { return CuboidSignedDistance(c, x); };
  int worst_axis = 0;
  double worst = -1, worst_fd = 0;
  for (int i = 0; i < 3; ++i) {
    const double fd = CentralDifference(sdf, p, i);
    if (std::abs(gradient[i] - fd) > worst) {
      worst = std::abs(gradient[i] - fd);
      worst_axis = i;
      worst_fd = fd;
    }
  }
  if (worst <= 1e-7) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "point " << p.transpose() << " axis " << worst_axis << ": gradient "
                                       << gradient[worst_axis] << ", central difference " << worst_fd;
}

RobotModel ShippedAtBase(const std::string& name) {
  RobotModel model = RobotModel::Shipped(name);
  model.X_WB = RobotBasePose();
  return model;
}

// ---- cuboid SDF ------------------------------------------------------------------------------------------
TEST(ClearanceSdf, MatchesSampledSurfaceDistance) {
  const Cuboid c = MakeCuboid(Vec3(0.3, -0.1, 0.2), 0.7, Vec3(0.06, 0.04, 0.1));
  // Surface samples on a 2 mm grid of every face.
  std::vector<Vec3> surface;
  const double step = 0.002;
  const Vec3 h = c.half_extents;
  for (int axis = 0; axis < 3; ++axis) {
    const int u = (axis + 1) % 3, v = (axis + 2) % 3;
    for (double a = -h[u]; a <= h[u] + 1e-12; a += step) {
      for (double b = -h[v]; b <= h[v] + 1e-12; b += step) {
        for (double side : {-1.0, 1.0}) {
          Vec3 p;
          p[axis] = side * h[axis];
          p[u] = a;
          p[v] = b;
          surface.push_back(c.X_WB * p);
        }
      }
    }
  }
  Rng rng(3);
  int inside = 0;
  for (int k = 0; k < 300; ++k) {
    const Vec3 p = c.X_WB.translation() + RandomVec(rng, -0.15, 0.15);
    double nearest = std::numeric_limits<double>::infinity();
    for (const Vec3& s : surface) nearest = std::min(nearest, (p - s).norm());
    const bool in = c.Contains(p);
    inside += in;
    const double d = CuboidSignedDistance(c, p);
    EXPECT_NEAR(d, in ? -nearest : nearest, 1.5e-3) << p.transpose();  // grid: <= step / sqrt(2)
    EXPECT_EQ(d <= 0, in);
  }
  EXPECT_GT(inside, 10);
}

TEST(ClearanceSdf, GradientMatchesCentralDifferences) {
  Rng rng(4);
  int compared = 0;
  for (int k = 0; k < 400; ++k) {
    const Cuboid c = MakeCuboid(RandomVec(rng, -0.5, 0.5), rng.Uniform(-std::numbers::pi, std::numbers::pi),
                                RandomVec(rng, 0.02, 0.2));
    const Vec3 p = c.X_WB.translation() + RandomVec(rng, -0.4, 0.4);
    // Skip points near the SDF's kinks (the medial planes inside, the face planes outside).
    const Vec3 q = (c.X_WB.inverse() * p).cwiseAbs() - c.half_extents;
    Vec3 sorted = q;
    std::sort(sorted.data(), sorted.data() + 3);
    if (q.maxCoeff() < 0 && sorted[2] - sorted[1] < 1e-3) continue;
    if (q.maxCoeff() > 0 && q.cwiseAbs().minCoeff() < 1e-3) continue;
    Vec3 gradient;
    CuboidSignedDistance(c, p, &gradient);
    EXPECT_NEAR(gradient.norm(), 1.0, 1e-12);
    EXPECT_TRUE(SdfGradientMatches(c, p, gradient));
    ++compared;
  }
  EXPECT_GT(compared, 300);
}

// The check above accepts the true gradient and reports deliberately wrong ones: the negated gradient, and
// one component off by 1e-5.
TEST(ClearanceSdf, GradientCheckRejectsAWrongGradient) {
  const Cuboid c = MakeCuboid(Vec3::Zero(), 0.3, Vec3(0.1, 0.2, 0.3));
  const Vec3 p(0.05, 0.01, 0.02);  // inside, nearest face +x
  Vec3 gradient;
  CuboidSignedDistance(c, p, &gradient);
  EXPECT_TRUE(SdfGradientMatches(c, p, gradient));
  const ::testing::AssertionResult negated = SdfGradientMatches(c, p, -gradient);
  EXPECT_FALSE(negated);
  EXPECT_NE(std::string(negated.message()).find("central difference"), std::string::npos)
      << negated.message();
  Vec3 off = gradient;
  off.z() += 1e-5;
  EXPECT_FALSE(SdfGradientMatches(c, p, off));
}

// ---- sphere covers ---------------------------------------------------------------------------------------
// Surface samples of a primitive, in its shape frame S.
std::vector<Vec3> SurfaceSamples(const LinkShape& shape, Rng& rng, int n) {
  std::vector<Vec3> out;
  const double r = shape.size.x(), half = 0.5 * shape.size.y();
  for (int i = 0; i < n; ++i) {
    switch (shape.type) {
      case ShapeType::Sphere:
        out.push_back(r * RandomUnit(rng));
        break;
      case ShapeType::Cylinder: {
        const double t = rng.Uniform(0, 2 * std::numbers::pi);
        const bool cap = i % 3 == 0;  // rims and caps included
        const double rho = cap ? r * std::sqrt(rng.Uniform()) : r;
        out.emplace_back(rho * std::cos(t), rho * std::sin(t),
                         cap ? (i % 2 ? half : -half) : rng.Uniform(-half, half));
        break;
      }
      case ShapeType::Capsule: {
        Vec3 u = RandomUnit(rng);
        if (i % 2 == 0) u.z() = 0;  // the cylindrical part
        u.normalize();
        const double z = i % 2 == 0 ? rng.Uniform(-half, half) : (u.z() > 0 ? half : -half);
        out.push_back(r * u + Vec3(0, 0, z));
        break;
      }
      case ShapeType::Box: {
        Vec3 p = RandomVec(rng, -1, 1).cwiseProduct(0.5 * shape.size);
        const int axis = i % 3;
        p[axis] = (i % 2 ? 0.5 : -0.5) * shape.size[axis];
        out.push_back(p);
        break;
      }
      case ShapeType::Convex: {  // a point on a hull triangle
        const TriMesh& hull = shape.hull->hull;
        const int f = std::min(static_cast<int>(rng.Uniform() * hull.NumFaces()), hull.NumFaces() - 1);
        double u = rng.Uniform(), v = rng.Uniform();
        if (u + v > 1) u = 1 - u, v = 1 - v;
        out.push_back(FaceVertex(hull, f, 0) + u * (FaceVertex(hull, f, 1) - FaceVertex(hull, f, 0)) +
                      v * (FaceVertex(hull, f, 2) - FaceVertex(hull, f, 0)));
        break;
      }
    }
  }
  return out;
}

bool Covered(const std::vector<LinkSphere>& spheres, int first, int count, const Vec3& p_L) {
  for (int s = first; s < first + count; ++s) {
    if ((p_L - spheres[s].centre_L).norm() <= spheres[s].radius + 1e-9) return true;
  }
  return false;
}

// Largest distance from the primitive reached by its spheres, checked per sphere along each shape axis.
double Overshoot(const LinkShape& shape, const LinkSphere& sphere) {
  const Vec3 c = shape.X_LS.inverse() * sphere.centre_L;
  const double r = shape.size.x(), half = 0.5 * shape.size.y();
  switch (shape.type) {
    case ShapeType::Sphere:
      return c.norm() + sphere.radius - r;
    case ShapeType::Cylinder:
      return std::hypot(c.x(), c.y()) + sphere.radius - r;  // radial (ends: see header)
    case ShapeType::Capsule:
      return Vec3(c.x(), c.y(), std::max(std::abs(c.z()) - half, 0.0)).norm() + sphere.radius - r;
    case ShapeType::Box:
      return (c.cwiseAbs() + Vec3::Constant(sphere.radius) - 0.5 * shape.size).maxCoeff();
    case ShapeType::Convex:  // beyond the face planes (the Euclidean bound is checked in mesh_shapes_test)
      return shape.hull->PlaneDistance(c) + sphere.radius;
  }
  return 0;
}

TEST(SphereCover, EachPrimitiveIsContainedWithBoundedOvershoot) {
  Rng rng(8);
  LinkShape sphere{ShapeType::Sphere, Vec3(0.05, 0, 0), MakePose(Vec3(0.1, 0, 0)), nullptr};
  LinkShape cylinder{ShapeType::Cylinder, Vec3(0.06, 0.34, 0),
                     MakePose(Vec3(0, 0.02, 0.1), RotationRpy(0.3, 1.0, 0)), nullptr};
  LinkShape disc{ShapeType::Cylinder, Vec3(0.143, 0.136, 0),
                 MakePose(Vec3::Zero(), RotationRpy(0, std::numbers::pi / 2, 0)), nullptr};
  LinkShape capsule{ShapeType::Capsule, Vec3(0.04, 0.25, 0),
                    MakePose(Vec3(0, 0, 0.2), RotationRpy(1.0, 0, 0.5)), nullptr};
  LinkShape ball{ShapeType::Capsule, Vec3(0.04, 0.0, 0), Isometry3::Identity(), nullptr};
  LinkShape box{ShapeType::Box, Vec3(0.075, 0.0848, 0.093), MakePose(Vec3(0, 0, 0.04)), nullptr};
  LinkShape plate{ShapeType::Box, Vec3(0.022, 0.00635, 0.0375),
                  MakePose(Vec3(0, 0.05, 0.13), RotationRpy(0, 0, 0.4)), nullptr};
  for (double overshoot : {0.01, 0.003}) {
    for (const LinkShape& shape : {sphere, cylinder, disc, capsule, ball, box, plate}) {
      std::vector<LinkSphere> spheres;
      AppendShapeSpheres(shape, 4, overshoot, &spheres);
      ASSERT_FALSE(spheres.empty());
      for (const LinkSphere& s : spheres) {
        EXPECT_EQ(s.link, 4);
        EXPECT_LE(Overshoot(shape, s), overshoot + 1e-12) << static_cast<int>(shape.type);
      }
      for (const Vec3& p_S : SurfaceSamples(shape, rng, 2000)) {
        ASSERT_TRUE(Covered(spheres, 0, static_cast<int>(spheres.size()), shape.X_LS * p_S))
            << "shape " << static_cast<int>(shape.type) << " point " << p_S.transpose();
      }
    }
  }
  std::vector<LinkSphere> out;
  AppendShapeSpheres(sphere, 0, 0.01, &out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].radius, 0.05);
  EXPECT_THROW(AppendShapeSpheres(sphere, 0, 0.0, &out), InputError);
}

class SphereCoverRobot : public ::testing::TestWithParam<const char*> {};

TEST_P(SphereCoverRobot, CoversEveryMovingLinkPrimitive) {
  const RobotModel model = ShippedAtBase(GetParam());
  const SphereModel spheres = ApproximateWithSpheres(model);
  ASSERT_EQ(spheres.links.size(), spheres.first.size());
  ASSERT_EQ(spheres.links.size(), spheres.count.size());
  Rng rng(9);
  int moving = 0;
  for (size_t k = 0; k < spheres.links.size(); ++k) {
    const int link = spheres.links[k];
    EXPECT_TRUE(model.links()[link].moves);
    for (int s = spheres.first[k]; s < spheres.first[k] + spheres.count[k]; ++s)
      EXPECT_EQ(spheres.spheres[s].link, link);
    for (const LinkShape& shape : model.links()[link].shapes) {
      for (const Vec3& p_S : SurfaceSamples(shape, rng, 500)) {
        ASSERT_TRUE(Covered(spheres.spheres, spheres.first[k], spheres.count[k], shape.X_LS * p_S))
            << model.links()[link].name;
      }
    }
  }
  for (const RobotLink& link : model.links()) moving += link.moves && !link.shapes.empty();
  EXPECT_EQ(static_cast<int>(spheres.links.size()), moving);
  EXPECT_GE(moving, 7);
}

INSTANTIATE_TEST_SUITE_P(SphereCoverRobots, SphereCoverRobot, ::testing::Values("sawyer", "panda"));

// ---- ComputeClearance ------------------------------------------------------------------------------------
class ClearanceRobot : public ::testing::TestWithParam<const char*> {};

std::vector<Cuboid> WorkspaceCuboids(Rng& rng) {
  std::vector<Cuboid> cuboids;
  Cuboid table = MakeCuboid(Vec3(0, 0, -0.02), 0, Vec3(0.5, 0.7, 0.02));
  table.label = Role::Table;
  cuboids.push_back(table);
  for (int i = 0; i < 5; ++i) {
    // Sequenced, last argument first: the draws GCC's argument order made, under every compiler.
    const Vec3 half_extents = RandomVec(rng, 0.03, 0.12);
    const double yaw = rng.Uniform(-std::numbers::pi, std::numbers::pi);
    const double z = rng.Uniform(0.03, 0.4), y = rng.Uniform(-0.5, 0.5), x = rng.Uniform(-0.4, 0.4);
    cuboids.push_back(MakeCuboid(Vec3(x, y, z), yaw, half_extents));
  }
  return cuboids;
}

// Uniform within the joint limits.
Eigen::VectorXd RandomQ(const RobotModel& model, Rng& rng) {
  const Eigen::VectorXd u = Eigen::VectorXd::NullaryExpr(model.nq(), [&] { return rng.Uniform(); });
  return model.lower() + (model.upper() - model.lower()).cwiseProduct(u);
}

TEST_P(ClearanceRobot, GradientMatchesCentralDifferences) {
  const RobotModel model = ShippedAtBase(GetParam());
  const SphereModel spheres = ApproximateWithSpheres(model);
  RobotData data(model);
  Eigen::Matrix<double, 6, Eigen::Dynamic> J;
  Rng rng(21);
  const std::vector<Cuboid> cuboids = WorkspaceCuboids(rng);
  ClearanceResult at, plus, minus;
  int compared = 0, total = 0;
  double worst = 0;
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd q = RandomQ(model, rng);
    ForwardKinematics(model, &data, q);
    ComputeClearance(model, data, spheres, cuboids, true, &at, &J);
    ASSERT_EQ(at.g.size(), static_cast<int>(spheres.links.size() * cuboids.size()));
    ASSERT_EQ(at.dg_dq.cols(), model.nq());
    for (int i = 0; i < model.nq(); ++i) {
      const double e = CentralDifferenceStep(q[i]);
      Eigen::VectorXd qp = q, qm = q;
      qp[i] += e;
      qm[i] -= e;
      ForwardKinematics(model, &data, qp);
      ComputeClearance(model, data, spheres, cuboids, false, &plus, &J);
      ForwardKinematics(model, &data, qm);
      ComputeClearance(model, data, spheres, cuboids, false, &minus, &J);
      for (int row = 0; row < at.g.size(); ++row) {
        ++total;
        if (plus.sphere[row] != at.sphere[row] || minus.sphere[row] != at.sphere[row]) continue;
        const double fd = (plus.g[row] - minus.g[row]) / (2 * e);
        const double err = std::abs(at.dg_dq(row, i) - fd);
        worst = std::max(worst, err);
        EXPECT_LT(err, 1e-6) << "row " << row << " q" << i << " analytic " << at.dg_dq(row, i) << " fd "
                             << fd;
        ++compared;
      }
    }
  }
  EXPECT_GT(compared, 0.9 * total) << "worst " << worst;
}

TEST_P(ClearanceRobot, NonPositiveExactlyWhenASphereReachesTheCuboid) {
  const RobotModel model = ShippedAtBase(GetParam());
  const SphereModel spheres = ApproximateWithSpheres(model);
  RobotData data(model);
  Eigen::Matrix<double, 6, Eigen::Dynamic> J;
  Rng rng(22);
  const std::vector<Cuboid> cuboids = WorkspaceCuboids(rng);
  ClearanceResult result;
  int touching = 0, clear = 0;
  for (int trial = 0; trial < 200; ++trial) {
    ForwardKinematics(model, &data, RandomQ(model, rng));
    ComputeClearance(model, data, spheres, cuboids, trial % 2 == 0, &result, &J);
    for (size_t k = 0; k < spheres.links.size(); ++k) {
      const Isometry3& X_WL = data.X_WL[spheres.links[k]];
      for (size_t j = 0; j < cuboids.size(); ++j) {
        const int row = static_cast<int>(k * cuboids.size() + j);
        bool reaches = false;
        double best = std::numeric_limits<double>::infinity();
        for (int s = spheres.first[k]; s < spheres.first[k] + spheres.count[k]; ++s) {
          const Vec3 c_W = X_WL * spheres.spheres[s].centre_L;
          reaches |= DistanceToSolid(cuboids[j], c_W) <= spheres.spheres[s].radius;
          best = std::min(best, CuboidSignedDistance(cuboids[j], c_W) - spheres.spheres[s].radius);
        }
        EXPECT_EQ(result.g[row] <= 0, reaches) << "row " << row << " g " << result.g[row];
        EXPECT_EQ(result.g[row], best);
        const LinkSphere& argmin = spheres.spheres[result.sphere[row]];
        EXPECT_EQ(argmin.link, spheres.links[k]);
        EXPECT_DOUBLE_EQ(CuboidSignedDistance(cuboids[j], X_WL * argmin.centre_L) - argmin.radius,
                         result.g[row]);
        (reaches ? touching : clear)++;
      }
    }
  }
  EXPECT_GT(touching, 50);
  EXPECT_GT(clear, 50);
}

TEST_P(ClearanceRobot, PresizedResultKeepsItsBuffers) {
  const RobotModel model = ShippedAtBase(GetParam());
  const SphereModel spheres = ApproximateWithSpheres(model);
  RobotData data(model);
  Eigen::Matrix<double, 6, Eigen::Dynamic> J(6, model.nq());
  Rng rng(23);
  const std::vector<Cuboid> cuboids = WorkspaceCuboids(rng);
  ClearanceResult result;
  ForwardKinematics(model, &data, model.Home());
  ComputeClearance(model, data, spheres, cuboids, true, &result, &J);
  const double* g = result.g.data();
  const double* dg = result.dg_dq.data();
  const int* s = result.sphere.data();
  const double* j = J.data();
  for (int trial = 0; trial < 10; ++trial) {
    ForwardKinematics(model, &data, RandomQ(model, rng));
    ComputeClearance(model, data, spheres, cuboids, true, &result, &J);
  }
  EXPECT_EQ(result.g.data(), g);
  EXPECT_EQ(result.dg_dq.data(), dg);
  EXPECT_EQ(result.sphere.data(), s);
  EXPECT_EQ(J.data(), j);
}

INSTANTIATE_TEST_SUITE_P(ClearanceRobots, ClearanceRobot, ::testing::Values("sawyer", "panda"));

}  // namespace
}  // namespace wts
