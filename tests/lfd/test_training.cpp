// Training on synthetic demonstrations: model shape and bookkeeping, reproduction errors on the training data.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>

#include "cocarry/learning/metrics.hpp"
#include "cocarry/learning/stiffness.hpp"
#include "cocarry/lfd/report.hpp"
#include "cocarry/lfd/training.hpp"
#include "synthetic.hpp"
#ifdef COCARRY_HAVE_CONTROL
#include "cocarry/control/reproduction.hpp"
#endif

using namespace cocarry;
using namespace cocarry::lfd;

namespace {
struct Set {
  std::vector<Demonstration> demos;
  std::vector<Segments> segments;
  std::vector<test::SynthDemo> synth;
};
Set makeSet(int n, bool auto_segment) {
  Set s;
  for (int i = 0; i < n; ++i) {
    test::SynthOptions o;
    o.seed = 100 + static_cast<std::uint64_t>(i);
    s.synth.push_back(test::makeDemo(o));
    const test::SynthDemo& d = s.synth.back();
    s.demos.push_back(d.demo);
    if (auto_segment) {
      s.segments.push_back(segmentDemonstration(d.demo));
    } else {
      Segments g;
      g.lift[0] = d.lift[0];
      g.lift[1] = d.lift[1];
      g.carry[0] = d.carry[0];
      g.carry[1] = d.carry[1];
      g.lower[0] = d.lower[0];
      g.lower[1] = d.lower[1];
      s.segments.push_back(g);
    }
  }
  return s;
}
}  // namespace

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

// One training run shared by the tests below (4 demonstrations, automatic segmentation, default K).
const TrainResult& trained() {
  static const TrainResult r = [] {
    const Set s = makeSet(4, true);
    TrainOptions o;
    o.version = 77;
    return trainStages(s.demos, s.segments, o);
  }();
  return r;
}
const Set& trainedSet() {
  static const Set s = makeSet(4, true);
  return s;
}

