// Robots from vendor-style URDFs with mesh collisions (robot/mesh_shapes.h): the shipped Panda's collision
// primitives exported as STL/OFF/OBJ/PLY files in millimetres (scale 0.001) of a package found through
// package://. Loading and FK (against the primitive robot and KDL), collision against direct FCL queries on
// the meshes, the sphere cover of the hulls (containment, the overshoot bound) and its clearance gradients,
// the errors, and package:// / file:// / relative resolution.
#include "robot/mesh_shapes.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <console_bridge/console.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/collision_object.h>
#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/tree.hpp>
#include <kdl_parser/kdl_parser.hpp>

#include "core/error.h"
#include "core/rng.h"
#include "geometry/fcl_convex.h"
#include "geometry/mesh_io.h"
#include "geometry/scene.h"
#include "geometry/shapes.h"
#include "robot/clearance.h"
#include "robot/collision.h"
#include "robot/fcl_shapes.h"
#include "robot/kinematics.h"
#include "tests/expect_input_error.h"
#include "tests/finite_difference.h"
#include "tests/test_folder.h"
#include "tests/vendor_urdf.h"

namespace wts {
namespace {
namespace fs = std::filesystem;
using wts_test::ExpectInputErrorNaming;

Eigen::VectorXd RandomQ(const RobotModel& model, Rng& rng) {
  Eigen::VectorXd q(model.nq());
  for (int i = 0; i < model.nq(); ++i) q[i] = rng.Uniform(model.lower()[i], model.upper()[i]);
  return q;
}

Vec3 RandomUnit(Rng& rng) {
  for (;;) {
    const double z = rng.Uniform(-1, 1), y = rng.Uniform(-1, 1), x = rng.Uniform(-1, 1);
    const Vec3 v(x, y, z);
    if (v.norm() > 0.1 && v.norm() <= 1.0) return v.normalized();
  }
}

// ROS_PACKAGE_PATH set for one scope (unset before and after, so that the machine's own cannot interfere).
class ScopedPackagePath {
 public:
  explicit ScopedPackagePath(const std::string& value) {
    if (value.empty())
      ::unsetenv("ROS_PACKAGE_PATH");
    else
      ::setenv("ROS_PACKAGE_PATH", value.c_str(), 1);
  }
  ~ScopedPackagePath() { ::unsetenv("ROS_PACKAGE_PATH"); }
};

// The shipped Panda's options (its "ready" home) with these package directories.
RobotOptions WithPackages(const std::vector<fs::path>& dirs) {
  RobotOptions options;
  options.package_paths = dirs;
  options.home = RobotModel::Shipped("panda").Home();
  return options;
}

// The vendor Panda written once for the suite, its hull robot and the shipped primitive robot.
class VendorPanda : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const ScopedPackagePath none("");
    dir_ = new fs::path(fs::temp_directory_path() / ("wts_vendor_panda_" + std::to_string(::getpid())));
    fs::remove_all(*dir_);
    vendor_ = new wts_test::VendorRobot(wts_test::WriteVendorRobot("panda", *dir_ / "src"));
    hulls_ = new RobotModel(RobotModel::FromUrdfFile(vendor_->urdf, WithPackages({vendor_->root})));
    primitives_ = new RobotModel(RobotModel::Shipped("panda"));
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete primitives_;
    delete hulls_;
    delete vendor_;
    delete dir_;
  }
  static const RobotModel& hulls() { return *hulls_; }
  static const RobotModel& primitives() { return *primitives_; }
  static const wts_test::VendorRobot& vendor() { return *vendor_; }

 private:
  static fs::path* dir_;
  static wts_test::VendorRobot* vendor_;
  static RobotModel* hulls_;
  static RobotModel* primitives_;
};
fs::path* VendorPanda::dir_ = nullptr;
wts_test::VendorRobot* VendorPanda::vendor_ = nullptr;
RobotModel* VendorPanda::hulls_ = nullptr;
RobotModel* VendorPanda::primitives_ = nullptr;

