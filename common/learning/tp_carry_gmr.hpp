#pragma once
// GMR of a planar TP carry (learning/tpgmm.hpp: data [x, y, dx, dy], two planar pose frames: start and goal) that
// is rebuilt under moved frames WITHOUT heap allocation, so that the 1 kHz control loop can follow a moving goal on
// every tick (a continuously changing product, no rebuild steps).
//
// Same mathematics as tpGmmProduct + Gmr (tested equal): per component i and frame j, with A_j = blockdiag(R_j, R_j)
// orthogonal, the frame's precision in the task frame is Lambda_ij = A_j Sigma_ij^-1 A_j^T (Sigma_ij^-1 factorised
// once at construction), the product Sigma_i = (sum_j Lambda_ij)^-1, mu_i = Sigma_i sum_j Lambda_ij (A_j mu_ij + b_j);
// then GMR (x, y) -> (dx, dy) with the input covariances widened by input_noise_std^2 and the far-query fallback as in
// learning/gmr.hpp. All storage is fixed-size Eigen types in vectors sized at construction.
#include <Eigen/Dense>
#include <vector>

#include "cocarry/learning/gmr.hpp"
#include "cocarry/learning/tpgmm.hpp"

namespace cocarry::learning {

class TpCarryGmr {
 public:
  /// `model`: D = 4, P = 2 frames, inputs {0, 1}, outputs {2, 3}. Throws ModelError otherwise (or if a frame
  /// covariance is not SPD).
  TpCarryGmr(const TpGmmModel& model, const WeightOptions& options = {});
  /// Rebuilds the product under the frames (start pose, goal pose). No allocation. Throws ModelError on non-finite
  /// frames (the product of SPD matrices is SPD: never otherwise).
  void setFrames(const Eigen::Vector2d& start, double start_heading, const Eigen::Vector2d& goal, double goal_heading);
  /// Conditional mean velocity at position x [m] -> v [m/s]. No allocation.
  QueryInfo queryMean(const Eigen::Vector2d& x, Eigen::Vector2d& v) const;
  int numComponents() const { return static_cast<int>(comp_.size()); }

 private:
  struct Local {  // component i in frame j (local coordinates)
    Eigen::Matrix4d precision;
    Eigen::Vector4d mean;
  };
  struct Component {  // component i under the current frames, as GMR needs it
    Eigen::Vector2d mu_in;
    Eigen::Matrix2d chol;  // lower Cholesky factor of Sigma_II + noise^2 I
    Eigen::Matrix2d a;     // Sigma_OI (Sigma_II + noise^2 I)^-1
    Eigen::Vector2d b;     // mu_O - a mu_I
    double log_norm = 0, log_prior = 0;
  };
  std::vector<Local> start_, goal_;
  std::vector<Component> comp_;
  double noise_var_ = 0, fallback_log_ = 0;
};

}  // namespace cocarry::learning
