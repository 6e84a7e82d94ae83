// wts demo [--method ours|generative] [--model M.wtsm] [--env N=4] [--skill grasp|place] [--seed S=0]
//          [--episode K=0] [--solver ipopt|ceres] [--samples N] [--out DIR=out/demo] [--no-validate]
//          [--robot NAME | --urdf FILE]
// One episode of the paper's method (methods/ours.h SelectOursDetailed) in the harness of `wts eval --method
// ours` (sim/episode.h RunEpisode: evaluation seed space, oracle-validated scene, same starts / max-time
// as eval's defaults), and its files in DIR, each written atomically (an existing DIR's files are replaced
// one by one; a file this run cannot produce, e.g. the images of an episode without a valid scene, is
// removed so that nothing stale is left to be read as this run's):
//   head_depth.png, head_segments.png, head_segments_color.png   the initial head observation (as wts scene)
//   cloud.ply, cuboids.json        the fused segmented cloud and the known obstacles the method saw
//   start.json                     q*, its logit and p = sigmoid(logit), the solver summary
//                                  (OursDetail::ToJson), every run: the viewing start it was optimised from
//                                  with its logit, and the result
//   path.json                      the planned path home -> q* (waypoints as joint vectors)
//   result.json                    the episode line (EpisodeResult::ToJson) with its timing breakdown
//   scene.json + meshes/           the true scene (LoadScene reads it back)
// and a short report on stdout. Everything comes from the one RunEpisode call (its EpisodeTrace and a
// selector that keeps the OursDetail), not from a re-run.
//
// --method generative: the Generative baseline (methods/generative.h) with the cvae checkpoint --model
// (default models/<skill>_cvae.wtsm, looked up as below; from `wts train --model cvae`), as `wts eval
// --method generative` runs it (--samples); start.json then holds q, the selection's detail
// (GenerativeDetail::ToJson) and q_view, and there are no solver runs.
//
// --model: default models/<skill>_small.wtsm, looked up relative to the current folder, then to the
// build's ../../models/ (the binary lives in build/<preset>/experiments/, so that is <exe folder>/../../../
// models: the repository's models/); not found: one error line naming both paths, exit 2.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/file_io.h"
#include "core/rng.h"
#include "core/stopwatch.h"
#include "experiments/commands.h"
#include "experiments/json_values.h"
#include "experiments/objects_flag.h"
#include "experiments/ours_defaults.h"
#include "experiments/robot_args.h"
#include "experiments/skill_policy_flag.h"
#include "learning/model.h"
#include "methods/generative.h"
#include "methods/learning_data.h"
#include "methods/ours.h"
#include "optimize/affordance_objective.h"
#include "perception/cloud_io.h"
#include "perception/observation_io.h"
#include "perception/point_cloud.h"
#include "perception/recorded.h"
#include "sim/episode.h"

namespace wts::cli {
namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

namespace {

struct DemoArgs {
  RobotArgs robot;
  std::string method = "ours";
  int samples = GenerativeOptions{}.samples;  // generative
  std::string model;                          // "" = models/<skill>_small.wtsm
  int env = 4;
  std::string skill = "grasp";
  uint64_t seed = 0;
  int episode = 0;
  std::string solver = "ipopt";
  std::string out = "out/demo";
  bool no_validate = false;
  std::string skill_policy = "scripted";
  std::string export_observation;  // "" = none; else the folder of the episode's recorded observation
  ObjectsArgs objects;
};

// The checkpoint: --model as given, or the shipped default looked up in ./models/ then <exe>/../../models/.
std::string ResolveModel(const DemoArgs& a) {
  if (!a.model.empty()) {
    if (!fs::is_regular_file(a.model)) throw InputError("--model " + a.model + ": no such file");
    return a.model;
  }
  const fs::path name =
      fs::path("models") / (a.skill + (a.method == "generative" ? "_cvae.wtsm" : "_small.wtsm"));
  std::vector<fs::path> tried = {name};
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  // <exe folder> = build/<preset>/experiments: the repository's models/ is three levels up.
  if (!ec && !exe.empty())
    tried.push_back((exe.parent_path() / ".." / ".." / ".." / name).lexically_normal());
  for (const fs::path& p : tried)
    if (fs::is_regular_file(p)) return p.string();
  std::string list;
  for (const fs::path& p : tried) list += (list.empty() ? "" : ", ") + p.string();
  throw InputError("--model: no " + name.string() + " found (tried " + list +
                   "): pass --model M.wtsm (a checkpoint from wts train)");
}

// What the demo keeps of the one selection RunEpisode makes (its starts and their logits are in the detail).
struct SelectionRecord {
  bool called = false;
  uint64_t method_key = 0;  // MethodInput::key: the selection's random stream
  OursDetail detail;
};

void RemoveStale(const fs::path& file) {
  std::error_code ec;
  fs::remove(file, ec);
  if (ec) throw IoError(file.string() + ": cannot remove the previous run's file: " + ec.message());
}

// As `wts eval --method ours` by default (experiments/ours_defaults.h), with the solver of --solver.
OursOptions DemoOursOptions(const DemoArgs& a) {
  OursOptions ours = CliOursOptions();
  ours.optimizer.solver = ParseStartSolverType(a.solver);  // InputError naming the value
  return ours;
}

EpisodeOptions DemoEpisodeOptions(const DemoArgs& a) {
  if (a.out.empty()) throw InputError("--out: expected a folder name");
  EpisodeOptions options = DefaultEpisodeOptions(a.env, ParseTask(a.skill));
  options.validate_scenes = !a.no_validate;
  std::string why;
  if (!options.IsValid(&why)) throw InputError("episode options: " + why);
  if (a.skill_policy != "scripted") UseSkillPolicyFlag(a.skill_policy, &options);
  UseObjectsFlag(a.objects, a.robot, &options.env);
  return options;
}

void CreateFolder(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir))
    throw IoError("--out " + dir.string() + ": cannot create folder" + (ec ? ": " + ec.message() : ""));
}