// ---- loading and kinematics ------------------------------------------------------------------------------
TEST_F(VendorPanda, EveryCollisionIsAHullInsideItsPrimitive) {
  ASSERT_EQ(vendor().meshes.size(), 36u);
  ASSERT_EQ(hulls().links().size(), primitives().links().size());
  for (const wts_test::VendorMesh& m : vendor().meshes) {
    const RobotLink& link = hulls().links()[hulls().LinkIndex(m.link)];
    ASSERT_LT(m.index, static_cast<int>(link.shapes.size())) << m.link;
    const LinkShape& shape = link.shapes[m.index];
    ASSERT_EQ(shape.type, ShapeType::Convex) << m.link;
    ASSERT_TRUE(shape.hull);
    EXPECT_TRUE(shape.X_LS.isApprox(m.X_LS, 1e-12)) << m.link;
    // The hull, in the primitive's frame, lies inside the primitive (every point within 1e-9 of it).
    const Isometry3 X_PS = m.primitive.X_LS.inverse() * shape.X_LS;
    const double r = m.primitive.size.x(), half = 0.5 * m.primitive.size.y();
    for (int i = 0; i < shape.hull->hull.NumVertices(); ++i) {
      const Vec3 p = X_PS * Vec3(shape.hull->hull.V.col(i));
      switch (m.primitive.type) {
        case ShapeType::Sphere:
          EXPECT_LE(p.norm(), r + 1e-9);
          break;
        case ShapeType::Cylinder:
          EXPECT_LE(std::hypot(p.x(), p.y()), r + 1e-9);
          EXPECT_LE(std::abs(p.z()), half + 1e-9);
          break;
        case ShapeType::Box:
          EXPECT_LE((p.cwiseAbs() - 0.5 * m.primitive.size).maxCoeff(), 1e-9);
          break;
        default:
          ADD_FAILURE() << "unexpected primitive";
      }
    }
    if (m.primitive.type == ShapeType::Box) {  // a box's hull is the box
      EXPECT_TRUE(shape.size.isApprox(m.primitive.size, 1e-9)) << shape.size.transpose();
    }
  }
  EXPECT_NEAR(hulls().max_finger_opening(), primitives().max_finger_opening(), 1e-9);
  EXPECT_EQ(hulls().keypoints().size(), primitives().keypoints().size());
}

TEST_F(VendorPanda, ForwardKinematicsEqualsThePrimitiveRobotsAndKdls) {
  console_bridge::setLogLevel(console_bridge::CONSOLE_BRIDGE_LOG_ERROR);  // KDL's root-inertia warning
  KDL::Tree tree;
  ASSERT_TRUE(kdl_parser::treeFromString(vendor().xml, tree));
  const std::string root = hulls().links()[hulls().root_link()].name;
  const int tool = hulls().tool_link();
  KDL::Chain chain;
  ASSERT_TRUE(tree.getChain(root, hulls().links()[tool].name, chain));
  RobotData a(hulls()), b(primitives());
  Rng rng({31, 1});
  double ours = 0, kdl = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::VectorXd q = RandomQ(hulls(), rng);
    ForwardKinematics(hulls(), &a, q);
    ForwardKinematics(primitives(), &b, q);
    for (size_t l = 0; l < hulls().links().size(); ++l)
      ours = std::max(ours, (a.X_WL[l].matrix() - b.X_WL[l].matrix()).cwiseAbs().maxCoeff());
    ours = std::max(ours, (a.keypoints_W - b.keypoints_W).cwiseAbs().maxCoeff());
    const std::vector<int>& support = hulls().support_joints(tool);
    KDL::JntArray q_chain(chain.getNrOfJoints());
    for (size_t i = 0; i < support.size(); ++i) q_chain(i) = q[hulls().joints()[support[i]].q_index];
    KDL::Frame frame;
    KDL::ChainFkSolverPos_recursive(chain).JntToCart(q_chain, frame);
    for (int r = 0; r < 3; ++r) {
      kdl = std::max(kdl, std::abs(a.X_WL[tool].translation()[r] - frame.p(r)));
      for (int c = 0; c < 3; ++c) kdl = std::max(kdl, std::abs(a.X_WL[tool].linear()(r, c) - frame.M(r, c)));
    }
  }
  EXPECT_LT(ours, 1e-9);
  EXPECT_LT(kdl, 1e-9);
}

// ---- collision -------------------------------------------------------------------------------------------
Cuboid BoxAt(const Vec3& centre, const Vec3& half) {
  Cuboid c;
  c.X_WB = MakePose(centre);
  c.half_extents = half;
  return c;
}

TEST_F(VendorPanda, HandInABoxCollidesAndAFarBoxDoesNot) {
  RobotData data(hulls());
  ForwardKinematics(hulls(), &data, primitives().Home());
  const int hand = hulls().LinkIndex("panda_hand");
  const Vec3 at = data.X_WL[hand] * Vec3(0, 0, 0.03);  // inside the hand's box
  CollisionOptions no_self;
  no_self.self_collision = false;
  {
    RobotCollider collider(
        hulls(), CollisionWorld::FromObservation({BoxAt(at, Vec3(0.01, 0.01, 0.01))}, nullptr), no_self);
    Contact contact;
    EXPECT_TRUE(collider.InCollision(data, &contact));
    EXPECT_FALSE(contact.link.empty());
  }
  RobotCollider far(hulls(),
                    CollisionWorld::FromObservation({BoxAt(Vec3(3, 3, 3), Vec3(0.1, 0.1, 0.1))}, nullptr),
                    no_self);
  EXPECT_FALSE(far.InCollision(data));
  // Home is free of self-collision (the pairs touching there are allowed, as for the primitive robot).
  RobotCollider self(hulls(), CollisionWorld::FromObservation({}, nullptr));
  EXPECT_FALSE(self.InCollision(data));
}

