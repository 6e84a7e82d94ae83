// Expert demonstrations and their HDF5 file (see demos.h).
#include "sim/demos.h"

#include <hdf5.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numeric>
#include <optional>
#include <set>
#include <utility>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/file_io.h"
#include "core/json_writer.h"
#include "core/rng.h"
#include "geometry/mesh.h"
#include "robot/kinematics.h"
#include "robot/viewing.h"
#include "sim/content_hash.h"
#include "sim/hdf5_io.h"

namespace wts {
namespace fs = std::filesystem;
using namespace hdf5;

namespace {

constexpr uint64_t kPurposeDemoScene = 0xDE30u, kPurposeDemoTarget = 0xDE31u, kPurposeDemoStarts = 0xDE32u,
                   kPurposeDemoSkill = 0xDE33u;
constexpr JsonNumberFormat kFixed4{true, 4};

uint64_t DemoSkillKey(uint64_t scene_seed, uint64_t salt) {
  return salt == 0 ? StreamKey({scene_seed, kPurposeDemoSkill})
                   : StreamKey({scene_seed, kPurposeDemoSkill, salt});
}

// Points down-sampled to one (their mean) per occupied voxel of `voxel` m, in the order of the voxels' keys
// (voxel <= 0 keeps them), then at most max_points of them, evenly strided: a deterministic function of the
// points.
std::vector<Eigen::Vector3f> Cap(std::vector<Eigen::Vector3f> in, int max_points) {
  if (static_cast<int>(in.size()) <= max_points) return in;
  std::vector<Eigen::Vector3f> out(static_cast<size_t>(max_points));
  for (int i = 0; i < max_points; ++i)
    out[static_cast<size_t>(i)] = in[static_cast<size_t>(i) * in.size() / static_cast<size_t>(max_points)];
  return out;
}
std::vector<Eigen::Vector3f> Downsample(const std::vector<Eigen::Vector3f>& in, double voxel,
                                        int max_points) {
  if (voxel <= 0 || in.empty()) return Cap(in, max_points);
  std::vector<std::pair<std::array<long, 3>, int>> keyed(in.size());
  for (size_t i = 0; i < in.size(); ++i) {
    std::array<long, 3> k;
    for (int c = 0; c < 3; ++c) k[c] = static_cast<long>(std::floor(in[i][c] / voxel));
    keyed[i] = {k, static_cast<int>(i)};
  }
  std::sort(keyed.begin(), keyed.end());
  std::vector<Eigen::Vector3f> out;
  for (size_t a = 0; a < keyed.size();) {
    size_t b = a;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (; b < keyed.size() && keyed[b].first == keyed[a].first; ++b)
      sum += in[keyed[b].second].cast<double>();
    out.push_back((sum / static_cast<double>(b - a)).cast<float>());
    a = b;
  }
  return Cap(std::move(out), max_points);
}

// The expert: the task's scripted skill seeing the true target's surface points; records what the wrist
// camera delivered at each step (in the tool frame) before the expert acts on it.
class RecordingExpert final : public Skill {
 public:
  RecordingExpert(Skill& expert, const std::vector<Eigen::Vector3f>& true_W, double voxel, int max_points,
                  std::vector<DemoStep>* steps)
      : expert_(expert), true_W_(true_W), voxel_(voxel), max_points_(max_points), steps_(steps) {}
  std::string Name() const override { return expert_.Name(); }
  void Reset() override {
    expert_.Reset();
    steps_->clear();
  }
  SkillAction Act(const SkillObservation& obs) override {
    DemoStep step;
    step.X_WT = obs.X_WT;
    step.points_T = ToolFrameCloud(*obs.target_points_W, obs.X_WT, voxel_, max_points_);
    steps_->push_back(std::move(step));
    SkillObservation privileged = obs;
    privileged.target_points_W = &true_W_;
    return expert_.Act(privileged);
  }