// --- Independent scoring (the implementation's report is not trusted to score itself) ---------------------------
// Training rows of one stage, taken here from the demonstrations: the samples with t in [start, end] of the segment,
// downsampled to `rate_hz` by keeping the first sample at or after each multiple of the period from the start.
struct StageRows {
  std::vector<double> z, dz, fz;       // lift / lower
  std::vector<Eigen::Vector2d> xy, v;  // carry
};
StageRows stageRows(const Set& s, int stage, double rate_hz) {
  StageRows r;
  const double period = 1.0 / rate_hz;
  for (size_t d = 0; d < s.demos.size(); ++d) {
    const Segments& g = s.segments[d];
    const double* iv = stage == 1 ? g.lift : stage == 2 ? g.carry : g.lower;
    double next = iv[0];
    for (const DemoSample& x : s.demos[d].samples) {
      if (x.t < iv[0] - 1e-12 || x.t + 1e-9 < next) continue;
      if (x.t > iv[1] + 1e-12) break;
      while (next <= x.t + 1e-9) next += period;
      r.z.push_back(x.x.z());
      r.dz.push_back(x.xdot.z());
      r.fz.push_back(x.f_demo.z());
      r.xy.emplace_back(x.x.x(), x.x.y());
      r.v.emplace_back(x.xdot.x(), x.xdot.y());
    }
  }
  return r;
}
// Weights of the model's input marginal: w_k(x) = pi_k N(x | mu_k^in, S_k^in,in) / sum_j pi_j N(x | mu_j^in, ...).
Eigen::VectorXd inputWeights(const learning::GmmModel& m, const Eigen::VectorXd& x) {
  const auto& in = m.inputs;
  const auto p = static_cast<Eigen::Index>(in.size());
  Eigen::VectorXd l(m.numComponents());
  for (int k = 0; k < m.numComponents(); ++k) {
    Eigen::VectorXd mu(p);
    Eigen::MatrixXd c(p, p);
    for (Eigen::Index a = 0; a < p; ++a) {
      mu(a) = m.means[static_cast<size_t>(k)](in[static_cast<size_t>(a)]);
      for (Eigen::Index b = 0; b < p; ++b)
        c(a, b) = m.covariances[static_cast<size_t>(k)](in[static_cast<size_t>(a)], in[static_cast<size_t>(b)]);
    }
    const Eigen::VectorXd e = x - mu;
    l(k) = std::log(m.priors(k)) - 0.5 * std::log(c.determinant()) - 0.5 * e.dot(c.ldlt().solve(e));
  }
  const Eigen::VectorXd w = (l.array() - l.maxCoeff()).exp();
  return w / w.sum();
}
struct Score {
  double mae = 0, max_abs = 0, percent = 0;
  int n = 0;
};
// Lift / lower: f_s(z) = sum_k w_k(z) (b mu_k^f + K_k (mu_k^z - z)), b = 1 for the biased form, 0 for eq. (9);
// MAE = mean |f_z - f_s(z)| over the rows, as a percentage of max |f_z|.
Score forceScore(const learning::GmmModel& m, const StageRows& r) {
  Score s;
  const double b = m.impedance_form == learning::kImpedanceBiased ? 1.0 : 0.0;
  for (size_t i = 0; i < r.z.size(); ++i) {
    const Eigen::VectorXd w = inputWeights(m, Eigen::VectorXd::Constant(1, r.z[i]));
    double f = 0;
    for (int k = 0; k < m.numComponents(); ++k) {
      const Eigen::VectorXd& mu = m.means[static_cast<size_t>(k)];
      f += w(k) * (b * mu(2) + m.stiffness(k) * (mu(0) - r.z[i]));
    }
    s.mae += std::abs(r.fz[i] - f);
    s.max_abs = std::max(s.max_abs, std::abs(r.fz[i]));
  }
  s.n = static_cast<int>(r.z.size());
  s.mae /= s.n;
  s.percent = 100 * s.mae / s.max_abs;
  return s;
}
// Carry: GMR v(x) = sum_k h_k(x) (mu_k^v + S_k^vx (S_k^xx)^-1 (x - mu_k^x)); MAE over both axes of every row, as a
// percentage of the largest |velocity component|.
Score velocityScore(const learning::GmmModel& m, const StageRows& r) {
  Score s;
  for (size_t i = 0; i < r.xy.size(); ++i) {
    const Eigen::VectorXd x = r.xy[i];
    const Eigen::VectorXd h = inputWeights(m, x);
    Eigen::Vector2d v = Eigen::Vector2d::Zero();
    for (int k = 0; k < m.numComponents(); ++k) {
      const Eigen::VectorXd& mu = m.means[static_cast<size_t>(k)];
      const Eigen::MatrixXd& c = m.covariances[static_cast<size_t>(k)];
      v += h(k) * (mu.tail<2>() + c.block<2, 2>(2, 0) * c.block<2, 2>(0, 0).ldlt().solve(x - mu.head<2>()));
    }
    s.mae += (r.v[i] - v).cwiseAbs().sum();
    s.max_abs = std::max(s.max_abs, r.v[i].cwiseAbs().maxCoeff());
  }
  s.n = static_cast<int>(r.xy.size());
  s.mae /= 2.0 * s.n;
  s.percent = 100 * s.mae / s.max_abs;
  return s;
}

TEST(Training, ModelsHaveTheShapesAndBookkeepingTheReproductionNeeds) {
  const TrainResult& r = trained();
  const Set& s = trainedSet();
  const learning::GmmModel* models[3] = {&r.lift, &r.carry, &r.lower};
  for (int st = 0; st < 3; ++st) {
    const learning::GmmModel& m = *models[st];
    SCOPED_TRACE(st);
    m.validate();
    EXPECT_EQ(m.stage, st + 1);
    EXPECT_EQ(m.version, 77);
    EXPECT_EQ(m.num_demonstrations, 4);
    if (st == 1) {
      EXPECT_EQ(m.dim_names, (std::vector<std::string>{"x", "y", "dx", "dy"}));
      EXPECT_EQ(m.dim_units, (std::vector<std::string>{"m", "m", "m/s", "m/s"}));
      EXPECT_EQ(m.inputs, (std::vector<int>{0, 1}));
      EXPECT_EQ(m.outputs, (std::vector<int>{2, 3}));
      EXPECT_EQ(m.numComponents(), 12);
      EXPECT_EQ(m.stiffness.size(), 0);
    } else {
      EXPECT_EQ(m.dim_names, (std::vector<std::string>{"z", "dz", "f_z"}));
      EXPECT_EQ(m.dim_units, (std::vector<std::string>{"m", "m/s", "N"}));
      EXPECT_EQ(m.inputs, (std::vector<int>{0}));
      EXPECT_EQ(m.outputs, (std::vector<int>{2}));
      EXPECT_EQ(m.numComponents(), 10);
      ASSERT_EQ(m.stiffness.size(), 10);
      EXPECT_TRUE((m.stiffness.array() >= 0).all());
    }
    // Start / target: mean true end points; duration: the longest true stage.
    Eigen::Vector3d start = Eigen::Vector3d::Zero(), target = Eigen::Vector3d::Zero();
    double longest = 0;
    for (const auto& d : s.synth) {
      const double* iv = st == 0 ? d.lift : st == 1 ? d.carry : d.lower;
      longest = std::max(longest, iv[1] - iv[0]);
      target += st == 0 ? d.end_lift : st == 1 ? d.end_carry : d.end_lower;
      start += st == 0 ? d.demo.samples.front().x : st == 1 ? d.end_lift : d.end_carry;
    }
    EXPECT_LT((m.target - target / 4).norm(), 0.005) << m.target.transpose();
    EXPECT_LT((m.start - start / 4).norm(), 0.005) << m.start.transpose();
    EXPECT_NEAR(m.duration_s, longest, 0.5);
  }
  EXPECT_NEAR(r.lift.target.z() - r.lift.start.z(), 0.16, 0.005);
  EXPECT_NEAR(r.carry.target.x() - r.carry.start.x(), 0.9, 0.005);
  EXPECT_NEAR(r.carry.target.y() - r.carry.start.y(), -1.35, 0.005);
}