// RobotCollider on the hull robot against FCL directly on the meshes written to the files (each primitive's
// mesh is convex, so it is its own hull) at the link poses: the same answer for every configuration and box.
TEST_F(VendorPanda, CollisionAgreesWithFclOnTheMeshes) {
  std::vector<std::shared_ptr<fcl::Convexd>> direct;
  for (const wts_test::VendorMesh& m : vendor().meshes) direct.push_back(MakeFclConvex(m.mesh));
  CollisionOptions no_self;
  no_self.self_collision = false;
  RobotData data(hulls());
  Rng rng({31, 2});
  int hits = 0, misses = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const Eigen::VectorXd q = RandomQ(hulls(), rng);
    ForwardKinematics(hulls(), &data, q);
    const double z = rng.Uniform(0.0, 1.0), y = rng.Uniform(-0.6, 0.6), x = rng.Uniform(-0.6, 0.6);
    const Vec3 half = Vec3::Constant(rng.Uniform(0.02, 0.12));
    const Cuboid box = BoxAt(Vec3(x, y, z), half);
    RobotCollider collider(hulls(), CollisionWorld::FromObservation({box}, nullptr), no_self);
    const bool ours = collider.InCollision(data);
    fcl::CollisionObjectd box_object(std::make_shared<fcl::Boxd>(2 * half), box.X_WB.linear(),
                                     box.X_WB.translation());
    bool reference = false;
    for (size_t k = 0; k < direct.size() && !reference; ++k) {
      const wts_test::VendorMesh& m = vendor().meshes[k];
      const Isometry3 X_WS = data.X_WL[hulls().LinkIndex(m.link)] * m.X_LS;
      fcl::CollisionObjectd mesh_object(direct[k], X_WS.linear(), X_WS.translation());
      fcl::CollisionRequestd request;
      fcl::CollisionResultd result;
      reference = fcl::collide(&mesh_object, &box_object, request, result) > 0;
    }
    EXPECT_EQ(ours, reference) << "trial " << trial;
    (reference ? hits : misses)++;
  }
  EXPECT_GT(hits, 30);
  EXPECT_GT(misses, 30);
}

// The safety margin inflates a hull by the Minkowski sum with a cube of half size m: for a box's hull that is
// the box grown by m per face, exactly the box primitive's inflation.
TEST(MeshShapes, InflatedHullOfABoxIsTheInflatedBox) {
  const Vec3 size(0.06, 0.2, 0.04);
  const LinkShape hull = MakeConvexShape(MakeBox(size).V, Isometry3::Identity(), "box");
  LinkShape box;
  box.type = ShapeType::Box;
  box.size = size;
  Rng rng(5);
  int inside = 0;
  for (const double margin : {0.0, 0.01, 0.03}) {
    fcl::CollisionObjectd a(MakeFclShape(hull, margin)), b(MakeFclShape(box, margin));
    for (int i = 0; i < 400; ++i) {
      const double z = rng.Uniform(-0.1, 0.1), y = rng.Uniform(-0.2, 0.2), x = rng.Uniform(-0.1, 0.1);
      fcl::CollisionObjectd probe(std::make_shared<fcl::Sphered>(1e-4), Mat3::Identity(), Vec3(x, y, z));
      fcl::CollisionRequestd request;
      fcl::CollisionResultd ra, rb;
      const bool hit_a = fcl::collide(&a, &probe, request, ra) > 0;
      const bool hit_b = fcl::collide(&b, &probe, request, rb) > 0;
      const Vec3 excess = Vec3(x, y, z).cwiseAbs() - 0.5 * size - Vec3::Constant(margin);
      if (std::abs(excess.maxCoeff()) > 2e-4) {  // not on the inflated surface
        EXPECT_EQ(hit_a, hit_b) << margin << " at " << x << " " << y << " " << z;
      }
      inside += hit_a;
    }
  }
  EXPECT_GT(inside, 100);
  EXPECT_THROW(MakeFclShape(hull, -0.01), InputError);
}

// A hull attached to a link (a held object's shape) is checked like any shape, and collides.
TEST(MeshShapes, AttachShapeTakesAHull) {
  RobotModel model = RobotModel::Shipped("sawyer");
  const int tool = model.tool_link();
  RobotData data(model);
  ForwardKinematics(model, &data, model.Home());
  const Vec3 inside = data.X_WL[tool] * Vec3(0, 0, 0.09);  // past the fingertips
  const CollisionWorld world =
      CollisionWorld::FromObservation({BoxAt(inside, Vec3::Constant(0.005))}, nullptr);
  CollisionOptions no_self;
  no_self.self_collision = false;
  EXPECT_FALSE(RobotCollider(model, world, no_self).InCollision(data));
  const LinkShape held = MakeConvexShape(MakeCylinder(0.03, 0.1, 9).V, MakePose(Vec3(0, 0, 0.05)), "held");
  LinkShape no_hull = held;
  no_hull.hull.reset();
  EXPECT_THROW(model.AttachShape(tool, no_hull, {}), InputError);
  model.AttachShape(tool, held, {});
  ASSERT_EQ(model.links()[tool].shapes.back().type, ShapeType::Convex);
  Contact contact;
  EXPECT_TRUE(RobotCollider(model, world, no_self).InCollision(data, &contact));
  EXPECT_EQ(contact.link, model.links()[tool].name);
}

