#pragma once
// The carry as a task-parameterised GMM (learning/tpgmm.hpp) from segmented demonstrations to several goals
// (docs/goals.md). Each demonstration's carry data (x, y, dx, dy) [m, m, m/s, m/s] at the training rate gets two
// frames: the start pose (the carry's first sample, heading 0: the task frame's axes) and the goal pose (the
// carry's last sample, heading = the direction of approach start -> goal). These are the frames the reproduction
// builds under a live goal (control/reproduction.cpp rebuildTpCarry), so training and reproduction agree.
#include <cstdint>
#include <vector>

#include "cocarry/learning/tpgmm.hpp"
#include "cocarry/lfd/demonstration.hpp"
#include "cocarry/lfd/segmentation.hpp"

namespace cocarry::lfd {

struct TpCarryOptions {
  int k = 6;                     ///< components
  double sample_rate_hz = 20.0;  ///< carry data rate [Hz] (the TP-GMM's EM runs on P = 2 stacked frames)
  std::uint64_t seed = 1;
  std::int64_t version = 0;
  learning::TpGmmFitOptions fit;  ///< num_components and seed are overridden
  void validate() const;          ///< throws InputError naming the field
};

/// The start and goal frames of one carry segment's data (rows x, y, dx, dy).
std::vector<learning::TpFrame> carryFrames(const Eigen::MatrixXd& carry_data);

/// Fits the TP carry model (stage kStageCarry, inputs x, y, outputs dx, dy). Throws InputError for mismatched sizes,
/// fewer than 2 demonstrations (a goal frame needs goals that differ) or too few samples for K.
learning::TpGmmModel trainTpCarry(const std::vector<Demonstration>& demos, const std::vector<Segments>& segments,
                                  const TpCarryOptions& options);

}  // namespace cocarry::lfd