// The learned lift/lower force against the demonstrator's f_z on the training data. The demonstrator's force is the
// weight share m g / 2 = 4.9 N plus a lead of up to ~3.8 N: always up. Eq. (9) as printed,
// f_s(z) = sum_k w_k(z) K_k (mu_k - z), is a sum of attractors to the component means: at each mean the dominant term
// vanishes and it changes sign on either side, so it cannot produce a one-signed force over the data and least
// squares leaves it near zero (MAE ~75 % of max |f_z|). The default biased form adds each component's mean force,
// f_s = sum_k w_k (mu_k^f + K_k (mu_k - z)); K then fits the position-dependent rest. Noise on f_z is 0.05 N
// and the GMM's 10 components cannot follow the lead's shape exactly: we require under 10 % of max (the paper's
// worst case in reproduction is 8.35 %), and that the paper's form does no better than predicting zero.
TEST(Training, BiasedImpedanceReproducesTheDemonstratorForce) {
  const TrainResult& r = trained();
  const Set& s = trainedSet();
  for (int st : {0, 2}) {
    const StageReport& rep = r.report.stages[static_cast<size_t>(st)];
    const Eigen::MatrixXd d = stageData(s.demos, s.segments, st + 1, 100.0);
    const double mean_abs = d.col(2).cwiseAbs().mean();
    std::printf(
        "[ training ] %s: force MAE %.3f N = %.1f %% of max %.2f N (mean |f_z| %.3f N); stiffness cond %.1f, "
        "rank %d, %d clamped\n",
        rep.stage.c_str(), rep.force_mae, rep.force_mae_percent, rep.force_max_abs, mean_abs,
        rep.stiffness_condition_number, rep.stiffness_rank, rep.stiffness_clamped);
    // Scored here from the model and the demonstrations: the pass condition is on this figure; the report's own
    // figure must agree with it (same rows, same formula: to rounding).
    const Score sc = forceScore(*(st == 0 ? &r.lift : &r.lower), stageRows(s, st + 1, 100.0));
    std::printf("[ training ] %s: independent force MAE %.4f N = %.2f %% of max %.3f N over %d rows\n",
                rep.stage.c_str(), sc.mae, sc.percent, sc.max_abs, sc.n);
    ASSERT_EQ(sc.n, rep.samples);
    EXPECT_LT(sc.percent, 10.0);
    EXPECT_GT(sc.max_abs, 4.9);
    EXPECT_NEAR(rep.force_mae, sc.mae, 1e-9 * sc.max_abs);
    EXPECT_NEAR(rep.force_max_abs, sc.max_abs, 1e-12);
  }
}

TEST(Training, PaperImpedanceFormCannotHoldAOneSignedForce) {
  const Set& s = trainedSet();
  TrainOptions o;
  o.impedance_form = learning::kImpedancePaper;
  const TrainResult r = trainStages(s.demos, s.segments, o);
  const StageReport& rep = r.report.stages[0];
  const Eigen::MatrixXd d = stageData(s.demos, s.segments, 1, 100.0);
  const double mean_abs = d.col(2).cwiseAbs().mean();
  std::printf("[ training ] lift, paper's eq. (9): force MAE %.3f N = %.1f %% of max (predicting 0: %.3f N)\n",
              rep.force_mae, rep.force_mae_percent, mean_abs);
  const Score sc = forceScore(r.lift, stageRows(s, 1, 100.0));
  std::printf("[ training ] lift, paper's eq. (9), independent: MAE %.3f N = %.1f %% of max\n", sc.mae, sc.percent);
  ASSERT_EQ(r.lift.impedance_form, learning::kImpedancePaper);
  EXPECT_GT(sc.percent, 50.0);
  EXPECT_LE(sc.mae, 1.05 * mean_abs);
  EXPECT_NEAR(rep.force_mae, sc.mae, 1e-9 * sc.max_abs);
}

