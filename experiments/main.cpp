// wts: Where To Start? -- command-line entry point. See README.md for the tour.
#include <cstdio>
#include <iostream>
#include <map>
#include <string>

#include "core/error.h"
#include "experiments/commands.h"

int main(int argc, char** argv) {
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
  runners["demo"] = wts::cli::AddDemoCommand(app);
  runners["view"] = wts::cli::AddViewCommand(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "wts: error: " << e.what() << "\n";
    return 2;
  }
  for (CLI::App* sub : app.get_subcommands()) {
    try {
      runners.at(sub->get_name())();
    } catch (const wts::InputError& e) {
      std::cerr << "wts " << sub->get_name() << ": error: " << e.what() << "\n";
      return 2;
    } catch (const wts::IoError& e) {
      std::cerr << "wts " << sub->get_name() << ": error: " << e.what() << "\n";
      return 3;
    } catch (const std::exception& e) {
      std::cerr << "wts " << sub->get_name() << ": failed: " << e.what() << "\n";
      return 1;
    }
  }
  return 0;
}