 private:
  Skill& expert_;
  const std::vector<Eigen::Vector3f>& true_W_;
  double voxel_;
  int max_points_;
  std::vector<DemoStep>* steps_;
};

// ---- hashing --------------------------------------------------------------------------------------------

uint64_t HeaderHash(const DemoHeader& header) {
  ContentHasher h(0xDE30000000000001ull);
  h.Add(header.format);
  h.Add(header.skill);
  h.Add(header.robot);
  h.Add(static_cast<uint64_t>(header.nq));
  h.Add(static_cast<uint64_t>(header.joint_names.size()));
  for (const auto& name : header.joint_names) h.Add(name);
  h.Add(header.settings_json);
  return h.value();
}

uint64_t DemoHash(const Demonstration& d) {
  ContentHasher h(0xDE30000000000002ull);
  h.Add(d.scene_seed);
  h.Add(static_cast<uint64_t>(d.env));
  h.Add(static_cast<uint64_t>(d.task));
  h.Add(d.target_kind);
  h.Add(static_cast<uint64_t>(d.attempts));
  h.Add(d.outcome);
  h.Add(static_cast<uint64_t>(d.steps.size()));
  for (const DemoStep& s : d.steps) {
    h.Add(static_cast<uint64_t>(s.q.size()));
    for (Eigen::Index i = 0; i < s.q.size(); ++i) h.Add(s.q[i]);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 4; ++j) h.Add(s.X_WT.matrix()(i, j));
    h.Add(static_cast<uint64_t>(s.points_T.size()));
    for (const auto& p : s.points_T)
      for (int i = 0; i < 3; ++i) h.Add(p[i]);
  }
  return h.value();
}

uint64_t Checksum(const DemoHeader& header, int index, const Demonstration& demo) {
  ContentHasher h(HeaderHash(header));
  h.Add(static_cast<uint64_t>(static_cast<int64_t>(index)));
  h.Add(DemoHash(demo));
  return h.value();
}

// ---- header ---------------------------------------------------------------------------------------------
void WriteHeader(hid_t file, const Site& root, const DemoHeader& h) {
  WriteStringAttribute(file, root, "format", h.format);
  WriteStringAttribute(file, root, "skill", h.skill);
  WriteStringAttribute(file, root, "robot", h.robot);
  WriteScalarAttribute<int32_t>(file, root, "nq", H5T_NATIVE_INT32, H5T_STD_I32LE, h.nq);
  WriteStringsAttribute(file, root, "joint_names", h.joint_names);
  WriteStringAttribute(file, root, "settings_json", h.settings_json);
}

DemoHeader ReadHeader(hid_t file, const Site& root) {
  DemoHeader h;
  h.format = ReadStringAttribute(file, root, "format");
  if (h.format != kDemoFormat)
    root.At("@format").Fail("format '" + Excerpt(h.format) + "', expected '" + kDemoFormat + "'");
  h.skill = ReadStringAttribute(file, root, "skill");
  h.robot = ReadStringAttribute(file, root, "robot");
  h.nq = ReadScalarAttribute<int32_t>(file, root, "nq", H5T_NATIVE_INT32);
  if (h.nq <= 0 || h.nq > 64) root.At("@nq").Fail("nq " + std::to_string(h.nq) + " not in 1..64");
  h.joint_names = ReadStringsAttribute(file, root, "joint_names", static_cast<hsize_t>(h.nq));
  h.settings_json = ReadStringAttribute(file, root, "settings_json");
  std::string why;
  if (!h.IsValid(&why)) root.Fail(why);
  return h;
}

std::string HeaderDifference(const DemoHeader& a, const DemoHeader& b) {
  if (a.format != b.format) return "format";
  if (a.skill != b.skill) return "skill";
  if (a.robot != b.robot) return "robot";
  if (a.nq != b.nq) return "nq";
  if (a.joint_names != b.joint_names) return "joint_names";
  if (a.settings_json != b.settings_json) return "settings_json";
  return "";
}

// ---- one group --------------------------------------------------------------------------------------------
void WriteGroup(hid_t demos, const Site& site, const DemoHeader& header, int index, const Demonstration& d,
                hid_t file, bool mark_complete) {
  const std::string name = site.path.substr(site.path.rfind('/') + 1);
  if (Exists(demos, name.c_str()))
    site.Check(H5Ldelete(demos, name.c_str(), H5P_DEFAULT), "cannot delete the incomplete group");
  Handle group = site.Own(H5Gcreate2(demos, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose,
                          "cannot create group");
  const hid_t g = group.get();
  WriteScalarAttribute<uint64_t>(g, site, "scene_seed", H5T_NATIVE_UINT64, H5T_STD_U64LE, d.scene_seed);
  WriteScalarAttribute<int32_t>(g, site, "env", H5T_NATIVE_INT32, H5T_STD_I32LE, d.env);
  WriteStringAttribute(g, site, "task", ToString(d.task));
  WriteStringAttribute(g, site, "target_kind", d.target_kind);
  WriteScalarAttribute<int32_t>(g, site, "attempts", H5T_NATIVE_INT32, H5T_STD_I32LE, d.attempts);
  WriteStringAttribute(g, site, "outcome", d.outcome);
  WriteScalarAttribute<uint64_t>(g, site, "checksum", H5T_NATIVE_UINT64, H5T_STD_U64LE,
                                 Checksum(header, index, d));
  const hsize_t T = d.steps.size(), nq = static_cast<hsize_t>(header.nq);
  std::vector<double> q, X;
  std::vector<int64_t> offsets{0};
  std::vector<float> points;
  std::vector<int8_t> gripper;
  for (hsize_t t = 0; t < T; ++t) {
    const DemoStep& s = d.steps[t];
    q.insert(q.end(), s.q.data(), s.q.data() + s.q.size());
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) X.push_back(s.X_WT.matrix()(i, j));
    for (const auto& p : s.points_T) points.insert(points.end(), {p.x(), p.y(), p.z()});
    offsets.push_back(static_cast<int64_t>(points.size() / 3));
    gripper.push_back(t + 1 == T ? 1 : 0);
  }
  WriteDataset(g, site.At("q"), H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, {T, nq}, q.data());
  WriteDataset(g, site.At("X_WT"), H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, {T, 4, 4}, X.data());
  WriteDataset(g, site.At("cloud_offsets"), H5T_NATIVE_INT64, H5T_STD_I64LE, {T + 1}, offsets.data());
  WriteDataset(g, site.At("points_T"), H5T_NATIVE_FLOAT, H5T_IEEE_F32LE, {points.size() / 3, 3},
               points.data());
  WriteDataset(g, site.At("gripper"), H5T_NATIVE_INT8, H5T_STD_I8LE, {T}, gripper.data());
  site.Check(H5Fflush(file, H5F_SCOPE_GLOBAL), "cannot flush");
  if (mark_complete) WriteScalarAttribute<int8_t>(g, site, "complete", H5T_NATIVE_INT8, H5T_STD_I8LE, 1);
}

Demonstration ReadGroup(hid_t demos, const fs::path& file, int index, int nq, uint64_t* checksum) {
  const Site site{file, DemoGroupPath(index), false};
  const std::string name = site.path.substr(site.path.rfind('/') + 1);
  if (!Exists(demos, name.c_str())) site.Fail("missing group");
  Handle group = site.Own(H5Gopen2(demos, name.c_str(), H5P_DEFAULT), H5Gclose, "cannot open group");
  const hid_t g = group.get();
  if (!HasAttribute(g, "complete")) site.Fail("incomplete demonstration (no 'complete' attribute)");
  Demonstration d;
  d.scene_seed = ReadScalarAttribute<uint64_t>(g, site, "scene_seed", H5T_NATIVE_UINT64);
  d.env = ReadScalarAttribute<int32_t>(g, site, "env", H5T_NATIVE_INT32);
  const std::string task = ReadStringAttribute(g, site, "task");
  if (!IsSkillName(task)) site.At("@task").Fail("task '" + Excerpt(task) + "': expected grasp or place");
  d.task = ParseTask(task);
  d.target_kind = ReadStringAttribute(g, site, "target_kind");
  d.attempts = ReadScalarAttribute<int32_t>(g, site, "attempts", H5T_NATIVE_INT32);
  d.outcome = ReadStringAttribute(g, site, "outcome");
  *checksum = ReadScalarAttribute<uint64_t>(g, site, "checksum", H5T_NATIVE_UINT64);
  hsize_t T = 0, rows = 0;
  const auto q = ReadRows<double>(g, site, "q", H5T_NATIVE_DOUBLE, {static_cast<hsize_t>(nq)},
                                  "(T, " + std::to_string(nq) + ")", &T);
  const std::string t_text = std::to_string(T);
  const auto X =
      ReadRows<double>(g, site, "X_WT", H5T_NATIVE_DOUBLE, {4, 4}, "(" + t_text + ", 4, 4)", &rows);
  if (rows != T) site.At("X_WT").Fail(std::to_string(rows) + " rows for " + t_text + " rows of q");
  const auto offsets =
      ReadRows<int64_t>(g, site, "cloud_offsets", H5T_NATIVE_INT64, {}, "(" + t_text + " + 1)", &rows);
  if (rows != T + 1)
    site.At("cloud_offsets").Fail(std::to_string(rows) + " rows, expected T + 1 = " + std::to_string(T + 1));
  hsize_t P = 0;
  const auto points = ReadRows<float>(g, site, "points_T", H5T_NATIVE_FLOAT, {3}, "(P, 3)", &P);
  const auto gripper = ReadRows<int8_t>(g, site, "gripper", H5T_NATIVE_INT8, {}, "(" + t_text + ")", &rows);
  if (rows != T) site.At("gripper").Fail(std::to_string(rows) + " rows for " + t_text + " rows of q");
  if (offsets[0] != 0 || offsets[T] != static_cast<int64_t>(P))
    site.At("cloud_offsets").Fail("must start at 0 and end at P = " + std::to_string(P));
  d.steps.resize(T);
  for (hsize_t t = 0; t < T; ++t) {
    if (offsets[t + 1] < offsets[t])
      site.At("cloud_offsets").Fail("row " + std::to_string(t + 1) + ": decreasing");
    if (gripper[t] != (t + 1 == T ? 1 : 0))
      site.At("gripper").Fail("row " + std::to_string(t) + ": the gripper label is 1 at the last step only");
    DemoStep& s = d.steps[t];
    s.q = Eigen::Map<const Eigen::VectorXd>(q.data() + t * nq, nq);
    Eigen::Matrix4d M;
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) M(i, j) = X[16 * t + 4 * i + j];
    if (!M.allFinite() || (M.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 1e-9)
      site.At("X_WT").Fail("row " + std::to_string(t) + ": not a finite homogeneous transform");
    s.X_WT.matrix() = M;
    for (int64_t k = offsets[t]; k < offsets[t + 1]; ++k)
      s.points_T.emplace_back(points[3 * k], points[3 * k + 1], points[3 * k + 2]);
  }
  std::string why;
  if (!IsValidDemo(d, nq, index, &why)) site.FileFail(why);
  return d;
}

}  // namespace

