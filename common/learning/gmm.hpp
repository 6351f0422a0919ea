#pragma once
// Gaussian mixture models: the model struct, EM fitting (k-means++ init, restarts, log-domain E-step),
// scoring and BIC model selection.
//
// Conventions: data matrices are N x D, one sample per ROW (as in the CSV files), in the original units
// of each dimension. Log-likelihoods are natural logs [nats] of densities in those original units.
#include <Eigen/Dense>
#include <cstdint>
#include <string>
#include <vector>

#include "cocarry/util/parse.hpp"
#include "cocarry/util/vocabulary.hpp"

namespace cocarry::learning {

/// Thrown for an invalid model (bad sizes, non-finite values, priors not summing to 1, covariance not
/// symmetric positive definite...). The message names the field, e.g. "field 'covariances[2]': ...".
using cocarry::ModelError;

/// Stage codes (util/vocabulary.hpp, the gmm_model_t message's; kStageIdle: not specified).
using cocarry::kStageCarry;
using cocarry::kStageIdle;
using cocarry::kStageLift;
using cocarry::kStageLower;
using cocarry::Stage;
enum ImpedanceForm : int {
  kImpedancePaper = gmm_model_t::IMPEDANCE_PAPER,
  kImpedanceBiased = gmm_model_t::IMPEDANCE_BIASED,
};

/// A trained Gaussian mixture for one task stage, in ORIGINAL units (means in dim_units, covariances in
/// dim_units^2). norm_offset/norm_scale document the per-dimension standardisation used during fitting
/// (x_norm = (x - offset) / scale); they are not needed to evaluate the model.
struct GmmModel {
  std::vector<std::string> dim_names;        ///< e.g. "z", "dz", "f_z"
  std::vector<std::string> dim_units;        ///< e.g. "m", "m/s", "N"
  Eigen::VectorXd priors;                    ///< K mixing weights, sum 1 [-]
  std::vector<Eigen::VectorXd> means;        ///< K vectors of size D [dim_units]
  std::vector<Eigen::MatrixXd> covariances;  ///< K symmetric positive definite D x D [dim_units^2]
  Eigen::VectorXd norm_offset;               ///< D, normalisation offset used in training [dim_units]
  Eigen::VectorXd norm_scale;                ///< D, > 0, normalisation scale used in training [dim_units]
  Eigen::VectorXd stiffness;                 ///< K stiffnesses [N/m] (lifting/lowering) or empty
  std::vector<int> inputs;                   ///< GMR input dims / position dims of the impedance model
  std::vector<int> outputs;                  ///< GMR output dims / force dims of the impedance model
  int stage = kStageIdle;                    ///< Stage code
  /// Impedance model form (lifting/lowering): kImpedancePaper f = sum_k w_k K_k (mu_k^x - x), eq. (9);
  /// kImpedanceBiased f = sum_k w_k (mu_k^f + K_k (mu_k^x - x)), the component's mean force as a feed-forward
  /// (needed to reproduce a one-signed force such as weight support; see stiffness.hpp).
  int impedance_form = 0;
  std::int64_t version = 0;  ///< model set version [-]
  // Bookkeeping carried by the LCM message (optional in files, default zero).
  Eigen::Vector3d target = Eigen::Vector3d::Zero();  ///< stage end point in the task frame [m]
  Eigen::Vector3d start = Eigen::Vector3d::Zero();   ///< stage start point in the task frame [m]
  double duration_s = 0.0;                           ///< longest demonstration of this stage [s]
  int num_demonstrations = 0;                        ///< demonstrations used [-]
  double mean_log_likelihood = 0.0;                  ///< training mean log-likelihood [nats/sample]
  // Anomaly detection (learning/anomaly.hpp, docs/partner.md); 0: not calibrated.
  double anomaly_threshold = 0.0;                          ///< force-residual threshold [sigma]
  double anomaly_nll_threshold = 0.0;                      ///< NLL threshold [nats per dimension]
  Eigen::Vector3d force_spread = Eigen::Vector3d::Zero();  ///< demonstrator force std per axis [N]

