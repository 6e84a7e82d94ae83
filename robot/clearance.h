#pragma once
// Differentiable clearance between the robot's links and cuboids, for the optimiser's constraints
// g_coll(FK_l(q), obs_j) >= margin (paper, eq. 1). Each link's collision shapes are covered by spheres
// (a sphere stays itself; cylinders and capsules become overlapping spheres along their axis; boxes a grid
// of spheres that contains them; convex hulls of mesh collisions a k-d subdivision), and
//     g(l, j) = min over the spheres s of link l of ( SDF_j(c_s(q)) - r_s ),
// where SDF_j is the exact signed distance to cuboid j (negative inside). Its gradient is
//     dg/dq = grad SDF_j(c_s*)^T * J_p(c_s*)   for the minimising sphere s*,
// with J_p the (3, nq) point Jacobian of the sphere centre (robot/kinematics.h). Checked against finite
// differences in tests.
#include <vector>

#include <Eigen/Core>

#include "perception/cuboid.h"
#include "robot/kinematics.h"
#include "robot/robot_model.h"

namespace wts {

struct LinkSphere {
  int link = -1;
  Vec3 centre_L = Vec3::Zero();
  double radius = 0.0;
};

struct SphereModel {
  std::vector<LinkSphere> spheres;  // grouped by link
  std::vector<int> links;           // links that have spheres, in order
  std::vector<int> first, count;    // per entry of `links`: range in `spheres`
};

// Covers every collision primitive of every MOVING link (RobotLink::moves; a fixed link's clearance does not
// depend on q) so that the union of its spheres contains the primitive:
//   sphere -> itself;
//   cylinder (r, L) -> k spheres at the centres of k equal sub-cylinders, radius sqrt(r^2 + (L/2k)^2);
//   capsule (r, L = segment length) -> k + 1 centres along the segment (ends included), same radius rule;
//   box -> a grid of sub-boxes, each in its circumscribed sphere;
//   convex hull -> pieces of the hull, each in one sphere: a piece (at first the whole hull) is covered by
//     the sphere about a centre c inside the hull (the mean of the piece's vertices, or its bounding box's
//     centre when that is better) through the piece's farthest vertex, radius R, once R - d(c) <=
//     max_overshoot, where d(c) is c's depth in the hull (distance to the nearest face plane); otherwise it
//     is cut exactly (clipped) across the middle of its bounding box's longest edge, and each half is
//     covered the same way. Each piece lies in its sphere, so the spheres contain the hull; the ball of
//     radius d(c) about c lies in the hull, so every point of a sphere is within R - d(c) <= max_overshoot of
//     the hull (a Euclidean bound; pieces deep inside get large spheres, pieces at the surface small ones).
// k (the grid) is the smallest with the spheres bulging out of the side surface (cylinders, capsules) or
// the faces (boxes) by at most max_overshoot (m); a cylinder's end spheres also reach past its flat ends
// (by up to ~r), which only makes the constraint conservative. Throws InputError for max_overshoot <= 0.
SphereModel ApproximateWithSpheres(const RobotModel& model, double max_overshoot = 0.01);
// The same cover for every link with collision shapes, fixed ones included (self-clearance: a moving link
// against the robot's own base and pedestal).
SphereModel ApproximateAllLinksWithSpheres(const RobotModel& model, double max_overshoot = 0.01);
// The cover of one primitive (centres in the link frame, X_LS applied), appended to *out.
void AppendShapeSpheres(const LinkShape& shape, int link, double max_overshoot, std::vector<LinkSphere>* out);

// Signed distance from p to the cuboid (negative inside) and its gradient d/dp.
double CuboidSignedDistance(const Cuboid& cuboid, const Vec3& p_W, Vec3* gradient_W = nullptr);

struct ClearanceResult {
  Eigen::VectorXd g;       // (n_links * n_cuboids), entry l * n_cuboids + j
  Eigen::MatrixXd dg_dq;   // (n_links * n_cuboids, nq), filled if requested
  Eigen::VectorXi sphere;  // (n_links * n_cuboids) index of the minimising sphere
};

// After ForwardKinematics(model, data, q). Allocation-free when `result` already has the right sizes.
void ComputeClearance(const RobotModel& model, const RobotData& data, const SphereModel& spheres,
                      const std::vector<Cuboid>& cuboids, bool with_gradient, ClearanceResult* result,
                      Eigen::Matrix<double, 6, Eigen::Dynamic>* jacobian_scratch);

}  // namespace wts