// ---- collection -------------------------------------------------------------------------------------------

bool DemoOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!episode.IsValid(why)) return false;
  if (max_attempts < 1) return fail("max_attempts " + std::to_string(max_attempts) + " must be >= 1");
  if (expert_points < 10) return fail("expert_points " + std::to_string(expert_points) + " must be >= 10");
  if (!(cloud_voxel >= 0 && cloud_voxel < 1)) return fail("cloud_voxel must be in [0, 1) m");
  if (max_points < 1) return fail("max_points " + std::to_string(max_points) + " must be >= 1");
  return true;
}

DemoOptions DefaultDemoOptions(int env, Task task) {
  DemoOptions o;
  o.episode = DefaultEpisodeOptions(env, task);
  return o;
}

uint64_t DemoSceneSeed(uint64_t seed, int env, Task task, int index, int attempt) {
  // Bit 62 set, bit 63 clear: apart from EvalSceneSeed (bit 63) and, up to a hash collision, TrainSceneSeed.
  const uint64_t h =
      StreamKey({seed, kPurposeDemoScene, static_cast<uint64_t>(env), static_cast<uint64_t>(task),
                 static_cast<uint64_t>(index), static_cast<uint64_t>(attempt)});
  return (h & ~(1ull << 63)) | (1ull << 62);
}

