#include "cocarry/lfd/training.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "cocarry/learning/gmr.hpp"
#include "cocarry/learning/metrics.hpp"
#include "cocarry/learning/stiffness.hpp"

namespace cocarry::lfd {
namespace {

const double* interval(const Segments& s, int stage) {
  return stage == learning::kStageLift ? s.lift : stage == learning::kStageCarry ? s.carry : s.lower;
}

// Index of the sample nearest in time to t.
size_t nearest(const Demonstration& d, double t) {
  const auto it =
      std::lower_bound(d.samples.begin(), d.samples.end(), t, [](const DemoSample& s, double v) { return s.t < v; });
  if (it == d.samples.end()) return d.samples.size() - 1;
  const size_t i = static_cast<size_t>(it - d.samples.begin());
  if (i > 0 && t - d.samples[i - 1].t < it->t - t) return i - 1;
  return i;
}

void checkInterval(const Demonstration& d, const Segments& s, int stage) {
  const double* iv = interval(s, stage);
  if (d.samples.empty()) throw InputError(d.source + ": empty demonstration");
  const double t0 = d.samples.front().t, t1 = d.samples.back().t;
  if (!(iv[0] < iv[1]) || iv[1] <= t0 || iv[0] >= t1)
    throw InputError(d.source + ": stage " + stageName(stage) + " [" + std::to_string(iv[0]) + ", " +
                     std::to_string(iv[1]) + "] s lies outside the demonstration (" + std::to_string(t0) + " to " +
                     std::to_string(t1) + " s)");
}

}  // namespace

void TrainOptions::validate() const {
  if (k_lift < 1 || k_carry < 1 || k_lower < 1) throw InputError("training: K must be >= 1 for every stage");
  if (use_bic && (bic_k_min < 1 || bic_k_max < bic_k_min))
    throw InputError("training: invalid BIC range " + std::to_string(bic_k_min) + ":" + std::to_string(bic_k_max));
  if (!(sample_rate_hz > 0) || !std::isfinite(sample_rate_hz))
    throw InputError("training: sample_rate_hz must be positive");
  if (min_samples_per_component < 1) throw InputError("training: min_samples_per_component must be >= 1");
}

Eigen::MatrixXd stageData(const std::vector<Demonstration>& demos, const std::vector<Segments>& segments, int stage,
                          double sample_rate_hz) {
  const bool carry = stage == learning::kStageCarry;
  const double period = 1.0 / sample_rate_hz;
  std::vector<Eigen::Vector4d> rows;
  for (size_t d = 0; d < demos.size(); ++d) {
    const double* iv = interval(segments[d], stage);
    double next = iv[0];
    for (const DemoSample& s : demos[d].samples) {
      if (s.t < iv[0] - 1e-12) continue;
      if (s.t > iv[1] + 1e-12) break;
      if (s.t + 1e-9 < next) continue;
      while (next <= s.t + 1e-9) next += period;
      if (carry)
        rows.emplace_back(s.x.x(), s.x.y(), s.xdot.x(), s.xdot.y());
      else
        rows.emplace_back(s.x.z(), s.xdot.z(), s.f_demo.z(), 0.0);
    }
  }
  const int cols = carry ? 4 : 3;
  Eigen::MatrixXd data(static_cast<Eigen::Index>(rows.size()), cols);
  for (size_t i = 0; i < rows.size(); ++i) data.row(static_cast<Eigen::Index>(i)) = rows[i].head(cols).transpose();
  return data;
}

TrainResult trainStages(const std::vector<Demonstration>& demos, const std::vector<Segments>& segments,
                        const TrainOptions& options) {
  using Clock = std::chrono::steady_clock;
  const auto t_all = Clock::now();
  options.validate();
  if (demos.empty()) throw InputError("training: no demonstrations");
  if (demos.size() != segments.size())
    throw InputError("training: " + std::to_string(demos.size()) + " demonstrations but " +
                     std::to_string(segments.size()) + " segment sets");
  TrainResult res;
  res.report.options = options;
  res.report.segments = segments;
  for (size_t d = 0; d < demos.size(); ++d) {
    res.report.sources.push_back(demos[d].source);
    validateSegments(segments[d], demos[d].source);
    for (int st = 1; st <= 3; ++st) checkInterval(demos[d], segments[d], st);
  }

  for (int stage = kStageLift; stage <= kStageLower; ++stage) {
    const auto t_stage = Clock::now();
    const bool carry = stage == learning::kStageCarry;
    StageReport rep;
    rep.stage = stageName(stage);
    rep.stage_code = stage;
    rep.demonstrations = static_cast<int>(demos.size());
    const Eigen::MatrixXd data = stageData(demos, segments, stage, options.sample_rate_hz);
    rep.samples = static_cast<int>(data.rows());
    int k = stage == learning::kStageLift ? options.k_lift : carry ? options.k_carry : options.k_lower;
    learning::GmmFitOptions fo = options.base;
    fo.seed = options.seed + static_cast<std::uint64_t>(stage);
    const auto need = [&](int kk) { return static_cast<long>(options.min_samples_per_component) * kk; };
    if (options.use_bic) {
      const int k_hi = std::min<long>(options.bic_k_max, data.rows() / options.min_samples_per_component);
      if (k_hi < options.bic_k_min)
        throw InputError("stage " + rep.stage + ": " + std::to_string(data.rows()) + " training samples (" +
                         std::to_string(demos.size()) + " demonstrations at " + std::to_string(options.sample_rate_hz) +
                         " Hz) are too few for the BIC range starting at K = " + std::to_string(options.bic_k_min) +
                         ": need at least " + std::to_string(need(options.bic_k_min)) +
                         " (min_samples_per_component = " + std::to_string(options.min_samples_per_component) + ")");
      const learning::BicResult b = learning::bicSweep(data, options.bic_k_min, k_hi, fo);
      rep.bic = b.entries;
      k = b.best_k;
    }
    if (data.rows() < need(k))
      throw InputError("stage " + rep.stage + ": " + std::to_string(data.rows()) + " training samples (" +
                       std::to_string(demos.size()) + " demonstrations at " + std::to_string(options.sample_rate_hz) +
                       " Hz) are too few for K = " + std::to_string(k) + " components: need at least " +
                       std::to_string(need(k)) +
                       " (min_samples_per_component = " + std::to_string(options.min_samples_per_component) + ")");
    fo.num_components = k;
    const std::vector<std::string> names =
        carry ? std::vector<std::string>{"x", "y", "dx", "dy"} : std::vector<std::string>{"z", "dz", "f_z"};
    const std::vector<std::string> units =
        carry ? std::vector<std::string>{"m", "m", "m/s", "m/s"} : std::vector<std::string>{"m", "m/s", "N"};
    learning::GmmFitResult fit = learning::fitGmm(data, fo, names, units);
    learning::GmmModel& m = fit.model;
    rep.k = k;
    rep.converged = fit.status.converged;
    rep.iterations = fit.status.iterations;
    rep.mean_log_likelihood = fit.status.mean_log_likelihood;
    m.stage = stage;
    m.version = options.version;
    m.mean_log_likelihood = fit.status.mean_log_likelihood;
    m.num_demonstrations = static_cast<int>(demos.size());
    if (carry) {
      m.inputs = {0, 1};
      m.outputs = {2, 3};
    } else {
      m.inputs = {0};
      m.outputs = {2};
    }
    // Start, target and durations from the segments.
    Eigen::Vector3d start = Eigen::Vector3d::Zero(), target = Eigen::Vector3d::Zero();
    double longest = 0, total = 0;
    for (size_t d = 0; d < demos.size(); ++d) {
      const double* iv = interval(segments[d], stage);
      const Demonstration& demo = demos[d];
      const double a = std::max(iv[0], demo.samples.front().t), b = std::min(iv[1], demo.samples.back().t);
      start += demo.samples[nearest(demo, a)].x;
      target += demo.samples[nearest(demo, b)].x;
      longest = std::max(longest, b - a);
      total += b - a;
    }
    m.start = start / static_cast<double>(demos.size());
    m.target = target / static_cast<double>(demos.size());
    m.duration_s = longest;
    rep.start = m.start;
    rep.target = m.target;
    rep.duration_s = longest;
    rep.mean_duration_s = total / static_cast<double>(demos.size());

    if (!carry) {
      const Eigen::MatrixXd pos = data.col(0), force = data.col(2);
      learning::StiffnessOptions so;
      so.non_negative = options.stiffness_non_negative;
      so.biased = options.impedance_form == learning::kImpedanceBiased;
      so.force_dims = {2};
      m.impedance_form = options.impedance_form;
      const learning::StiffnessResult sr = learning::estimateStiffness(m, {0}, pos, force, so);
      m.stiffness = sr.stiffness;
      rep.stiffness_condition_number = sr.condition_number;
      rep.stiffness_rank = sr.rank;
      rep.stiffness_residual_rms = sr.residual_rms;
      rep.stiffness_clamped = sr.num_clamped;
      learning::ImpedanceModel imp(m);
      const Eigen::MatrixXd f_s = imp.forces(pos);
      const learning::ErrorMetrics em = learning::errorMetrics(force, f_s);
      rep.force_mae = em.mae;
      rep.force_max_abs = em.max_abs_ref;
      rep.force_mae_percent = em.mae_percent;
    } else {
      learning::Gmr gmr(m, m.inputs, m.outputs);
      Eigen::MatrixXd v_hat(data.rows(), 2);
      Eigen::VectorXd in(2), out(2);
      for (Eigen::Index i = 0; i < data.rows(); ++i) {
        in = data.row(i).head<2>().transpose();
        gmr.queryMean(in, out);
        v_hat.row(i) = out.transpose();
      }
      const Eigen::MatrixXd v = data.rightCols(2);
      const learning::ErrorMetrics em = learning::errorMetrics(v, v_hat);
      rep.velocity_mae = em.mae;
      rep.velocity_max_abs = em.max_abs_ref;
      rep.velocity_mae_percent = em.mae_percent;
      rep.max_speed = v.rowwise().norm().maxCoeff();
    }
    m.validate();
    rep.fit_time_s = std::chrono::duration<double>(Clock::now() - t_stage).count();
    (stage == learning::kStageLift ? res.lift : carry ? res.carry : res.lower) = std::move(m);
    res.report.stages.push_back(rep);
  }
  res.report.total_time_s = std::chrono::duration<double>(Clock::now() - t_all).count();
  return res;
}

}  // namespace cocarry::lfd
