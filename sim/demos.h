#pragma once
// Expert demonstrations for behaviour-cloned skills (paper, Appendix A): on the open table, a privileged
// expert runs the skill from a start near the target while the wrist camera records what a learned skill
// would see. One HDF5 file per run, written by `wts demos` and read by the policy trainer.
//
// The expert is the scripted skill of the task (sim/skill.h) given privileged information: instead of the
// wrist camera's noisy, partial, segmented view it sees `expert_points` points sampled uniformly on the TRUE
// target mesh at its true pose (its whole surface, never occluded, never out of range), so it picks its
// grasp or release pose from the object's real geometry. Its motion follows from where it starts, as the
// scripted skill's does. The executor runs it in the closed loop at the control rate with the collision
// monitor and the Bullet judge of every rollout (sim/execution.h); at every control step the demonstration
// records the wrist camera's segmented target points as the skill stream delivers them (depth noise and
// segmentation distortion of ExecutionOptions::noise), in the tool frame, voxel down-sampled and capped, with
// the tool pose and the arm configuration. Only judged successes are demonstrations: demonstration i tries
// scenes (a fresh open-table scene and start each) until the expert succeeds, at most max_attempts.
//
// Labels (what a policy learns, paper: a*_eef = T_t^-1 T_{t+1} and a*_grip): RelativeAction(demo, t) is
// X_WT[t]^-1 X_WT[t+1] for t < T - 1 and the identity at the last step, whose gripper label is 1 (the expert
// closed or opened the gripper there); every other step's is 0.
//
// File layout (inspect with `h5dump -A file.h5`):
//   /                   attributes: format ("wts-demos-1"), skill, robot, nq (int32), joint_names (nq
//                       strings), settings_json, num_demos (int32, written by Finish); strings fixed-length
//   /demos/<000042>     one group per demonstration index; attributes: scene_seed (uint64), env (int32),
//                       task, target_kind, attempts (int32: scenes tried), outcome ("success", or the last
//                       attempt's failure when none succeeded: the group then has T = 0 steps), checksum
//                       (uint64: header, index and content), complete (int8 = 1, written last)
//     q                 (T, nq) float64: arm configuration at each control step, rad
//     X_WT              (T, 4, 4) float64: tool pose at each step, row-major homogeneous
//     cloud_offsets     (T + 1) int64: step t's points are rows cloud_offsets[t] .. cloud_offsets[t+1] - 1 of
//     points_T          (P, 3) float32: the wrist camera's segmented target points, tool frame, m
//     gripper           (T) int8: 1 at the step of the gripper action (the last), else 0
// Crash safety, resume, sharding and errors are the rollout dataset's (sim/dataset.h): a run writes
// "<path>.partial", each group flushed with "complete" last; Open resumes a .partial with the same header
// (checking every complete group against its checksum, dropping incomplete ones); Finish requires 0..K-1 and
// renames atomically, never over an existing file. Every read is checked (shape, type, offsets monotone and
// within P, finite values) before use: a bad file is one InputError naming the file and the HDF5 path.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "robot/robot_model.h"
#include "sim/episode.h"

namespace wts {

inline constexpr const char* kDemoFormat = "wts-demos-1";

struct DemoOptions {
  EpisodeOptions episode = DefaultEpisodeOptions(1, Task::Grasp);  // env (1: the open table), task, the
                                                                   // skill stream's noise, sampler, skill
  int max_attempts = 10;       // scenes tried per demonstration until the expert succeeds
  int expert_points = 2000;    // points on the true target the expert sees
  double cloud_voxel = 0.005;  // recorded step clouds down-sampled to this (m, tool frame); 0 = as seen
  int max_points = 512;        // and then at most this many per step (evenly strided over the voxels' order):
                               // a container fills ~3000 voxels of 5 mm close up, 37 kB a step
  bool IsValid(std::string* why) const;
};
// DefaultEpisodeOptions(env, task) in a DemoOptions.
DemoOptions DefaultDemoOptions(int env, Task task);

struct DemoStep {
  Eigen::VectorXd q;                       // (nq) rad
  Isometry3 X_WT = Isometry3::Identity();  // tool pose
  std::vector<Eigen::Vector3f> points_T;   // wrist camera's segmented target points, tool frame
};

struct Demonstration {
  uint64_t scene_seed = 0;  // of the last attempt
  int env = 1;
  Task task = Task::Grasp;
  std::string target_kind;
  int attempts = 0;
  std::string outcome;          // "success", or why the last attempt failed (then steps is empty)
  std::vector<DemoStep> steps;  // the last is the step of the gripper action
  bool ok() const { return outcome == "success"; }
};

// a*_eef of step t (see above). Throws InputError for t outside the steps.
Isometry3 RelativeAction(const Demonstration& demo, int t);

// Demonstration `index` of a run: scenes DemoSceneSeed(seed, env, task, index, attempt) for attempt 0, 1,
// ..., a start from the viewing sampler on the true world (robot and held object free), the privileged
// expert run from it. Deterministic in (options, seed, index): independent of threads and of other indices.
Demonstration CollectDemonstration(const RobotModel& model, const DemoOptions& options, uint64_t seed,
                                   int index);
// A wrist view as a demonstration records it and a policy is given it: points_W in the tool frame of X_WT,
// one point (the mean) per occupied voxel of `voxel` m (0: all), then at most max_points of them, evenly
// strided over the voxels' key order. Deterministic in its inputs.
std::vector<Eigen::Vector3f> ToolFrameCloud(const std::vector<Eigen::Vector3f>& points_W,
                                            const Isometry3& X_WT, double voxel, int max_points);

// The cloud a policy is given at a step, the same rule for training and deployment: the step's own points
// (tool frame) when it has at least min_points, else the last such step's points carried into the current
// tool frame by the robot's own motion (the D435 sees nothing nearer than 17 cm, so the last centimetres of
// an approach are blind; the expert's estimate is frozen there too). Empty until a step has min_points.
class CloudMemory {
 public:
  explicit CloudMemory(int min_points = 15) : min_points_(min_points) {}
  void Reset() { last_W_.clear(), current_.clear(); }
  const std::vector<Eigen::Vector3f>& Update(const std::vector<Eigen::Vector3f>& points_T,
                                             const Isometry3& X_WT);