// The true scene and what the method observed (removing the previous run's files this run has none of).
void WriteObservationFiles(const fs::path& dir, const EpisodeTrace& trace) {
  if (trace.has_scene) SaveScene(trace.scene, dir);
  if (trace.observed && !trace.views.empty()) {
    const DepthImage& image = trace.views.front().image;  // the head camera
    WriteHeadImages(dir, image, trace.segments);
    WriteCloudPly(trace.cloud, dir / "cloud.ply");
    WriteFileAtomic(dir / "cuboids.json", CuboidsJson(trace.cuboids));
    if (trace.occupancy) WriteOccupancy(*trace.occupancy, (dir / "occupancy.bt").string());
  } else {
    for (const char* f : {"head_depth.png", "head_segments.png", "head_segments_color.png", "cloud.ply",
                          "cuboids.json", "occupancy.bt"})
      RemoveStale(dir / f);
  }
}

// --export-observation DIR: what the method was given, as a recorded observation (perception/recorded.h) in
// the world frame with the robot's base pose, its q at the time (home) and the task; `wts start
// --observation DIR --method-key <start.json's method_key>` then chooses the same start.
void ExportObservation(const DemoArgs& a, const RobotModel& robot, const EpisodeTrace& trace) {
  if (a.export_observation.empty()) return;
  if (!trace.observed || trace.views.empty())
    throw InputError("--export-observation: the episode has no observation to export (no valid scene)");
  RecordedObservation rec;
  rec.frame = "world";
  rec.X_FB = robot.X_WB;
  rec.robot = robot.name();
  rec.task = ParseTask(a.skill);
  rec.q = robot.Home();
  for (const CameraView& v : trace.views) rec.views.push_back(CameraView{v.camera, v.image, {}});
  rec.segments = trace.segments;
  WriteRecordedObservation(a.export_observation, rec);
}

// The start the selection chose: its run (if optimised), its logit, and whether there is a q at all.
struct ChosenStart {
  const StartResult* run = nullptr;
  double logit = std::numeric_limits<double>::quiet_NaN();
  bool has_q = false;
};

ChosenStart ChosenStartOf(const SelectionRecord& rec) {
  const OursDetail& d = rec.detail;
  ChosenStart c;
  c.run = d.chosen_run >= 0 ? &d.summary.runs[static_cast<size_t>(d.chosen_run)] : nullptr;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  c.logit = c.run ? c.run->score : (d.fallback ? d.start_logit : nan);  // of the chosen q
  c.has_q = rec.called && d.choice.ok;
  return c;
}

