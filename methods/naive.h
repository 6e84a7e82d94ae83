#pragma once
// The Naive method of the paper (Table 2): where the skill starts is not learned.
#include "sim/episode.h"

namespace wts {

// Naive (paper, Table 2): a random configuration with the wrist camera facing the perceived target, free in
// the perceived world (planner margin included).
StartChoice SelectNaive(const MethodInput& input);

}  // namespace wts
