// One training scene: what the affordance model sees and the labelled configurations rolled out in it.
#pragma once

#include <string>
#include <vector>

#include "learning/model.h"

namespace wts::learning {

struct TrainScene {
  std::string name;                       // for messages, e.g. "a.h5:/scenes/000003"
  SceneClouds<float> clouds;              // target (N_t >= 1, 3), obstacle (N_o, 3), robot base frame
  std::vector<RobotInput<float>> robots;  // (S)
  std::vector<float> labels;              // (S), 0 or 1
  // (S) or empty (= all false): true for a sample not drawn from the viewing sampler (the dataset's extra
  // facing-away negatives). Such samples train as any other; the within-scene ranking metrics leave them out,
  // since at deployment the candidates all come from the viewing sampler.
  std::vector<bool> extra;
};

}  // namespace wts::learning