// ---- the sphere cover and clearance ----------------------------------------------------------------------
// Points of a hull: its vertices, points on its faces, and convex combinations of four vertices inside.
std::vector<Vec3> HullSamples(const ConvexPart& hull, Rng& rng, int n) {
  std::vector<Vec3> out;
  const TriMesh& m = hull.hull;
  for (int i = 0; i < m.NumVertices(); ++i) out.push_back(m.V.col(i));
  const auto index = [&](int count) { return std::min(static_cast<int>(rng.Uniform() * count), count - 1); };
  for (int i = 0; i < n; ++i) {
    const int f = index(m.NumFaces());
    double u = rng.Uniform(), v = rng.Uniform();
    if (u + v > 1) u = 1 - u, v = 1 - v;
    out.push_back(FaceVertex(m, f, 0) + u * (FaceVertex(m, f, 1) - FaceVertex(m, f, 0)) +
                  v * (FaceVertex(m, f, 2) - FaceVertex(m, f, 0)));
    double w[4], total = 0;
    for (double& x : w) total += (x = -std::log(std::max(rng.Uniform(), 1e-300)));  // Dirichlet(1, 1, 1, 1)
    Vec3 p = Vec3::Zero();
    for (double x : w) p += (x / total) * Vec3(m.V.col(index(m.NumVertices())));
    out.push_back(p);
  }
  return out;
}

// The point of triangle abc nearest to p (Ericson, Real-Time Collision Detection, 5.1.5).
Vec3 ClosestOnTriangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + (d1 / (d1 - d3)) * ab;
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + (d2 / (d2 - d6)) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

// Euclidean distance from p to the solid hull: 0 inside, else the distance to the nearest boundary triangle.
double DistanceToHull(const ConvexPart& hull, const Vec3& p) {
  if (hull.PlaneDistance(p) <= 0) return 0.0;
  double best = std::numeric_limits<double>::infinity();
  for (int f = 0; f < hull.hull.NumFaces(); ++f)
    best = std::min(best, (p - ClosestOnTriangle(p, FaceVertex(hull.hull, f, 0), FaceVertex(hull.hull, f, 1),
                                                 FaceVertex(hull.hull, f, 2)))
                              .norm());
  return best;
}

