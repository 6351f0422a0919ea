#include "cocarry/learning/gmm_kernels.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "cocarry/learning/gmm.hpp"
#include "cocarry/learning/parallel_for.hpp"

namespace cocarry::learning::detail {
namespace {

constexpr double kLog2Pi = 1.8378770664093454835606594728112;

// Lower Cholesky factor of a covariance; if the factorisation fails (numerically indefinite), adds a
// growing diagonal jitter relative to the mean diagonal. Throws ModelError if that does not help.
Eigen::MatrixXd choleskyLower(const Eigen::MatrixXd& cov, const std::string& what) {
  Eigen::LLT<Eigen::MatrixXd> llt(cov);
  auto ok = [&]() {
    return llt.info() == Eigen::Success && llt.matrixLLT().diagonal().allFinite() &&
           (llt.matrixLLT().diagonal().array() > 0.0).all();
  };
  if (ok()) return llt.matrixL();
  const double base = std::max(cov.diagonal().cwiseAbs().mean(), std::numeric_limits<double>::min());
  for (int i = 0; i < 12; ++i) {
    Eigen::MatrixXd jittered = cov;
    jittered.diagonal().array() += base * 1e-12 * std::pow(10.0, i);
    llt.compute(jittered);
    if (ok()) return llt.matrixL();
  }
  throw ModelError(what + ": covariance is not positive definite");
}

// Rows per chunk: the unit of (deterministic, thread-count independent) parallel reduction.
constexpr Eigen::Index kChunkRows = 4096;
// Rows per cache block inside a chunk (block workspaces stay in L1).
constexpr Eigen::Index kBlockRows = 256;

struct Workspace {
  Eigen::MatrixXd logp;          // block x K
  Eigen::MatrixXd y;             // block x D (generic path)
  Eigen::ArrayXd maha, mx, sum;  // block
  Eigen::MatrixXd resp;          // chunk x K (when the caller does not keep responsibilities)
  Workspace(Eigen::Index chunk, Eigen::Index k, Eigen::Index d)
      : logp(std::min(chunk, kBlockRows), k),
        y(std::min(chunk, kBlockRows), d),
        maha(std::min(chunk, kBlockRows)),
        mx(std::min(chunk, kBlockRows)),
        sum(std::min(chunk, kBlockRows)),
        resp(chunk, k) {}
};

// log(pi_k N(x_n | mu_k, L_k L_k^T)) for rows [r0, r0 + len): fixed-dimension path, the forward substitution
// is unrolled per row and the row loop vectorised by the compiler.
template <int D>
void logDensityFixed(const Eigen::MatrixXd& X, Eigen::Index r0, Eigen::Index len, const Eigen::MatrixXd& l,
                     const double* mu, double log_norm, double* __restrict out) {
  const double* __restrict x = X.data() + r0;
  const Eigen::Index ld = X.rows();
  double lc[D][D] = {};
  double inv[D];
  for (int i = 0; i < D; ++i) {
    for (int j = 0; j < i; ++j) lc[i][j] = l(i, j);
    inv[i] = 1.0 / l(i, i);
  }
#pragma omp simd
  for (Eigen::Index n = 0; n < len; ++n) {
    double y[D];
    double m2 = 0.0;
    for (int i = 0; i < D; ++i) {
      double s = x[i * ld + n] - mu[i];
      for (int j = 0; j < i; ++j) s -= lc[i][j] * y[j];
      y[i] = s * inv[i];
      m2 += y[i] * y[i];
    }
    out[n] = log_norm - 0.5 * m2;
  }
}

// Generic-dimension path: column-wise forward substitution over the block.
void logDensityGeneric(const Eigen::MatrixXd& X, Eigen::Index r0, Eigen::Index len, const Eigen::MatrixXd& l,
                       const double* mu, double log_norm, Workspace& ws, double* out) {
  auto maha = ws.maha.head(len);
  maha.setZero();
  for (Eigen::Index i = 0; i < X.cols(); ++i) {
    auto yi = ws.y.col(i).head(len).array();
    yi = X.col(i).segment(r0, len).array() - mu[i];
    for (Eigen::Index j = 0; j < i; ++j) yi -= l(i, j) * ws.y.col(j).head(len).array();
    yi *= 1.0 / l(i, i);
    maha += yi.square();
  }
  Eigen::Map<Eigen::ArrayXd>(out, len) = log_norm - 0.5 * maha;
}

// The fixed-dimension kernels for D = 1..kMaxFixedDim, by D - 1.
constexpr int kMaxFixedDim = 8;
using FixedKernel = void (*)(const Eigen::MatrixXd&, Eigen::Index, Eigen::Index, const Eigen::MatrixXd&, const double*,
                             double, double*);
template <std::size_t... I>
constexpr std::array<FixedKernel, sizeof...(I)> fixedKernels(std::index_sequence<I...>) {
  return {&logDensityFixed<static_cast<int>(I) + 1>...};
}
constexpr std::array<FixedKernel, kMaxFixedDim> kFixedKernels = fixedKernels(std::make_index_sequence<kMaxFixedDim>{});

void logDensity(const Eigen::MatrixXd& X, Eigen::Index r0, Eigen::Index len, const Eigen::MatrixXd& l, const double* mu,
                double log_norm, Workspace& ws, double* out) {
  if (X.cols() >= 1 && X.cols() <= kMaxFixedDim)
    return kFixedKernels[static_cast<std::size_t>(X.cols() - 1)](X, r0, len, l, mu, log_norm, out);
  logDensityGeneric(X, r0, len, l, mu, log_norm, ws, out);
}

// E-step on rows [r0, r0 + len) (len <= kBlockRows): log-sum-exp over components, ll, responsibilities
// written to resp rows [resp_r0, resp_r0 + len). Every pass runs down a component's column of the block (Eigen's
// packet exp and log), so the exponentials are vectorised, not one libm call per row and component.
void processBlock(const Eigen::MatrixXd& X, Eigen::Index r0, Eigen::Index len, const Prepared& p, Workspace& ws,
                  Eigen::VectorXd& ll, Eigen::MatrixXd& resp, Eigen::Index resp_r0) {
  const Eigen::Index k = p.log_norm.size();
  for (Eigen::Index c = 0; c < k; ++c)
    logDensity(X, r0, len, p.chol[static_cast<size_t>(c)], p.means.col(c).data(), p.log_norm(c), ws,
               ws.logp.col(c).data());
  // Log-sum-exp per row. Terms more than 40 nats below the row maximum (relative weight < 4.3e-18, below
  // double resolution of the sum) are set to exactly zero.
  auto mx = ws.mx.head(len);
  mx = ws.logp.col(0).head(len).array();
  for (Eigen::Index c = 1; c < k; ++c) mx = mx.max(ws.logp.col(c).head(len).array());
  // exp is monotonic, so exp(v) > exp(-40) is the cut (exp's last-ulp error only matters at weight 4e-18).
  constexpr double kCut = 4.248354255291588995e-18;  // exp(-40)
  auto sum = ws.sum.head(len);
  sum.setZero();
  for (Eigen::Index c = 0; c < k; ++c) {
    auto e = ws.logp.col(c).head(len).array();
    e = (e - mx).exp();
    double* __restrict ep = e.data();
    double* __restrict sp = sum.data();
#pragma omp simd
    for (Eigen::Index n = 0; n < len; ++n) {
      ep[n] = ep[n] > kCut ? ep[n] : 0.0;
      sp[n] += ep[n];
    }
  }
  ll.segment(r0, len).array() = mx + sum.log();
  sum = sum.inverse();
  for (Eigen::Index c = 0; c < k; ++c)
    resp.col(c).segment(resp_r0, len).array() = ws.logp.col(c).head(len).array() * sum;
}

// One chunk: blocks of E-step, then the chunk's statistics by three small matrix products.
void processChunk(const Eigen::MatrixXd& X, const Eigen::MatrixXd* feats, Eigen::Index r0, Eigen::Index len,
                  const Prepared& p, Workspace& ws, Eigen::VectorXd& ll, Eigen::MatrixXd* resp_out, Stats* stats) {
  Eigen::MatrixXd& resp = resp_out ? *resp_out : ws.resp;
  const Eigen::Index base = resp_out ? r0 : 0;
  for (Eigen::Index b = 0; b < len; b += kBlockRows)
    processBlock(X, r0 + b, std::min(kBlockRows, len - b), p, ws, ll, resp, base + b);
  if (!stats) return;
  const auto r = resp.middleRows(base, len);
  stats->nk = r.colwise().sum().transpose();
  stats->s1.noalias() = X.middleRows(r0, len).transpose() * r;
  stats->s2.noalias() = feats->middleRows(r0, len).transpose() * r;
}

}  // namespace

Prepared prepare(const Eigen::VectorXd& priors, const Eigen::MatrixXd& means,
                 const std::vector<Eigen::MatrixXd>& covs) {
  Prepared p;
  const auto k = priors.size();
  const auto d = means.rows();
  p.means = means;
  p.chol.resize(static_cast<size_t>(k));
  p.log_norm.resize(k);
  for (Eigen::Index c = 0; c < k; ++c) {
    const auto cs = static_cast<size_t>(c);
    p.chol[cs] = choleskyLower(covs[cs], "component " + std::to_string(c));
    const double log_det = 2.0 * p.chol[cs].diagonal().array().log().sum();
    const double lp = priors(c) > 0.0 ? std::log(priors(c)) : -std::numeric_limits<double>::infinity();
    p.log_norm(c) = lp - 0.5 * (static_cast<double>(d) * kLog2Pi + log_det);
  }
  return p;
}

Eigen::MatrixXd productFeatures(const Eigen::MatrixXd& X) {
  const Eigen::Index d = X.cols();
  Eigen::MatrixXd f(X.rows(), d * (d + 1) / 2);
  Eigen::Index p = 0;
  for (Eigen::Index j = 0; j < d; ++j)
    for (Eigen::Index i = j; i < d; ++i) f.col(p++) = X.col(i).cwiseProduct(X.col(j));
  return f;
}

void eStep(const Eigen::MatrixXd& X, const Eigen::MatrixXd* feats, const Prepared& p, int threads, Eigen::VectorXd& ll,
           Eigen::MatrixXd* resp_out, Stats* stats) {
  const Eigen::Index n = X.rows();
  const Eigen::Index d = X.cols();
  const Eigen::Index k = p.log_norm.size();
  const Eigen::Index chunks = (n + kChunkRows - 1) / kChunkRows;
  ll.resize(n);
  if (resp_out) resp_out->resize(n, k);
  std::vector<Stats> chunk_stats(static_cast<size_t>(stats ? chunks : 0));
  const Eigen::Index nt = std::max<Eigen::Index>(1, std::min<Eigen::Index>(threads, chunks));
  auto worker = [&](int t) {
    Workspace ws(resp_out ? std::min(kBlockRows, n) : std::min(kChunkRows, n), k, d);
    for (Eigen::Index ch = t; ch < chunks; ch += nt) {
      const Eigen::Index r0 = ch * kChunkRows;
      Stats* st = nullptr;
      if (stats) {
        st = &chunk_stats[static_cast<size_t>(ch)];
        st->reset(k, d);
      }
      processChunk(X, feats, r0, std::min(kChunkRows, n - r0), p, ws, ll, resp_out, st);
    }
  };
  runOnThreads(static_cast<int>(nt), worker);
  if (stats) {
    stats->reset(k, d);
    for (const Stats& cs : chunk_stats) stats->add(cs);
  }
}

}  // namespace cocarry::learning::detail
