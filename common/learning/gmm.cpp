#include "cocarry/learning/gmm.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>
#include <random>
#include <set>
#include <string>

#include "cocarry/learning/gmm_kernels.hpp"
#include "cocarry/learning/kmeans.hpp"
#include "cocarry/learning/parallel_for.hpp"

namespace cocarry::learning {
namespace {

using detail::eStep;
using detail::prepare;
using detail::Prepared;
using detail::productFeatures;
using detail::Stats;
using detail::threadCount;

struct Params {
  Eigen::VectorXd priors;
  Eigen::MatrixXd means;  // D x K
  std::vector<Eigen::MatrixXd> covs;
};

// Zeroes the covariance entries outside the diagonal blocks (sizes `blocks`, empty: none).
void applyBlocks(const std::vector<int>& blocks, Eigen::MatrixXd& cov) {
  Eigen::Index r0 = 0;
  for (const int br : blocks) {
    Eigen::Index c0 = 0;
    for (const int bc : blocks) {
      if (c0 != r0) cov.block(r0, c0, br, bc).setZero();
      c0 += bc;
    }
    r0 += br;
  }
}

// M-step from statistics into `out` (storage reused: no allocation once sized); reg (D) is added to every
// covariance diagonal; `blocks` as GmmFitOptions::covariance_blocks. N_k (plus 10 eps) into nk.
void mStep(const Stats& st, Eigen::Index n, const Eigen::VectorXd& reg, Params& out, Eigen::VectorXd& nk,
           const std::vector<int>& blocks = {}) {
  const Eigen::Index k = st.nk.size();
  const Eigen::Index d = st.s1.rows();
  nk = st.nk.array() + 10.0 * std::numeric_limits<double>::epsilon();
  out.priors = nk / static_cast<double>(n);
  out.priors /= out.priors.sum();
  out.means.resize(d, k);
  out.covs.resize(static_cast<size_t>(k));
  for (Eigen::Index c = 0; c < k; ++c) {
    out.means.col(c) = st.s1.col(c) / nk(c);
    Eigen::MatrixXd& cov = out.covs[static_cast<size_t>(c)];
    cov.resize(d, d);
    Eigen::Index q = 0;
    for (Eigen::Index j = 0; j < d; ++j)
      for (Eigen::Index i = j; i < d; ++i, ++q) {
        cov(i, j) = st.s2(q, c) / nk(c) - out.means(i, c) * out.means(j, c);
        cov(j, i) = cov(i, j);
      }
    cov.diagonal() = cov.diagonal().cwiseMax(0.0) + reg;
    applyBlocks(blocks, cov);
  }
}

// Statistics of a hard assignment (k-means labels).
Stats hardStats(const Eigen::MatrixXd& X, const Eigen::MatrixXd& feats, const std::vector<int>& labels, int k) {
  Stats st;
  st.reset(k, X.cols());
  for (Eigen::Index i = 0; i < X.rows(); ++i) {
    const int l = labels[static_cast<size_t>(i)];
    st.nk(l) += 1.0;
    st.s1.col(l) += X.row(i).transpose();
    st.s2.col(l) += feats.row(i).transpose();
  }
  return st;
}

// Nearest centre (Euclidean; the lowest index among ties) of every row of X (N x D); centres D x K.
std::vector<int> nearestLabels(const Eigen::MatrixXd& X, const Eigen::MatrixXd& centres) {
  std::vector<int> labels(static_cast<size_t>(X.rows()), 0);
  Eigen::VectorXd best, lab;
  detail::assignNearestRows(X, centres, labels, best, lab);
  return labels;
}

void checkData(const Eigen::MatrixXd& data, const char* what) {
  if (data.rows() == 0 || data.cols() == 0) throw InputError(std::string(what) + ": empty data");
  if (!data.allFinite()) throw InputError(std::string(what) + ": data contains non-finite values");
}

struct RestartResult {
  Params params;
  std::vector<double> history;  // working-coordinate mean log-likelihood
  std::vector<int> reseeds;
  int iterations = 0;
  bool converged = false;
};

// One k-means++ / EM run on X (N x D, working coordinates).
RestartResult runEm(const Eigen::MatrixXd& X, const Eigen::MatrixXd& feats, const Eigen::VectorXd& reg,
                    const GmmFitOptions& opt, std::mt19937_64& rng) {
  const int k = opt.num_components;
  const Eigen::Index n = X.rows();
  const Eigen::Index d = X.cols();
  const int threads = threadCount(opt.num_threads);
  RestartResult r;
  KMeansOptions kopt;
  kopt.max_iterations = opt.kmeans_max_iterations;
  std::vector<int> labels;
  Eigen::MatrixXd centres;
  if (opt.kmeans_max_points > 0 && n > opt.kmeans_max_points && opt.kmeans_max_points >= k) {
    // k-means on a random subsample (partial Fisher-Yates), then label every point by its nearest centre.
    std::vector<Eigen::Index> idx(static_cast<size_t>(n));
    std::iota(idx.begin(), idx.end(), Eigen::Index{0});
    const auto m = static_cast<Eigen::Index>(opt.kmeans_max_points);
    for (Eigen::Index i = 0; i < m; ++i) {
      std::uniform_int_distribution<Eigen::Index> u(i, n - 1);
      std::swap(idx[static_cast<size_t>(i)], idx[static_cast<size_t>(u(rng))]);
    }
    Eigen::MatrixXd sub(d, m);
    for (Eigen::Index i = 0; i < m; ++i) sub.col(i) = X.row(idx[static_cast<size_t>(i)]).transpose();
    centres = kmeans(sub, k, rng, kopt).centers;
    labels = nearestLabels(X, centres);
  } else {
    KMeansResult km = kmeans(X.transpose(), k, rng, kopt);
    centres = std::move(km.centers);
    labels = std::move(km.labels);
  }
  Eigen::VectorXd nk(k);
  mStep(hardStats(X, feats, labels, k), n, reg, r.params, nk, opt.covariance_blocks);

  // Everything the iterations use is sized here: an EM iteration then allocates nothing (the reseed aside).
  Eigen::VectorXd ll(n);
  Eigen::MatrixXd resp(n, k);
  Stats st;
  st.reset(k, d);
  Prepared prepared;
  Params next = r.params;
  const detail::EStepWorkspacePtr ws = detail::makeEStepWorkspace();
  r.history.reserve(static_cast<size_t>(opt.max_iterations) + 2);
  int reseeds_done = 0;
  bool reseeded_last = false;
  for (int it = 0;; ++it) {
    detail::prepareInto(r.params.priors, r.params.means, r.params.covs, prepared);
    eStep(X, &feats, prepared, threads, ll, &resp, &st, ws.get());
    r.history.push_back(ll.mean());
    if (it > 0 && !reseeded_last &&
        std::abs(r.history[static_cast<size_t>(it)] - r.history[static_cast<size_t>(it - 1)]) < opt.tol) {
      r.converged = true;
      break;
    }
    if (it >= opt.max_iterations) break;
    mStep(st, n, reg, next, nk, opt.covariance_blocks);
    reseeded_last = false;
    if (reseeds_done < opt.max_reseeds && (nk.array() < opt.collapse_min_points).any()) {
      // Samples ordered by how badly the current mixture explains them.
      std::vector<Eigen::Index> order(static_cast<size_t>(n));
      std::iota(order.begin(), order.end(), Eigen::Index{0});
      std::sort(order.begin(), order.end(),
                [&](Eigen::Index a, Eigen::Index b) { return ll(a) < ll(b) || (ll(a) == ll(b) && a < b); });
      Eigen::MatrixXd avg_cov = Eigen::MatrixXd::Zero(d, d);
      double wsum = 0.0;
      for (int c = 0; c < k; ++c) {
        if (nk(c) < opt.collapse_min_points) continue;
        avg_cov += next.priors(c) * next.covs[static_cast<size_t>(c)];
        wsum += next.priors(c);
      }
      if (wsum > 0.0) {
        avg_cov /= wsum;
      } else {
        avg_cov = Eigen::MatrixXd::Identity(d, d);
        avg_cov.diagonal() += reg;
      }
      const double new_prior = std::min(1.0 / k, 2.0 * std::max(1.0, opt.collapse_min_points) / static_cast<double>(n));
      size_t next_point = 0;
      for (int c = 0; c < k && reseeds_done < opt.max_reseeds; ++c) {
        if (nk(c) >= opt.collapse_min_points) continue;
        next.means.col(c) = X.row(order[next_point % order.size()]).transpose();
        ++next_point;
        next.covs[static_cast<size_t>(c)] = avg_cov;
        next.priors(c) = new_prior;
        ++reseeds_done;
        reseeded_last = true;
      }
      next.priors /= next.priors.sum();
      if (reseeded_last) r.reseeds.push_back(it + 1);
    }
    std::swap(r.params, next);
    r.iterations = it + 1;
  }
  return r;
}

// Working coordinates of the model over dims: data normalised by the model's norm_offset/scale.
struct Working {
  Eigen::MatrixXd X;  // N x |dims| normalised data
  Prepared prepared;
  double log_scale_sum = 0.0;
};

std::vector<int> allDims(int d) {
  std::vector<int> v(static_cast<size_t>(d));
  std::iota(v.begin(), v.end(), 0);
  return v;
}

Working working(const GmmModel& model, const Eigen::MatrixXd& data, std::vector<int> dims) {
  if (dims.empty()) dims = allDims(model.dim());
  const auto m = static_cast<Eigen::Index>(dims.size());
  const bool full = data.cols() != m && data.cols() == model.dim();
  if (!full && data.cols() != m)
    throw InputError("data has " + std::to_string(data.cols()) + " columns, model has " + std::to_string(model.dim()) +
                     " dims (" + std::to_string(m) + " selected)");
  checkData(data, "GMM evaluation");
  Working w;
  Eigen::VectorXd off(m), scale(m);
  for (Eigen::Index j = 0; j < m; ++j) {
    const int dj = dims[static_cast<size_t>(j)];
    off(j) = model.norm_offset(dj);
    scale(j) = model.norm_scale(dj);
  }
  w.X.resize(data.rows(), m);
  for (Eigen::Index j = 0; j < m; ++j) {
    const Eigen::Index src = full ? dims[static_cast<size_t>(j)] : j;
    w.X.col(j) = (data.col(src).array() - off(j)) / scale(j);
  }
  const auto k = model.numComponents();
  Eigen::MatrixXd means(m, k);
  std::vector<Eigen::MatrixXd> covs(static_cast<size_t>(k), Eigen::MatrixXd(m, m));
  for (int c = 0; c < k; ++c) {
    for (Eigen::Index a = 0; a < m; ++a) {
      const int da = dims[static_cast<size_t>(a)];
      means(a, c) = (model.means[static_cast<size_t>(c)](da) - off(a)) / scale(a);
      for (Eigen::Index b = 0; b < m; ++b) {
        const int db = dims[static_cast<size_t>(b)];
        covs[static_cast<size_t>(c)](a, b) = model.covariances[static_cast<size_t>(c)](da, db) / (scale(a) * scale(b));
      }
    }
  }
  w.prepared = prepare(model.priors, means, covs);
  w.log_scale_sum = scale.array().log().sum();
  return w;
}

std::string idx(const std::string& field, size_t i) {
  return field + "[" + std::to_string(i) + "]";
}

[[noreturn]] void fail(const std::string& field, const std::string& msg) {
  throw ModelError("field '" + field + "': " + msg);
}

void checkIndexSet(const std::vector<int>& set, int d, const std::string& field) {
  std::set<int> seen;
  for (size_t i = 0; i < set.size(); ++i) {
    if (set[i] < 0 || set[i] >= d)
      fail(idx(field, i), "index " + std::to_string(set[i]) + " out of range [0, " + std::to_string(d) + ")");
    if (!seen.insert(set[i]).second) fail(idx(field, i), "duplicate index " + std::to_string(set[i]));
  }
}

}  // namespace

int GmmModel::dimIndex(const std::string& name) const {
  for (size_t i = 0; i < dim_names.size(); ++i)
    if (dim_names[i] == name) return static_cast<int>(i);
  std::string known;
  for (const auto& n : dim_names) known += (known.empty() ? "" : ",") + n;
  throw ModelError("unknown dimension '" + name + "' (model dims: " + known + ")");
}

void GmmModel::validate() const {
  if (impedance_form != kImpedancePaper && impedance_form != kImpedanceBiased)
    throw ModelError("field 'impedance_form': " + std::to_string(impedance_form) + " is not 0 (paper) or 1 (biased)");
  if (impedance_form == kImpedanceBiased && inputs.size() != outputs.size())
    throw ModelError("field 'impedance_form': the biased form needs as many output (force) dims as input dims");
  const int d = dim();
  const int k = numComponents();
  if (d < 1) fail("norm_offset", "model has no dimensions");
  if (k < 1) fail("priors", "model has no components");
  if (static_cast<int>(dim_names.size()) != d)
    fail("dim_names", "size " + std::to_string(dim_names.size()) + " != dim " + std::to_string(d));
  if (static_cast<int>(dim_units.size()) != d)
    fail("dim_units", "size " + std::to_string(dim_units.size()) + " != dim " + std::to_string(d));
  if (norm_scale.size() != d)
    fail("norm_scale", "size " + std::to_string(norm_scale.size()) + " != dim " + std::to_string(d));
  if (!norm_offset.allFinite()) fail("norm_offset", "non-finite value");
  for (int i = 0; i < d; ++i)
    if (!std::isfinite(norm_scale(i)) || norm_scale(i) <= 0.0)
      fail(idx("norm_scale", static_cast<size_t>(i)), "must be finite and > 0");
  if (!priors.allFinite()) fail("priors", "non-finite value");
  if ((priors.array() < 0.0).any()) fail("priors", "negative prior");
  if (std::abs(priors.sum() - 1.0) > 1e-9) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.17g", priors.sum());
    fail("priors", std::string("sum is ") + buf + ", expected 1 within 1e-9");
  }
  if (static_cast<int>(means.size()) != k)
    fail("means", std::to_string(means.size()) + " means for " + std::to_string(k) + " components");
  if (static_cast<int>(covariances.size()) != k)
    fail("covariances", std::to_string(covariances.size()) + " covariances for " + std::to_string(k) + " components");
  for (size_t c = 0; c < static_cast<size_t>(k); ++c) {
    if (means[c].size() != d) fail(idx("means", c), "size " + std::to_string(means[c].size()) + " != dim");
    if (!means[c].allFinite()) fail(idx("means", c), "non-finite value");
    const Eigen::MatrixXd& s = covariances[c];
    if (s.rows() != d || s.cols() != d)
      fail(idx("covariances", c), "not " + std::to_string(d) + "x" + std::to_string(d));
    if (!s.allFinite()) fail(idx("covariances", c), "non-finite value");
    const double asym = (s - s.transpose()).cwiseAbs().maxCoeff();
    if (asym > 1e-9 * std::max(s.cwiseAbs().maxCoeff(), std::numeric_limits<double>::min()))
      fail(idx("covariances", c), "not symmetric");
    const Eigen::LLT<Eigen::MatrixXd> llt(s);
    if (llt.info() != Eigen::Success || !(llt.matrixLLT().diagonal().array() > 0.0).all())
      fail(idx("covariances", c), "not positive definite");
  }
  if (stiffness.size() != 0 && stiffness.size() != k)
    fail("stiffness", "size " + std::to_string(stiffness.size()) + ", expected 0 or " + std::to_string(k));
  if (!stiffness.allFinite()) fail("stiffness", "non-finite value");
  checkIndexSet(inputs, d, "inputs");
  checkIndexSet(outputs, d, "outputs");
  for (size_t i = 0; i < outputs.size(); ++i)
    if (std::find(inputs.begin(), inputs.end(), outputs[i]) != inputs.end())
      fail(idx("outputs", i), "index " + std::to_string(outputs[i]) + " is also an input");
  if (stage < kStageIdle || stage > kStageLower) fail("stage", "must be 0..3, got " + std::to_string(stage));
  if (!target.allFinite()) fail("target", "non-finite value");
  if (!start.allFinite()) fail("start", "non-finite value");
  if (!std::isfinite(duration_s)) fail("duration_s", "non-finite value");
  if (!std::isfinite(mean_log_likelihood)) fail("mean_log_likelihood", "non-finite value");
  if (!(anomaly_threshold >= 0) || !std::isfinite(anomaly_threshold)) fail("anomaly_threshold", "must be finite, >= 0");
  if (!std::isfinite(anomaly_nll_threshold)) fail("anomaly_nll_threshold", "non-finite value");
  if (!force_spread.allFinite() || (force_spread.array() < 0).any()) fail("force_spread", "must be finite, >= 0");
}