TEST(Training, CarryGmrVelocityErrorIsSmall) {
  const StageReport& rep = trained().report.stages[1];
  std::printf("[ training ] carry: GMR velocity MAE %.4f m/s = %.2f %% of max |v_i| %.3f m/s (max speed %.3f m/s)\n",
              rep.velocity_mae, rep.velocity_mae_percent, rep.velocity_max_abs, rep.max_speed);
  const Score sc = velocityScore(trained().carry, stageRows(trainedSet(), 2, 100.0));
  double speed = 0;
  for (const auto& v : stageRows(trainedSet(), 2, 100.0).v) speed = std::max(speed, v.norm());
  std::printf("[ training ] carry, independent: GMR velocity MAE %.5f m/s = %.2f %% of max %.4f m/s\n", sc.mae,
              sc.percent, sc.max_abs);
  ASSERT_EQ(sc.n, rep.samples);
  EXPECT_LT(sc.percent, 5.0);
  EXPECT_GT(speed, 0.1);
  EXPECT_NEAR(rep.velocity_mae, sc.mae, 1e-9 * sc.max_abs);
  EXPECT_NEAR(rep.max_speed, speed, 1e-12);
}

TEST(Training, ReportJson) {
  const nlohmann::json j = trainReportToJson(trained().report);
  EXPECT_EQ(j["stages"].size(), 3u);
  EXPECT_EQ(j["stages"][0]["stage"], "lift");
  EXPECT_TRUE(j["stages"][0]["training_force_error"].contains("mae_percent_of_max"));
  EXPECT_TRUE(j["stages"][1]["training_velocity_error"].contains("mae_m_s"));
  EXPECT_EQ(j["demonstrations"].size(), 4u);
  EXPECT_EQ(j["options"]["version"], 77);
}

TEST(Training, TooFewSamplesNamesTheStageAndCounts) {
  Set s = makeSet(1, false);
  TrainOptions o;
  o.sample_rate_hz = 5;  // lift: 4 s * 5 Hz ~ 21 samples < 5 * 10
  const std::string e = errorOf([&] { trainStages(s.demos, s.segments, o); });
  EXPECT_NE(e.find("stage lift"), std::string::npos) << e;
  EXPECT_NE(e.find("too few for K = 10"), std::string::npos) << e;
  EXPECT_NE(e.find("need at least 50"), std::string::npos) << e;
}

TEST(Training, BadInputsAreClearErrors) {
  Set s = makeSet(1, false);
  TrainOptions o;
  EXPECT_NE(errorOf([&] { trainStages(s.demos, {}, o); }).find("1 demonstrations but 0 segment sets"),
            std::string::npos);
  Segments late = s.segments[0];
  late.lower[0] = 100;
  late.lower[1] = 110;
  const std::string e = errorOf([&] { trainStages(s.demos, {late}, o); });
  EXPECT_NE(e.find("synthetic-100: stage lower"), std::string::npos) << e;
  EXPECT_NE(e.find("outside the demonstration"), std::string::npos) << e;
  EXPECT_NE(errorOf([&] { trainStages({}, {}, o); }).find("no demonstrations"), std::string::npos);
}

TEST(Training, BicChoosesKInRangeAndReportsTheTable) {
  const Set s = makeSet(2, false);
  TrainOptions o;
  o.use_bic = true;
  o.bic_k_min = 2;
  o.bic_k_max = 4;
  o.sample_rate_hz = 20;
  o.base.restarts = 1;
  const TrainResult r = trainStages(s.demos, s.segments, o);
  for (const auto& st : r.report.stages) {
    EXPECT_GE(st.k, 2);
    EXPECT_LE(st.k, 4);
    EXPECT_EQ(st.bic.size(), 3u);
  }
  EXPECT_EQ(r.lift.numComponents(), r.report.stages[0].k);
}

#ifdef COCARRY_HAVE_CONTROL
TEST(Training, ReproductionPolicyAcceptsTheModels) {
  const TrainResult& r = trained();
  StageModels m;
  m.lift = r.lift;
  m.carry = r.carry;
  m.lower = r.lower;
  EXPECT_NO_THROW(ReproductionPolicy(m, ReproductionParams{}));
}
#endif
