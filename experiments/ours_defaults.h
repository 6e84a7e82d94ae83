#pragma once
// The settings `wts eval --method ours` and `wts demo` run the paper's method with when no flag says
// otherwise: OursOptions' (methods/ours.h), with a wall-clock safety limit of kOursMaxTimeS per local solve.
#include "methods/ours.h"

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

}  // namespace wts::cli