TEST_F(VendorPanda, SphereCoverContainsEveryHullWithinTheOvershootBound) {
  const ConvexPart cube = ConvexPart::FromHull(ConvexHull(MakeBox(Vec3(1, 1, 1)).V));  // the reference itself
  EXPECT_NEAR(DistanceToHull(cube, Vec3(1.5, 1.5, 0.2)), std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(DistanceToHull(cube, Vec3(0.2, 0.9, -0.1)), 0.4, 1e-12);
  EXPECT_EQ(DistanceToHull(cube, Vec3(0.2, 0.3, -0.1)), 0.0);
  Rng rng(41);
  for (const double overshoot : {0.01, 0.004}) {
    size_t total = 0;
    double worst_plane = -1, worst_euclid = -1;
    for (const RobotLink& link : hulls().links()) {
      for (const LinkShape& shape : link.shapes) {
        std::vector<LinkSphere> spheres;
        AppendShapeSpheres(shape, 3, overshoot, &spheres);
        ASSERT_FALSE(spheres.empty()) << link.name;
        total += spheres.size();
        for (const LinkSphere& s : spheres) {
          EXPECT_EQ(s.link, 3);
          const Vec3 c_S = shape.X_LS.inverse() * s.centre_L;
          worst_plane = std::max(worst_plane, shape.hull->PlaneDistance(c_S) + s.radius);
          for (int k = 0; k < 24; ++k)
            worst_euclid =
                std::max(worst_euclid, DistanceToHull(*shape.hull, c_S + s.radius * RandomUnit(rng)));
        }
        for (const Vec3& p_S : HullSamples(*shape.hull, rng, 300)) {
          const Vec3 p_L = shape.X_LS * p_S;
          const bool covered = std::any_of(spheres.begin(), spheres.end(), [&](const LinkSphere& s) {
            return (p_L - s.centre_L).norm() <= s.radius + 1e-9;
          });
          ASSERT_TRUE(covered) << link.name << " point " << p_S.transpose();
        }
      }
    }
    EXPECT_LE(worst_plane, overshoot + 1e-12);
    EXPECT_LE(worst_euclid, overshoot + 1e-6);
    std::printf(
        "[ measured ] %zu spheres for the 36 hulls at max_overshoot %.3f m: largest overshoot %.4f m "
        "beyond the face planes, %.4f m sampled (Euclidean)\n",
        total, overshoot, worst_plane, worst_euclid);
  }
  const SphereModel shipped = ApproximateAllLinksWithSpheres(primitives());
  const SphereModel ours = ApproximateAllLinksWithSpheres(hulls());
  std::printf("[ measured ] all links at 0.01 m: %zu spheres (hulls), %zu (the shipped primitives)\n",
              ours.spheres.size(), shipped.spheres.size());
  EXPECT_EQ(ours.links, shipped.links);
}

// A hull whose faces are far from the grid's axes and thin along one: still contained, still bounded.
TEST(MeshShapes, SphereCoverOfATiltedThinHull) {
  TriMesh plate =
      MakeCylinder(0.05, 0.004, 7).Transformed(MakePose(Vec3(0.01, 0, 0), RotationRpy(0.4, 0.9, 0.2)));
  const LinkShape shape = MakeConvexShape(plate.V, MakePose(Vec3(0, 0.1, 0)), "plate");
  std::vector<LinkSphere> spheres;
  AppendShapeSpheres(shape, 0, 0.005, &spheres);
  Rng rng(3);
  for (const Vec3& p : HullSamples(*shape.hull, rng, 2000)) {
    const Vec3 p_L = shape.X_LS * p;
    ASSERT_TRUE(std::any_of(spheres.begin(), spheres.end(), [&](const LinkSphere& s) {
      return (p_L - s.centre_L).norm() <= s.radius + 1e-9;
    })) << p.transpose();
  }
  for (const LinkSphere& s : spheres)
    EXPECT_LE(shape.hull->PlaneDistance(shape.X_LS.inverse() * s.centre_L) + s.radius, 0.005 + 1e-12);
  EXPECT_THROW(AppendShapeSpheres(shape, 0, 0.0, &spheres), InputError);
}

TEST_F(VendorPanda, ClearanceGradientMatchesCentralDifferences) {
  RobotModel model = hulls();
  model.X_WB = RobotBasePose();
  const SphereModel spheres = ApproximateWithSpheres(model);
  RobotData data(model);
  Eigen::Matrix<double, 6, Eigen::Dynamic> J;
  Rng rng(43);
  std::vector<Cuboid> cuboids = {BoxAt(Vec3(0, 0, -0.02), Vec3(0.5, 0.7, 0.02))};
  for (int i = 0; i < 4; ++i) {
    const double z = rng.Uniform(0.05, 0.4), y = rng.Uniform(-0.4, 0.4), x = rng.Uniform(-0.3, 0.3);
    cuboids.push_back(BoxAt(Vec3(x, y, z), Vec3::Constant(rng.Uniform(0.03, 0.1))));
  }
  ClearanceResult at, plus, minus;
  int compared = 0, total = 0;
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::VectorXd q = RandomQ(model, rng);
    ForwardKinematics(model, &data, q);
    ComputeClearance(model, data, spheres, cuboids, true, &at, &J);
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
        EXPECT_LT(std::abs(at.dg_dq(row, i) - fd), 1e-6) << "row " << row << " q" << i;
        ++compared;
      }
    }
  }
  EXPECT_GT(compared, 0.9 * total);
}

// ---- errors ----------------------------------------------------------------------------------------------
// A two-link robot whose link b has one collision `geometry` (the XML inside <geometry>).
std::string TinyMeshUrdf(const std::string& geometry) {
  return "<robot name='tiny'><link name='a'/><link name='b'><inertial><mass value='1'/>"
         "<inertia ixx='1' ixy='0' ixz='0' iyy='1' iyz='0' izz='1'/></inertial>"
         "<collision><geometry>" +
         geometry +
         "</geometry></collision></link><joint name='j' type='revolute'><parent link='a'/><child link='b'/>"
         "<axis xyz='0 0 1'/><limit lower='-1' upper='1' velocity='1' effort='1'/></joint></robot>";
}

RobotOptions Bare(const std::vector<fs::path>& packages = {}) {
  RobotOptions options;
  options.tool_frame.clear();
  options.wrist_camera_frame.clear();
  options.head_camera_frame.clear();
  options.finger_links.clear();
  options.package_paths = packages;
  return options;
}