std::vector<Eigen::Vector3f> ToolFrameCloud(const std::vector<Eigen::Vector3f>& points_W,
                                            const Isometry3& X_WT, double voxel, int max_points) {
  const Isometry3 X_TW = X_WT.inverse();
  std::vector<Eigen::Vector3f> seen;
  seen.reserve(points_W.size());
  for (const auto& p : points_W) seen.push_back((X_TW * p.cast<double>()).cast<float>());
  return Downsample(seen, voxel, max_points);
}

const std::vector<Eigen::Vector3f>& CloudMemory::Update(const std::vector<Eigen::Vector3f>& points_T,
                                                        const Isometry3& X_WT) {
  if (static_cast<int>(points_T.size()) >= min_points_) {
    current_ = points_T;
    last_W_.resize(points_T.size());
    for (size_t i = 0; i < points_T.size(); ++i)
      last_W_[i] = (X_WT * points_T[i].cast<double>()).cast<float>();
    return current_;
  }
  const Isometry3 X_TW = X_WT.inverse();
  current_.resize(last_W_.size());
  for (size_t i = 0; i < last_W_.size(); ++i) current_[i] = (X_TW * last_W_[i].cast<double>()).cast<float>();
  return current_;
}

Isometry3 RelativeAction(const Demonstration& demo, int t) {
  const int T = static_cast<int>(demo.steps.size());
  if (t < 0 || t >= T)
    throw InputError("demonstration step " + std::to_string(t) + " not in 0.." + std::to_string(T - 1));
  if (t + 1 == T) return Isometry3::Identity();
  return demo.steps[t].X_WT.inverse() * demo.steps[t + 1].X_WT;
}