GmmFitResult fitGmm(const Eigen::MatrixXd& data, const GmmFitOptions& options, const std::vector<std::string>& names,
                    const std::vector<std::string>& units) {
  checkData(data, "fitGmm");
  const auto n = data.rows();
  const auto d = data.cols();
  const int k = options.num_components;
  if (k < 1) throw InputError("fitGmm: number of components must be >= 1, got " + std::to_string(k));
  if (k > n)
    throw InputError("fitGmm: " + std::to_string(k) + " components need at least " + std::to_string(k) +
                     " samples, the data has " + std::to_string(n));
  if (!names.empty() && static_cast<Eigen::Index>(names.size()) != d)
    throw InputError("fitGmm: " + std::to_string(names.size()) + " names for " + std::to_string(d) + " dims");
  if (!units.empty() && static_cast<Eigen::Index>(units.size()) != d)
    throw InputError("fitGmm: " + std::to_string(units.size()) + " units for " + std::to_string(d) + " dims");
  if (!options.covariance_blocks.empty()) {
    long sum = 0;
    for (const int b : options.covariance_blocks) {
      if (b < 1) throw InputError("fitGmm: covariance block sizes must be >= 1");
      sum += b;
    }
    if (sum != d)
      throw InputError("fitGmm: covariance blocks sum to " + std::to_string(sum) + ", the data has " +
                       std::to_string(d) + " dims");
  }

  // Standardisation (offset = mean, scale = population std; constant dims get scale 1).
  Eigen::VectorXd offset = Eigen::VectorXd::Zero(d);
  Eigen::VectorXd scale = Eigen::VectorXd::Ones(d);
  const Eigen::VectorXd mean = data.colwise().mean().transpose();
  const Eigen::VectorXd var =
      (data.rowwise() - mean.transpose()).colwise().squaredNorm().transpose() / static_cast<double>(n);
  offset = mean;  // always centred (numerics of the moment statistics); scaled only if standardise
  if (options.standardise) {
    for (Eigen::Index j = 0; j < d; ++j) scale(j) = var(j) > 0.0 ? std::sqrt(var(j)) : 1.0;
  }
  Eigen::MatrixXd X(n, d);
  for (Eigen::Index j = 0; j < d; ++j) X.col(j) = (data.col(j).array() - offset(j)) / scale(j);
  Eigen::VectorXd reg(d);
  for (Eigen::Index j = 0; j < d; ++j) {
    const double wv = var(j) / (scale(j) * scale(j));
    reg(j) = options.reg_rel * (wv > 0.0 ? wv : 1.0);
  }
  const double log_scale_sum = scale.array().log().sum();
  const Eigen::MatrixXd feats = productFeatures(X);

  std::mt19937_64 rng(options.seed);
  GmmFitResult out;
  RestartResult best;
  double best_ll = -std::numeric_limits<double>::infinity();
  const int restarts = std::max(1, options.restarts);
  for (int r = 0; r < restarts; ++r) {
    RestartResult rr = runEm(X, feats, reg, options, rng);
    const double final_ll = rr.history.back() - log_scale_sum;
    out.status.restart_log_likelihoods.push_back(final_ll);
    if (final_ll > best_ll || r == 0) {
      best_ll = final_ll;
      best = std::move(rr);
      out.status.best_restart = r;
    }
  }
  out.status.restarts = restarts;
  out.status.converged = best.converged;
  out.status.iterations = best.iterations;
  out.status.reseed_iterations = best.reseeds;
  for (const double h : best.history) out.status.log_likelihood_history.push_back(h - log_scale_sum);
  out.status.mean_log_likelihood = best_ll;

  GmmModel& m = out.model;
  for (Eigen::Index j = 0; j < d; ++j) {
    m.dim_names.push_back(names.empty() ? "x" + std::to_string(j) : names[static_cast<size_t>(j)]);
    m.dim_units.push_back(units.empty() ? "" : units[static_cast<size_t>(j)]);
  }
  m.priors = best.params.priors;
  m.norm_offset = offset;
  m.norm_scale = scale;
  for (int c = 0; c < k; ++c) {
    m.means.push_back(offset + scale.cwiseProduct(best.params.means.col(c)));
    Eigen::MatrixXd cov = scale.asDiagonal() * best.params.covs[static_cast<size_t>(c)] * scale.asDiagonal();
    cov = 0.5 * (cov + cov.transpose()).eval();
    m.covariances.push_back(cov);
  }
  m.mean_log_likelihood = best_ll;
  return out;
}

