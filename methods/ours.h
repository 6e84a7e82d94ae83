#pragma once
// The paper's method ("ours", Section 4 and Appendix B.3): choose the start configuration by maximising the
// learned affordance logit s(q) subject to joint limits, clearance to the perceived cuboids and the wrist
// camera viewing the target (optimize/start_problem.h), from N viewing configurations (the sampler of
// robot/viewing.h, as Naive draws them: in distribution for the model) as starts.
//
// Per episode: observe (RunEpisode) -> the observation's target and obstacle + structure clouds, voxel
// down-sampled like a rollout dataset (CollectOptions::dataset_voxel) and moved into the robot BASE frame
// (p_B = X_WB^-1 p_W, learning/model.h), encoded once -> N viewing configurations, free in the perceived
// world, from the method's own random stream (MethodInput::key) -> StartOptimizer (Ipopt or Ceres) ->
// the feasible results, best logit first, are checked against what the optimiser does not model (the
// OcTree of the perceived world and self-collision with the planner's margin, occlusion of the target by
// the perceived cuboids and the in-image fraction, EvaluateView): the first that passes is the start.
//
// Failures are values (StartChoice ok = false): "target_not_visible", "no_start_found" (the sampler found
// no viewing configuration to start from), "optimizer:<status>" (no start converged to a feasible point;
// status = ToString(StartStatus), e.g. "optimizer:infeasible"), "optimizer:perceived_collision" /
// "optimizer:target_not_in_view" (feasible optima, none passing the check above).
// Deterministic for a given MethodInput (the optimiser's time limits aside, see optimize/multi_start.h),
// whatever the thread count.
#include <limits>
#include <memory>
#include <string>

#include "learning/model.h"
#include "optimize/multi_start.h"
#include "sim/episode.h"

namespace wts {

// p_B = X_WB^-1 p_W as (N, 3) floats: the clouds as the affordance model sees them (in the robot base frame,
// learning/model.h); the training data's conversion too (methods/learning_data.h WorldToBase). Throws
// InputError naming a non-finite point.
learning::MatrixX3<float> ToBaseFrame(const std::vector<Eigen::Vector3f>& p_W, const Isometry3& X_WB);

// What a learned method sees of an episode's observation, as the training data has it (CollectScene): the
// cloud voxel down-sampled (CollectOptions::dataset_voxel), the target and the obstacle + structure points
// in the robot base frame. Used by Ours and the Generative baseline.
learning::SceneClouds<float> ModelClouds(const MethodInput& in);

// The optimiser's defaults for the learned logit: StartOptimizerOptions' defaults plus Ipopt's stall stop
// (5 feasible iterations gaining < 1e-3 logit end a start; see optimize/ipopt_solver.h, docs/optimize.md).
StartOptimizerOptions OursOptimizerDefaults();

struct OursOptions {
  StartOptimizerOptions optimizer = OursOptimizerDefaults();  // solver (Ipopt, the paper's, or Ceres), its
                                                              //  limits; max_starts is set to `starts`
  int starts = 3;       // viewing configurations optimised from (paper: 3) ...
  int candidates = 16;  // ... the best-scoring of this many drawn (= starts: the paper's, no ranking)
  bool fallback_to_start = true;  // no optimised start usable: take the best-scoring drawn start itself
                                  // (free in the perceived world and viewing the target by construction)
  double start_radius = 0.2;      // rad, > 0: each joint stays within this of its start (StartProblemOptions;
                                  // 0: none, the paper's; docs/measurements.md "Ours vs Naive" for why 0.2)
  bool optimize = true;           // false: the best-scoring drawn start itself, no optimisation (the
                                  // ranking-only ablation; `wts eval --solver none`)
  bool IsValid(std::string* why) const;
};

// Everything one selection did, for result rows (SelectOurs puts ToJson into StartChoice::detail_json, which
// the episode JSON carries as "method_detail").
struct OursDetail {
  StartChoice choice;
  int candidates_drawn = 0;             // viewing configurations the sampler returned (<= options.candidates)
  int starts_drawn = 0;                 // of them optimised from: the best-scoring (<= options.starts)
  std::vector<Eigen::VectorXd> starts;  // those starts, in run order (summary.runs[i] began at starts[i])
  std::vector<double> start_logits;     // their logits
  bool optimized = true;          // false: options.optimize was off (ranking only; solver "none" in JSON)
  bool fallback = false;          // the choice is starts[0] itself (no optimised start was usable) ...
  std::string fallback_reason;    // ... because of this ("optimizer:infeasible", ...)
  StartOptimizerSummary summary;  // per-start runs, status, reason
  int chosen_run = -1;            // index into summary.runs of the chosen start, -1 if none
  // Where on the chosen run's segment from its start (0) to its optimum (1) the choice lies: 1 = the optimum
  // itself; < 1 = no optimum passed the perceived-world and view check, and the run was walked back toward
  // its start (which passes by construction) until a point passed; NaN = no run chosen.
  double return_fraction = std::numeric_limits<double>::quiet_NaN();
  std::string returned_reason;  // with return_fraction < 1: why the optima were unusable
                                //  ("optimizer:perceived_collision", ...) ...
  double returned_logit = std::numeric_limits<double>::quiet_NaN();  // ... and the logit at the choice
  double encode_ms = 0.0;                                            // clouds -> SceneEncoding
  double start_logit = 0.0;  // the logit at the chosen run's start configuration (NaN if none)
  // One JSON object, one line, for the episode row:
  // {"solver":"ipopt","status":"converged","reason":"...","starts":3,"feasible_runs":3,"chosen_run":0,
  //  "logit":0.29,"start_logit":0.07,"max_violation":0,"worst_constraint":"","iterations":40,
  //  "iterations_total":120,"solve_ms":218.6,"encode_ms":3.1,"candidates":16,"fallback":false}; logit,
  //  start_logit, max_violation and
  // iterations are the chosen run's (the least-violating run's without one; null when there is no run).
  std::string ToJson(StartSolverType solver) const;
};

// One selection, with its detail. Throws InputError when the model's dof or key point count differs from
// the robot's, or for invalid options.
OursDetail SelectOursDetailed(const MethodInput& input, const learning::AffordanceModel<float>& model,
                              const OursOptions& options);

// A StartSelector for RunEpisode: SelectOursDetailed(...).choice with detail_json = its ToJson. The model is
// shared read-only by the episodes' threads (each selection has its own Workspace). Throws InputError for a
// null model, invalid options or a model whose dof / key point count differs from the shipped robot it is
// used with (at selection).
StartSelector SelectOurs(std::shared_ptr<const learning::AffordanceModel<float>> model,
                         const OursOptions& options);

}  // namespace wts