Demonstration CollectDemonstration(const RobotModel& model, const DemoOptions& options, uint64_t seed,
                                   int index) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("demonstration options: " + why);
  if (index < 0) throw InputError("demonstration index " + std::to_string(index) + " is negative");
  const EpisodeOptions& eo = options.episode;
  const Task task = eo.env.task;
  const HeldObject held = DefaultHeld();
  const RobotModel task_model = TaskModel(model, task, held);
  const std::unique_ptr<Skill> expert = MakeScriptedSkill(model, eo, held);
  Demonstration demo;
  demo.env = eo.env.type;
  demo.task = task;
  for (int attempt = 0; attempt < options.max_attempts; ++attempt) {
    demo.attempts = attempt + 1;
    demo.scene_seed = DemoSceneSeed(seed, eo.env.type, task, index, attempt);
    demo.steps.clear();
    const Scene scene = GenerateScene(eo.env, demo.scene_seed);
    const TrueWorld world(scene);
    const SceneObject& target = scene.objects[world.target_index()];
    demo.target_kind = ToString(target.model.kind);
    // The privileged view: the true target's whole surface at its true pose.
    Rng surface({demo.scene_seed, kPurposeDemoTarget});
    const SurfaceSampler sampler(target.model.mesh);
    std::vector<Eigen::Vector3f> true_W(options.expert_points);
    for (auto& p : true_W) {
      int face = 0;
      p = (target.X_WO * sampler.Sample(surface, &face)).cast<float>();
    }
    // A start near the target: the viewing sampler on the true world, the held object free too.
    RobotCollider collider(task_model, world.collision());
    Executor executor(task_model, world, task, task == Task::Place ? &held : nullptr, eo.execution);
    Rng starts_rng({demo.scene_seed, kPurposeDemoStarts});
    const auto candidates =
        SampleViewingConfigurations(task_model, collider, true_W, 4, starts_rng, eo.viewing);
    const Eigen::VectorXd* start = nullptr;
    for (const auto& q : candidates)
      if (executor.Free(q, false)) {
        start = &q;
        break;
      }
    if (!start) {
      demo.outcome = "no_start_found";
      continue;
    }
    std::vector<DemoStep> steps;
    RecordingExpert recorder(*expert, true_W, options.cloud_voxel, options.max_points, &steps);
    std::vector<Eigen::VectorXd> trajectory;
    const StageResult run =
        executor.RunSkill(recorder, *start, DemoSkillKey(demo.scene_seed, 0), &trajectory);
    if (!run.ok) {
      demo.outcome = run.reason;
      continue;
    }
    for (size_t t = 0; t < steps.size(); ++t) steps[t].q = trajectory[t];
    demo.steps = std::move(steps);
    demo.outcome = "success";
    return demo;
  }
  return demo;
}

StageResult RunFromDemonstrationStart(const RobotModel& model, const DemoOptions& options,
                                      const Demonstration& demo, Skill& skill, uint64_t noise_salt) {
  if (demo.steps.empty())
    throw InputError("demonstration without steps (" + demo.outcome + "): no start to run from");
  const EpisodeOptions& eo = options.episode;
  const HeldObject held = DefaultHeld();
  const RobotModel task_model = TaskModel(model, demo.task, held);
  EnvSpec env = eo.env;
  env.type = demo.env;
  env.task = demo.task;
  const Scene scene = GenerateScene(env, demo.scene_seed);
  const TrueWorld world(scene);
  Executor executor(task_model, world, demo.task, demo.task == Task::Place ? &held : nullptr, eo.execution);
  return executor.RunSkill(skill, demo.steps.front().q, DemoSkillKey(demo.scene_seed, noise_salt));
}