Json RunsJson(const OursDetail& d) {
  Json runs = Json::array();
  for (size_t i = 0; i < d.starts.size(); ++i) {
    Json run{{"start", VectorOrNulls(d.starts[i])},
             {"start_logit", NumberOrNull(d.start_logits[i])},
             {"start_p", NumberOrNull(Sigmoid(d.start_logits[i]))}};
    if (i < d.summary.runs.size()) {
      const StartResult& s = d.summary.runs[i];
      run["q"] = VectorOrNulls(s.q);
      run["logit"] = NumberOrNull(s.score);
      run["status"] = ToString(s.status);
      run["message"] = s.message;
      run["feasible"] = s.feasible;
      run["max_violation"] = NumberOrNull(s.max_violation);
      run["worst_constraint"] = s.worst_constraint;
      run["iterations"] = s.iterations;
      run["ms"] = NumberOrNull(s.ms);
    }
    runs.push_back(run);
  }
  return runs;
}

// start.json: q*, its logit and p, the solver summary and every run.
Json StartJson(const SelectionRecord& rec, const ChosenStart& c, const OursOptions& ours,
               const EpisodeResult& r, const EpisodeTrace& trace, const std::string& model_path) {
  const OursDetail& d = rec.detail;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  Json start{{"ok", rec.called && d.choice.ok},
             {"reason", rec.called ? (d.choice.ok ? "" : d.choice.reason) : "not_selected:" + r.reason},
             {"q", c.has_q ? VectorOrNulls(d.choice.q) : Json(nullptr)},
             {"logit", NumberOrNull(c.logit)},
             {"p", NumberOrNull(c.has_q ? Sigmoid(c.logit) : nan)},
             {"chosen_run", d.chosen_run},
             {"fallback", d.fallback},
             {"start_logit", NumberOrNull(d.start_logit)},
             {"solver", rec.called ? Json::parse(d.ToJson(ours.optimizer.solver)) : Json(nullptr)},
             {"solver_brief", rec.called ? d.summary.BriefReport() : ""}};
  start["runs"] = RunsJson(d);
  start["q_view"] = VectorOrNulls(trace.q_view);
  start["model"] = model_path;
  start["method_key"] = std::to_string(rec.method_key);
  return start;
}

// path.json: the planned path home -> q*, one waypoint per line (a path has tens to hundreds of them).
std::string PathText(const EpisodeTrace& trace, const EpisodeResult& r) {
  Json waypoints = Json::array();
  for (const Eigen::VectorXd& q : trace.plan.path) waypoints.push_back(VectorOrNulls(q));
  Json path{{"planned", trace.planned},
            {"status", trace.planned ? ToString(trace.plan.status) : "not_planned"},
            {"reason", trace.plan.reason},
            {"from", VectorOrNulls(trace.q_home)},
            {"to", VectorOrNulls(r.q_start)},
            {"plan_ms", NumberOrNull(trace.plan.plan_ms)},
            {"simplify_ms", NumberOrNull(trace.plan.simplify_ms)}};
  std::string path_text = "{\n";
  for (const auto& [key, value] : path.items())
    path_text += " " + Json(key).dump() + ": " + value.dump() + ",\n";
  path_text += " \"waypoints\": [";
  for (size_t i = 0; i < waypoints.size(); ++i) path_text += (i ? ",\n  " : "\n  ") + waypoints[i].dump();
  path_text += waypoints.empty() ? "]\n}\n" : "\n ]\n}\n";
  return path_text;
}

void PrintSceneReport(const DemoArgs& a, const std::string& model_path, const EpisodeOptions& options,
                      const EpisodeTrace& trace, const EpisodeResult& r) {
  int obstacles = 0, structures = 0;
  for (const SceneObject& o : trace.scene.objects) {
    obstacles += o.role == Role::Obstacle ? 1 : 0;
    structures += o.role == Role::Structure ? 1 : 0;
  }
  std::printf("wts demo: env %d, skill %s, seed %llu, episode %d, model %s\n", a.env, a.skill.c_str(),
              static_cast<unsigned long long>(a.seed), a.episode, model_path.c_str());
  std::printf("scene:    seed %llu after %d attempt(s)%s; target %s, %d obstacles, %d structure objects\n",
              static_cast<unsigned long long>(r.scene_seed), r.scene_attempts,
              options.validate_scenes ? " (oracle-validated)" : " (not validated)", r.target_kind.c_str(),
              obstacles, structures);
  if (trace.observed)
    std::printf("observed: %zu points (%zu target), %zu cuboids, wrist view %s\n", trace.cloud.Size(),
                trace.cloud.Count(Role::Target), trace.cuboids.size(),
                trace.q_view.size() > 0 ? "yes" : "no");
}

