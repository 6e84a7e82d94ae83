#pragma once
// The settings `wts eval --method ours` and `wts demo` run the paper's method with when no flag says
// otherwise: OursOptions' (methods/ours.h), with a wall-clock safety limit of kOursMaxTimeS per local solve.
#include <string>

#include <CLI/CLI.hpp>

#include "core/error.h"
#include "experiments/flag_checks.h"
#include "methods/ours.h"
#include "optimize/multi_start.h"

namespace wts::cli {

// s per start: a safety net only. The budget of a solve is the solver's iteration limit (Ipopt 100, Ceres 500
// over its rounds), which no table episode reached in 0.5 s even with 3-5 runs on 2 cores; a wall-clock limit
// that binds makes the episode depend on the machine's load (with 0.5 s and a niced run beside two
// collections, 2 of 50 place env 6 starts differed).
inline constexpr double kOursMaxTimeS = 5.0;

inline OursOptions CliOursOptions() {
  OursOptions o;
  o.optimizer.ipopt.max_time_s = kOursMaxTimeS;
  o.optimizer.ceres.max_time_s = kOursMaxTimeS;
  return o;
}

// The --method ours flags shared by `wts eval` and `wts view --results` (which must re-run an episode exactly
// as eval ran it). Their defaults are the commands' (CliOursOptions).
struct OursFlags {
  std::string solver;  // ipopt | ceres | none (ranking only: the best-scoring drawn start)
  int starts = 0, candidates = 0;
  double max_time = 0, start_radius = 0;  // s per start; rad (0 = no trust region)
  bool no_fallback = false;
};

// The flags' defaults: CliOursOptions'.
inline OursFlags DefaultOursFlags() {
  const OursOptions o = CliOursOptions();
  return OursFlags{ToString(o.optimizer.solver), o.starts,       o.candidates,
                   o.optimizer.ipopt.max_time_s, o.start_radius, !o.fallback_to_start};
}

// Registers --solver, --starts, --candidates, --no-fallback, --max-time and --start-radius on `cmd`, each
// help text after `prefix` (e.g. "ours: " where other methods share the command).
inline void AddOursFlags(CLI::App* cmd, OursFlags* f, const std::string& prefix = "") {
  cmd->add_option("--solver", f->solver,
                  prefix +
                      "ipopt (the paper's) | ceres | none (no optimisation: the best-scoring of "
                      "--candidates drawn starts)")
      ->capture_default_str();
  cmd->add_option("--starts", f->starts, prefix + "viewing configurations optimised from")
      ->capture_default_str()
      ->check(CLI::Range(1, 100));
  cmd->add_option("--candidates", f->candidates,
                  prefix +
                      "viewing configurations drawn and scored; the --starts best are optimised (= "
                      "--starts: the paper's)")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  cmd->add_flag("--no-fallback", f->no_fallback,
                prefix + "no optimised start usable = no start (default: the best-scoring drawn start)");
  cmd->add_option(
         "--max-time", f->max_time,
         prefix + "wall-clock safety limit per start (s); the budget is the solver's iteration limit")
      ->capture_default_str()
      ->check(RealIn(0, 3600, "(]", "seconds"));
  cmd->add_option("--start-radius", f->start_radius,
                  prefix + "trust region, rad: each joint stays within this of its start (0 = none)")
      ->capture_default_str()
      ->check(RealIn(0, 10, "[]", "rad (0 = no trust region)"));
}

// OursOptions of the flags. Throws InputError naming the flag (each flag's own range is checked by its
// validator; here the rules between flags and OursOptions::IsValid).
inline OursOptions OursOptionsOf(const OursFlags& f) {
  OursOptions o;
  if (f.solver == "none")
    o.optimize = false;
  else
    o.optimizer.solver = ParseStartSolverType(f.solver);  // InputError naming the value
  if (f.candidates < f.starts)
    throw InputError("--candidates " + std::to_string(f.candidates) + ": expected --starts (" +
                     std::to_string(f.starts) + ")..1000");
  o.starts = f.starts;
  o.candidates = f.candidates;
  o.start_radius = f.start_radius;
  o.fallback_to_start = !f.no_fallback;
  o.optimizer.ipopt.max_time_s = f.max_time;
  o.optimizer.ceres.max_time_s = f.max_time;
  std::string why;
  if (!o.IsValid(&why)) throw InputError("--method ours: " + why);
  return o;
}

}  // namespace wts::cli
