// wts view DIR [--out FILE=DIR/view.html] [--robot NAME | --urdf FILE]
// wts view --results R.jsonl --episode K [--seed S --model M.wtsm --solver ... --starts N --candidates C
//          --no-fallback --max-time S --start-radius R --no-validate --start-self-margin M --robot | --urdf]
//          [--out FILE=<R's stem>_episode<K>.html]
// One self-contained HTML page (no network: three.js, its orbit controls, the page's script and the data are
// inlined) showing a `wts scene` folder, a `wts demo` folder, or one evaluation episode re-simulated:
//   scene folder   the true scene, the head observation (cloud, cuboids, occupancy voxels, images) and the
//                  robot at home
//   demo folder    the same, the robot at home, at q* (with p) and at
//                  every run's start and result, the planned path as an animation, the wrist camera at q*,
//                  the first contact of a collision failure
//   --results      episode K of a `wts eval` results file, run again with RunEpisode exactly as eval runs it
//                  (method, env and skill from its line; every other flag as eval's, with eval's defaults);
//                  the re-simulated line must equal the recorded one (timings aside), else one error line
//                  names the first differing field. Then the trace: the scene, what was observed (head and
//                  wrist views with their images), the starts (for ours every run's start and result with p),
//                  the path and skill animations, the first contact of a failure.
// The data is the JSON of experiments/view_data.h in the page template viewer/viewer.html. Without three.js
// (viewer/node_modules, from scripts/setup.sh) when the program was configured: one error line, exit 2.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/file_io.h"
#include "experiments/commands.h"
#include "experiments/flag_checks.h"
#include "experiments/json_values.h"
#include "experiments/ours_defaults.h"
#include "experiments/results_file.h"
#include "experiments/robot_args.h"
#include "experiments/view_data.h"
#include "geometry/camera.h"
#include "geometry/scene.h"
#include "methods/generative.h"
#include "methods/learning_data.h"
#include "methods/naive.h"
#include "methods/ours.h"
#include "perception/cloud_io.h"
#include "perception/image_io.h"
#include "perception/observation_io.h"
#include "robot/kinematics.h"
#include "sim/episode.h"

