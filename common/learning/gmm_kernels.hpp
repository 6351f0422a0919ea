#pragma once
// E-step and k-means kernels of the GMM (internal to cocarry_learning): component factors, the blocked log-density and
// log-sum-exp over rows (vectorised with `#pragma omp simd`), the per-chunk sufficient statistics, reduced in a fixed
// chunk order so that results do not depend on the number of threads, and the nearest-centre assignment. The hot
// kernels exist as portable (SSE2) and AVX2+FMA builds of one source, chosen at run time.
#include <Eigen/Dense>
#include <memory>
#include <vector>

namespace cocarry::learning::detail {

// Components prepared for batch evaluation in some working coordinates.
struct Prepared {
  Eigen::MatrixXd means;              // D x K
  std::vector<Eigen::MatrixXd> chol;  // lower factors
  Eigen::MatrixXd chol_packed;        // D*D x K: column c is chol[c] (column-major), for the raw kernels
  Eigen::VectorXd log_norm;           // log pi_k - 0.5 (D log 2pi + log det Sigma_k)
  Eigen::LLT<Eigen::MatrixXd> llt;    // factorisation workspace (reused: no allocation once sized)
  Eigen::MatrixXd jittered;           // workspace of the jitter fallback
};

/// Factors every component (Cholesky; a numerically indefinite covariance gets a growing diagonal jitter relative
/// to its mean diagonal). Throws ModelError naming the component if that does not help.
Prepared prepare(const Eigen::VectorXd& priors, const Eigen::MatrixXd& means, const std::vector<Eigen::MatrixXd>& covs);
/// The same into `p`, reusing its storage: allocates nothing once `p` has been prepared for the same K and D (the
/// jitter fallback for an indefinite covariance aside, and the error message when that fails).
void prepareInto(const Eigen::VectorXd& priors, const Eigen::MatrixXd& means, const std::vector<Eigen::MatrixXd>& covs,
                 Prepared& p);

/// Whether the E-step and k-means kernels run their AVX2+FMA versions (chosen once from the CPU; the portable SSE2
/// versions otherwise). The two agree to rounding (FMA contraction, summation order within a vector); each is
/// deterministic and independent of the thread count. setUseAvx2 (for tests and benchmarks) switches to the portable
/// kernels (false) or back to the CPU's choice (true); returns whether AVX2 is now in use.
bool useAvx2();
bool setUseAvx2(bool on);

/// exp(v) for v <= 0 as the E-step uses it: exactly 0 for v <= -40 (relative weight < 4.3e-18, below the resolution
/// of a sum that holds a term 1), else within a few ulp of std::exp. Vectorisable (no calls, no branches).
double expNonPositive(double v);

/// Persistent E-step storage (per-thread block workspaces, per-chunk statistics) so that repeated E-steps on data of
/// one shape allocate nothing.
struct EStepWorkspace;
struct EStepWorkspaceDeleter {
  void operator()(EStepWorkspace* w) const;
};
using EStepWorkspacePtr = std::unique_ptr<EStepWorkspace, EStepWorkspaceDeleter>;
EStepWorkspacePtr makeEStepWorkspace();

// Sufficient statistics of an E-step in working coordinates (standardised data: zero mean, unit variance):
// nk = sum_n r_nk, s1 = sum_n r_nk x_n (D x K), s2 = sum_n r_nk f(x_n) (P x K) with f the P = D(D+1)/2
// products x_i x_j (i >= j). Covariances are then s2/nk - mu mu^T: because the working data are centred
// and unit-scaled, the cancellation error is ~1e-16 |mu|^2 / sigma^2, far below the reg_rel floor.
struct Stats {
  Eigen::VectorXd nk;
  Eigen::MatrixXd s1;
  Eigen::MatrixXd s2;
  void reset(Eigen::Index k, Eigen::Index d) {
    nk.setZero(k);
    s1.setZero(d, k);
    s2.setZero(d * (d + 1) / 2, k);
  }
  void add(const Stats& o) {
    nk += o.nk;
    s1 += o.s1;
    s2 += o.s2;
  }
};

/// Products x_i x_j (i >= j, packed column-major lower order) of every row: N x D(D+1)/2.
Eigen::MatrixXd productFeatures(const Eigen::MatrixXd& X);

/// E-step over all rows of X (working coordinates, N x D) in chunks on up to `threads` threads: the per-row mixture
/// log-likelihood `ll` (N) and, when asked, the responsibilities (N x K) and the statistics. Statistics are reduced
/// in chunk order, so the result does not depend on the number of threads. feats (productFeatures(X)) is read only
/// with stats and D > 8 (the fixed-dimension kernels form the products from X). `ws` (optional) keeps the
/// workspaces across calls: with it, a repeated E-step on data of the same shape allocates nothing.
void eStep(const Eigen::MatrixXd& X, const Eigen::MatrixXd* feats, const Prepared& p, int threads, Eigen::VectorXd& ll,
           Eigen::MatrixXd* resp_out, Stats* stats, EStepWorkspace* ws = nullptr);

/// k-means assignment kernel: for every point (row of Xt, N x D column-major) the nearest centre of C (D x K; lowest
/// index among ties) into labels and its squared distance into min_d; returns whether any label changed. lab
/// is N-sized scratch (resized if needed).
bool assignNearestRows(const Eigen::MatrixXd& Xt, const Eigen::MatrixXd& C, std::vector<int>& labels,
                       Eigen::VectorXd& min_d, Eigen::VectorXd& lab);

}  // namespace cocarry::learning::detail
