// An episode as the renderer needs it: the MuJoCo configuration and the network's activity at every
// rendered instant. The MuJoCo plant fills it from its substeps (docs/method.md §7: frames come
// from the substeps at a frame rate of simulated time, not from the 0.1 s control steps); the
// renderer replays it and never drives the learner.
#pragma once

#include <Eigen/Dense>
#include <string>
#include <vector>

namespace epinet {

struct RecordedFrame {
  double time = 0.0;     // simulated time within the episode (s)
  Eigen::VectorXd qpos;  // mjData.qpos, full model configuration
  Eigen::VectorXd x;     // network activity x ∈ R^n (held in C++)
};

struct RecordedEpisode {
  std::string title;              // e.g. "episode 3" or "learned policy"
  int k = -1;                     // learning episode index, −1 if not from learning
  std::vector<int> lesion;        // lesioned units (drawn greyed out)
  std::vector<RecordedFrame> frames;
};

}  // namespace epinet