Eigen::VectorXd logLikelihoods(const GmmModel& model, const Eigen::MatrixXd& data) {
  const Working w = working(model, data, {});
  Eigen::VectorXd ll;
  eStep(w.X, nullptr, w.prepared, threadCount(0), ll, nullptr, nullptr);
  return ll.array() - w.log_scale_sum;
}

double meanLogLikelihood(const GmmModel& model, const Eigen::MatrixXd& data) {
  return logLikelihoods(model, data).mean();
}

Eigen::MatrixXd responsibilities(const GmmModel& model, const Eigen::MatrixXd& data, const std::vector<int>& dims) {
  const Working w = working(model, data, dims);
  Eigen::VectorXd ll;
  Eigen::MatrixXd resp;
  eStep(w.X, nullptr, w.prepared, threadCount(0), ll, &resp, nullptr);
  return resp;
}

GmmModel marginal(const GmmModel& model, const std::vector<int>& dims) {
  GmmModel m;
  checkIndexSet(dims, model.dim(), "dims");
  const auto s = static_cast<Eigen::Index>(dims.size());
  m.priors = model.priors;
  m.norm_offset.resize(s);
  m.norm_scale.resize(s);
  for (Eigen::Index j = 0; j < s; ++j) {
    const int dj = dims[static_cast<size_t>(j)];
    m.dim_names.push_back(model.dim_names.at(static_cast<size_t>(dj)));
    m.dim_units.push_back(model.dim_units.at(static_cast<size_t>(dj)));
    m.norm_offset(j) = model.norm_offset(dj);
    m.norm_scale(j) = model.norm_scale(dj);
  }
  for (int c = 0; c < model.numComponents(); ++c) {
    Eigen::VectorXd mu(s);
    Eigen::MatrixXd cov(s, s);
    for (Eigen::Index a = 0; a < s; ++a) {
      mu(a) = model.means[static_cast<size_t>(c)](dims[static_cast<size_t>(a)]);
      for (Eigen::Index b = 0; b < s; ++b)
        cov(a, b) =
            model.covariances[static_cast<size_t>(c)](dims[static_cast<size_t>(a)], dims[static_cast<size_t>(b)]);
    }
    m.means.push_back(mu);
    m.covariances.push_back(cov);
  }
  m.stage = model.stage;
  m.version = model.version;
  return m;
}