std::string DemoSettingsJson(const DemoOptions& o, uint64_t seed, int count) {
  const EpisodeOptions& e = o.episode;
  JsonObjectWriter json;
  json.Integer("seed", seed).Integer("env", e.env.type).String("task", ToString(e.env.task));
  json.Integer("demos", count)
      .Integer("max_attempts", o.max_attempts)
      .Integer("expert_points", o.expert_points);
  json.Number("cloud_voxel", o.cloud_voxel, kFixed4).Integer("max_points", o.max_points);
  json.Integer("skill_noise", static_cast<int>(e.execution.noise.model));
  json.Integers("skill_wrist", {e.execution.wrist_width, e.execution.wrist_height});
  json.Number("control_rate", e.execution.control_rate, kFixed4);
  json.Number("check_resolution", e.execution.check_resolution, kFixed4);
  return json.Finish();
}

// ---- validation -------------------------------------------------------------------------------------------

bool DemoHeader::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (format != kDemoFormat) return fail("format '" + Excerpt(format) + "', expected '" + kDemoFormat + "'");
  if (!IsSkillName(skill)) return fail("skill '" + Excerpt(skill) + "': expected grasp or place");
  if (robot.empty()) return fail("robot is empty");
  if (nq <= 0) return fail("nq " + std::to_string(nq) + " must be positive");
  if (joint_names.size() != static_cast<size_t>(nq))
    return fail(std::to_string(joint_names.size()) + " joint names for nq " + std::to_string(nq));
  if (!IsJsonObject(settings_json))
    return fail("settings_json '" + Excerpt(settings_json) + "' is not a JSON object");
  return true;
}

std::string DemoGroupPath(int index) {
  char name[32];
  std::snprintf(name, sizeof name, "/demos/%06d", index);
  return name;
}

bool IsValidDemo(const Demonstration& d, int nq, int index, std::string* why) {
  const std::string group = DemoGroupPath(index);
  auto fail = [&](const std::string& field, const std::string& m) {
    if (why) *why = group + (field.empty() ? "" : "/" + field) + ": " + m;
    return false;
  };
  if (d.env < 1 || d.env > 6) return fail("@env", "env " + std::to_string(d.env) + " not in 1..6");
  if (d.task != Task::Grasp && d.task != Task::Place) return fail("@task", "unknown task");
  if (d.attempts < 0) return fail("@attempts", "negative");
  if (d.outcome.empty()) return fail("@outcome", "empty");
  if (!d.ok() && !d.steps.empty())
    return fail("q", "a failed demonstration (" + Excerpt(d.outcome) + ") has steps");
  if (d.ok() && d.steps.empty()) return fail("q", "a successful demonstration has no steps");
  for (size_t t = 0; t < d.steps.size(); ++t) {
    const DemoStep& s = d.steps[t];
    const std::string row = "row " + std::to_string(t) + ": ";
    if (s.q.size() != nq)
      return fail("q", row + std::to_string(s.q.size()) + " values, expected nq = " + std::to_string(nq));
    if (!s.q.allFinite()) return fail("q", row + "not finite");
    const Mat3 R = s.X_WT.linear();
    if (!s.X_WT.matrix().allFinite() || (R.transpose() * R - Mat3::Identity()).norm() > 1e-6)
      return fail("X_WT", row + "not a rigid transform");
    for (const auto& p : s.points_T)
      if (!p.allFinite()) return fail("points_T", row + "a point is not finite");
  }
  return true;
}

// ---- writer
// -------------------------------------------------------------------------------------------------