class MeshErrors : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = wts_test::FreshTestFolder("wts_mesh_errors");
    fs::create_directories(dir_ / "pkgs" / "arm" / "meshes");
    WriteMesh(MakeBox(Vec3(0.1, 0.1, 0.1)), dir_ / "pkgs" / "arm" / "meshes" / "box.stl");
  }
  void TearDown() override { fs::remove_all(dir_); }
  // Loads TinyMeshUrdf(geometry) from <dir>/robot.urdf with <dir>/pkgs as the package directory.
  RobotModel Load(const std::string& geometry) {
    std::ofstream(dir_ / "robot.urdf") << TinyMeshUrdf(geometry);
    return RobotModel::FromUrdfFile(dir_ / "robot.urdf", Bare({dir_ / "pkgs"}));
  }
  // Expects Load(geometry) to throw one line naming the file, link 'b' and each of `parts`.
  void ExpectRefused(const std::string& geometry, std::initializer_list<std::string> parts) {
    SCOPED_TRACE(geometry);
    for (const std::string& part : parts)
      ExpectInputErrorNaming([&] { Load(geometry); }, (dir_ / "robot.urdf").string() + ": link 'b'", part);
  }
  void Write(const fs::path& file, const std::string& bytes) {
    std::ofstream(file, std::ios::binary) << bytes;
  }
  fs::path dir_;
  const ScopedPackagePath no_env_{""};
};

TEST_F(MeshErrors, AGoodMeshLoads) {
  const RobotModel model = Load("<mesh filename='package://arm/meshes/box.stl' scale='2 1 0.5'/>");
  const LinkShape& shape = model.links()[model.LinkIndex("b")].shapes.at(0);
  EXPECT_EQ(shape.type, ShapeType::Convex);
  EXPECT_TRUE(shape.size.isApprox(Vec3(0.2, 0.1, 0.05), 1e-12)) << shape.size.transpose();
}

// A COLLADA file as exporters write it: a mesh in millimetres (<unit meter="0.001">), Z_UP, under a node
// that moves it 10 mm along x. Vertices and triangles of `mesh` (given in millimetres).
std::string ColladaOf(const TriMesh& mesh) {
  std::ostringstream s;
  s << "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n"
    << "<COLLADA xmlns=\"http://www.collada.org/2005/11/COLLADASchema\" version=\"1.4.1\">\n"
    << "<asset><unit name=\"millimeter\" meter=\"0.001\"/><up_axis>Z_UP</up_axis></asset>\n"
    << "<library_geometries><geometry id=\"g\" name=\"g\"><mesh>\n"
    << "<source id=\"g-pos\"><float_array id=\"g-pos-array\" count=\"" << 3 * mesh.NumVertices() << "\">";
  for (int i = 0; i < mesh.NumVertices(); ++i)
    s << mesh.V(0, i) << " " << mesh.V(1, i) << " " << mesh.V(2, i) << " ";
  s << "</float_array><technique_common><accessor source=\"#g-pos-array\" count=\"" << mesh.NumVertices()
    << "\" stride=\"3\"><param name=\"X\" type=\"float\"/><param name=\"Y\" type=\"float\"/>"
    << "<param name=\"Z\" type=\"float\"/></accessor></technique_common></source>\n"
    << "<vertices id=\"g-vtx\"><input semantic=\"POSITION\" source=\"#g-pos\"/></vertices>\n"
    << "<triangles count=\"" << mesh.NumFaces()
    << "\"><input semantic=\"VERTEX\" source=\"#g-vtx\" offset=\"0\"/><p>";
  for (int f = 0; f < mesh.NumFaces(); ++f)
    s << mesh.F(0, f) << " " << mesh.F(1, f) << " " << mesh.F(2, f) << " ";
  s << "</p></triangles></mesh></geometry></library_geometries>\n"
    << "<library_visual_scenes><visual_scene id=\"s\" name=\"s\"><node id=\"n\" name=\"n\">"
    << "<matrix sid=\"transform\">1 0 0 10 0 1 0 0 0 0 1 0 0 0 0 1</matrix><instance_geometry url=\"#g\"/>"
    << "</node></visual_scene></library_visual_scenes>\n"
    << "<scene><instance_visual_scene url=\"#s\"/></scene>\n</COLLADA>\n";
  return s.str();
}

// COLLADA collision meshes (Assimp): the unit and the node transforms applied, the up axis not, as a ROS
// description's meshes mean them; then scaled and hulled as any other mesh.
TEST_F(MeshErrors, AColladaMeshLoadsInMetresAsWritten) {
  Write(dir_ / "pkgs" / "arm" / "meshes" / "box.dae", ColladaOf(MakeBox(Vec3(100, 200, 300))));
  const RobotModel model = Load("<mesh filename='package://arm/meshes/box.dae' scale='1 1 0.5'/>");
  const LinkShape& shape = model.links()[model.LinkIndex("b")].shapes.at(0);
  ASSERT_EQ(shape.type, ShapeType::Convex);
  EXPECT_TRUE(shape.size.isApprox(Vec3(0.1, 0.2, 0.15), 1e-6)) << shape.size.transpose();  // Assimp: floats
  const Eigen::AlignedBox3d bounds = shape.hull->hull.Bounds();
  EXPECT_NEAR(bounds.center().x(), 0.01, 1e-7) << "the node's 10 mm";
  const Eigen::Matrix3Xd V = ReadColladaVertices(dir_ / "pkgs" / "arm" / "meshes" / "box.dae");
  EXPECT_GE(V.cols(), 8);  // Assimp may repeat a vertex per triangle
  EXPECT_NEAR(V.row(2).maxCoeff(), 0.15, 1e-7) << "z stays z (Z_UP not turned to Y_UP)";
}

