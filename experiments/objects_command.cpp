// wts objects check DIR [--objects-scale S --threads T --robot NAME | --urdf FILE]
// wts objects export DIR [--count N --seed S --format off|stl]
// Object sets (geometry/object_set.h), the folders of meshes that --objects reads.
//
// check: reads the set as --objects does (both splits) and prints one JSON line per object, in name order:
//   name, split ("train" or "eval"), role (declared), files, scale, vertices, faces, watertight, volume
//   (m^3), mass (kg), parts (convex), bbox (size x y z, m), min_width (narrowest horizontal width, m),
//   antipodal_grasps (collision-free antipodal grasps of the robot's gripper, the object alone on the table;
//   at most GraspOracleOptions::max_grasps), graspable (>= 1 of them), container (an open top) with its
//   opening, stable_upright, upright_margin (m the centre of mass lies inside its base's edges), stable_poses
//   (hull faces it rests stably on, of hull_faces), grasp_target / place_target / obstacle (usable for the
//   role by the scene generator) and notes (why a role is not);
// then the summary line: {"dir", "objects", "train", "eval", "grasp_targets", "place_targets", "obstacles",
//   "fingerprint" (of the whole set, split "all"), "robot", "seconds"}.
// export: writes `--count` procedural objects (the kinds in turn) as a set into DIR, which must be new or
// empty (ExportProceduralObjects); stdout: {"out", "objects", "format", "seed", "names"}.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/stopwatch.h"
#include "experiments/commands.h"
#include "experiments/objects_flag.h"
#include "experiments/robot_args.h"
#include "geometry/object_set.h"
#include "sim/scene_validation.h"

namespace wts::cli {
namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

namespace {

struct ObjectsCommandArgs {
  std::string dir;
  // check
  RobotArgs robot;
  double scale = 1.0;
  int threads = 0;
  // export
  int count = 20;
  uint64_t seed = 0;
  std::string format = "off";
};

Json Vector3(const Vec3& v) {
  return Json::array({v.x(), v.y(), v.z()});
}

Json EntryJson(const ObjectSetEntry& e, int grasps) {
  Json opening = nullptr;
  if (e.model.opening) {
    const ContainerOpening& o = *e.model.opening;
    opening = Json{{"rim_height", o.rim_height},
                   {"floor_height", o.floor_height},
                   {"half_extents", {o.half_extents.x(), o.half_extents.y()}},
                   {"round", o.round}};
  }
  Json j{{"name", e.name},
         {"split", e.eval ? "eval" : "train"},
         {"role", ToString(e.role)},
         {"files", e.files},
         {"scale", e.scale},
         {"vertices", e.model.mesh.NumVertices()},
         {"faces", e.model.mesh.NumFaces()},
         {"watertight", e.closed},
         {"volume", e.volume},
         {"mass", e.model.mass},
         {"parts", e.model.parts.size()},
         {"bbox", Vector3(e.model.mesh.Bounds().sizes())},
         {"min_width", e.min_width},
         {"antipodal_grasps", grasps},
         {"graspable", grasps >= 1},
         {"container", e.model.opening.has_value()},
         {"opening", opening},
         {"stable_upright", e.resting.upright},
         {"upright_margin",
          std::isfinite(e.resting.upright_margin) ? Json(e.resting.upright_margin) : Json(nullptr)},
         {"stable_poses", e.resting.stable},
         {"hull_faces", e.resting.faces},
         {"grasp_target", e.grasp_target},
         {"place_target", e.place_target},
         {"obstacle", e.obstacle},
         {"notes", e.notes}};
  return j;
}

void RunCheck(const ObjectsCommandArgs& a) {
  const auto t0 = std::chrono::steady_clock::now();
  const RobotModel robot = LoadRobot(a.robot);
  ObjectSetOptions options = ObjectSetOptionsFor(robot, ObjectSplit::All, ObjectsScaleFlag(a.scale));
  options.threads = a.threads;
  const ObjectSet set = LoadObjectSet(a.dir, options);
  // The grasp count of every object, also of those the set did not check (not a grasp target for another
  // reason: its width, its role, its pose).
  std::vector<int> grasps(set.objects.size());
  ParallelFor(static_cast<int>(set.objects.size()), ResolveThreads(a.threads), [&](int k, int) {
    const ObjectSetEntry& e = set.objects[static_cast<size_t>(k)];
    grasps[static_cast<size_t>(k)] =
        e.antipodal_grasps >= 0 ? e.antipodal_grasps : options.grasp_check(e.model, e.content);
  });
  int eval = 0;
  for (size_t k = 0; k < set.objects.size(); ++k) {
    eval += set.objects[k].eval ? 1 : 0;
    std::printf("%s\n", EntryJson(set.objects[k], grasps[k]).dump().c_str());
  }
  const Json summary{{"dir", set.dir},
                     {"objects", set.objects.size()},
                     {"train", static_cast<int>(set.objects.size()) - eval},
                     {"eval", eval},
                     {"grasp_targets", set.grasp_targets.size()},
                     {"place_targets", set.place_targets.size()},
                     {"obstacles", set.obstacles.size()},
                     {"fingerprint", set.FingerprintHex()},
                     {"robot", robot.name()},
                     {"seconds", MsSince(t0) / 1000.0}};
  std::printf("%s\n", summary.dump().c_str());
  std::fflush(stdout);
}

void RunExport(const ObjectsCommandArgs& a) {
  if (a.format != "off" && a.format != "stl")
    throw InputError("--format " + a.format + ": expected off or stl");
  const std::vector<std::string> names = ExportProceduralObjects(a.dir, a.count, a.seed, "." + a.format);
  const Json line{
      {"out", a.dir}, {"objects", names.size()}, {"format", a.format}, {"seed", a.seed}, {"names", names}};
  std::printf("%s\n", line.dump().c_str());
  std::fflush(stdout);
}

}  // namespace

Runner AddObjectsCommand(CLI::App& app) {
  auto a = std::make_shared<ObjectsCommandArgs>();
  CLI::App* cmd =
      app.add_subcommand("objects", "object sets (folders of meshes for --objects): check, export");
  cmd->require_subcommand(1);
  CLI::App* check = cmd->add_subcommand(
      "check", "per object: watertight, volume, parts, size, graspable, container, resting");
  check->add_option("dir", a->dir, "the object set's folder")->required();
  check->add_option("--objects-scale", a->scale, "multiplies every object's scale")->capture_default_str();
  check->add_option("--threads", a->threads, "objects checked in parallel (0 = every core)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1024));
  AddRobotOptions(check, &a->robot);
  CLI::App* exp = cmd->add_subcommand("export", "write procedural objects as an object set (mesh files)");
  exp->add_option("dir", a->dir, "output folder (new or empty)")->required();
  exp->add_option("--count", a->count, "objects (the procedural kinds in turn)")
      ->capture_default_str()
      ->check(CLI::Range(1, 10000));
  exp->add_option("--seed", a->seed, "dimensions' seed")->capture_default_str();
  exp->add_option("--format", a->format, "off or stl")->capture_default_str();
  return [a, check] {
    if (check->parsed())
      RunCheck(*a);
    else
      RunExport(*a);
  };
}

}  // namespace wts::cli
