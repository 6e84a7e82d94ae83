#pragma once
// Subcommands of the `wts` program. Each registers its options on the CLI11 app and returns a runner that
// is called after parsing; runners throw InputError / IoError for bad input, which main() turns into one
// line on stderr and exit code 2.
#include <functional>

#include <CLI/CLI.hpp>

namespace wts::cli {

using Runner = std::function<void()>;

Runner AddSceneCommand(CLI::App& app);
Runner AddRobotCommand(CLI::App& app);
Runner AddPlanCommand(CLI::App& app);
Runner AddViewsCommand(CLI::App& app);

}  // namespace wts::cli