TEST_F(MeshErrors, MissingFile) {
  ExpectRefused("<mesh filename='package://arm/meshes/nope.stl'/>",
                {"collision mesh filename 'package://arm/meshes/nope.stl'", "nope.stl: file does not exist"});
  ExpectRefused("<mesh filename='meshes/nope.obj'/>", {"filename 'meshes/nope.obj'", "does not exist"});
}

TEST_F(MeshErrors, UnreadableOrEmptyMesh) {
  const fs::path meshes = dir_ / "pkgs" / "arm" / "meshes";
  Write(meshes / "junk.off", "OFF\n3 1 0\n0 0 zero\n");
  Write(meshes / "empty.stl", "");
  Write(meshes / "nofaces.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n");
  ExpectRefused("<mesh filename='package://arm/meshes/junk.off'/>",
                {"filename 'package://arm/meshes/junk.off'", "junk.off"});
  ExpectRefused("<mesh filename='package://arm/meshes/empty.stl'/>", {"filename", "empty.stl"});
  ExpectRefused("<mesh filename='package://arm/meshes/nofaces.obj'/>",
                {"filename", "nofaces.obj: cannot parse"});
}

TEST_F(MeshErrors, MeshWithoutAHull) {
  // A flat square: 4 coplanar points, and a single triangle: 3.
  Write(dir_ / "pkgs" / "arm" / "meshes" / "flat.off",
        "OFF\n4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n");
  Write(dir_ / "pkgs" / "arm" / "meshes" / "tri.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  ExpectRefused("<mesh filename='package://arm/meshes/flat.off'/>",
                {"filename 'package://arm/meshes/flat.off'", "no convex hull", "4 vertices"});
  ExpectRefused("<mesh filename='package://arm/meshes/tri.off'/>", {"no convex hull", "3 vertices"});
}

TEST_F(MeshErrors, BadScale) {
  for (const std::string scale : {"nan 1 1", "0 1 1", "-1 1 1", "1 1", "inf 1 1", "1e9 1 1", "a b c"}) {
    ExpectRefused("<mesh filename='package://arm/meshes/box.stl' scale='" + scale + "'/>",
                  {"collision mesh scale '" + scale + "'"});
  }
  // Finite and positive, but the scaled mesh is beyond 100 m (a 1 m cube, scaled as if it were in mm by
  // 1000).
  WriteMesh(MakeBox(Vec3(1, 1, 1)), dir_ / "pkgs" / "arm" / "meshes" / "cube.obj");
  ExpectRefused("<mesh filename='package://arm/meshes/cube.obj' scale='1000 1 1'/>",
                {"filename 'package://arm/meshes/cube.obj'", "beyond +-100 m"});
}

TEST_F(MeshErrors, UnknownPackageListsTheDirectoriesSearched) {
  ExpectRefused("<mesh filename='package://hand/meshes/box.stl'/>",
                {"filename 'package://hand/meshes/box.stl'", "package 'hand'", (dir_ / "pkgs").string()});
  {
    const ScopedPackagePath env("/nonexistent/ros");
    ExpectRefused("<mesh filename='package://hand/meshes/box.stl'/>",
                  {"/nonexistent/ros", (dir_ / "pkgs").string()});
  }
  std::ofstream(dir_ / "robot.urdf") << TinyMeshUrdf("<mesh filename='package://hand/meshes/box.stl'/>");
  ExpectInputErrorNaming([&] { RobotModel::FromUrdfFile(dir_ / "robot.urdf", Bare()); }, "link 'b'",
                         "no package directories");
  ExpectRefused("<mesh filename='package://arm'/>", {"expected package://PACKAGE/PATH"});
  ExpectRefused("<mesh filename='package:///meshes/box.stl'/>", {"expected package://PACKAGE/PATH"});
}