int numFreeParameters(int k, int d) {
  return (k - 1) + k * d + k * d * (d + 1) / 2;
}

double bic(const GmmModel& model, const Eigen::MatrixXd& data) {
  const double n = static_cast<double>(data.rows());
  return -2.0 * logLikelihoods(model, data).sum() + numFreeParameters(model.numComponents(), model.dim()) * std::log(n);
}

BicResult bicSweep(const Eigen::MatrixXd& data, int k_min, int k_max, const GmmFitOptions& options) {
  if (k_min < 1 || k_max < k_min)
    throw InputError("bic: invalid k range " + std::to_string(k_min) + ":" + std::to_string(k_max));
  if (k_min > data.rows())
    throw InputError("bic: k_min=" + std::to_string(k_min) + " exceeds the number of samples " +
                     std::to_string(data.rows()));
  BicResult res;
  double best = std::numeric_limits<double>::infinity();
  for (int k = k_min; k <= k_max && k <= data.rows(); ++k) {
    GmmFitOptions o = options;
    o.num_components = k;
    const GmmFitResult fit = fitGmm(data, o);
    BicEntry e;
    e.k = k;
    e.mean_log_likelihood = fit.status.mean_log_likelihood;
    e.bic = -2.0 * fit.status.mean_log_likelihood * static_cast<double>(data.rows()) +
            numFreeParameters(k, static_cast<int>(data.cols())) * std::log(static_cast<double>(data.rows()));
    e.converged = fit.status.converged;
    if (e.bic < best) {
      best = e.bic;
      res.best_k = k;
    }
    res.entries.push_back(e);
  }
  return res;
}

}  // namespace cocarry::learning
