#pragma once
// --objects DIR [--objects-split train|eval|all] [--objects-scale S] [--objects-use targets|obstacles|both]
// (scene, collect, eval, demo): targets and/or obstacles drawn from a folder of object meshes
// (geometry/object_set.h) instead of the procedural kinds. The set is loaded once per run, its grasp targets
// checked with the gripper of the run's robot (sim/scene_validation.h CountTableGrasps), and shared read-only
// by every scene (EnvSpec::objects). Runs record it as "object_set": {"fingerprint", "split", "use",
// "objects"} in the scene summary, the collect settings and the eval settings and summary.
#include <cstdio>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "geometry/object_set.h"
#include "robot/robot_source.h"
#include "sim/scene_validation.h"

namespace wts::cli {

struct ObjectsArgs {
  std::string dir;  // "" = the procedural objects only
  std::string split = "all";
  double scale = 1.0;
  std::string use = "both";
};

inline void AddObjectsOptions(CLI::App* cmd, ObjectsArgs* a) {
  cmd->add_option("--objects", a->dir,
                  "folder of object meshes: one .stl/.obj/.ply/.off file, or one sub-folder of convex parts, "
                  "per object (docs/cli.md)");
  cmd->add_option("--objects-split", a->split,
                  "train|eval|all: the set's objects used (eval: 1 in 5 by name hash, or eval.txt/train.txt)")
      ->capture_default_str();
  cmd->add_option("--objects-scale", a->scale,
                  "multiplies every object's scale (0.001: meshes in millimetres)")
      ->capture_default_str();
  cmd->add_option("--objects-use", a->use, "targets|obstacles|both: which objects the set provides")
      ->capture_default_str();
}

// The options of an object set loaded for `robot`'s gripper: its stroke, and the grasp oracle's check.
inline ObjectSetOptions ObjectSetOptionsFor(const RobotModel& robot, ObjectSplit split, double scale) {
  ObjectSetOptions options;
  options.split = split;
  options.scale = scale;
  const GraspOracleOptions grasp;
  options.max_grasp_width = robot.max_finger_opening() - 2.0 * grasp.clearance;
  options.grasp_check = [&robot, grasp](const ObjectModel& object, uint64_t key) {
    return CountTableGrasps(object, robot, key, grasp);
  };
  return options;
}

// The --objects-scale value, checked; errors name the flag.
inline double ObjectsScaleFlag(double scale) {
  if (!(scale > 0.0 && scale <= 1000.0)) {
    char text[32];
    std::snprintf(text, sizeof text, "%g", scale);
    throw InputError("--objects-scale " + std::string(text) + ": expected a scale in (0, 1000]");
  }
  return scale;
}

// Loads --objects into env->objects (nothing without it) and checks that the set serves the env and task.
// Errors name the flag, and the file for a bad one.
inline void UseObjectsFlag(const ObjectsArgs& a, const RobotSource& robot_source, EnvSpec* env) {
  const ObjectsArgs defaults;
  if (a.dir.empty()) {
    for (const auto& [set, flag] : {std::pair{a.split != defaults.split, "--objects-split"},
                                    std::pair{a.scale != defaults.scale, "--objects-scale"},
                                    std::pair{a.use != defaults.use, "--objects-use"}})
      if (set) throw InputError(std::string(flag) + ": only with --objects DIR");
    return;
  }
  ObjectSplit split;
  try {
    split = ParseObjectSplit(a.split);
  } catch (const InputError&) {
    throw InputError("--objects-split " + a.split + ": expected train, eval or all");
  }
  ObjectSetUse use;
  try {
    use = ParseObjectSetUse(a.use);
  } catch (const InputError&) {
    throw InputError("--objects-use " + a.use + ": expected targets, obstacles or both");
  }
  const double scale = ObjectsScaleFlag(a.scale);
  const RobotModel robot = LoadRobot(robot_source);
  try {
    env->objects =
        std::make_shared<const ObjectSet>(LoadObjectSet(a.dir, ObjectSetOptionsFor(robot, split, scale)));
  } catch (const InputError& e) {
    throw InputError(std::string("--objects: ") + e.what());
  }
  env->objects_use = use;
  std::string why;
  if (!env->IsValid(&why)) throw InputError("--objects: " + why);
}

// The record of the set in settings and summaries (`with_dir`: also its folder, for people); null without
// one.
inline nlohmann::ordered_json ObjectSetJson(const EnvSpec& env, bool with_dir = false) {
  if (!env.objects) return nullptr;
  const ObjectSet& set = *env.objects;
  nlohmann::ordered_json j;
  if (with_dir) j["dir"] = set.dir;
  j["fingerprint"] = set.FingerprintHex();
  j["split"] = ToString(set.split);
  j["use"] = ToString(env.objects_use);
  j["objects"] = set.objects.size();
  if (with_dir) {
    j["grasp_targets"] = set.grasp_targets.size();
    j["place_targets"] = set.place_targets.size();
    j["obstacles"] = set.obstacles.size();
  }
  return j;
}

// Adds "object_set" to a JSON object (nothing without a set).
inline void AddObjectSetJson(const EnvSpec& env, nlohmann::ordered_json* j, bool with_dir = false) {
  if (env.objects) (*j)["object_set"] = ObjectSetJson(env, with_dir);
}

// A settings JSON object's text with "object_set" appended (unchanged without a set): datasets made without a
// set keep their settings byte for byte.
inline std::string WithObjectSetSettings(const std::string& settings_json, const EnvSpec& env) {
  if (!env.objects) return settings_json;
  if (settings_json.size() < 2 || settings_json.back() != '}')
    throw InternalError("WithObjectSetSettings: not a JSON object: " + settings_json);
  const bool empty = settings_json.find_first_not_of(" \t\n", 1) == settings_json.size() - 1;
  return settings_json.substr(0, settings_json.size() - 1) + (empty ? "" : ",") +
         "\"object_set\":" + ObjectSetJson(env).dump() + "}";
}

}  // namespace wts::cli