struct DemoWriter::Impl {
  DemoHeader header;
  fs::path path;
  Handle file, demos;
  std::set<int> complete;
  int dropped = 0;
  Site Root(bool writing = true) const { return Site{fs::path(path.string() + ".partial"), "/", writing}; }
  void CheckOpen() const {
    if (file.get() < 0) Root().FileFail("the writer is finished");
  }
  void Write(int index, const Demonstration& d, bool mark_complete) {
    const Site root = Root();
    CheckOpen();
    if (index < 0) root.FileFail("demonstration index " + std::to_string(index) + " is negative");
    const Site site{root.file, DemoGroupPath(index), true};
    if (complete.count(index)) site.Fail("demonstration already written");
    std::string why;
    if (!IsValidDemo(d, header.nq, index, &why)) root.FileFail("cannot write " + why);
    WriteGroup(demos.get(), site, header, index, d, file.get(), mark_complete);
    site.Check(H5Fflush(file.get(), H5F_SCOPE_GLOBAL), "cannot flush");
    if (mark_complete) complete.insert(index);
  }
  void Resume() {
    const Site root = Root(false);
    const DemoHeader existing = ReadHeader(file.get(), root);
    const std::string field = HeaderDifference(existing, header);
    if (!field.empty())
      root.At("@" + field)
          .Fail("cannot resume: " + field + " differs from this run's (delete the file to start over)");
    const Site demos_site = root.At("demos");
    if (!Exists(file.get(), "demos")) demos_site.Fail("missing group");
    demos = demos_site.Own(H5Gopen2(file.get(), "demos", H5P_DEFAULT), H5Gclose, "cannot open group");
    for (const std::string& name : LinkNames(demos.get(), demos_site)) {
      const int index = ParseIndexName(name);
      if (index < 0 || DemoGroupPath(index) != demos_site.At(name).path)
        demos_site.At(name).Fail("not a demonstration group name");
      bool done = false;
      {
        Handle g = demos_site.At(name).Own(H5Gopen2(demos.get(), name.c_str(), H5P_DEFAULT), H5Gclose,
                                           "cannot open group");
        done = HasAttribute(g.get(), "complete");
      }
      if (done) {
        uint64_t checksum = 0;
        Demonstration d;
        try {
          d = ReadGroup(demos.get(), root.file, index, header.nq, &checksum);
        } catch (const InputError& e) {
          throw InputError(std::string(e.what()) + " (cannot resume: delete it to start over)");
        }
        if (checksum != Checksum(header, index, d))
          root.FileFail(
              "demonstration " + std::to_string(index) +
              ": content does not match its checksum (corrupted .partial): delete it to start over");
        complete.insert(index);
      } else {
        Site{root.file, demos_site.At(name).path, true}.Check(
            H5Ldelete(demos.get(), name.c_str(), H5P_DEFAULT), "cannot delete the incomplete group");
        ++dropped;
      }
    }
    if (dropped > 0) Root().Check(H5Fflush(file.get(), H5F_SCOPE_GLOBAL), "cannot flush");
  }
};

