#include "cocarry/learning/gmm_kernels.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <utility>

#include "cocarry/learning/gmm.hpp"
#include "cocarry/learning/parallel_for.hpp"

namespace cocarry::learning::detail {
namespace {

constexpr double kLog2Pi = 1.8378770664093454835606594728112;

// Lower Cholesky factor of a covariance into `out` (storage reused); if the factorisation fails (numerically
// indefinite), adds a growing diagonal jitter relative to the mean diagonal. Throws ModelError if that does not help.
void choleskyLower(const Eigen::MatrixXd& cov, Eigen::LLT<Eigen::MatrixXd>& llt, Eigen::MatrixXd& jittered,
                   Eigen::MatrixXd& out, Eigen::Index c) {
  llt.compute(cov);
  auto ok = [&]() {
    return llt.info() == Eigen::Success && llt.matrixLLT().diagonal().allFinite() &&
           (llt.matrixLLT().diagonal().array() > 0.0).all();
  };
  if (!ok()) {
    const double base = std::max(cov.diagonal().cwiseAbs().mean(), std::numeric_limits<double>::min());
    bool done = false;
    for (int i = 0; i < 12 && !done; ++i) {
      jittered = cov;
      jittered.diagonal().array() += base * 1e-12 * std::pow(10.0, i);
      llt.compute(jittered);
      done = ok();
    }
    if (!done) throw ModelError("component " + std::to_string(c) + ": covariance is not positive definite");
  }
  out.resize(cov.rows(), cov.cols());
  out.triangularView<Eigen::Lower>() = llt.matrixL();
  out.triangularView<Eigen::StrictlyUpper>().setZero();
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

// Dimensions with an unrolled kernel (BlockView); larger D takes the generic path.
constexpr int kMaxFixedDim = 8;

void logDensity(const Eigen::MatrixXd& X, Eigen::Index r0, Eigen::Index len, const Eigen::MatrixXd& l, const double* mu,
                double log_norm, Workspace& ws, double* out) {
  logDensityGeneric(X, r0, len, l, mu, log_norm, ws, out);
}

#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
#define COCARRY_GMM_AVX2 1
#define COCARRY_INLINE inline __attribute__((always_inline))
#else
#define COCARRY_GMM_AVX2 0
#define COCARRY_INLINE inline
#endif

// exp for v <= 0: Cody-Waite reduction v = n ln2 + r, |r| <= ln2/2 (ln2 in a 32-bit head, exact times n, and its
// tail), Taylor polynomial of degree 13 (truncation r^14/14! < 5e-18 relative), 2^n from the exponent bits (n is in
// [-60, 0]: always a normal number). v <= -40 gives exactly 0 (the E-step's cut), v is clamped at -41 first so that
// -inf needs no special case.
COCARRY_INLINE double expNonPositiveInline(double v) {
  constexpr double kLog2e = 1.44269504088896338700e+00;
  constexpr double kLn2Hi = 6.93147180369123816490e-01;
  constexpr double kLn2Lo = 1.90821492927058770002e-10;
  constexpr double kShift = 6755399441055744.0;  // 1.5 * 2^52: t = x + kShift holds round(x) in its low bits
  const double x = v > -41.0 ? v : -41.0;
  const double t = x * kLog2e + kShift;
  const double n = t - kShift;
  const double r = (x - n * kLn2Hi) - n * kLn2Lo;
  double p = 1.0 / 6227020800.0;  // 1/13!
  p = p * r + 1.0 / 479001600.0;
  p = p * r + 1.0 / 39916800.0;
  p = p * r + 1.0 / 3628800.0;
  p = p * r + 1.0 / 362880.0;
  p = p * r + 1.0 / 40320.0;
  p = p * r + 1.0 / 5040.0;
  p = p * r + 1.0 / 720.0;
  p = p * r + 1.0 / 120.0;
  p = p * r + 1.0 / 24.0;
  p = p * r + 1.0 / 6.0;
  p = p * r + 0.5;
  p = p * r + 1.0;
  p = p * r + 1.0;
  constexpr std::uint64_t kShiftBits = 0x4338000000000000ULL;  // bits of kShift
  const std::uint64_t sb = (__builtin_bit_cast(std::uint64_t, t) - kShiftBits + 1023ULL) << 52;
  const double scale = __builtin_bit_cast(double, sb);
  const double e = p * scale;  // unconditional, so that the select below needs no branch
  return v > -40.0 ? e : 0.0;
}

// Raw view of one block of rows for the fixed-dimension kernels.
struct BlockView {
  const double* x;     // first row of the block in column 0 of X
  Eigen::Index ldx;    // rows of X
  Eigen::Index len;    // rows in the block
  Eigen::Index k;      // components
  const double* chol;  // D*D x K packed lower factors
  const double* mu;    // D x K
  const double* log_norm;
  double* logp;  // len x K, leading dimension ldp: log densities in, exponentials out
  Eigen::Index ldp;
  double* mx;   // len: row maxima
  double* sum;  // len: sum of the exponentials
};

// Log densities of every component (forward substitution unrolled per row, the row loop vectorised), then the row
// maxima and exp(logp - max) with their sum. Everything runs down columns of the block.
template <int D>
COCARRY_INLINE void blockKernel(const BlockView& b) {
  const Eigen::Index len = b.len;
  for (Eigen::Index c = 0; c < b.k; ++c) {
    const double* l = b.chol + c * D * D;
    const double* mu = b.mu + c * D;
    double lc[D][D] = {};
    double inv[D];
    double m[D];
    for (int i = 0; i < D; ++i) {
      for (int j = 0; j < i; ++j) lc[i][j] = l[j * D + i];
      inv[i] = 1.0 / l[i * D + i];
      m[i] = mu[i];
    }
    const double ln = b.log_norm[c];
    const double* __restrict x = b.x;
    const Eigen::Index ld = b.ldx;
    double* __restrict out = b.logp + c * b.ldp;
#pragma omp simd
    for (Eigen::Index n = 0; n < len; ++n) {
      double y[D];
      double m2 = 0.0;
#pragma GCC unroll 8
      for (int i = 0; i < D; ++i) {
        double s = x[i * ld + n] - m[i];
#pragma GCC unroll 8
        for (int j = 0; j < i; ++j) s -= lc[i][j] * y[j];
        y[i] = s * inv[i];
        m2 += y[i] * y[i];
      }
      out[n] = ln - 0.5 * m2;
    }
  }
  double* __restrict mx = b.mx;
  double* __restrict sum = b.sum;
  {
    const double* __restrict l0 = b.logp;
#pragma omp simd
    for (Eigen::Index n = 0; n < len; ++n) mx[n] = l0[n];
  }
  for (Eigen::Index c = 1; c < b.k; ++c) {
    const double* __restrict lp = b.logp + c * b.ldp;
#pragma omp simd
    for (Eigen::Index n = 0; n < len; ++n) mx[n] = lp[n] > mx[n] ? lp[n] : mx[n];
  }
#pragma omp simd
  for (Eigen::Index n = 0; n < len; ++n) sum[n] = 0.0;
  for (Eigen::Index c = 0; c < b.k; ++c) {
    double* __restrict lp = b.logp + c * b.ldp;
#pragma omp simd
    for (Eigen::Index n = 0; n < len; ++n) {
      const double e = expNonPositiveInline(lp[n] - mx[n]);
      lp[n] = e;
      sum[n] += e;
    }
  }
}

// Sufficient statistics of one component over rows [0, len): out[0] += sum r, out[1 + i] += sum r x_i, out[1 + D + q]
// += sum r x_i x_j (i >= j, productFeatures' order). Four rows a step in GCC vector types (two SSE2 registers each
// in the portable build, one AVX register in the AVX2 one), accumulators in registers, the products formed from
// the loaded x (no feature matrix read); lanes summed in a fixed order, so deterministic.
typedef double V4 __attribute__((vector_size(32)));
COCARRY_INLINE void loadV4(V4& v, const double* p) {  // by reference: a V4 by value would change the portable ABI
  std::memcpy(&v, p, sizeof v);
}
template <int D>
COCARRY_INLINE void statsKernel(const double* x, Eigen::Index ld, const double* r, Eigen::Index len, double* out) {
  constexpr int P = D * (D + 1) / 2;
  constexpr int T = 1 + D + P;
  V4 acc[T];
  for (int t = 0; t < T; ++t) acc[t] = V4{0.0, 0.0, 0.0, 0.0};
  Eigen::Index n = 0;
  for (; n + 4 <= len; n += 4) {
    V4 rv;
    loadV4(rv, r + n);
    V4 xv[D], rx[D];
#pragma GCC unroll 8
    for (int i = 0; i < D; ++i) loadV4(xv[i], x + i * ld + n);
    acc[0] += rv;
#pragma GCC unroll 8
    for (int i = 0; i < D; ++i) {
      rx[i] = rv * xv[i];
      acc[1 + i] += rx[i];
    }
    int q = 0;
#pragma GCC unroll 8
    for (int j = 0; j < D; ++j) {
#pragma GCC unroll 8
      for (int i = j; i < D; ++i) {
        acc[1 + D + q] += rx[i] * xv[j];
        ++q;
      }
    }
  }
  double sum[T];
  for (int t = 0; t < T; ++t) sum[t] = (acc[t][0] + acc[t][1]) + (acc[t][2] + acc[t][3]);
  for (; n < len; ++n) {
    const double rn = r[n];
    sum[0] += rn;
    int q = 0;
    for (int i = 0; i < D; ++i) sum[1 + i] += rn * x[i * ld + n];
    for (int j = 0; j < D; ++j)
      for (int i = j; i < D; ++i, ++q) sum[1 + D + q] += rn * x[i * ld + n] * x[j * ld + n];
  }
  for (int t = 0; t < T; ++t) out[t] += sum[t];
}

// Squared distances of every row of Xt (N x D) to every centre, nearest kept (strict <: the lowest index wins ties).
// Labels are carried as doubles (exact for any K) so that the row loop vectorises with one element width. D > 0:
// unrolled dimension; D = 0: d at run time.
template <int D>
COCARRY_INLINE void assignKernel(const double* xt, Eigen::Index n, Eigen::Index d, const double* c, Eigen::Index k,
                                 double* __restrict best, double* __restrict lab) {
  if constexpr (D > 0) d = D;
#pragma omp simd
  for (Eigen::Index i = 0; i < n; ++i) {
    best[i] = std::numeric_limits<double>::infinity();
    lab[i] = 0.0;
  }
  for (Eigen::Index cc = 0; cc < k; ++cc) {
    const double* cp = c + cc * d;
    const double cl = static_cast<double>(cc);
    if constexpr (D > 0) {
      double cv[D];
      for (int j = 0; j < D; ++j) cv[j] = cp[j];
#pragma omp simd
      for (Eigen::Index i = 0; i < n; ++i) {
        double s = 0.0;
#pragma GCC unroll 8
        for (int j = 0; j < D; ++j) {
          const double t = xt[j * n + i] - cv[j];
          s += t * t;
        }
        // The label by arithmetic on 0/1 (exact for small integers) and the distance by the min pattern: both stores
        // unconditional (a select here becomes a masked store, slow on some CPUs).
        const double b0 = best[i], l0 = lab[i];
        const double closer = static_cast<double>(s < b0);
        lab[i] = l0 + closer * (cl - l0);
        best[i] = s < b0 ? s : b0;
      }
    } else {
      for (Eigen::Index i = 0; i < n; ++i) {
        double s = 0.0;
        for (Eigen::Index j = 0; j < d; ++j) {
          const double t = xt[j * n + i] - cp[j];
          s += t * t;
        }
        if (s < best[i]) {
          best[i] = s;
          lab[i] = cl;
        }
      }
    }
  }
}

using BlockFn = void (*)(const BlockView&);
using StatsFn = void (*)(const double*, Eigen::Index, const double*, Eigen::Index, double*);
using AssignFn = void (*)(const double*, Eigen::Index, Eigen::Index, const double*, Eigen::Index, double*, double*);

template <int D>
void blockPortable(const BlockView& b) {
  blockKernel<D>(b);
}
template <int D>
void statsPortable(const double* x, Eigen::Index ld, const double* r, Eigen::Index len, double* out) {
  statsKernel<D>(x, ld, r, len, out);
}
template <int D>
void assignPortable(const double* xt, Eigen::Index n, Eigen::Index d, const double* c, Eigen::Index k, double* best,
                    double* lab) {
  assignKernel<D>(xt, n, d, c, k, best, lab);
}
#if COCARRY_GMM_AVX2
// The same source compiled for AVX2 + FMA (4 doubles a vector, fused multiply-add), chosen at run time.
template <int D>
__attribute__((target("avx2,fma"))) void blockAvx2(const BlockView& b) {
  blockKernel<D>(b);
}
template <int D>
__attribute__((target("avx2,fma"))) void statsAvx2(const double* x, Eigen::Index ld, const double* r, Eigen::Index len,
                                                   double* out) {
  statsKernel<D>(x, ld, r, len, out);
}
template <int D>
__attribute__((target("avx2,fma"))) void assignAvx2(const double* xt, Eigen::Index n, Eigen::Index d, const double* c,
                                                    Eigen::Index k, double* best, double* lab) {
  assignKernel<D>(xt, n, d, c, k, best, lab);
}
bool cpuHasAvx2() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
}
#else
bool cpuHasAvx2() {
  return false;
}
#endif

template <std::size_t... I>
constexpr std::array<BlockFn, sizeof...(I)> portableKernels(std::index_sequence<I...>) {
  return {&blockPortable<static_cast<int>(I) + 1>...};
}
constexpr std::array<BlockFn, kMaxFixedDim> kPortableKernels =
    portableKernels(std::make_index_sequence<kMaxFixedDim>{});
#if COCARRY_GMM_AVX2
template <std::size_t... I>
constexpr std::array<BlockFn, sizeof...(I)> avx2Kernels(std::index_sequence<I...>) {
  return {&blockAvx2<static_cast<int>(I) + 1>...};
}
constexpr std::array<BlockFn, kMaxFixedDim> kAvx2Kernels = avx2Kernels(std::make_index_sequence<kMaxFixedDim>{});
#endif

template <std::size_t... I>
constexpr std::array<StatsFn, sizeof...(I)> portableStats(std::index_sequence<I...>) {
  return {&statsPortable<static_cast<int>(I) + 1>...};
}
constexpr std::array<StatsFn, kMaxFixedDim> kPortableStats = portableStats(std::make_index_sequence<kMaxFixedDim>{});
#if COCARRY_GMM_AVX2
template <std::size_t... I>
constexpr std::array<StatsFn, sizeof...(I)> avx2Stats(std::index_sequence<I...>) {
  return {&statsAvx2<static_cast<int>(I) + 1>...};
}
constexpr std::array<StatsFn, kMaxFixedDim> kAvx2Stats = avx2Stats(std::make_index_sequence<kMaxFixedDim>{});
#endif

// k-means kernels for d = 0 (run time), 1..kMaxFixedDim.
template <std::size_t... I>
constexpr std::array<AssignFn, sizeof...(I)> portableAssign(std::index_sequence<I...>) {
  return {&assignPortable<static_cast<int>(I)>...};
}
constexpr std::array<AssignFn, kMaxFixedDim + 1> kPortableAssign =
    portableAssign(std::make_index_sequence<kMaxFixedDim + 1>{});
#if COCARRY_GMM_AVX2
template <std::size_t... I>
constexpr std::array<AssignFn, sizeof...(I)> avx2Assign(std::index_sequence<I...>) {
  return {&assignAvx2<static_cast<int>(I)>...};
}
constexpr std::array<AssignFn, kMaxFixedDim + 1> kAvx2Assign = avx2Assign(std::make_index_sequence<kMaxFixedDim + 1>{});
#endif

const bool kCpuHasAvx2 = cpuHasAvx2();
std::atomic<bool> g_use_avx2{kCpuHasAvx2};

StatsFn statsFn(Eigen::Index d) {
#if COCARRY_GMM_AVX2
  if (g_use_avx2.load(std::memory_order_relaxed)) return kAvx2Stats[static_cast<std::size_t>(d - 1)];
#endif
  return kPortableStats[static_cast<std::size_t>(d - 1)];
}

BlockFn blockFn(Eigen::Index d) {
#if COCARRY_GMM_AVX2
  if (g_use_avx2.load(std::memory_order_relaxed)) return kAvx2Kernels[static_cast<std::size_t>(d - 1)];
#endif
  return kPortableKernels[static_cast<std::size_t>(d - 1)];
}

// E-step on rows [r0, r0 + len) (len <= kBlockRows): log-sum-exp over components, ll, responsibilities
// written to resp rows [resp_r0, resp_r0 + len). D <= kMaxFixedDim: the dispatched block kernel (log densities, maxima,
// exponentials and their sum), then Eigen's packet log and the scaling. Larger D: the generic column-wise path with
// Eigen's packet exp. Every pass runs down a component's column of the block.
void processBlock(const Eigen::MatrixXd& X, Eigen::Index r0, Eigen::Index len, const Prepared& p, Workspace& ws,
                  Eigen::VectorXd& ll, Eigen::MatrixXd& resp, Eigen::Index resp_r0) {
  const Eigen::Index k = p.log_norm.size();
  if (X.cols() >= 1 && X.cols() <= kMaxFixedDim) {
    const BlockView b{X.data() + r0,
                      X.rows(),
                      len,
                      k,
                      p.chol_packed.data(),
                      p.means.data(),
                      p.log_norm.data(),
                      ws.logp.data(),
                      ws.logp.rows(),
                      ws.mx.data(),
                      ws.sum.data()};
    blockFn(X.cols())(b);
    auto sum = ws.sum.head(len);
    ll.segment(r0, len).array() = ws.mx.head(len) + sum.log();
    sum = sum.inverse();
    for (Eigen::Index c = 0; c < k; ++c)
      resp.col(c).segment(resp_r0, len).array() = ws.logp.col(c).head(len).array() * sum;
    return;
  }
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

// One chunk: blocks of E-step, then the chunk's statistics: the dispatched per-component kernel for D <= kMaxFixedDim,
// else coefficient-wise products.
void processChunk(const Eigen::MatrixXd& X, const Eigen::MatrixXd* feats, Eigen::Index r0, Eigen::Index len,
                  const Prepared& p, Workspace& ws, Eigen::VectorXd& ll, Eigen::MatrixXd* resp_out, Stats* stats) {
  Eigen::MatrixXd& resp = resp_out ? *resp_out : ws.resp;
  const Eigen::Index base = resp_out ? r0 : 0;
  for (Eigen::Index b = 0; b < len; b += kBlockRows)
    processBlock(X, r0 + b, std::min(kBlockRows, len - b), p, ws, ll, resp, base + b);
  if (!stats) return;
  const Eigen::Index d = X.cols(), k = p.log_norm.size();
  if (d <= kMaxFixedDim) {
    const Eigen::Index per = 1 + d + d * (d + 1) / 2;
    const StatsFn fn = statsFn(d);
    double out[1 + kMaxFixedDim + kMaxFixedDim * (kMaxFixedDim + 1) / 2];
    for (Eigen::Index c = 0; c < k; ++c) {
      std::fill(out, out + per, 0.0);
      fn(X.data() + r0, X.rows(), resp.col(c).data() + base, len, out);
      stats->nk(c) = out[0];
      for (Eigen::Index i = 0; i < d; ++i) stats->s1(i, c) = out[1 + i];
      for (Eigen::Index q = 0; q < d * (d + 1) / 2; ++q) stats->s2(q, c) = out[1 + d + q];
    }
    return;
  }
  const auto r = resp.middleRows(base, len);
  stats->nk = r.colwise().sum().transpose();
  // Coefficient-wise products (each entry one contiguous dot product of two columns): no blocking buffers, so no
  // allocation, and for these shapes (D(D+1)/2 x len x K) as fast as the blocked product.
  stats->s1.noalias() = X.middleRows(r0, len).transpose().lazyProduct(r);
  stats->s2.noalias() = feats->middleRows(r0, len).transpose().lazyProduct(r);
}

}  // namespace

void prepareInto(const Eigen::VectorXd& priors, const Eigen::MatrixXd& means, const std::vector<Eigen::MatrixXd>& covs,
                 Prepared& p) {
  const auto k = priors.size();
  const auto d = means.rows();
  p.means = means;
  p.chol.resize(static_cast<size_t>(k));
  p.chol_packed.resize(d * d, k);
  p.log_norm.resize(k);
  for (Eigen::Index c = 0; c < k; ++c) {
    const auto cs = static_cast<size_t>(c);
    choleskyLower(covs[cs], p.llt, p.jittered, p.chol[cs], c);
    p.chol_packed.col(c) = Eigen::Map<const Eigen::VectorXd>(p.chol[cs].data(), d * d);
    const double log_det = 2.0 * p.chol[cs].diagonal().array().log().sum();
    const double lp = priors(c) > 0.0 ? std::log(priors(c)) : -std::numeric_limits<double>::infinity();
    p.log_norm(c) = lp - 0.5 * (static_cast<double>(d) * kLog2Pi + log_det);
  }
}

Prepared prepare(const Eigen::VectorXd& priors, const Eigen::MatrixXd& means,
                 const std::vector<Eigen::MatrixXd>& covs) {
  Prepared p;
  prepareInto(priors, means, covs, p);
  return p;
}

bool useAvx2() {
  return g_use_avx2.load(std::memory_order_relaxed);
}

bool setUseAvx2(bool on) {
  g_use_avx2.store(on && kCpuHasAvx2, std::memory_order_relaxed);
  return useAvx2();
}

double expNonPositive(double v) {
  return expNonPositiveInline(v);
}

bool assignNearestRows(const Eigen::MatrixXd& Xt, const Eigen::MatrixXd& C, std::vector<int>& labels,
                       Eigen::VectorXd& min_d, Eigen::VectorXd& lab) {
  const Eigen::Index n = Xt.rows(), d = Xt.cols(), k = C.cols();
  min_d.resize(n);
  lab.resize(n);
  labels.resize(static_cast<size_t>(n));
  const auto which = static_cast<std::size_t>(d <= kMaxFixedDim ? d : 0);
#if COCARRY_GMM_AVX2
  const AssignFn fn = useAvx2() ? kAvx2Assign[which] : kPortableAssign[which];
#else
  const AssignFn fn = kPortableAssign[which];
#endif
  fn(Xt.data(), n, d, C.data(), k, min_d.data(), lab.data());
  bool changed = false;
  for (Eigen::Index i = 0; i < n; ++i) {
    const int l = static_cast<int>(lab(i));
    if (labels[static_cast<size_t>(i)] != l) changed = true;
    labels[static_cast<size_t>(i)] = l;
  }
  return changed;
}

Eigen::MatrixXd productFeatures(const Eigen::MatrixXd& X) {
  const Eigen::Index d = X.cols();
  Eigen::MatrixXd f(X.rows(), d * (d + 1) / 2);
  Eigen::Index p = 0;
  for (Eigen::Index j = 0; j < d; ++j)
    for (Eigen::Index i = j; i < d; ++i) f.col(p++) = X.col(i).cwiseProduct(X.col(j));
  return f;
}

struct EStepWorkspace {
  std::vector<Workspace> threads;
  std::vector<Stats> chunk_stats;
  Eigen::Index chunk = -1, k = -1, d = -1;
};

void EStepWorkspaceDeleter::operator()(EStepWorkspace* w) const {
  delete w;
}

EStepWorkspacePtr makeEStepWorkspace() {
  return EStepWorkspacePtr(new EStepWorkspace);
}

void eStep(const Eigen::MatrixXd& X, const Eigen::MatrixXd* feats, const Prepared& p, int threads, Eigen::VectorXd& ll,
           Eigen::MatrixXd* resp_out, Stats* stats, EStepWorkspace* persistent) {
  const Eigen::Index n = X.rows();
  const Eigen::Index d = X.cols();
  const Eigen::Index k = p.log_norm.size();
  const Eigen::Index chunks = (n + kChunkRows - 1) / kChunkRows;
  ll.resize(n);
  if (resp_out) resp_out->resize(n, k);
  const Eigen::Index nt = std::max<Eigen::Index>(1, std::min<Eigen::Index>(threads, chunks));
  EStepWorkspace local;
  EStepWorkspace& ws = persistent ? *persistent : local;
  const Eigen::Index chunk = resp_out ? std::min(kBlockRows, n) : std::min(kChunkRows, n);
  if (ws.chunk != chunk || ws.k != k || ws.d != d || static_cast<Eigen::Index>(ws.threads.size()) < nt) {
    ws.threads.clear();
    for (Eigen::Index t = 0; t < nt; ++t) ws.threads.emplace_back(chunk, k, d);
    ws.chunk = chunk;
    ws.k = k;
    ws.d = d;
  }
  if (stats) ws.chunk_stats.resize(static_cast<size_t>(chunks));
  auto worker = [&](int t) {
    Workspace& w = ws.threads[static_cast<size_t>(t)];
    for (Eigen::Index ch = t; ch < chunks; ch += nt) {
      const Eigen::Index r0 = ch * kChunkRows;
      Stats* st = nullptr;
      if (stats) {
        st = &ws.chunk_stats[static_cast<size_t>(ch)];
        st->reset(k, d);
      }
      processChunk(X, feats, r0, std::min(kChunkRows, n - r0), p, w, ll, resp_out, st);
    }
  };
  runOnThreads(static_cast<int>(nt), worker);
  if (stats) {
    stats->reset(k, d);
    for (Eigen::Index ch = 0; ch < chunks; ++ch) stats->add(ws.chunk_stats[static_cast<size_t>(ch)]);
  }
}

}  // namespace cocarry::learning::detail
