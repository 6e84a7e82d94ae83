#pragma once
// Subcommands of the `wts` program. Each registers its options on the CLI11 app and returns a runner that
// is called after parsing; runners throw InputError (bad input) or IoError (a file that cannot be read or
// written), which main() turns into one line on stderr and exit code 2 or 3.
#include <functional>

#include <CLI/CLI.hpp>

#include "core/parallel_for.h"

namespace wts::cli {

using wts::ParallelFor;
using wts::ResolveThreads;

using Runner = std::function<void()>;

Runner AddSceneCommand(CLI::App& app);
Runner AddRobotCommand(CLI::App& app);
Runner AddPlanCommand(CLI::App& app);
Runner AddViewsCommand(CLI::App& app);
Runner AddCollectCommand(CLI::App& app);  // wts collect: training rollouts -> HDF5 dataset
Runner AddEvalCommand(CLI::App& app);     // wts eval: evaluation episodes -> JSON lines
Runner AddTrainCommand(CLI::App& app);    // wts train: rollout datasets -> affordance model checkpoint
Runner AddScoreCommand(
    CLI::App& app);  // wts score: one configuration in a scene folder -> logit, d logit / d q
Runner AddMergeCommand(CLI::App& app);  // wts merge: shard outputs of collect (.h5) or eval (.jsonl) -> one
Runner AddDemosCommand(CLI::App& app);  // wts demos: expert demonstrations for behaviour cloning -> HDF5
Runner AddTrainPolicyCommand(CLI::App& app);  // wts train-policy: demonstrations -> a BC skill's policy
Runner AddDemoCommand(CLI::App& app);     // wts demo: one episode of the paper's method, its files and report
Runner AddMetricsCommand(CLI::App& app);  // wts metrics: checkpoints on held-out datasets -> ranking metrics
Runner AddViewCommand(CLI::App& app);     // wts view: a scene, demo or eval episode -> one HTML page
Runner AddObjectsCommand(CLI::App& app);  // wts objects check|export: object sets (folders of meshes)
Runner AddStartCommand(CLI::App& app);  // wts start: a recorded observation -> the chosen start and its plan
Runner AddCeilingCommand(CLI::App& app);  // wts ceiling: the best of N starts per eval episode, replayed

}  // namespace wts::cli
