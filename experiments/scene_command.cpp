// wts scene --env N --seed S --out DIR [--width W --height H --noise MODEL --task grasp|place]
// Generates a scene, observes it with the head camera and writes (each file atomically, summary.json last):
//   scene.json + meshes/    the scene (LoadScene reads it back)
//   head_depth.png          16-bit depth in millimetres (0 = no return), after noise
//   head_segments.png       16-bit segment ids (0 = none; see summary.json "segments"), after distortion
//   head_segments_color.png the same, coloured by role, for people
//   cloud.ply               fused, down-sampled segmented cloud (x y z label segment)
//   cuboids.json            the known obstacles: table + one box per obstacle / structure board
//   occupancy.bt            OctoMap occupancy (free space carved from the camera)
//   summary.json            counts and timings
// and with --export-observation DIR2 the head view as a recorded observation (perception/recorded.h: depth in
// metres as float32 .npy, segment ids, intrinsics, the camera pose and the robot's base pose in the world
// frame, the segments' roles), the input of `wts start`.
#include <chrono>
#include <cmath>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/file_io.h"
#include "core/rng.h"
#include "core/stopwatch.h"
#include "experiments/commands.h"
#include "experiments/flag_checks.h"
#include "experiments/objects_flag.h"
#include "geometry/camera.h"
#include "geometry/scene.h"
#include "perception/cloud_io.h"
#include "perception/observation.h"
#include "perception/observation_io.h"
#include "perception/raycaster.h"
#include "perception/recorded.h"

namespace wts::cli {
namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

namespace {

struct SceneArgs {
  int env = 1;
  uint64_t seed = 0;
  std::string out;
  int width = 640, height = 480;
  std::string noise = "kinect";
  std::string task = "grasp";
  double voxel = ObserveOptions{}.voxel;
  double occupancy_resolution = OccupancyOptions{}.resolution;
  int threads = ObserveOptions{}.threads;
  std::string export_observation;  // "" = none; else a recorded observation folder (perception/recorded.h)
  ObjectsArgs objects;
};

// Creates DIR and proves it writable before any work is done, so a bad --out fails fast and cleanly.
void PrepareOutput(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir))
    throw IoError("--out " + dir.string() + ": cannot create folder" + (ec ? ": " + ec.message() : ""));
  WriteFileAtomic(dir / ".write_test", "");
  fs::remove(dir / ".write_test", ec);
}

// Pixels of the head image on the target.
size_t TargetPixels(const DepthImage& image, const Raycaster& raycaster) {
  return std::count_if(image.segment.begin(), image.segment.end(),
                       [&](uint16_t s) { return s > 0 && raycaster.Segments()[s - 1].role == Role::Target; });
}

// summary.json: the run's settings, counts and timings, and the segment ids of head_segments.png.
Json SummaryJson(const SceneArgs& a, const Scene& scene, const Raycaster& raycaster, const Observation& obs,
                 size_t target_px, double generate_ms, double build_ms) {
  Json segments = Json::array();
  for (size_t s = 0; s < raycaster.Segments().size(); ++s) {
    const SegmentInfo& info = raycaster.Segments()[s];
    segments.push_back({{"id", s + 1},
                        {"object", scene.objects[info.object].name},
                        {"part", info.part},
                        {"role", ToString(info.role)}});
  }
  return Json{{"env", a.env},
              {"seed", a.seed},
              {"task", a.task},
              {"noise", a.noise},
              {"width", a.width},
              {"height", a.height},
              {"objects", scene.objects.size()},
              {"obstacles", std::count_if(scene.objects.begin(), scene.objects.end(),
                                          [](const SceneObject& o) { return o.role == Role::Obstacle; })},
              {"target_kind", scene.Target().kind},
              {"triangles", raycaster.NumTriangles()},
              {"target_pixels", target_px},
              {"points", obs.cloud.Size()},
              {"target_points", obs.cloud.Count(Role::Target)},
              {"obstacle_points", obs.cloud.Count(Role::Obstacle)},
              {"structure_points", obs.cloud.Count(Role::Structure)},
              {"table_points", obs.cloud.Count(Role::Table)},
              {"cuboids", obs.cuboids.size()},
              {"occupancy_leaves", obs.occupancy->getNumLeafNodes()},
              {"generate_ms", generate_ms},
              {"raycaster_build_ms", build_ms},
              {"render_ms", obs.render_ms},
              {"noise_ms", obs.noise_ms},
              {"cloud_ms", obs.cloud_ms},
              {"cuboid_ms", obs.cuboid_ms},
              {"occupancy_ms", obs.occupancy_ms},
              {"segments", segments}};
}

