#pragma once
// Task-parameterised Gaussian mixture models (TP-GMM; Calinon, "A tutorial on task-parameterized movement
// learning and retrieval", Intelligent Service Robotics 9(1), 2016).
//
// P frames {A_j, b_j} are known per demonstration (for the carry: the start pose and the goal pose). A
// task-frame datapoint xi is seen in frame j as X^(j) = A_j^-1 (xi - b_j). Training is one EM over the
// frame-stacked data [X^(1); ...; X^(P)] (learning/gmm.hpp's fitGmm): with block-diagonal covariances (the
// default, one block per frame) its E-step responsibility is pi_i prod_j N(X^(j) | mu_i^(j), Sigma_i^(j)),
// exactly the TP-GMM's; with full covariances it is the joint-stacked variant (cross-frame covariances are
// estimated at training and dropped at reproduction).
// Reproduction under new frames: each component becomes the product of its frames' Gaussians mapped to the
// task frame,
//   Sigma_i = ( sum_j (A_j Sigma_i^(j) A_j^T)^-1 )^-1,   mu_i = Sigma_i sum_j (A_j Sigma_i^(j) A_j^T)^-1 (A_j mu_i^(j)
//   + b_j),
// an ordinary GmmModel on which GMR (learning/gmr.hpp) gives the command.
//
// Conventions as gmm.hpp: data N x D, one sample per row, original units.
#include <Eigen/Dense>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cocarry/learning/gmm.hpp"

namespace cocarry::learning {

/// An affine frame: task = A * local + b. A is D x D invertible, b has size D.
struct TpFrame {
  Eigen::MatrixXd A;
  Eigen::VectorXd b;
};

/// The frame of a planar pose for data [x, y, dx, dy] (positions [m], velocities [m/s]): origin p [m],
/// heading theta [rad] about z. A = blockdiag(R(theta), R(theta)), b = [p; 0, 0] (velocities rotate, do not
/// translate).
TpFrame planarPoseFrame(const Eigen::Vector2d& p, double theta);

/// Data (N x D, task frame) seen in the frame: rows X = A^-1 (xi - b). Throws InputError on size mismatch or
/// a singular A.
Eigen::MatrixXd toFrame(const TpFrame& frame, const Eigen::MatrixXd& data);
/// Inverse of toFrame: rows xi = A X + b.
Eigen::MatrixXd fromFrame(const TpFrame& frame, const Eigen::MatrixXd& local);

/// Product of Gaussians N(means[j], covs[j]) (unnormalised): Sigma = (sum Sigma_j^-1)^-1,
/// mu = Sigma sum Sigma_j^-1 mu_j. Throws InputError if empty, sizes differ or a covariance is not SPD.
struct Gaussian {
  Eigen::VectorXd mean;
  Eigen::MatrixXd cov;
};
Gaussian gaussianProduct(const std::vector<Eigen::VectorXd>& means, const std::vector<Eigen::MatrixXd>& covs);

/// A trained TP-GMM: K components, each with one Gaussian per frame (in that frame's coordinates).
struct TpGmmModel {
  std::vector<std::string> dim_names;  ///< D names of the task-frame data, e.g. "x", "y", "dx", "dy"
  std::vector<std::string> dim_units;  ///< D units, e.g. "m", "m", "m/s", "m/s"
  Eigen::VectorXd priors;              ///< K mixing weights, sum 1 [-]
  /// means[i][j]: component i in frame j, size D [dim_units]; covariances[i][j] D x D SPD [dim_units^2].
  std::vector<std::vector<Eigen::VectorXd>> means;
  std::vector<std::vector<Eigen::MatrixXd>> covariances;
  std::vector<int> inputs;   ///< GMR input dims (e.g. x, y)
  std::vector<int> outputs;  ///< GMR output dims (e.g. dx, dy)
  int stage = kStageIdle;
  std::int64_t version = 0;
  int num_demonstrations = 0;
  double mean_log_likelihood = 0.0;  ///< of the stacked training data [nats/sample]

  int dim() const { return static_cast<int>(dim_names.size()); }
  int numComponents() const { return static_cast<int>(priors.size()); }
  int numFrames() const { return means.empty() ? 0 : static_cast<int>(means[0].size()); }
  /// Sizes, finiteness, priors (>= 0, sum 1), covariances SPD, index sets. Throws ModelError naming the field.
  void validate() const;
};

/// One demonstration: its samples (N x D, task frame) and its P frames.
struct TpDemo {
  Eigen::MatrixXd data;
  std::vector<TpFrame> frames;
};

struct TpGmmFitOptions {
  GmmFitOptions gmm;               ///< num_components, seed, restarts...; covariance_blocks is set by fitTpGmm
  bool independent_frames = true;  ///< block-diagonal (true TP-GMM EM) or full joint-stacked covariances
  /// Added to every frame covariance's diagonal after the fit [dim_units^2]: a direction in which all
  /// demonstrations agree exactly in a frame (a straight approach has no sideways motion in the goal frame) has
  /// a variance at rounding level there, and the frame's precision would then be unbounded in the product.
  /// 1e-6 = (1 mm)^2 and (1 mm/s)^2: below what a demonstrator repeats, so it changes no real fit.
  double min_variance = 1e-6;
};

struct TpGmmFitResult {
  TpGmmModel model;
  GmmFitStatus status;  ///< of the stacked fit
};

/// Frame-stacked data of the demonstrations: rows [X^(1), ..., X^(P)] (N_total x P*D).
Eigen::MatrixXd stackFrames(const std::vector<TpDemo>& demos);

/// Fits a TP-GMM. All demos need the same D and the same number P >= 1 of frames. Throws InputError.
TpGmmFitResult fitTpGmm(const std::vector<TpDemo>& demos, const TpGmmFitOptions& options,
                        const std::vector<std::string>& names = {}, const std::vector<std::string>& units = {});

/// The task-frame GMM of the model under the frames (one per model frame): per component the product of the
/// frames' Gaussians mapped by the frames. Its norm_offset/scale are 0/1, inputs/outputs/stage/version copied.
/// Throws InputError on a frame count or size mismatch.
GmmModel tpGmmProduct(const TpGmmModel& model, const std::vector<TpFrame>& frames);

/// JSON {"format": "cocarry-tpgmm", "format_version": 1, ...}; doubles round-trip exactly.
inline constexpr const char* kTpModelFormat = "cocarry-tpgmm";
inline constexpr int kTpModelFormatVersion = 1;
nlohmann::json tpModelToJson(const TpGmmModel& model);
TpGmmModel tpModelFromJson(const nlohmann::json& j);
void saveTpModel(const TpGmmModel& model, const std::string& path);
TpGmmModel loadTpModel(const std::string& path);

}  // namespace cocarry::learning
