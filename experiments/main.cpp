// wts: Where To Start? -- command-line entry point. See README.md for the tour.
#include <cstdio>
#include <iostream>
#include <map>
#include <string>

#include "core/error.h"
#include "core/mpi.h"
#include "experiments/commands.h"

namespace {

// Under mpirun a failing rank stops every rank (the others would wait for it at the next collective call).
int Exit(int code) {
  if (wts::mpi::Distributed() && code != 0) wts::mpi::Abort(code);
  wts::mpi::Finalize();
  return code;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    wts::mpi::Init(&argc, &argv);
  } catch (const std::exception& e) {
    std::cerr << "wts: error: " << e.what() << "\n";
    return 3;
  }
  CLI::App app{"wts: learn where to start simple skills in cluttered scenes (Vosylius & Johns, CoRL 2022)"};
  app.require_subcommand(1);
  std::map<std::string, wts::cli::Runner> runners;
  runners["scene"] = wts::cli::AddSceneCommand(app);
  runners["robot"] = wts::cli::AddRobotCommand(app);
  runners["plan"] = wts::cli::AddPlanCommand(app);
  runners["views"] = wts::cli::AddViewsCommand(app);
  runners["collect"] = wts::cli::AddCollectCommand(app);
  runners["eval"] = wts::cli::AddEvalCommand(app);
  runners["train"] = wts::cli::AddTrainCommand(app);
  runners["score"] = wts::cli::AddScoreCommand(app);
  runners["metrics"] = wts::cli::AddMetricsCommand(app);
  runners["merge"] = wts::cli::AddMergeCommand(app);
  runners["demos"] = wts::cli::AddDemosCommand(app);
  runners["train-policy"] = wts::cli::AddTrainPolicyCommand(app);
  runners["demo"] = wts::cli::AddDemoCommand(app);
  runners["view"] = wts::cli::AddViewCommand(app);
  runners["objects"] = wts::cli::AddObjectsCommand(app);
  runners["start"] = wts::cli::AddStartCommand(app);
  runners["ceiling"] = wts::cli::AddCeilingCommand(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return Exit(app.exit(e));
  } catch (const CLI::CallForAllHelp& e) {
    return Exit(app.exit(e));
  } catch (const CLI::ParseError& e) {
    std::cerr << "wts: error: " << e.what() << "\n";
    return Exit(2);
  }
  for (CLI::App* sub : app.get_subcommands()) {
    const std::string where = wts::mpi::Distributed() ? " (" + wts::mpi::RankLabel() + ")" : "";
    try {
      const std::string name = sub->get_name();
      if (wts::mpi::Distributed() && name != "collect" && name != "eval" && name != "train")
        throw wts::InputError("mpirun: only collect, eval and train run on more than one process, not " +
                              name);
      runners.at(name)();
    } catch (const wts::InputError& e) {
      std::cerr << "wts " << sub->get_name() << where << ": error: " << e.what() << "\n";
      return Exit(2);
    } catch (const wts::IoError& e) {
      std::cerr << "wts " << sub->get_name() << where << ": error: " << e.what() << "\n";
      return Exit(3);
    } catch (const std::exception& e) {
      std::cerr << "wts " << sub->get_name() << where << ": failed: " << e.what() << "\n";
      return Exit(1);
    }
  }
  return Exit(0);
}
