#pragma once
// Differentiable clearance between the robot's links and cuboids, for the optimiser's constraints
// g_coll(FK_l(q), obs_j) >= margin (paper, eq. 1). Each link's collision primitives are covered by spheres
// (a sphere stays itself; cylinders and capsules become overlapping spheres along their axis; boxes a grid
// of spheres that contains them), and
//     g(l, j) = min over the spheres s of link l of ( SDF_j(c_s(q)) - r_s ),
// where SDF_j is the exact signed distance to cuboid j (negative inside). Its gradient is
//     dg/dq = grad SDF_j(c_s*)^T * J_p(c_s*)   for the minimising sphere s*,
// with J_p the (3, nq) point Jacobian of the sphere centre (geometry/kinematics.h). Checked against finite
// differences in tests.
#include <vector>

#include <Eigen/Core>

#include "geometry/kinematics.h"
#include "geometry/point_cloud.h"
#include "geometry/robot_model.h"

namespace wts {

struct LinkSphere {
  int link = -1;
  Vec3 centre_L = Vec3::Zero();
  double radius = 0.0;
};

struct SphereModel {
  std::vector<LinkSphere> spheres;     // grouped by link
  std::vector<int> links;              // links that have spheres, in order
  std::vector<int> first, count;       // per entry of `links`: range in `spheres`
};

// Covers every collision primitive so that the union of spheres contains it and overshoots it by at most
// max_overshoot (m) along the axis direction.
SphereModel ApproximateWithSpheres(const RobotModel& model, double max_overshoot = 0.01);

// Signed distance from p to the cuboid (negative inside) and its gradient d/dp.
double CuboidSignedDistance(const Cuboid& cuboid, const Vec3& p_W, Vec3* gradient_W = nullptr);

struct ClearanceResult {
  Eigen::VectorXd g;                   // (n_links * n_cuboids), entry l * n_cuboids + j
  Eigen::MatrixXd dg_dq;               // (n_links * n_cuboids, nq), filled if requested
  Eigen::VectorXi sphere;              // (n_links * n_cuboids) index of the minimising sphere
};

// After ForwardKinematics(model, data, q). Allocation-free when `result` already has the right sizes.
void ComputeClearance(const RobotModel& model, const RobotData& data, const SphereModel& spheres,
                      const std::vector<Cuboid>& cuboids, bool with_gradient, ClearanceResult* result,
                      Eigen::Matrix<double, 6, Eigen::Dynamic>* jacobian_scratch);

}  // namespace wts
