// Training on synthetic demonstrations: model shape and bookkeeping, reproduction errors on the training data.
#include <gtest/gtest.h>

#include <cstdio>
#include <functional>

#include "learning/metrics.hpp"
#include "learning/stiffness.hpp"
#include "lfd/report.hpp"
#include "lfd/training.hpp"
#include "synthetic.hpp"
#ifdef COCARRY_HAVE_CONTROL
#include "control/reproduction.hpp"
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
    EXPECT_LT(rep.force_mae_percent, 10.0);
    EXPECT_GT(rep.force_max_abs, 4.9);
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
  EXPECT_GT(rep.force_mae_percent, 50.0);
  EXPECT_LE(rep.force_mae, 1.05 * mean_abs);
}

TEST(Training, CarryGmrVelocityErrorIsSmall) {
  const StageReport& rep = trained().report.stages[1];
  std::printf("[ training ] carry: GMR velocity MAE %.4f m/s = %.2f %% of max |v_i| %.3f m/s (max speed %.3f m/s)\n",
              rep.velocity_mae, rep.velocity_mae_percent, rep.velocity_max_abs, rep.max_speed);
  EXPECT_LT(rep.velocity_mae_percent, 5.0);
  EXPECT_GT(rep.max_speed, 0.1);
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
