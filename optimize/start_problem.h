#pragma once
// The start-configuration problem (paper, eq. 1 and Appendix B.3):
//     maximise_q  s(q)
//     subject to  lower + joint_margin <= q <= upper - joint_margin                      (bounds)
//                 g_coll(link l, cuboid j; q) >= clearance_margin    for every link l, obstacle cuboid j
//                 g_self(link a, link b; q) >= self_clearance_margin  for every self pair (a, b) the collider
//                                                                     checks, three or more joints apart
//                 angle(optical axis, direction camera -> target centroid) <= max_axis_angle
//                 min_distance <= |p_WC(q) - c_W| <= max_distance
// s is a StartObjective (the learned affordance through AffordanceObjective, or a toy in tests). Every
// constraint is written as c_i(q) >= 0 (the margin folded in), in metres for clearance and distance and,
// to first order, radians for the camera angle, so one feasibility tolerance fits all.
//
// Model / Data split: StartProblem is constant after construction and may be shared by threads;
// everything an evaluation writes lives in a StartProblemData, one per thread (and per solver).
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "perception/cuboid.h"
#include "robot/clearance.h"
#include "robot/kinematics.h"
#include "robot/robot_model.h"
#include "robot/viewing.h"

namespace wts {

// A differentiable score s(q) to MAXIMISE (e.g. the affordance logit).
class StartObjective {
 public:
  virtual ~StartObjective() = default;
  StartObjective(const StartObjective&) = delete;
  StartObjective& operator=(const StartObjective&) = delete;
  // Returns s(q) for q (nq); when grad != nullptr fills *grad (nq, resized if needed) with ds/dq. It may
  // return a non-finite value: solvers turn that into StartStatus::Error, never a silent NaN.
  virtual double Evaluate(const Eigen::VectorXd& q, Eigen::VectorXd* grad) const = 0;

 protected:
  StartObjective() = default;
};

// How the link-cuboid clearances become constraints (see docs/optimize.md for the measurements).
enum class ClearanceAggregation {
  PerPair,  // one constraint per (moving link, cuboid): g_lj - margin >= 0 (exact, ~n_links x more rows)
  PerCuboidSoftMin,  // one per cuboid over ALL link spheres s: softmin_s(d_sj) - margin >= 0 with
                     //  d_sj = SDF_j(c_s) - r_s and softmin = -tau log sum_s exp(-d_sj / tau) <= min_s d_sj:
                     //  conservative (by at most tau log n_spheres, ~tau log k for k near-equidistant
                     //  spheres) and smooth outside the cuboids, where a hard min switches spheres
};
const char* ToString(ClearanceAggregation aggregation);

struct StartProblemOptions {
  double joint_margin = 0.02;      // rad (m for prismatic) inside each joint limit
  double clearance_margin = 0.01;  // m, required clearance between every link sphere and every cuboid
  ClearanceAggregation aggregation = ClearanceAggregation::PerCuboidSoftMin;
  double softmin_temperature = 0.005;  // m, tau of PerCuboidSoftMin
  double sphere_overshoot = 0.01;      // m, ApproximateWithSpheres' max_overshoot for the link sphere cover
  // Self-clearance: one row per link pair that the self-collision check tests (not in
  // RobotModel::allowed_collisions) with three or more actuated joints between them (the arm against its
  // base, pedestal and head, which moves with j0; nearer pairs sit millimetres apart by design), over both
  // links' sphere covers (fixed links included): softmin over the sphere pairs of
  // |c_a - c_b| - r_a - r_b, minus the margin. Without it an optimum may fold the arm into the robot itself,
  // which the perceived-world check after the solve then rejects.
  bool self_clearance = true;
  double self_clearance_margin = 0.01;  // m
  // One self row for all pairs (the softmin over every pair's sphere pairs, the same tau) instead of one per
  // pair: conservative by at most tau log(pairs at the minimum), smooth, and one row for the solver.
  bool self_single_row = false;
  // The wrist camera must see the target as in the training rollouts (robot/viewing.h's sampler, which
  // generated the training configurations): defaults are ViewingOptions' defaults; WithViewing copies them.
  bool camera_constraints = true;
  double min_distance = ViewingOptions().min_distance;              // m, camera centre to target centroid
  double max_distance = ViewingOptions().max_distance;              // m
  double max_axis_angle_deg = ViewingOptions().max_axis_angle_deg;  // deg, optical axis vs centroid direction
  // A result is feasible when every c_i >= -feasibility_tolerance and q is within the margin-shrunk bounds.
  double feasibility_tolerance = 1e-4;  // m (rad for the camera angle)
  // Trust region: > 0 keeps every joint within start_radius (rad, m for prismatic) of the run's start, as
  // extra variable bounds (StartBounds); 0: none. The model was trained on the viewing sampler's
  // configurations only, and far from them its gradient leads where it was never taught (docs/optimize.md).
  double start_radius = 0.0;