TEST_F(MeshErrors, UnsupportedFormatsAndSchemes) {
  Write(dir_ / "pkgs" / "arm" / "meshes" / "link.dae", "<COLLADA/>");
  Write(dir_ / "pkgs" / "arm" / "meshes" / "junk.dae", "not xml at all");
  Write(dir_ / "pkgs" / "arm" / "meshes" / "link.3ds", "3ds");
  ExpectRefused("<mesh filename='package://arm/meshes/link.dae'/>",
                {"filename 'package://arm/meshes/link.dae'", "link.dae: "});
  ExpectRefused("<mesh filename='package://arm/meshes/junk.dae'/>",
                {"filename 'package://arm/meshes/junk.dae'", "junk.dae: cannot read it as COLLADA"});
  ExpectRefused("<mesh filename='package://arm/meshes/none.dae'/>", {"none.dae: file does not exist"});
  ExpectRefused("<mesh filename='package://arm/meshes/link.3ds'/>",
                {"filename", "unknown mesh extension \".3ds\""});
  ExpectRefused("<mesh filename='http://example.org/box.stl'/>",
                {"filename", "unsupported scheme 'http://'"});
  ExpectRefused("<mesh filename=''/>", {"collision mesh has no filename"});
  ExpectRefused("<mesh/>", {"collision mesh has no filename"});
  ExpectRefused("<capsule radius='1' length='1'/>", {"<capsule> is not supported"});
}

// ---- filename resolution ---------------------------------------------------------------------------------
class MeshResolution : public MeshErrors {};

TEST_F(MeshResolution, PackageDirectoriesInOrder) {
  const fs::path pkgs = dir_ / "pkgs";
  const std::string uri = "package://arm/meshes/box.stl";
  // D/PKG, and D named PKG (with or without a trailing separator).
  EXPECT_EQ(ResolveMeshFilename(uri, {}, {pkgs}, "w"), pkgs / "arm" / "meshes/box.stl");
  EXPECT_EQ(ResolveMeshFilename(uri, {}, {pkgs / "arm"}, "w"), pkgs / "arm" / "meshes/box.stl");
  EXPECT_EQ(ResolveMeshFilename(uri, {}, {fs::path((pkgs / "arm").string() + "/")}, "w").lexically_normal(),
            pkgs / "arm" / "meshes/box.stl");
  // The first directory that has the package wins; directories without it are passed over.
  fs::create_directories(dir_ / "other" / "arm");
  EXPECT_EQ(ResolveMeshFilename(uri, {}, {dir_ / "none", dir_ / "other", pkgs}, "w"),
            dir_ / "other" / "arm" / "meshes/box.stl");
  // ROS_PACKAGE_PATH comes after the given directories.
  const ScopedPackagePath env("::" + (dir_ / "other").string() + ":" + pkgs.string());
  EXPECT_EQ(PackageSearchPath({dir_ / "x"}), (std::vector<fs::path>{dir_ / "x", dir_ / "other", pkgs}));
}

TEST_F(MeshResolution, RosPackagePathAloneFindsThePackage) {
  std::ofstream(dir_ / "robot.urdf") << TinyMeshUrdf("<mesh filename='package://arm/meshes/box.stl'/>");
  const ScopedPackagePath env("/nonexistent:" + (dir_ / "pkgs").string());
  const RobotModel model = RobotModel::FromUrdfFile(dir_ / "robot.urdf", Bare());
  EXPECT_EQ(model.links()[model.LinkIndex("b")].shapes.at(0).type, ShapeType::Convex);
}

TEST_F(MeshResolution, FileAndRelativePathsAgainstTheUrdfsFolder) {
  // Relative: against the URDF's folder, not the working directory.
  fs::create_directories(dir_ / "robot" / "urdf");
  WriteMesh(MakeBox(Vec3(0.1, 0.2, 0.3)), dir_ / "robot" / "part.ply");
  const fs::path urdf = dir_ / "robot" / "urdf" / "r.urdf";
  std::ofstream(urdf) << TinyMeshUrdf("<mesh filename='../part.ply'/>");
  EXPECT_TRUE(
      RobotModel::FromUrdfFile(urdf, Bare()).links()[1].shapes.at(0).size.isApprox(Vec3(0.1, 0.2, 0.3)));
  std::ofstream(urdf) << TinyMeshUrdf("<mesh filename='file://" + (dir_ / "robot" / "part.ply").string() +
                                      "'/>");
  EXPECT_NO_THROW(RobotModel::FromUrdfFile(urdf, Bare()));
  std::ofstream(urdf) << TinyMeshUrdf("<mesh filename='file://../part.ply'/>");
  EXPECT_NO_THROW(RobotModel::FromUrdfFile(urdf, Bare()));
  // FromUrdfString: against RobotOptions::base_dir.
  RobotOptions options = Bare();
  options.base_dir = dir_ / "robot";
  EXPECT_NO_THROW(
      RobotModel::FromUrdfString(TinyMeshUrdf("<mesh filename='part.ply'/>"), "text.urdf", options));
  ExpectInputErrorNaming(
      [&] { RobotModel::FromUrdfString(TinyMeshUrdf("<mesh filename='part.ply'/>"), "text.urdf", Bare()); },
      "text.urdf: link 'b'", "does not exist");
}

}  // namespace
}  // namespace wts
