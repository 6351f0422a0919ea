#pragma once
// Training of the three stage models from segmented demonstrations (the paper's section III-B):
//  - lift and lower: a GMM over (z [m], dz [m/s], f_z [N]) (inputs {0}: the position dim of the weights; outputs
//    {2}: the force dim) and one stiffness per component, K_k, from (non-negative) least squares on
//    f_z = sum_k w_k(z) (mu_k^f + K_k (mu_k^z - z)) (learning::estimateStiffness, eq. (9)-(10); mu_k^f = 0 with
//    TrainOptions::impedance_form = the paper's), f_z = demonstrator force;
//  - carry: a GMM over (x, y, dx, dy) [m, m, m/s, m/s], inputs {0, 1}, outputs {2, 3} (GMR position -> velocity).
// Each model also carries target (mean stage end point over the demonstrations, task frame), start (mean start
// point), duration_s (longest demonstration of the stage), num_demonstrations, version and stage.
#include <cstdint>
#include <string>
#include <vector>

#include "cocarry/learning/gmm.hpp"
#include "cocarry/lfd/demonstration.hpp"
#include "cocarry/lfd/segmentation.hpp"

namespace cocarry::lfd {

struct TrainOptions {
  int k_lift = 10, k_carry = 12, k_lower = 10;  ///< components per stage (ignored with use_bic)
  bool use_bic = false;                         ///< choose K per stage by BIC over [bic_k_min, bic_k_max]
  int bic_k_min = 2, bic_k_max = 15;
  std::uint64_t seed = 1;              ///< GMM fitting seed (stage s uses seed + s)
  double sample_rate_hz = 100.0;       ///< training data rate: the 1 kHz stream is downsampled [Hz]
  std::int64_t version = 0;            ///< model set version written into every model
  int min_samples_per_component = 5;   ///< a stage needs >= this * K training samples
  learning::GmmFitOptions base;        ///< EM options (num_components and seed are overridden)
  bool stiffness_non_negative = true;  ///< NNLS (K_k >= 0) or unconstrained least squares
  /// Impedance form of lifting/lowering: learning::kImpedanceBiased (default: the components' mean force as a
  /// feed-forward, so the learned force can support the load) or learning::kImpedancePaper (eq. 9 as printed).
  int impedance_form = learning::kImpedanceBiased;
  void validate() const;  ///< throws InputError naming the field
};

struct StageReport {
  std::string stage;  ///< "lift", "carry", "lower"
  int stage_code = 0;
  int demonstrations = 0;
  int samples = 0;                      ///< training samples after downsampling
  int k = 0;                            ///< components used
  std::vector<learning::BicEntry> bic;  ///< BIC table (use_bic only)
  bool converged = false;
  int iterations = 0;
  double mean_log_likelihood = 0.0;  ///< [nats/sample]
  double fit_time_s = 0.0;           ///< wall time of this stage's fitting (BIC sweep included) [s]
  double duration_s = 0.0;           ///< longest demonstration of the stage [s]
  double mean_duration_s = 0.0;
  Eigen::Vector3d start = Eigen::Vector3d::Zero(), target = Eigen::Vector3d::Zero();
  // Lift / lower: stiffness estimation and the reproduced force f_s(z) vs the demonstrator's f_z on the data.
  double stiffness_condition_number = 0.0;
  int stiffness_rank = 0;
  double stiffness_residual_rms = 0.0;  ///< [N]
  int stiffness_clamped = 0;
  double force_mae = 0.0;          ///< [N]
  double force_max_abs = 0.0;      ///< max |f_z| of the training data [N]
  double force_mae_percent = 0.0;  ///< 100 * force_mae / force_max_abs [%]
  // Carry: GMR velocity vs the demonstrated horizontal velocity on the training data.
  double velocity_mae = 0.0;          ///< mean over both axes [m/s]
  double velocity_max_abs = 0.0;      ///< max |component| [m/s]
  double velocity_mae_percent = 0.0;  ///< [%] of velocity_max_abs
  double max_speed = 0.0;             ///< max horizontal speed of the training data [m/s]
};

struct TrainReport {
  std::vector<StageReport> stages;  ///< lift, carry, lower
  std::vector<std::string> sources;
  std::vector<Segments> segments;
  TrainOptions options;
  double total_time_s = 0.0;  ///< wall time of trainStages [s]
};

struct TrainResult {
  learning::GmmModel lift, carry, lower;
  TrainReport report;
};

/// Trains the three stage models. demos[i] is segmented by segments[i] (same size). Throws InputError for
/// mismatched sizes, a segment outside its demonstration's time span (naming the source and the stage), or a stage
/// with too few training samples for K (naming the stage and the counts).
TrainResult trainStages(const std::vector<Demonstration>& demos, const std::vector<Segments>& segments,
                        const TrainOptions& options);

/// The training data of one stage (rows = samples at sample_rate_hz): lift/lower (z, dz, f_z), carry (x, y, dx, dy).
Eigen::MatrixXd stageData(const std::vector<Demonstration>& demos, const std::vector<Segments>& segments, int stage,
                          double sample_rate_hz);

}  // namespace cocarry::lfd
