#pragma once
// The Generative baseline of the paper (Table 2): start configurations regressed by a conditional VAE
// (learning/cvae.h) conditioned on the segmented point cloud, instead of found by maximising a learned
// affordance.
//
// Per episode: the observation's target and obstacle + structure clouds, voxel down-sampled like a rollout
// dataset and moved into the robot base frame exactly as Ours does (methods/ours.h ModelClouds), encoded
// once into the condition c -> up to `samples` latents z ~ N(0, I) drawn from the method's own random stream
// (MethodInput::key) -> q = decoder(z, c), in draw order. The first q that is
//   1. within the joint limits (not clamped: a sample outside them counts as infeasible),
//   2. free in the perceived world under StartCollisionOptions (the planner's margin and the start self
//      margin, as Naive's viewing sampler checks its starts), and
//   3. viewing the target from the wrist camera past the perceived cuboids (EvaluateView with the
//      observation's cuboids as occluders, the rule of Ours' final check)
// is the start. None: StartChoice ok = false with reason "generative:no_feasible_sample"; no target points:
// "target_not_visible". Deterministic for a given MethodInput whatever the thread count.
#include <memory>
#include <string>

#include "learning/cvae.h"
#include "robot/robot_model.h"
#include "robot/robot_source.h"
#include "sim/episode.h"

namespace wts {

struct GenerativeOptions {
  int samples = 16;  // latent samples drawn per episode (N); the first feasible one is the start
  bool IsValid(std::string* why) const;
};

// What one selection did (StartChoice::detail_json is ToJson).
struct GenerativeDetail {
  StartChoice choice;
  int drawn = 0;          // samples decoded (the chosen one included)
  int chosen = -1;        // index of the chosen sample in draw order, -1 if none
  int out_of_limits = 0;  // of the rejected: outside the joint limits ...
  int in_collision = 0;   // ... in collision in the perceived world ...
  int not_in_view = 0;    // ... the wrist camera does not see the target
  double encode_ms = 0.0;
  // {"samples":16,"drawn":3,"chosen":2,"out_of_limits":1,"in_collision":1,"not_in_view":0,"encode_ms":1.2}
  std::string ToJson(int samples) const;
};

// One selection. Throws InputError for invalid options or a model whose dof differs from the robot's.
GenerativeDetail SelectGenerativeDetailed(const MethodInput& input, const learning::CvaeModel<float>& model,
                                          const GenerativeOptions& options);
// SelectGenerativeDetailed(...).choice with detail_json = its ToJson.
StartChoice SelectGenerative(const MethodInput& input, const learning::CvaeModel<float>& model,
                             const GenerativeOptions& options);
// A StartSelector for RunEpisode; the model is shared read-only by the episodes' threads (each selection has
// its own workspace). InputError for a null model or invalid options.
StartSelector GenerativeSelector(std::shared_ptr<const learning::CvaeModel<float>> model,
                                 const GenerativeOptions& options);

// The CVAE checkpoint a run uses (eval / demo --method generative) and the robot it runs on: LoadCvae, then
// the header's skill and robot (when recorded, as `wts train` writes them) must be `skill` and the robot's
// name, and the model's dof the robot's. InputError "--model PATH: ..." otherwise.
struct GenerativeModel {
  RobotModel robot;
  std::unique_ptr<learning::CvaeModel<float>> model;
};
GenerativeModel LoadGenerativeModel(const std::string& path, const std::string& skill,
                                    const RobotSource& robot);

}  // namespace wts
