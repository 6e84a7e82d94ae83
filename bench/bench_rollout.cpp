// Rollout throughput: how many skill rollouts per second one core runs (goal: >= 5 per second per
// core in env 4), and what the rollouts' outcomes are. A measurement, not a test.
//   ./build/default/bench/bench_rollout                      # env 4, grasp and place, 100 rollouts each
//   ./build/default/bench/bench_rollout --env=1 --rollouts=50 --verbose
// Per task: the median and p90 wall time of one rollout (Executor::RunSkill: the 30 Hz loop with a wrist
// render per step, collision monitoring, the arm lift and the Bullet judge), the end-to-end collection rate
// (CollectScene: scene generation, observation, start sampling, rollouts, extra negatives) and the outcome
// counts. Single thread (collection parallelises over scenes, one per core).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "core/rng.h"
#include "core/stopwatch.h"
#include "geometry/scene.h"
#include "sim/episode.h"

namespace {

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(p * (v.size() - 1) + 0.5))];
}

}  // namespace

int main(int argc, char** argv) {
  int env = 4, rollouts = 100, configs = 10;
  bool verbose = false;
  std::string only;
  for (int i = 1; i < argc; ++i) {
    if (std::strncmp(argv[i], "--env=", 6) == 0)
      env = std::atoi(argv[i] + 6);
    else if (std::strncmp(argv[i], "--rollouts=", 11) == 0)
      rollouts = std::atoi(argv[i] + 11);
    else if (std::strncmp(argv[i], "--configs=", 10) == 0)
      configs = std::atoi(argv[i] + 10);
    else if (std::strncmp(argv[i], "--task=", 7) == 0)
      only = argv[i] + 7;
    else if (std::strcmp(argv[i], "--verbose") == 0)
      verbose = true;
    else {
      std::fprintf(stderr, "bench_rollout: unknown argument %s\n", argv[i]);
      return 2;
    }
  }
  wts::RobotModel model = wts::RobotModel::Shipped("sawyer");
  model.X_WB = wts::RobotBasePose();
  std::printf("env %d, %d rollouts per task, %d start configurations per scene, 1 thread\n", env, rollouts,
              configs);
  std::printf("%-6s %9s %9s %12s %14s %9s  %s\n", "task", "median_ms", "p90_ms", "rollouts/s", "collect_r/s",
              "success", "outcomes");
  for (const wts::Task task : {wts::Task::Grasp, wts::Task::Place}) {
    if (!only.empty() && only != wts::ToString(task)) continue;
    wts::CollectOptions options;
    options.episode = wts::DefaultEpisodeOptions(env, task);
    options.configs_per_scene = configs;
    options.extra_negative_fraction = 0.0;
    std::vector<double> per_rollout;
    std::map<std::string, int> outcomes;
    int done = 0, success = 0;
    double collect_ms = 0;
    size_t collected = 0;
    for (int scene_index = 0; done < rollouts; ++scene_index) {
      // The whole collection step, timed end to end...
      const auto t0 = std::chrono::steady_clock::now();
      const wts::SceneRecord record = wts::CollectScene(model, options, 0, scene_index);
      collect_ms += wts::MsSince(t0);
      collected += record.samples.size();
      // ...and each rollout alone (same scene and starts, rerun in isolation).
      const wts::Scene scene = wts::GenerateScene(options.episode.env, record.scene_seed);
      const wts::TrueWorld world(scene);
      const wts::HeldObject held = wts::DefaultHeld();
      wts::RobotModel task_model = model;
      if (task == wts::Task::Place) task_model.SetFingerOpening(held.width);
      wts::Executor executor(task_model, world, task, task == wts::Task::Place ? &held : nullptr,
                             options.episode.execution);
      wts::ScriptedSkillOptions so = options.episode.skill;
      std::unique_ptr<wts::Skill> skill;
      if (task == wts::Task::Grasp) {
        skill = wts::MakeScriptedGraspSkill(so);
      } else {
        so.held_bounds_T = wts::HeldBoundsT(held);
        skill = wts::MakeScriptedPlaceSkill(so);
      }
      for (size_t j = 0; j < record.samples.size() && done < rollouts; ++j, ++done) {
        const auto t1 = std::chrono::steady_clock::now();
        const wts::StageResult run = executor.RunSkill(*skill, record.samples[j].q, wts::StreamKey({7, j}));
        per_rollout.push_back(wts::MsSince(t1));
        success += run.ok;
        ++outcomes[run.ok ? "success" : run.reason];
        if (verbose && run.reason.rfind("self_collision", 0) == 0) {
          std::printf("    q_start");
          for (int i = 0; i < record.samples[j].q.size(); ++i) std::printf(" %.3f", record.samples[j].q[i]);
          std::printf("\n    q_final");
          for (int i = 0; i < run.q_final.size(); ++i) std::printf(" %.3f", run.q_final[i]);
          std::printf("\n");
        }
        if (verbose)
          std::printf("  scene %d (%s) start %zu: %s (%d steps, %.1f ms, judge %.1f ms)\n", scene_index,
                      scene.objects[1].kind.c_str(), j, run.ok ? "success" : run.reason.c_str(), run.steps,
                      per_rollout.back(), run.judge_ms);
      }
      if (scene_index > 50 * rollouts) break;  // no starts at all: give up
    }
    std::string counts;
    for (const auto& [reason, n] : outcomes) counts += reason + "=" + std::to_string(n) + " ";
    const double median = Percentile(per_rollout, 0.5);
    std::printf("%-6s %9.1f %9.1f %12.2f %14.2f %9.2f  %s\n", wts::ToString(task), median,
                Percentile(per_rollout, 0.9), median > 0 ? 1000.0 / median : 0.0,
                collect_ms > 0 ? 1000.0 * static_cast<double>(collected) / collect_ms : 0.0,
                done ? static_cast<double>(success) / done : 0.0, counts.c_str());
  }
  return 0;
}