void RunScene(const SceneArgs& a) {
  EnvSpec spec;
  spec.type = a.env;
  spec.task = ParseTask(a.task);
  std::string why;
  if (!spec.IsValid(&why)) throw InputError("--env: " + why);
  UseObjectsFlag(a.objects, RobotSource{}, &spec);  // grasp targets checked with the shipped Sawyer's 2F-85
  const DepthCamera head = HeadCamera(a.width, a.height);  // throws InputError for a bad resolution
  ObserveOptions options;
  options.noise.model = ParseNoiseModel(a.noise);
  options.voxel = a.voxel;
  options.occupancy.resolution = a.occupancy_resolution;
  options.occupancy.downsample = a.occupancy_resolution;
  options.threads = a.threads;
  const fs::path dir(a.out);
  PrepareOutput(dir);
  fs::remove(dir / "summary.json");  // an old summary must not vouch for a new, partial run

  auto t0 = std::chrono::steady_clock::now();
  const Scene scene = GenerateScene(spec, a.seed);
  const double generate_ms = MsSince(t0);
  SaveScene(scene, dir);

  t0 = std::chrono::steady_clock::now();
  const Raycaster raycaster(scene);
  const double build_ms = MsSince(t0);
  const Observation obs =
      Observe(raycaster, {head}, options, StreamKey({a.seed, 0x0B5E, static_cast<uint64_t>(a.env)}));
  const DepthImage& image = obs.views[0].image;

  WriteHeadImages(dir, image, raycaster.Segments());
  WriteCloudPly(obs.cloud, dir / "cloud.ply");

  WriteFileAtomic(dir / "cuboids.json", CuboidsJson(obs.cuboids));
  WriteOccupancy(*obs.occupancy, (dir / "occupancy.bt").string());
  if (!a.export_observation.empty()) {  // the head view as a real robot would record it, in the world frame
    RecordedObservation rec;
    rec.frame = "world";
    rec.X_FB = RobotBasePose();
    rec.task = spec.task;
    rec.views.push_back(CameraView{obs.views[0].camera, obs.views[0].image, {}});
    rec.segments = raycaster.Segments();
    WriteRecordedObservation(a.export_observation, rec);
  }

  const size_t target_px = TargetPixels(image, raycaster);
  Json summary = SummaryJson(a, scene, raycaster, obs, target_px, generate_ms, build_ms);
  AddObjectSetJson(spec, &summary, /*with_dir=*/true);
  WriteFileAtomic(dir / "summary.json", summary.dump(1) + "\n");
  std::printf(
      "wts scene: env %d seed %llu (%s): %zu objects, target %s with %zu px / %zu points, render %.1f ms -> "
      "%s\n",
      a.env, static_cast<unsigned long long>(a.seed), a.task.c_str(), scene.objects.size(),
      scene.Target().kind.c_str(), target_px, obs.cloud.Count(Role::Target), obs.render_ms, dir.c_str());
}

}  // namespace

Runner AddSceneCommand(CLI::App& app) {
  auto args = std::make_shared<SceneArgs>();
  CLI::App* cmd =
      app.add_subcommand("scene", "generate a scene, observe it with the head camera, write its files");
  cmd->add_option("--env", args->env, "environment type 1..6")->required();
  cmd->add_option("--seed", args->seed, "scene seed")->capture_default_str();
  cmd->add_option("--out", args->out, "output folder")->required();
  cmd->add_option("--width", args->width, "head camera width in pixels")->capture_default_str();
  cmd->add_option("--height", args->height, "head camera height in pixels")->capture_default_str();
  cmd->add_option("--noise", args->noise, "depth noise: none|gaussian|stereo|kinect")->capture_default_str();
  cmd->add_option("--task", args->task, "grasp (target object) or place (target container)")
      ->capture_default_str();
  cmd->add_option("--voxel", args->voxel, "cloud down-sampling voxel (m, 0 = none)")
      ->capture_default_str()
      ->check(RealIn(0, 0.1, "[)", "m"));
  cmd->add_option("--occupancy-resolution", args->occupancy_resolution, "OctoMap resolution (m)")
      ->capture_default_str()
      ->check(RealIn(0.001, 0.5, "()", "m"));
  cmd->add_option("--threads", args->threads, "ray casting threads (0 = all cores)")->capture_default_str();
  cmd->add_option("--export-observation", args->export_observation,
                  "also write the head view as a recorded observation folder (the input of wts start)");
  AddObjectsOptions(cmd, &args->objects);
  return [args] { RunScene(*args); };
}

}  // namespace wts::cli