 private:
  int min_points_;
  std::vector<Eigen::Vector3f> last_W_, current_;
};

// Runs `skill` where demonstration `demo` began: its scene (demo.scene_seed), its first step's configuration,
// its wrist noise (noise_salt 0) or other noise for the same scene and start. How a learned skill does from
// a start the expert succeeded from. InputError for a demonstration without steps.
StageResult RunFromDemonstrationStart(const RobotModel& model, const DemoOptions& options,
                                      const Demonstration& demo, Skill& skill, uint64_t noise_salt = 0);

// Demonstration scenes are keyed apart from training (TrainSceneSeed) and evaluation (EvalSceneSeed) scenes.
uint64_t DemoSceneSeed(uint64_t seed, int env, Task task, int index, int attempt);

// The run's settings as canonical JSON (the file's settings_json).
std::string DemoSettingsJson(const DemoOptions& options, uint64_t seed, int count);

struct DemoHeader {
  std::string format = kDemoFormat;
  std::string skill;  // "grasp" | "place"
  std::string robot;  // e.g. "sawyer"
  int nq = 0;
  std::vector<std::string> joint_names;  // (nq)
  std::string settings_json = "{}";      // compared byte for byte on resume
  bool IsValid(std::string* why) const;
  bool operator==(const DemoHeader&) const = default;
};

// Checks a demonstration against nq: q of nq finite values, finite poses with orthonormal rotations,
// finite points, env 1..6, steps only when ok(). false with *why = "<hdf5 path>: <what>".
bool IsValidDemo(const Demonstration& demo, int nq, int index, std::string* why);
std::string DemoGroupPath(int index);  // "/demos/000042"

class DemoWriter {
 public:
  // Resumes "<path>.partial" (same header, else InputError naming the field) or starts one. Throws InputError
  // if `path` is finished and no .partial exists.
  static DemoWriter Open(const std::filesystem::path& path, const DemoHeader& header);
  DemoWriter(DemoWriter&&) noexcept;
  DemoWriter& operator=(DemoWriter&&) noexcept;
  ~DemoWriter();  // closes the .partial without finishing: the run stays resumable
  bool Has(int index) const;
  int NumDropped() const;  // incomplete groups deleted when resuming
  // Writes and flushes demonstration `index`; InputError if already written or invalid (IsValidDemo).
  void Write(int index, const Demonstration& demo);
  // Test hook: leaves the group as a crash in the middle of Write would (no "complete").
  void WriteIncompleteForTesting(int index, const Demonstration& demo);
  // Requires 0..K-1 complete, writes num_demos, renames the .partial to the final path.
  void Finish();

 private:
  struct Impl;
  explicit DemoWriter(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

class DemoReader {
 public:
  explicit DemoReader(const std::filesystem::path& file);  // a finished file; InputError otherwise
  DemoReader(DemoReader&&) noexcept;
  DemoReader& operator=(DemoReader&&) noexcept;
  ~DemoReader();
  const DemoHeader& header() const;
  int NumDemos() const;
  Demonstration Read(int index) const;  // validated and checked against its checksum

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Canonical fingerprint of a header and demonstrations in index order (independent of the HDF5 layout, the
// write order and the thread count), and of a finished file's content.
uint64_t DemoFingerprint(const DemoHeader& header, const std::vector<Demonstration>& demos);
uint64_t DemoFileFingerprint(const std::filesystem::path& file);

}  // namespace wts