DemoWriter::DemoWriter(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
DemoWriter::DemoWriter(DemoWriter&&) noexcept = default;
DemoWriter& DemoWriter::operator=(DemoWriter&& other) noexcept {
  Hdf5Lock lock;
  impl_ = std::move(other.impl_);
  return *this;
}
DemoWriter::~DemoWriter() {
  Hdf5Lock lock;
  impl_.reset();
}

DemoWriter DemoWriter::Open(const fs::path& path, const DemoHeader& header) {
  Hdf5Lock lock;
  auto impl = std::make_unique<Impl>();
  impl->header = header;
  impl->path = path;
  const Site root = impl->Root();
  std::string why;
  if (!header.IsValid(&why)) root.FileFail("invalid header: " + why);
  std::error_code ec;
  if (fs::exists(root.file, ec)) {
    try {
      impl->file = OpenFile(Site{root.file, "/", false}, H5F_ACC_RDWR);
    } catch (const InputError& e) {
      throw InputError(std::string(e.what()) + " (cannot resume: delete it to start over)");
    }
    impl->Resume();
    return DemoWriter(std::move(impl));
  }
  if (fs::exists(path, ec))
    throw InputError(path.string() + ": already finished (read it, or delete it to record again)");
  Handle fapl = FileAccess(root);
  impl->file = root.Own(H5Fcreate(root.file.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get()), H5Fclose,
                        "cannot create file");
  WriteHeader(impl->file.get(), root, header);
  impl->demos =
      root.At("demos").Own(H5Gcreate2(impl->file.get(), "demos", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                           H5Gclose, "cannot create group");
  root.Check(H5Fflush(impl->file.get(), H5F_SCOPE_GLOBAL), "cannot flush");
  return DemoWriter(std::move(impl));
}

bool DemoWriter::Has(int index) const {
  Hdf5Lock lock;
  return impl_->complete.count(index) > 0;
}
int DemoWriter::NumDropped() const {
  return impl_->dropped;
}
void DemoWriter::Write(int index, const Demonstration& demo) {
  Hdf5Lock lock;
  impl_->Write(index, demo, true);
}
void DemoWriter::WriteIncompleteForTesting(int index, const Demonstration& demo) {
  Hdf5Lock lock;
  impl_->Write(index, demo, false);
}

void DemoWriter::Finish() {
  Hdf5Lock lock;
  Impl& w = *impl_;
  const Site root = w.Root();
  w.CheckOpen();
  int k = 0;
  for (int index : w.complete) {
    if (index != k) Site{root.file, DemoGroupPath(k), false}.Fail("missing: cannot finish");
    ++k;
  }
  WriteScalarAttribute<int32_t>(w.file.get(), root, "num_demos", H5T_NATIVE_INT32, H5T_STD_I32LE, k);
  w.demos.Reset();
  root.Check(H5Fflush(w.file.get(), H5F_SCOPE_GLOBAL), "cannot flush");
  root.Check(H5Fclose(w.file.Release()), "cannot close");
  SyncFile(root.file);
  RenameNoReplace(root.file, w.path);
}

// ---- reader
// -------------------------------------------------------------------------------------------------

struct DemoReader::Impl {
  DemoHeader header;
  fs::path path;
  Handle file, demos;
  int num_demos = 0;
};

DemoReader::DemoReader(const fs::path& file) {
  Hdf5Lock lock;
  auto impl = std::make_unique<Impl>();
  Impl& r = *impl;
  r.path = file;
  const Site root{file, "/", false};
  r.file = OpenFile(root, H5F_ACC_RDONLY);
  r.header = ReadHeader(r.file.get(), root);
  if (!HasAttribute(r.file.get(), "num_demos")) root.Fail("no num_demos: an unfinished file");
  r.num_demos = ReadScalarAttribute<int32_t>(r.file.get(), root, "num_demos", H5T_NATIVE_INT32);
  const Site demos_site = root.At("demos");
  if (!Exists(r.file.get(), "demos")) demos_site.Fail("missing group");
  r.demos = demos_site.Own(H5Gopen2(r.file.get(), "demos", H5P_DEFAULT), H5Gclose, "cannot open group");
  const size_t links = LinkNames(r.demos.get(), demos_site).size();
  if (r.num_demos < 0 || links != static_cast<size_t>(r.num_demos))
    demos_site.Fail(std::to_string(links) + " groups, expected num_demos = " + std::to_string(r.num_demos));
  impl_ = std::move(impl);
}
DemoReader::DemoReader(DemoReader&&) noexcept = default;
DemoReader& DemoReader::operator=(DemoReader&& other) noexcept {
  Hdf5Lock lock;
  impl_ = std::move(other.impl_);
  return *this;
}
DemoReader::~DemoReader() {
  Hdf5Lock lock;
  impl_.reset();
}
const DemoHeader& DemoReader::header() const {
  return impl_->header;
}
int DemoReader::NumDemos() const {
  return impl_->num_demos;
}

Demonstration DemoReader::Read(int index) const {
  Hdf5Lock lock;
  const Impl& r = *impl_;
  const Site site{r.path, DemoGroupPath(index), false};
  if (index < 0 || index >= r.num_demos)
    site.Fail("demonstration index out of range (" + std::to_string(r.num_demos) + " demonstrations)");
  uint64_t checksum = 0;
  Demonstration d = ReadGroup(r.demos.get(), r.path, index, r.header.nq, &checksum);
  if (checksum != Checksum(r.header, index, d))
    site.FileFail("demonstration " + std::to_string(index) +
                  ": content does not match its checksum (corrupted file)");
  return d;
}

uint64_t DemoFingerprint(const DemoHeader& header, const std::vector<Demonstration>& demos) {
  ContentHasher h(HeaderHash(header));
  h.Add(static_cast<uint64_t>(demos.size()));
  for (const Demonstration& d : demos) h.Add(DemoHash(d));
  return h.value();
}

uint64_t DemoFileFingerprint(const fs::path& file) {
  const DemoReader reader(file);
  std::vector<Demonstration> demos;
  for (int i = 0; i < reader.NumDemos(); ++i) demos.push_back(reader.Read(i));
  return DemoFingerprint(reader.header(), demos);
}

}  // namespace wts