namespace wts::cli {

// The page's files, compiled in by experiments/CMakeLists.txt from viewer/ (empty when a file was absent when
// the build was configured).
namespace viewer_files {
std::string_view Template();
std::string_view App();
std::string_view Three();
std::string_view Orbit();
}  // namespace viewer_files

namespace {
namespace fs = std::filesystem;
using nlohmann::ordered_json;

constexpr size_t kPathFrames = 60;  // a planned path of fewer waypoints is resampled to this many frames

struct ViewArgs {
  RobotArgs robot;
  std::string dir;
  std::string out;
  std::string results;
  int episode = -1;
  // As `wts eval` (its flags and defaults): what the results line does not record.
  uint64_t seed = 0;
  std::string model;
  OursFlags ours = DefaultOursFlags();  // the evaluation's --solver, --starts, ...
  int samples = GenerativeOptions{}.samples;
  bool no_validate = !EpisodeOptions{}.validate_scenes;
  double start_self_margin = EpisodeOptions{}.start_self_margin;
};

double Round4(double x) {
  return std::round(x * 1e4) / 1e4;
}

// ---- files
// ---------------------------------------------------------------------------------------------------
ordered_json ReadJson(const fs::path& file) {
  ordered_json j = ordered_json::parse(ReadFile(file), nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) throw InputError(file.string() + ": not valid JSON");
  return j;
}

// A joint vector written by `wts demo` (numbers; null for a non-finite value); empty for null / absent.
Eigen::VectorXd JointVector(const ordered_json& j, const std::string& where) {
  if (j.is_null()) return {};
  if (!j.is_array()) throw InputError(where + ": expected an array of joint values");
  Eigen::VectorXd q(static_cast<int>(j.size()));
  for (size_t i = 0; i < j.size(); ++i) {
    if (!j[i].is_number()) throw InputError(where + "[" + std::to_string(i) + "]: expected a number");
    q[static_cast<int>(i)] = j[i].get<double>();
  }
  return q;
}

double NumberOr(const ordered_json& j, const char* key, double fallback) {
  return j.contains(key) && j[key].is_number() ? j[key].get<double>() : fallback;
}

// The rounded timings of a "ms" object.
ordered_json Timings(const ordered_json& ms) {
  ordered_json out = ordered_json::object();
  if (!ms.is_object()) return out;
  for (const auto& [key, value] : ms.items())
    if (value.is_number()) out[key] = std::lround(value.get<double>());
  return out;
}

// ---- the page
// ------------------------------------------------------------------------------------------------
void CheckThreeInstalled() {
  if (viewer_files::Three().empty() || viewer_files::Orbit().empty())
    throw InputError("three.js is not installed: run bash scripts/setup.sh");
}

// The template with its four placeholders replaced (each found in the template itself, never in what is
// inserted). "</" in the data is written "<\/" (the same JSON string) so that it cannot end the script
// element.
std::string PageHtml(const ViewJson& data) {
  std::string json = data.dump();
  for (size_t at = json.find("</"); at != std::string::npos; at = json.find("</", at + 3))
    json.insert(at + 1, "\\");
  const std::string_view page = viewer_files::Template();
  const std::vector<std::pair<std::string_view, std::string_view>> slots = {
      {"/*WTS_THREE*/", viewer_files::Three()},
      {"/*WTS_ORBIT*/", viewer_files::Orbit()},
      {"/*WTS_APP*/", viewer_files::App()},
      {"\"WTS_DATA\"", json}};
  std::vector<std::pair<size_t, size_t>> at;  // (position in the template, slot)
  for (size_t s = 0; s < slots.size(); ++s) {
    const size_t pos = page.find(slots[s].first);
    if (pos == std::string_view::npos)
      throw InternalError("viewer/viewer.html (compiled in) has no " + std::string(slots[s].first) +
                          " placeholder");
    at.emplace_back(pos, s);
  }
  std::sort(at.begin(), at.end());
  std::string html;
  html.reserve(page.size() + json.size() + viewer_files::Three().size() + viewer_files::App().size() + 4096);
  size_t from = 0;
  for (const auto& [pos, s] : at) {
    html.append(page.substr(from, pos - from)).append(slots[s].second);
    from = pos + slots[s].first.size();
  }
  return html.append(page.substr(from));
}

ordered_json DataJson(const std::string& title, ordered_json panel) {
  return ordered_json{{"version", 1}, {"title", title}, {"panel", std::move(panel)}};
}

void WritePage(const ViewJson& data, const fs::path& out) {
  const std::string html = PageHtml(data);
  WriteFileAtomic(out, html);
  size_t frames = 0;
  for (const auto& track : data["robot"]["tracks"]) frames += track["link_poses"]["shape"][0].get<size_t>();
  std::printf(
      "wts view: wrote %s (%.2f MB): %zu meshes, %zu points, %zu cuboids, %zu robot poses, %zu frames\n",
      out.c_str(), html.size() / 1e6, data["meshes"].size(),
      data["cloud"]["positions"]["shape"][0].get<size_t>(), data["cuboids"].size(),
      data["robot"]["poses"].size(), frames);
  std::fflush(stdout);
}

// A viewable PNG of a 16-bit depth image in millimetres (which a browser shows nearly black): 8-bit grey, the
// nearest return white, the farthest dark grey, no return black. Written through `scratch` (a folder).
// The bytes of an 8-bit RGB PNG of `rgb` (H * W * 3), encoded through a file in `scratch` (the PNG writer
// writes files only).
std::string RgbPng(const std::vector<uint8_t>& rgb, int width, int height, const fs::path& scratch) {
  const fs::path file = scratch / "image.png";
  WritePngRgb(file, width, height, rgb);
  std::string bytes = ReadFile(file);
  std::error_code ec;
  fs::remove(file, ec);
  return bytes;
}

std::string DepthPreviewPng(const std::vector<uint16_t>& mm, int width, int height, const fs::path& scratch) {
  uint16_t lo = 0xFFFF, hi = 0;
  for (uint16_t d : mm)
    if (d > 0) lo = std::min(lo, d), hi = std::max(hi, d);
  std::vector<uint8_t> rgb(mm.size() * 3, 0);
  for (size_t i = 0; i < mm.size(); ++i) {
    if (mm[i] == 0) continue;
    const double t = hi > lo ? double(mm[i] - lo) / double(hi - lo) : 0.0;
    const uint8_t g = static_cast<uint8_t>(std::lround(255.0 - 191.0 * t));
    rgb[3 * i] = rgb[3 * i + 1] = rgb[3 * i + 2] = g;
  }
  return RgbPng(rgb, width, height, scratch);
}

// A scratch folder removed when it goes out of scope.
struct ScratchFolder {
  fs::path dir;
  ScratchFolder() : dir(fs::temp_directory_path() / ("wts_view_" + std::to_string(::getpid()))) {
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) throw IoError(dir.string() + ": cannot create a scratch folder: " + ec.message());
  }
  ~ScratchFolder() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
  ScratchFolder(const ScratchFolder&) = delete;
  ScratchFolder& operator=(const ScratchFolder&) = delete;
};

// ---- a scene or demo folder
// ----------------------------------------------------------------------------------- The head camera of the
// folder's head_depth.png (its size) with the depth and coloured segment images.
ordered_json HeadCameraOfFolder(const fs::path& dir) {
  int width = 0, height = 0;
  const std::vector<uint16_t> mm = ReadPng16(dir / "head_depth.png", &width, &height);
  const DepthCamera head = HeadCamera(width, height);
  const ScratchFolder scratch;
  std::vector<ViewImage> images = {{"depth", DepthPreviewPng(mm, width, height, scratch.dir)}};
  if (fs::is_regular_file(dir / "head_segments_color.png"))
    images.push_back({"segments", ReadFile(dir / "head_segments_color.png")});
  return ViewCamera("head", head.X_WC, head.K, images);
}

// What every folder has: the scene, the cloud, cuboids and voxels when there, the head camera when imaged.
ordered_json ObservationOfFolder(const fs::path& dir, ordered_json data) {
  data["meshes"] = ViewMeshes(LoadScene(dir));
  data["cloud"] =
      ViewCloud(fs::is_regular_file(dir / "cloud.ply") ? ReadCloudPly(dir / "cloud.ply") : SegmentedCloud{});
  data["cuboids"] = ViewCuboids(fs::is_regular_file(dir / "cuboids.json") ? ReadCuboids(dir / "cuboids.json")
                                                                          : std::vector<Cuboid>{});
  if (fs::is_regular_file(dir / "occupancy.bt"))
    data["voxels"] = ViewVoxels(*ReadOccupancy(dir / "occupancy.bt"));
  data["cameras"] = ordered_json::array();
  if (fs::is_regular_file(dir / "head_depth.png")) data["cameras"].push_back(HeadCameraOfFolder(dir));
  return data;
}

ordered_json ScenePanel(const ordered_json& summary) {
  ordered_json panel = ordered_json::object();
  for (const char* key : {"env", "seed", "task", "noise", "target_kind", "objects", "obstacles", "points",
                          "target_points", "cuboids", "occupancy_leaves"})
    if (summary.contains(key)) panel[key] = summary[key];
  ordered_json ms = ordered_json::object();
  for (const char* key : {"generate_ms", "render_ms", "noise_ms", "cloud_ms", "cuboid_ms", "occupancy_ms"})
    if (summary.contains(key) && summary[key].is_number())
      ms[std::string(key, std::strlen(key) - 3)] = summary[key];
  if (!ms.empty()) panel["ms"] = Timings(ms);
  return panel;
}

ordered_json SceneFolderData(const fs::path& dir, const RobotModel& robot) {
  const ordered_json summary =
      fs::is_regular_file(dir / "summary.json") ? ReadJson(dir / "summary.json") : ordered_json{};
  std::string title = "wts scene: " + dir.string();
  if (summary.contains("env") && summary.contains("seed"))
    title = "wts scene: env " + summary["env"].dump() + ", seed " + summary["seed"].dump();
  ordered_json data = ObservationOfFolder(dir, DataJson(title, ScenePanel(summary)));
  data["robot"] = ViewRobot(robot, {{"home", "home", NAN, robot.Home()}}, {});
  data["contact"] = nullptr;
  return data;
}

// The robot at home, at q* and at every run's start and result (start.json).
std::vector<ViewPose> DemoPoses(const RobotModel& robot, const ordered_json& start, const fs::path& file) {
  std::vector<ViewPose> poses = {{"home", "home", NAN, robot.Home()}};
  const Eigen::VectorXd q = JointVector(start.value("q", ordered_json()), file.string() + ": q");
  if (q.size() > 0) poses.push_back({"start", "chosen", NumberOr(start, "p", NAN), q});
  const ordered_json runs = start.value("runs", ordered_json::array());
  for (size_t i = 0; i < runs.size(); ++i) {
    const std::string where = file.string() + ": runs[" + std::to_string(i) + "]";
    const std::string run = "run " + std::to_string(i);
    poses.push_back({run + " start", "candidate", NumberOr(runs[i], "start_p", NAN),
                     JointVector(runs[i].value("start", ordered_json()), where + ".start")});
    if (runs[i].contains("q") && runs[i]["q"].is_array())
      poses.push_back({run + " result", "candidate", Sigmoid(NumberOr(runs[i], "logit", NAN)),
                       JointVector(runs[i]["q"], where + ".q")});
  }
  return poses;
}

ordered_json EpisodePanel(const ordered_json& line) {
  ordered_json panel{{"method", line.value("method", "")},
                     {"skill", line.value("task", "")},
                     {"env", line.value("env", 0)},
                     {"episode", line.value("episode", 0)},
                     {"scene_seed", line.contains("scene_seed") ? ordered_json(line["scene_seed"].dump())
                                                                : ordered_json(nullptr)},  // 64 bits: text
                     {"target_kind", line.value("target_kind", "")}};
  return panel;
}

void AddOutcome(const ordered_json& line, ordered_json* panel) {
  (*panel)["result"] = line.value("success", false) ? "success" : "failed";
  (*panel)["reason"] = line.value("reason", "");
  if (line.contains("plan_detail")) (*panel)["plan_detail"] = line["plan_detail"];
  (*panel)["skill_steps"] = line.value("skill_steps", 0);
  (*panel)["path_waypoints"] = line.value("path_waypoints", 0);
  (*panel)["ms"] = Timings(line.value("ms", ordered_json()));
}

ordered_json DemoFolderData(const fs::path& dir, const RobotModel& robot_in) {
  const ordered_json start = ReadJson(dir / "start.json"), result = ReadJson(dir / "result.json");
  const ordered_json path =
      fs::is_regular_file(dir / "path.json") ? ReadJson(dir / "path.json") : ordered_json{};
  const Task task = ParseTask(result.value("task", "grasp"));
  const RobotModel robot = PlanningModel(robot_in, task, DefaultHeld());  // the held box drawn for place
  ordered_json panel = EpisodePanel(result);
  if (start.contains("p") && start["p"].is_number()) panel["p"] = Round4(start["p"].get<double>());
  if (start.contains("solver_brief")) panel["solver"] = start["solver_brief"];
  AddOutcome(result, &panel);
  const std::string title = "wts demo: env " + std::to_string(result.value("env", 0)) + ", " +
                            ToString(task) + ", episode " + std::to_string(result.value("episode", 0));
  ordered_json data = ObservationOfFolder(dir, DataJson(title, panel));
  const std::vector<ViewPose> poses = DemoPoses(robot, start, dir / "start.json");
  std::vector<Eigen::VectorXd> waypoints;
  const ordered_json list = path.value("waypoints", ordered_json::array());
  for (size_t i = 0; i < list.size(); ++i)
    waypoints.push_back(
        JointVector(list[i], (dir / "path.json").string() + ": waypoints[" + std::to_string(i) + "]"));
  std::vector<ViewTrack> tracks;
  if (!waypoints.empty()) tracks.push_back({"path", ResamplePath(waypoints, kPathFrames)});
  data["robot"] = ViewRobot(robot, poses, tracks);
  data["contact"] = ViewContact(ContactOfReason(result.value("reason", "")));
  if (poses.size() > 1 && poses[1].kind == "chosen") {  // the wrist camera at q*
    RobotData fk(robot);
    ForwardKinematics(robot, &fk, poses[1].q);
    const EpisodeOptions defaults;
    data["cameras"].push_back(
        ViewCamera("wrist", WristCameraPose(robot, fk),
                   robot.wrist_camera_model().Intrinsics(defaults.wrist_width, defaults.wrist_height), {}));
  }
  return data;
}

void RunFolder(const ViewArgs& a) {
  const fs::path dir(a.dir);
  if (!fs::is_directory(dir)) throw InputError(a.dir + ": no such folder");
  if (!fs::is_regular_file(dir / "scene.json"))
    throw InputError((dir / "scene.json").string() + ": not found: expected a wts scene or wts demo folder");
  const bool demo = fs::is_regular_file(dir / "start.json");
  if (demo && !fs::is_regular_file(dir / "result.json"))
    throw InputError((dir / "result.json").string() + ": not found: a wts demo folder has one");
  const fs::path out = a.out.empty() ? dir / "view.html" : fs::path(a.out);
  CheckThreeInstalled();
  const RobotModel robot = LoadRobot(a.robot);
  WritePage(demo ? DemoFolderData(dir, robot) : SceneFolderData(dir, robot), out);
}

// ---- an evaluation episode ----------------------------------------------------------------------------
// As `wts eval`'s options for --method ours.
OursOptions OursOptionsOf(const ViewArgs& a) {
  return OursOptionsOf(a.ours);
}

EpisodeOptions EpisodeOptionsOf(const ViewArgs& a, int env, Task task) {
  EpisodeOptions options = DefaultEpisodeOptions(env, task);
  options.validate_scenes = !a.no_validate;
  options.start_self_margin = a.start_self_margin;
  std::string why;
  if (!options.IsValid(&why)) throw InputError("episode options: " + why);
  return options;
}

// The re-simulated episode and what it did.
struct Replay {
  EpisodeResult result;
  EpisodeTrace trace;
  RobotModel robot;
  bool ours = false;
  bool selected = false;  // ours: the selection ran (its detail below)
  OursDetail detail;
};

std::unique_ptr<Replay> ReplayEpisode(const ViewArgs& a, const ordered_json& line) {
  const std::string method = line["method"].get<std::string>(), skill = line["task"].get<std::string>();
  const EpisodeOptions options = EpisodeOptionsOf(a, line["env"].get<int>(), ParseTask(skill));
  auto replay = std::make_unique<Replay>();
  Replay& r = *replay;
  StartSelector select = SelectNaive;
  std::shared_ptr<const learning::AffordanceModel<float>> model;
  if (method == "ours") {
    if (a.model.empty())
      throw InputError("--model: episode " + line["episode"].dump() +
                       " is of --method ours: pass its checkpoint");
    MethodModel loaded = LoadMethodModel(a.model, skill, a.robot);
    r.robot = std::move(loaded.robot);
    model = std::move(loaded.model);
    const OursOptions ours = OursOptionsOf(a);
    r.ours = true;
    select = [&r, model, ours](const MethodInput& in) {  // SelectOurs, keeping the detail
      r.selected = true;
      r.detail = SelectOursDetailed(in, *model, ours);
      r.detail.choice.detail_json = r.detail.ToJson(ours.optimizer.solver);
      return r.detail.choice;
    };
  } else if (method == "generative") {
    if (a.model.empty())
      throw InputError("--model: episode " + line["episode"].dump() +
                       " is of --method generative: pass its cvae checkpoint");
    GenerativeModel loaded = LoadGenerativeModel(a.model, skill, a.robot);
    r.robot = std::move(loaded.robot);
    GenerativeOptions generative;
    generative.samples = a.samples;
    select = GenerativeSelector(std::move(loaded.model), generative);  // the chosen start only, as Naive
  } else if (method == "naive") {
    if (!a.model.empty())
      throw InputError("--model: only --method ours or generative reads a model (episode is naive)");
    r.robot = LoadRobot(a.robot);
  } else {
    throw InputError("method \"" + method + "\" of the results line: expected naive, ours or generative");
  }
  r.result = RunEpisode(method, select, r.robot, options, a.seed, line["episode"].get<int>(), &r.trace);
  return replay;
}

// "" when equal, else "<path> <got> != <want>" for the first difference (in the recorded line's order).
std::string FirstDifference(const ordered_json& got, const ordered_json& want, const std::string& path) {
  if (got.is_object() && want.is_object()) {
    for (const auto& [key, value] : want.items()) {
      const std::string at = path.empty() ? key : path + "." + key;
      if (!got.contains(key)) return at + " (absent) != " + value.dump();
      const std::string d = FirstDifference(got[key], value, at);
      if (!d.empty()) return d;
    }
    for (const auto& [key, value] : got.items())
      if (!want.contains(key))
        return (path.empty() ? key : path + "." + key) + " " + value.dump() + " != (absent)";
    return "";
  }
  if (got.is_array() && want.is_array() && got.size() == want.size()) {
    for (size_t i = 0; i < got.size(); ++i) {
      const std::string d = FirstDifference(got[i], want[i], path + "[" + std::to_string(i) + "]");
      if (!d.empty()) return d;
    }
    return "";
  }
  return got == want ? "" : path + " " + got.dump() + " != " + want.dump();
}

// The line without its timings (wall-clock, never the same twice): "ms" and every "..._ms" at any depth.
ordered_json WithoutTimings(const ordered_json& j) {
  if (j.is_array()) {
    ordered_json out = ordered_json::array();
    for (const auto& v : j) out.push_back(WithoutTimings(v));
    return out;
  }
  if (!j.is_object()) return j;
  ordered_json out = ordered_json::object();
  for (const auto& [key, value] : j.items())
    if (key != "ms" && !(key.size() > 3 && key.ends_with("_ms"))) out[key] = WithoutTimings(value);
  return out;
}

void CheckSameEpisode(const ViewArgs& a, const EpisodeResult& r, const ordered_json& line) {
  const ordered_json got = WithoutTimings(ordered_json::parse(r.ToJson())), recorded = WithoutTimings(line);
  const std::string d = FirstDifference(got, recorded, "");
  if (d.empty()) return;
  const bool scene = d.rfind("scene_", 0) == 0;
  throw InputError("episode " + std::to_string(r.episode) + " of " + a.results +
                   " re-simulated differs: " + d +
                   (scene ? ": pass the --seed (and --no-validate) the evaluation ran with"
                          : ": pass the flags the evaluation ran with (--seed, --model, --solver, ...)"));
}

// The PNGs of a view: the depth as a grey preview, the segments coloured by role (as `wts demo` writes them).
std::vector<ViewImage> ViewImages(const DepthImage& image, const std::vector<SegmentInfo>& segments,
                                  const fs::path& scratch) {
  return {{"depth", DepthPreviewPng(DepthMillimetres(image), image.width, image.height, scratch)},
          {"segments", RgbPng(ColourSegments(image, segments), image.width, image.height, scratch)}};
}

ordered_json ReplayCameras(const EpisodeTrace& trace) {
  ordered_json cameras = ordered_json::array();
  const ScratchFolder scratch;
  for (const CameraView& view : trace.views)
    cameras.push_back(ViewCamera(view.camera.name, view.camera.X_WC, view.camera.K,
                                 ViewImages(view.image, trace.segments, scratch.dir)));
  return cameras;
}

std::vector<ViewPose> ReplayPoses(const Replay& r, const RobotModel& robot) {
  std::vector<ViewPose> poses = {{"home", "home", NAN, robot.Home()}};
  const OursDetail& d = r.detail;
  if (r.result.q_start.size() > 0) {
    double p = NAN;
    if (r.ours && d.chosen_run >= 0) p = Sigmoid(d.summary.runs[static_cast<size_t>(d.chosen_run)].score);
    if (r.ours && d.chosen_run < 0 && d.fallback) p = Sigmoid(d.start_logit);
    poses.push_back({"start", "chosen", p, r.result.q_start});
  }
  for (size_t i = 0; r.selected && i < d.starts.size(); ++i) {
    const std::string run = "run " + std::to_string(i);
    poses.push_back({run + " start", "candidate", Sigmoid(d.start_logits[i]), d.starts[i]});
    if (i < d.summary.runs.size() && d.summary.runs[i].q.size() == robot.nq())
      poses.push_back({run + " result", "candidate", Sigmoid(d.summary.runs[i].score), d.summary.runs[i].q});
  }
  return poses;
}

ordered_json ReplayData(const ViewArgs& a, const Replay& r, const ordered_json& line) {
  const EpisodeTrace& t = r.trace;
  ordered_json panel = EpisodePanel(line);
  panel["seed"] = std::to_string(a.seed);  // 64 bits: text
  const std::vector<ViewPose> poses = ReplayPoses(r, r.robot);
  if (poses.size() > 1 && poses[1].kind == "chosen" && std::isfinite(poses[1].p))
    panel["p"] = Round4(poses[1].p);
  if (r.selected) panel["solver"] = r.detail.summary.BriefReport();
  AddOutcome(line, &panel);
  const std::string title = "wts eval: " + r.result.method + ", env " + std::to_string(r.result.env) + ", " +
                            ToString(r.result.task) + ", seed " + std::to_string(a.seed) + ", episode " +
                            std::to_string(r.result.episode);
  ordered_json data = DataJson(title, panel);
  data["meshes"] = t.has_scene ? ViewMeshes(t.scene) : ordered_json::array();
  data["cloud"] = ViewCloud(t.cloud);
  data["cuboids"] = ViewCuboids(t.cuboids);
  if (t.occupancy) data["voxels"] = ViewVoxels(*t.occupancy);
  const RobotModel robot =
      PlanningModel(r.robot, r.result.task, DefaultHeld());  // the held box drawn for place
  std::vector<ViewTrack> tracks;
  if (t.planned && !t.plan.path.empty()) tracks.push_back({"path", ResamplePath(t.plan.path, kPathFrames)});
  if (!t.skill_q.empty()) tracks.push_back({"skill", t.skill_q});
  data["robot"] = ViewRobot(robot, poses, tracks);
  data["contact"] = ViewContact(t.contact.link.empty() ? ContactOfReason(r.result.reason) : t.contact);
  data["cameras"] = ReplayCameras(t);
  return data;
}

void RunResults(const ViewArgs& a) {
  if (!a.dir.empty()) throw InputError("DIR " + a.dir + ": give either a folder or --results, not both");
  if (a.episode < 0) throw InputError("--results: needs --episode K (the episode to re-simulate)");
  if (!fs::is_regular_file(a.results)) throw InputError("--results " + a.results + ": no such file");
  const ordered_json line = EpisodeLine(a.results, a.episode);
  const fs::path results(a.results);
  const fs::path out = a.out.empty() ? results.parent_path() / (results.stem().string() + "_episode" +
                                                                std::to_string(a.episode) + ".html")
                                     : fs::path(a.out);
  CheckThreeInstalled();
  const std::unique_ptr<Replay> replay = ReplayEpisode(a, line);
  CheckSameEpisode(a, replay->result, line);
  WritePage(ReplayData(a, *replay, line), out);
}

void RunView(const ViewArgs& a) {
  if (!a.results.empty()) return RunResults(a);
  if (a.dir.empty())
    throw InputError("expected a scene or demo folder DIR, or --results R.jsonl --episode K");
  if (a.episode >= 0) throw InputError("--episode: only with --results");
  RunFolder(a);
}

void AddEvalOptions(CLI::App* cmd, ViewArgs* a) {
  cmd->add_option("--seed", a->seed, "--results: the evaluation's --seed")->capture_default_str();
  cmd->add_option("--model", a->model, "--results, ours: the evaluation's --model");
  AddOursFlags(cmd, &a->ours, "--results, ours (as the evaluation ran): ");
  cmd->add_option("--samples", a->samples, "--results, generative: the evaluation's --samples")
      ->capture_default_str()
      ->check(CLI::Range(1, 10000));
  cmd->add_flag("--no-validate", a->no_validate, "--results: the evaluation's --no-validate");
  cmd->add_option("--start-self-margin", a->start_self_margin,
                  "--results: the evaluation's --start-self-margin (m)")
      ->capture_default_str();
}

}  // namespace

Runner AddViewCommand(CLI::App& app) {
  auto a = std::make_shared<ViewArgs>();
  CLI::App* cmd = app.add_subcommand(
      "view",
      "one self-contained HTML page of a scene or demo folder, or of an evaluation episode re-simulated");
  cmd->add_option("DIR", a->dir, "a wts scene or wts demo folder");
  cmd->add_option("--out", a->out,
                  "HTML file (default DIR/view.html; --results: <R's stem>_episode<K>.html)");
  cmd->add_option("--results", a->results, "a wts eval results file (.jsonl): re-simulate --episode K of it");
  cmd->add_option("--episode", a->episode, "--results: the episode to re-simulate")
      ->check(CLI::Range(0, 10000000));
  AddEvalOptions(cmd, a.get());
  AddRobotOptions(cmd, &a->robot);
  return [a] { RunView(*a); };
}

}  // namespace wts::cli