  static StartProblemOptions WithViewing(const ViewingOptions& viewing);
  bool IsValid(std::string* why) const;
};

enum class ConstraintKind { Clearance, SelfClearance, CameraAngle, CameraMinDistance, CameraMaxDistance };
const char* ToString(ConstraintKind kind);
struct ConstraintInfo {
  ConstraintKind kind = ConstraintKind::Clearance;
  int link = -1;    // clearance PerPair: the link (index into RobotModel::links()); -1 otherwise
  int cuboid = -1;  // clearance: index into the problem's cuboids; -1 for camera rows
  int other = -1;   // self clearance: the pair's second link (`link` is the first; both -1 for the single
                    //  row over all pairs)
};

// A self-clearance pair: links a < b and their ranges in StartProblem::self_spheres().
struct SelfPair {
  int link_a = -1, link_b = -1;
  int entry_a = -1, entry_b = -1;  // indices into self_spheres().links
};

class StartProblem;

// Per-thread workspace of one StartProblem: every buffer an evaluation writes, sized once.
struct StartProblemData {
  explicit StartProblemData(const StartProblem& problem);

  RobotData robot;                                    // FK of the last q given to EvaluateConstraints
  ClearanceResult clearance;                          // (n_links * n_cuboids) link-cuboid clearances
  Eigen::Matrix<double, 6, Eigen::Dynamic> jacobian;  // (6, nq) point Jacobian scratch
  Eigen::VectorXd c;                                  // (m) constraint values, feasible when >= 0
  Eigen::MatrixXd dc_dq;                              // (m, nq) constraint Jacobian
  Eigen::VectorXd score_grad;                         // (nq) ds/dq
  Eigen::MatrixXd sphere_distance;                    // (n_spheres, n_cuboids) PerCuboidSoftMin: d_sj
  Eigen::Matrix3Xd sphere_gradient;                   // (3, n_spheres * n_cuboids) grad SDF_j at sphere s
  Eigen::MatrixXd sphere_weight;                      // (n_spheres, n_cuboids) softmin weights
  Eigen::Matrix3Xd self_centre;                       // (3, n_self_spheres) world centres
  Eigen::MatrixXd self_jacobian;                      // (3 n_self_spheres, nq) their linear Jacobians
  std::vector<char> self_jacobian_ready;              // (n_self_spheres) computed in this evaluation
  Eigen::VectorXd self_distance;                      // (max sphere pairs of a self pair) d_ij, then weights
  Eigen::VectorXd self_c;                             // (n_self_pairs) each pair's row
  Eigen::MatrixXd self_dc;                            // (n_self_pairs, nq) and its gradient
  Eigen::VectorXd self_weight;                        // (n_self_pairs) single-row softmin weights
  Eigen::VectorXd self_offset;                        // (n_self_pairs) <= 0: BeginRun's start-relative shift
  Eigen::VectorXd q;                                  // (nq) scratch for solver callbacks
};

class StartProblem {
 public:
  // cuboids: the known obstacles in the world frame (table first, then the segmented objects' cuboids, as in
  // Observation::cuboids; target cuboids, if any, are the caller's to leave out). target_centroid_W: the
  // target cloud's centroid. The model and objective must outlive the problem.
  // Throws InputError for invalid options, a non-finite centroid or cuboid, negative half extents, or joint
  // limits narrower than twice the margin (naming the joint).
  StartProblem(const RobotModel& model, const StartObjective& objective, std::vector<Cuboid> cuboids,
               const Vec3& target_centroid_W, const StartProblemOptions& options = {});