void PrintSolverReport(const SelectionRecord& rec, const ChosenStart& c, const OursOptions& ours) {
  const OursDetail& d = rec.detail;
  std::printf("solver:   %s %s, %d/%d starts feasible (best of %d drawn), %.1f ms (encode %.1f ms)\n",
              ToString(ours.optimizer.solver), ToString(d.summary.status), d.summary.feasible_runs,
              d.starts_drawn, d.candidates_drawn, d.summary.ms, d.encode_ms);
  for (size_t i = 0; i < d.starts.size() && i < d.summary.runs.size(); ++i)
    std::printf("  run %zu:  start logit %+.3f -> logit %+.3f (%s, %d iterations)%s\n", i, d.start_logits[i],
                d.summary.runs[i].score, d.summary.runs[i].feasible ? "feasible" : "infeasible",
                d.summary.runs[i].iterations, static_cast<int>(i) == d.chosen_run ? "  <- chosen" : "");
  if (c.has_q)
    std::printf("start:    q* logit %+.3f, p = %.3f%s\n", c.logit, Sigmoid(c.logit),
                d.fallback ? (" (the best drawn start itself: " + d.fallback_reason + ")").c_str() : "");
  else
    std::printf("start:    none (%s)\n", d.choice.reason.c_str());
}

void PrintOutcomeReport(const EpisodeTrace& trace, const EpisodeResult& r, const fs::path& dir) {
  if (trace.planned) {
    std::printf("plan:     %s, %zu waypoints, %.1f ms\n", ToString(trace.plan.status), trace.plan.path.size(),
                trace.plan.plan_ms + trace.plan.simplify_ms);
    if (!r.plan_detail.empty()) std::printf("          %s\n", r.plan_detail.c_str());
  }
  std::printf("skill:    %d steps\n", r.skill_steps);
  std::printf("result:   %s\n", r.success ? "success" : ("failed: " + r.reason).c_str());
  std::printf(
      "time ms:  validate %.0f, observe %.0f, select %.0f, plan %.0f, path %.0f, skill %.0f, judge %.0f, "
      "total %.0f\n",
      r.validate_ms, r.observe_ms, r.select_ms, r.plan_ms, r.path_ms, r.skill_ms, r.judge_ms, r.total_ms);
  std::printf("wrote:    %s\n", dir.c_str());
  std::fflush(stdout);
}

// --method generative: the one episode with the CVAE baseline; the same files, start.json with its detail.
void RunGenerativeDemo(const DemoArgs& a) {
  GenerativeOptions generative;
  generative.samples = a.samples;
  std::string why;
  if (!generative.IsValid(&why)) throw InputError("--samples: " + why);
  const EpisodeOptions options = DemoEpisodeOptions(a);
  const std::string model_path = ResolveModel(a);
  GenerativeModel method = LoadGenerativeModel(model_path, a.skill, a.robot);
  const RobotModel& robot = method.robot;
  const fs::path dir(a.out);
  CreateFolder(dir);

  bool called = false;
  uint64_t method_key = 0;
  GenerativeDetail detail;
  const StartSelector select = [&](const MethodInput& in) {
    called = true;
    method_key = in.key;
    detail = SelectGenerativeDetailed(in, *method.model, generative);
    detail.choice.detail_json = detail.ToJson(generative.samples);
    return detail.choice;
  };
  EpisodeTrace trace;
  const EpisodeResult r = RunEpisode("generative", select, robot, options, a.seed, a.episode, &trace);

  WriteObservationFiles(dir, trace);
  ExportObservation(a, robot, trace);
  const bool has_q = called && detail.choice.ok;
  Json start{{"ok", has_q},
             {"reason", called ? (has_q ? "" : detail.choice.reason) : "not_selected:" + r.reason},
             {"q", has_q ? VectorOrNulls(detail.choice.q) : Json(nullptr)},
             {"method", "generative"},
             {"detail", called ? Json::parse(detail.ToJson(generative.samples)) : Json(nullptr)},
             {"q_view", VectorOrNulls(trace.q_view)},
             {"model", a.model},
             {"method_key", std::to_string(method_key)}};
  WriteFileAtomic(dir / "start.json", start.dump(1) + "\n");
  WriteFileAtomic(dir / "path.json", PathText(trace, r));
  WriteFileAtomic(dir / "result.json", r.ToJson() + "\n");

  PrintSceneReport(a, model_path, options, trace, r);
  if (called) {
    std::printf(
        "samples:  %d of %d decoded: %d out of the joint limits, %d in collision, %d not viewing the "
        "target, encode %.1f ms\n",
        detail.drawn, generative.samples, detail.out_of_limits, detail.in_collision, detail.not_in_view,
        detail.encode_ms);
    if (has_q)
      std::printf("start:    sample %d\n", detail.chosen);
    else
      std::printf("start:    none (%s)\n", detail.choice.reason.c_str());
  }
  PrintOutcomeReport(trace, r, dir);
}