  int dim() const { return static_cast<int>(norm_offset.size()); }
  int numComponents() const { return static_cast<int>(priors.size()); }
  /// Index of a dimension by name; throws ModelError if unknown.
  int dimIndex(const std::string& name) const;
  /// Checks sizes, finiteness, priors (>= 0, sum 1 within 1e-9), covariances (symmetric within 1e-9
  /// relative, positive definite), norm_scale > 0, index sets (in range, unique, inputs/outputs
  /// disjoint), stiffness size (0 or K), stage in 0..3. Throws ModelError naming the field.
  void validate() const;
};

struct GmmFitOptions {
  int num_components = 1;    ///< K
  int max_iterations = 300;  ///< EM iteration bound per restart
  double tol = 1e-3;         ///< convergence: |change of mean log-likelihood| < tol [nats/sample]
  /// Covariance regularisation, relative to each dimension's scale: reg_rel * var_d is added to the
  /// diagonal (in normalised units the data has unit variance, so reg_rel is added there). 1e-6 equals
  /// scikit-learn's default reg_covar for unit-variance data; it keeps covariances positive definite
  /// for duplicated or collinear points while changing the likelihood negligibly.
  double reg_rel = 1e-6;
  int restarts = 3;        ///< independent k-means++/EM runs; the best final likelihood is kept
  std::uint64_t seed = 0;  ///< std::mt19937_64 seed: same seed + data + options => same model
  int kmeans_max_iterations = 100;
  /// k-means initialisation runs on at most this many randomly drawn samples (all samples are then
  /// labelled by their nearest centre); 0 = always all samples. Only an initialisation cost bound.
  int kmeans_max_points = 20000;
  /// Threads for the E-step (0 = std::thread::hardware_concurrency()). Data are processed in fixed chunks
  /// of 4096 rows reduced in a fixed order, so results are bit-identical for any thread count.
  int num_threads = 0;
  /// A component whose effective sample count N_k = sum_n r_nk falls below this is "collapsed" and
  /// re-seeded at the worst-explained sample (lowest mixture log-likelihood) with the prior-weighted
  /// average covariance. Reseeding makes the likelihood history non-monotonic at that iteration.
  double collapse_min_points = 1.0;
  int max_reseeds = 20;     ///< per restart; after that collapsed components are left as they are
  bool standardise = true;  ///< scale each dim by its std (offset = mean is always removed)
  /// Block-diagonal covariances: sizes of consecutive dimension blocks (summing to D); the M-step keeps only
  /// the within-block entries. Empty: full covariances. With one block per frame of frame-stacked data this is
  /// the task-parameterised GMM's EM: a block-diagonal Gaussian is the product of its blocks' Gaussians, the
  /// TP-GMM E-step's responsibility pi_i prod_j N(X^(j) | mu_i^(j), Sigma_i^(j)) (learning/tpgmm.hpp).
  std::vector<int> covariance_blocks;
};

struct GmmFitStatus {
  bool converged = false;  ///< of the kept restart
  int iterations = 0;      ///< EM iterations of the kept restart
  /// Mean log-likelihood per sample [nats, original units] of the kept restart: entry 0 after the
  /// k-means initialisation, entry i after EM iteration i. The last entry is that of the returned model.
  std::vector<double> log_likelihood_history;
  std::vector<int> reseed_iterations;           ///< EM iterations (of the kept restart) where a reseed happened
  int restarts = 0;                             ///< restarts run
  int best_restart = 0;                         ///< index of the kept restart
  std::vector<double> restart_log_likelihoods;  ///< final mean log-likelihood of each restart
  double mean_log_likelihood = 0.0;             ///< final mean log-likelihood of the returned model
};

struct GmmFitResult {
  GmmModel model;  ///< dim_names "x0".."x{D-1}" and empty units unless given to fitGmm
  GmmFitStatus status;
};

/// Fits a full-covariance GMM by EM. `data` is N x D (rows = samples, original units), finite.
/// Throws cocarry::InputError if K < 1, K > N (the data cannot support K components), data non-finite
/// or empty. `names`/`units` (optional, size D) are copied into the model.
GmmFitResult fitGmm(const Eigen::MatrixXd& data, const GmmFitOptions& options,
                    const std::vector<std::string>& names = {}, const std::vector<std::string>& units = {});

/// Per-sample log-likelihood log p(x_n) [nats, original units]; `data` N x D.
Eigen::VectorXd logLikelihoods(const GmmModel& model, const Eigen::MatrixXd& data);
/// Mean of logLikelihoods() [nats/sample].
double meanLogLikelihood(const GmmModel& model, const Eigen::MatrixXd& data);
/// Responsibilities N x K of the marginal model over `dims` (all dims if empty). `data` is N x D
/// (all model dims; only columns `dims` are read) or N x |dims| (exactly the marginal's columns).
Eigen::MatrixXd responsibilities(const GmmModel& model, const Eigen::MatrixXd& data, const std::vector<int>& dims = {});
/// Marginal model over `dims` (priors kept, sub-means/sub-covariances, names/units/normalisation subset;
/// stiffness and index sets dropped).
GmmModel marginal(const GmmModel& model, const std::vector<int>& dims);

/// Number of free parameters of a full-covariance GMM: (K-1) + K*D + K*D*(D+1)/2.
int numFreeParameters(int k, int d);
/// BIC = -2 * total log-likelihood + p * ln N (lower is better).
double bic(const GmmModel& model, const Eigen::MatrixXd& data);

struct BicEntry {
  int k = 0;
  double bic = 0.0;
  double mean_log_likelihood = 0.0;  ///< [nats/sample]
  bool converged = false;
};
struct BicResult {
  std::vector<BicEntry> entries;  ///< one per k in [k_min, k_max] (k > N skipped)
  int best_k = 0;                 ///< k with the lowest BIC
};
/// Fits a GMM for each k in [k_min, k_max] (options.num_components is overridden) and returns the BIC
/// of each and the best k. Throws InputError if the range is empty or k_min > N.
BicResult bicSweep(const Eigen::MatrixXd& data, int k_min, int k_max, const GmmFitOptions& options);

}  // namespace cocarry::learning