  const RobotModel& model() const { return *model_; }
  const StartObjective& objective() const { return *objective_; }
  const StartProblemOptions& options() const { return options_; }
  const std::vector<Cuboid>& cuboids() const { return cuboids_; }
  const SphereModel& spheres() const { return spheres_; }
  const SphereModel& self_spheres() const { return self_spheres_; }  // every link's cover (self rows)
  const std::vector<SelfPair>& self_pairs() const { return self_pairs_; }
  int max_self_sphere_pairs() const { return max_self_sphere_pairs_; }
  const Vec3& target_centroid() const { return target_W_; }
  int nq() const { return model_->nq(); }
  int num_constraints() const { return static_cast<int>(info_.size()); }
  const std::vector<ConstraintInfo>& constraint_info() const { return info_; }
  std::string ConstraintName(int i) const;  // e.g. "clearance right_l4 / cuboid 2", "camera angle"
  const Eigen::VectorXd& lower() const { return lower_; }  // (nq) joint limits + margin
  const Eigen::VectorXd& upper() const { return upper_; }  // (nq) joint limits - margin

  // s(q); with_gradient fills data->score_grad = ds/dq. Does not check q.
  double Score(const Eigen::VectorXd& q, bool with_gradient, StartProblemData* data) const;
  // FK at q, then data->c (m) and, with_jacobian, data->dc_dq (m, nq). Allocation-free after warm-up.
  void EvaluateConstraints(const Eigen::VectorXd& q, bool with_jacobian, StartProblemData* data) const;

  // max(0, -c_i) over the constraints (data->c must be current) and the bound excess of q.
  double MaxViolation(const Eigen::VectorXd& q, const StartProblemData& data, int* worst = nullptr) const;
  // q clamped into [lower(), upper()].
  Eigen::VectorXd Clamp(const Eigen::VectorXd& q) const;
  // The variable bounds of a run from q_start (clamped first): [lower(), upper()] intersected with
  // Clamp(q_start) +- options().start_radius when that is > 0. Always contains Clamp(q_start).
  void StartBounds(const Eigen::VectorXd& q_start, Eigen::VectorXd* lower, Eigen::VectorXd* upper) const;
  // A solver's first call for a run from q_start (clamped first): makes the self rows relative to the start.
  // A pair whose covers already overlap at the start (the covers are conservative: a fat cylinder's end
  // spheres bulge up to its radius past its flat faces) may not overlap more than there; every other pair
  // keeps its margin. Without BeginRun (a fresh data) the rows are absolute.
  void BeginRun(const Eigen::VectorXd& q_start, StartProblemData* data) const;
  // Throws InputError("start configuration: expected 7 joint values, got 6" / "... value 2 is nan").
  void CheckStart(const Eigen::VectorXd& q, const std::string& what = "start configuration") const;

 private:
  void AddCameraRows(const Eigen::VectorXd& q, bool with_jacobian, int row, StartProblemData* data) const;
  // The self-clearance pair values into data->self_c (and self_dc), then, with rows_out, the rows from
  // `row` on; returns the row after them.
  int AddSelfRows(bool with_jacobian, int row, StartProblemData* data, bool rows_out = true) const;

  const RobotModel* model_;
  const StartObjective* objective_;
  std::vector<Cuboid> cuboids_;
  Vec3 target_W_;
  StartProblemOptions options_;
  SphereModel spheres_;
  SphereModel self_spheres_;
  std::vector<SelfPair> self_pairs_;
  int max_self_sphere_pairs_ = 0;
  std::vector<ConstraintInfo> info_;
  Eigen::VectorXd lower_, upper_;
  double cos_max_ = 1.0, sin_max_ = 0.0;  // of max_axis_angle
};

}  // namespace wts