void RunDemo(const DemoArgs& a) {
  if (a.method == "generative") return RunGenerativeDemo(a);
  if (a.samples != GenerativeOptions{}.samples)
    throw InputError("--samples: only --method generative draws samples");
  const OursOptions ours = DemoOursOptions(a);
  const EpisodeOptions options = DemoEpisodeOptions(a);
  const std::string model_path = ResolveModel(a);
  MethodModel method = LoadMethodModel(model_path, a.skill, a.robot);
  const RobotModel& robot = method.robot;
  const std::unique_ptr<learning::AffordanceModel<float>> model = std::move(method.model);
  const fs::path dir(a.out);
  CreateFolder(dir);

  // The one episode. The selector is SelectOurs' (SelectOursDetailed + ToJson) keeping what it did.
  SelectionRecord rec;
  const StartSelector select = [&](const MethodInput& in) {
    rec.called = true;
    rec.method_key = in.key;
    rec.detail = SelectOursDetailed(in, *model, ours);
    rec.detail.choice.detail_json = rec.detail.ToJson(ours.optimizer.solver);
    return rec.detail.choice;
  };
  EpisodeTrace trace;
  const EpisodeResult r = RunEpisode("ours", select, robot, options, a.seed, a.episode, &trace);

  WriteObservationFiles(dir, trace);
  ExportObservation(a, robot, trace);
  const ChosenStart chosen = ChosenStartOf(rec);
  WriteFileAtomic(dir / "start.json", StartJson(rec, chosen, ours, r, trace, model_path).dump(1) + "\n");
  WriteFileAtomic(dir / "path.json", PathText(trace, r));
  WriteFileAtomic(dir / "result.json", r.ToJson() + "\n");

  PrintSceneReport(a, model_path, options, trace, r);
  if (rec.called) PrintSolverReport(rec, chosen, ours);
  PrintOutcomeReport(trace, r, dir);
}

}  // namespace

Runner AddDemoCommand(CLI::App& app) {
  auto a = std::make_shared<DemoArgs>();
  CLI::App* cmd =
      app.add_subcommand("demo", "one episode of the paper's method with its images, start, path and result");
  cmd->add_option("--method", a->method,
                  "ours (the paper's method) | generative (the CVAE baseline, --model from wts train --model "
                  "cvae)")
      ->capture_default_str()
      ->check(CLI::IsMember({"ours", "generative"}));
  cmd->add_option("--samples", a->samples,
                  "generative: latent samples decoded; the first feasible is the start")
      ->capture_default_str()
      ->check(CLI::Range(1, 10000));
  cmd->add_option(
      "--model", a->model,
      "affordance checkpoint (default models/<skill>_small.wtsm, from . or the build's ../../models)");
  cmd->add_option("--env", a->env, "environment type 1..6")->capture_default_str()->check(CLI::Range(1, 6));
  cmd->add_option("--skill", a->skill, "grasp or place")
      ->capture_default_str()
      ->check(CLI::IsMember({"grasp", "place"}));
  cmd->add_option("--seed", a->seed, "evaluation seed (as wts eval)")->capture_default_str();
  AddSkillPolicyOption(cmd, &a->skill_policy);
  AddObjectsOptions(cmd, &a->objects);
  cmd->add_option("--episode", a->episode, "episode index (as wts eval)")
      ->capture_default_str()
      ->check(CLI::Range(0, 10000000));
  cmd->add_option("--solver", a->solver, "ipopt (the paper's) | ceres")->capture_default_str();
  cmd->add_option("--out", a->out, "output folder (its files are replaced one by one)")
      ->capture_default_str();
  cmd->add_flag("--no-validate", a->no_validate, "skip the oracle check of the scene (ValidateScene)");
  cmd->add_option("--export-observation", a->export_observation,
                  "also write what the method saw as a recorded observation folder (for wts start)");
  AddRobotOptions(cmd, &a->robot);
  return [a] { RunDemo(*a); };
}

}  // namespace wts::cli
