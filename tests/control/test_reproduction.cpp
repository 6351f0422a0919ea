#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "cocarry/control/reproduction.hpp"
#include "sample_models.hpp"

using namespace cocarry;

using test::carryModel;
using test::impedanceModel;

TEST(ReproductionPolicy, RunsLiftCarryLowerAndSwitchesOnTargets) {
  StageModels models;
  models.lift = impedanceModel(learning::kStageLift, 0.33, 0.49, 6.0);
  models.carry = carryModel();
  models.lower = impedanceModel(learning::kStageLower, 0.49, 0.33, 3.0);
  ReproductionPolicy p(models, ReproductionParams{});
  PolicyInput in;
  in.x = Eigen::Vector3d(0.6, 0, 0.33);
  p.start(in);
  PolicyOutput out = p.update(in);
  EXPECT_EQ(out.stage, kReproLift);
  EXPECT_TRUE(out.compliant[2]);
  EXPECT_FALSE(out.compliant[0]);
  // At the first component's mean the biased form gives that component's mean force (support), not zero.
  EXPECT_NEAR(out.force_offset.z(), 6.0, 0.01);
  in.x.z() = 0.4895;  // within tolerance_z (1 mm) of the lift target
  in.t = 2.0;
  out = p.update(in);
  EXPECT_EQ(out.stage, kReproCarry);
  EXPECT_NEAR(out.xdot_ff.x(), 0.05, 1e-6);  // GMR of the single component: its mean velocity
  EXPECT_FALSE(out.compliant[2]);
  in.x = Eigen::Vector3d(1.43, 0.05, 0.49);  // past the target along the demonstrated direction, 5 cm aside
  in.t = 20.0;
  out = p.update(in);
  EXPECT_EQ(out.stage, kReproLower);
  in.x.z() = 0.40;
  in.t = 21.0;
  EXPECT_EQ(p.update(in).stage, kReproLower);
  in.t = 26.1;  // the lower stage times out after its longest demonstration (5 s)
  out = p.update(in);
  EXPECT_EQ(out.stage, kReproDone);
  EXPECT_TRUE(out.done);
}

TEST(ReproductionPolicy, TheCarrysEndEnvelopeStopsItAtItsTargetInsteadOfCreepingOn) {
  // GMR is no attractor: the sample carry keeps its 0.05 m/s past the target (as a learned carry's last components
  // keep a few mm/s). Driven kinematically at the feed-forward it commands, with the end envelope (carry_end_gain
  // 2 / s) the carry slows as the target nears (0.05 m/s where 2.5 cm are left), comes to rest at it and ends there
  // (settle_speed 5 mm/s: within 2.5 mm); with the envelope off it passes the target at 0.05 m/s and only ends once
  // it is past (progress >= 1) and at rest, which it never is: its time-out.
  for (const double gain : {2.0, 0.0}) {
    SCOPED_TRACE(gain);
    StageModels models;
    models.carry = carryModel();
    ReproductionParams rp;
    rp.carry_end_gain = gain;
    ReproductionPolicy p(models, rp);
    PolicyInput in;
    in.x = Eigen::Vector3d(0.6, 0, 0.5);
    p.start(in);
    PolicyOutput out = p.update(in);
    ASSERT_EQ(out.stage, kReproCarry);
    double ended = -1, x_end = 0;
    for (int i = 1; i <= 60000 && ended < 0; ++i) {
      in.xdot = out.xdot_ff;
      in.x += 1e-3 * out.xdot_ff;
      in.t = i * 1e-3;
      const double left = 1.4 - in.x.x();
      out = p.update(in);
      if (out.stage != kReproCarry) {
        ended = in.t;
        x_end = in.x.x();
      } else if (gain > 0) {
        ASSERT_LE(out.xdot_ff.x(), gain * std::max(0.0, 1.4 - in.x.x()) + 1e-12) << "at " << left << " m left";
      }
    }
    ASSERT_GT(ended, 0);
    if (gain > 0) {
      EXPECT_NEAR(x_end, 1.4, rp.settle_speed / gain + 1e-4) << "at rest at the target";
      EXPECT_LT(ended, 17.0) << "0.8 m at 0.05 m/s (16 s), then the envelope's 2 / s: about 1 s more";
    } else {
      EXPECT_NEAR(ended, rp.timeout_factor * models.carry->duration_s, 2e-3) << "its time-out";
      EXPECT_GT(x_end, 1.4 + 0.1) << "well past the target";
    }
  }
}

// Following a partner slower than the demonstrations (a constant 6 N against the carry: the pace law's rate
// 1 - 6 / 10 = 0.4, 0.02 m/s), the carry's time-out counts the learned motion's time: 0.8 m take ~40 s against the
// demonstrations' 30 s, and the carry ends at rest at its target (before session 21 it ended by the 30 s wall-clock
// time-out, 0.2 m short).
TEST(ReproductionPolicy, FollowingASlowerPartnerTheCarrysTimeOutCountsTheLearnedMotionsTime) {
  StageModels models;
  models.carry = carryModel();
  ReproductionParams rp;
  rp.follow = true;
  ReproductionPolicy p(models, rp);
  PolicyInput in;
  in.x = Eigen::Vector3d(0.6, 0, 0.5);
  in.force = Eigen::Vector3d(-6.0, 0, 0);
  p.start(in);
  PolicyOutput out = p.update(in);
  ASSERT_EQ(out.stage, kReproCarry);
  double ended = -1, x_end = 0, rate = 0;
  for (int i = 1; i <= 120000 && ended < 0; ++i) {
    in.xdot = out.xdot_ff;
    in.x += 1e-3 * out.xdot_ff;
    in.t = i * 1e-3;
    out = p.update(in);
    if (i == 20000) rate = out.phase_rate;
    if (out.stage != kReproCarry) {
      ended = in.t;
      x_end = in.x.x();
    }
  }
  EXPECT_NEAR(rate, 0.4, 1e-6);
  ASSERT_GT(ended, 0);
  EXPECT_GT(ended, models.carry->duration_s + 5.0) << "not by the demonstrations' duration";
  EXPECT_LT(ended, 0.8 / (0.4 * 0.05) + 3.0) << "at its target: 40 s, then the end envelope";
  EXPECT_NEAR(x_end, 1.4, rp.tolerance_xy);
}

namespace {

/// The carry alone, following through the pivot: the object's axis across the carry (+x), its far end 0.6 m from the
/// grasp at (0.6, 0, 0.5); the far end `lead` m ahead along the carry is the axis (lead, sqrt(0.36 - lead^2), 0) / 0.6.
struct PivotFollow {
  explicit PivotFollow(const ReproductionParams& rp) : p(models(), rp) {
    in.x = Eigen::Vector3d(0.6, 0, 0.5);
    in.object_axis = Eigen::Vector3d::UnitY();
    in.object_axis_valid = true;
    p.start(in);
    out = p.update(in);
  }
  static StageModels models() {
    StageModels m;
    m.carry = carryModel();
    return m;
  }
  static ReproductionParams params(double lag_ref) {
    ReproductionParams rp;
    rp.follow = true;
    rp.follow_lag_ref = lag_ref;
    rp.object_length = 0.6;
    return rp;
  }
  static Eigen::Vector3d axis(double lead) { return Eigen::Vector3d(lead, std::sqrt(0.36 - lead * lead), 0) / 0.6; }
  ReproductionPolicy p;
  PolicyInput in;
  PolicyOutput out;
};

}  // namespace

// Following through the pivot grasp: the far end's lead along the carry (object_length times the encoder's axis,
// against its heading as the carry began) counts as follow_force_ref per follow_lag_ref of force. A partner 3 cm
// behind with no force (the object across the carry turns about the grasp): rate 1 - 0.03 / 0.1 = 0.7; 3 cm ahead:
// 1.3; without the rule (follow_lag_ref 0) the pace stays 1 whatever the far end does.
TEST(ReproductionPolicy, FollowingThroughThePivotTheFarEndsLeadSetsThePace) {
  for (const double lag_ref : {0.1, 0.0}) {
    for (const double lead : {-0.03, 0.03}) {
      SCOPED_TRACE(testing::Message() << "lag_ref " << lag_ref << " lead " << lead);
      PivotFollow r(PivotFollow::params(lag_ref));
      ReproductionPolicy& p = r.p;
      PolicyInput& in = r.in;
      PolicyOutput& out = r.out;
      ASSERT_EQ(out.stage, kReproCarry);
      in.object_axis = PivotFollow::axis(lead);
      for (int i = 1; i <= 2000; ++i) {
        in.t = i * 1e-3;
        out = p.update(in);
      }
      EXPECT_NEAR(out.phase_rate, lag_ref > 0 ? 1.0 + lead / lag_ref : 1.0, 1e-6);
      EXPECT_NEAR(out.xdot_ff.x(), 0.05 * out.phase_rate, 1e-9);
    }
  }
}

// A partner falling behind at 1 cm/s along the carry (the far end's lead, from the encoder, ramping from 0 to -2 cm
// over 2 s), then keeping pace 2 cm back: with follow_lag_td (2 s) the pace takes the lead's rate too, 1 + (lead +
// td * rate) / L_ref = 1 + (-0.02 - 0.02) / 0.1 = 0.6 at 2 s (0.8 from the lead alone), and once the partner keeps
// pace only the lead counts (0.8): a lasting offset slows the robot no more than the proportional law does.
TEST(ReproductionPolicy, FollowingAPartnerWhoFallsBehindThePaceTakesTheLeadsRateAndALastingOffsetOnlyItsLead) {
  for (const double td : {2.0, 0.0}) {
    SCOPED_TRACE(td);
    ReproductionParams rp = PivotFollow::params(0.1);
    rp.follow_lag_td = td;
    PivotFollow r(rp);
    ReproductionPolicy& p = r.p;
    PolicyInput& in = r.in;
    PolicyOutput& out = r.out;
    ASSERT_EQ(out.stage, kReproCarry);
    for (int i = 1; i <= 2000; ++i) {
      in.t = i * 1e-3;
      in.object_axis = PivotFollow::axis(-0.01 * in.t);
      out = p.update(in);
    }
    // The lead along the carry is the far end's x here (the axis' x times L): -0.02 m, falling at 0.01 m/s; the pace
    // estimate's low-pass (follow_tau 0.1 s) trails the ramp by ~0.1 s of it.
    const double ramp_lag = rp.follow_tau * 0.01 / rp.follow_lag_ref;
    EXPECT_NEAR(out.phase_rate, 1.0 + (-0.02 - td * 0.01) / 0.1 + ramp_lag, 0.01);
    for (int i = 2001; i <= 3000; ++i) {
      in.t = i * 1e-3;
      out = p.update(in);
    }
    EXPECT_NEAR(out.phase_rate, 1.0 - 0.02 / 0.1, 1e-3);
  }
}

// A carry held off its end across the demonstrated path (a partner leading on a path of their own, 5 cm aside) ends
// once it is at rest within tolerance_xy of the target along start -> target; before session 21 neither rule held
// there (5 cm from the target, the end envelope keeping it short of "past") and it ended by its time-out.
TEST(ReproductionPolicy, ACarryHeldAsideOfItsTargetEndsWhereItReachesItAlongThePath) {
  StageModels models;
  models.carry = carryModel();
  ReproductionPolicy p(models, ReproductionParams{});
  PolicyInput in;
  in.x = Eigen::Vector3d(0.6, 0, 0.5);
  p.start(in);
  PolicyOutput out = p.update(in);
  ASSERT_EQ(out.stage, kReproCarry);
  double ended = -1, x_end = 0;
  for (int i = 1; i <= 60000 && ended < 0; ++i) {
    in.xdot = Eigen::Vector3d(out.xdot_ff.x(), 0, 0);
    in.x.x() += 1e-3 * out.xdot_ff.x();
    in.x.y() = std::min(0.05, 0.05 * i * 1e-3);  // led 5 cm aside over the carry's first second, held there
    in.t = i * 1e-3;
    out = p.update(in);
    if (out.stage != kReproCarry) {
      ended = in.t;
      x_end = in.x.x();
    }
  }
  ASSERT_GT(ended, 0);
  EXPECT_LT(ended, 18.0) << "16 s at 0.05 m/s and the envelope, not the 30 s time-out";
  EXPECT_GT(x_end, 1.4 - ReproductionParams{}.tolerance_xy - 1e-9);
}

// The lowering begins 6 mm below the demonstrations' start height: in the stage's frame the learned force and the
// target are those of the demonstrations shifted by -6 mm; in absolute height the first query is 6 mm into the
// profile.
TEST(ReproductionPolicy, VerticalStagesAreQueriedInTheStagesFrame) {
  StageModels models;
  models.lower = impedanceModel(learning::kStageLower, 0.49, 0.33, 3.0);
  models.lower->means[0][2] = 5.0;  // force 5 N at the top, 3 N at the bottom
  for (const bool frame : {true, false}) {
    ReproductionParams rp;
    rp.vertical_stage_frame = frame;
    ReproductionPolicy p(models, rp);
    PolicyInput in;
    in.x = Eigen::Vector3d(0.6, 0, 0.484);
    p.start(in);
    PolicyOutput out = p.update(in);
    ASSERT_EQ(out.stage, kReproLower);
    learning::ImpedanceModel ref(*models.lower);
    Eigen::VectorXd z(1), f(1);
    z[0] = frame ? 0.49 : 0.484;
    ref.force(z, f);
    EXPECT_NEAR(out.force_offset.z(), f[0], 1e-12) << frame;
    EXPECT_NEAR(out.target.z(), frame ? 0.33 - 0.006 : 0.33, 1e-12);
    in.x.z() = 0.33 + 0.5 * rp.tolerance_z;  // within tolerance_z of the absolute target, 6 mm above the shifted one
    in.t = 1.0;
    EXPECT_EQ(p.update(in).stage, frame ? kReproLower : kReproDone) << frame;
  }
}

// A stage ends at its target only once its motion has settled there (settle_speed), as the demonstrations' segments
// end where their motion settles; the time-out still ends it.
TEST(ReproductionPolicy, StagesEndAtTheTargetOnceAtRest) {
  StageModels models;
  models.lift = impedanceModel(learning::kStageLift, 0.33, 0.49, 6.0);
  ReproductionParams rp;
  rp.settle_speed = 0.005;
  ReproductionPolicy p(models, rp);
  PolicyInput in;
  in.x = Eigen::Vector3d(0.6, 0, 0.33);
  p.start(in);
  in.x.z() = 0.49 - 0.5 * rp.tolerance_z;  // within tolerance_z of the target ...
  in.xdot.z() = 0.006;                     // ... still rising faster than settle_speed
  in.t = 2.0;
  EXPECT_EQ(p.update(in).stage, kReproLift);
  in.xdot.z() = 0.004;
  in.t = 2.5;
  EXPECT_EQ(p.update(in).stage, kReproDone);  // no carry or lower model: done
  ReproductionPolicy q(models, rp);
  in = PolicyInput{};
  in.x = Eigen::Vector3d(0.6, 0, 0.40);
  q.start(in);
  in.xdot.z() = 0.02;
  in.t = 5.01;  // the longest demonstration (5 s) has passed: time-out, moving or not
  EXPECT_EQ(q.update(in).stage, kReproDone);
}

// The carry begins 15 mm behind the demonstrated start along the path: in the carry's frame the GMR sees the
// demonstrated start (its velocity there) and the target moves with it; in absolute position it sees the offset.
TEST(ReproductionPolicy, CarryIsQueriedInTheCarrysFrame) {
  StageModels models;
  models.carry = carryModel();
  models.carry->covariances[0](0, 2) = models.carry->covariances[0](2, 0) = 1e-3;  // speed rises along x
  for (const bool frame : {true, false}) {
    ReproductionParams rp;
    rp.carry_stage_frame = frame;
    ReproductionPolicy p(models, rp);
    PolicyInput in;
    in.x = Eigen::Vector3d(0.585, 0, 0.5);
    p.start(in);
    const PolicyOutput out = p.update(in);
    ASSERT_EQ(out.stage, kReproCarry);
    // Single component, query noise sigma: v_x = 0.05 + 1e-3 / (0.1 + sigma^2) (x - 1.0).
    const double gain = 1e-3 / (0.1 + rp.carry_input_noise * rp.carry_input_noise);
    EXPECT_NEAR(out.xdot_ff.x(), 0.05 + gain * ((frame ? 0.6 : 0.585) - 1.0), 1e-12) << frame;
    EXPECT_NEAR(out.target.x(), frame ? 1.4 - 0.015 : 1.4, 1e-12) << frame;
  }
}

TEST(ReproductionPolicy, RefusesModelsItCannotUse) {
  StageModels models;
  models.lift = impedanceModel(learning::kStageLift, 0.33, 0.49, 6.0);
  models.lift->stiffness.resize(0);
  EXPECT_THROW(ReproductionPolicy(models, ReproductionParams{}), learning::ModelError);
  StageModels m2;
  m2.carry = carryModel();
  m2.carry->outputs = {2};
  EXPECT_THROW(ReproductionPolicy(m2, ReproductionParams{}), learning::ModelError);
}

// Following the partner's lowering (lower_lead_m): with the pivot encoder, the robot's end may go 2 cm below the
// partner's before the learned lowering force blends, over the next 1 cm, into a hold where it waits, and the
// lowering's clock stops while it does. The same inputs without the encoder give the learned force throughout.
namespace {
/// The encoder's axis (grasp -> far end) for the grasp at x and the far end at height z_far, the object's length L
/// along +x: the lowering tests' input.
PolicyInput alongXInput(double t, const Eigen::Vector3d& x, double z_far, double L) {
  PolicyInput in;
  in.t = t;
  in.x = x;
  const double dz = z_far - x.z();
  in.object_axis = Eigen::Vector3d(std::sqrt(L * L - dz * dz), 0, dz) / L;
  in.object_axis_valid = true;
  return in;
}
}  // namespace

TEST(ReproductionPolicy, TheLoweringWaitsForAPartnerWhoseEndStaysUp) {
  StageModels models;
  models.lift = impedanceModel(learning::kStageLift, 0.33, 0.49, 6.0);
  models.carry = carryModel();
  models.lower = impedanceModel(learning::kStageLower, 0.49, 0.33, 3.0);
  const double L = 0.6;
  ReproductionParams with, without;
  with.monitor = without.monitor = true;
  with.object_length = L;
  ReproductionPolicy p(models, with), ref(models, without);
  double t = 0;
  // The far end at height z_far, the grasp at x: the encoder's axis (grasp -> far end).
  const auto input = [&](const Eigen::Vector3d& x, double z_far) { return alongXInput(t, x, z_far, L); };
  PolicyOutput out, out_ref;
  const auto run = [&](const Eigen::Vector3d& x, double z_far, int ticks) {
    for (int i = 0; i < ticks; ++i, t += 1e-3) {
      const PolicyInput in = input(x, z_far);
      out = p.update(in);
      out_ref = ref.update(in);
    }
  };
  p.start(input(Eigen::Vector3d(0.6, 0, 0.33), 0.33));
  ref.start(input(Eigen::Vector3d(0.6, 0, 0.33), 0.33));
  run(Eigen::Vector3d(0.6, 0, 0.33), 0.33, 300);  // the lift's level: the object level
  run(Eigen::Vector3d(0.6, 0, 0.489), 0.489, 300);
  ASSERT_EQ(out.stage, kReproCarry);
  run(Eigen::Vector3d(1.0, 0, 0.489), 0.489, 300);  // the carry's level, as it began
  run(Eigen::Vector3d(1.43, 0, 0.489), 0.489, 300);
  ASSERT_EQ(out.stage, kReproLower);
  ASSERT_EQ(out.event, kEventNone);
  // 1.5 cm ahead of the partner's end: the learned force.
  run(Eigen::Vector3d(1.43, 0, 0.474), 0.489, 300);
  EXPECT_NEAR(out.force_offset.z(), out_ref.force_offset.z(), 1e-9);
  EXPECT_GT(out_ref.force_offset.z(), 1.0);
  // 2.5 cm: half-way through the blend (its hold point where the robot's end first passed 2 cm).
  run(Eigen::Vector3d(1.43, 0, 0.464), 0.489, 300);
  EXPECT_LT(out.force_offset.z(), out_ref.force_offset.z() - 0.5);
  EXPECT_GT(out.force_offset.z(), 0.0);
  // 4 cm, past the blend: the hold alone, a spring back up to where it began to wait (2.5 cm ahead, the position of
  // the first tick past 2 cm): 200 N/m x 1.5 cm = 3 N up.
  run(Eigen::Vector3d(1.43, 0, 0.449), 0.489, 300);
  EXPECT_NEAR(out.force_offset.z(), with.hold_stiffness * 0.015, 1e-6);
  EXPECT_EQ(out.event, kEventNone) << "a pace, not an anomaly";
  // Waiting, the lowering does not time out (the longest demonstration: 5 s); the reference's does.
  run(Eigen::Vector3d(1.43, 0, 0.449), 0.489, 6000);
  EXPECT_EQ(out.stage, kReproLower);
  EXPECT_EQ(out_ref.stage, kReproDone);
  // The partner lowers their end to the robot's (at 0.02 m/s: a far end falling at 0.25 m/s is a release): the
  // learned force again, that of the lowering's frame (it began 1 mm below the demonstrations' start).
  for (int i = 0; i < 2000; ++i) run(Eigen::Vector3d(1.43, 0, 0.449), 0.489 - 0.04 * (i + 1) / 2000.0, 1);
  run(Eigen::Vector3d(1.43, 0, 0.449), 0.449, 300);
  EXPECT_EQ(out.stage, kReproLower);
  EXPECT_EQ(out.event, kEventNone);
  learning::ImpedanceModel learned(*models.lower);
  Eigen::VectorXd z(1), f(1);
  z[0] = 0.449 + 0.001;
  learned.force(z, f);
  EXPECT_NEAR(out.force_offset.z(), f[0], 1e-9);
}

TEST(ReproductionPolicy, AStopInTheLoweringIsNamedWhenTheGraspComesToRestWithThePartnerBeforeTheDetectTime) {
  // The lowering at 0.04 m/s, both ends together; then the partner stops their end abruptly and the compliant grasp
  // comes to rest with them within 60 ms (5 kg, ctest partner.outside: the rule held 0.099 s, under stop_detect_s
  // 0.1 s, and the stop was never named; the lowering timed out while both stood). partner_stopped is named within
  // 0.3 s, lasts while they stand (longer than the lowering's time-out, which it pauses) and clears once they lower
  // on. Both slowing to rest together over 0.5 s (a partner who does not stop abruptly) names nothing.
  const double L = 0.6;
  enum Case { kAbrupt, kTogether };
  for (const Case c : {kAbrupt, kTogether}) {
    SCOPED_TRACE(c);
    StageModels models;
    models.lift = impedanceModel(learning::kStageLift, 0.33, 0.49, 6.0);
    models.carry = carryModel();
    models.lower = impedanceModel(learning::kStageLower, 0.49, 0.33, 3.0);
    ReproductionParams rp;
    rp.monitor = true;
    rp.object_length = L;
    ReproductionPolicy p(models, rp);
    double t = 0;
    PolicyOutput out;
    const auto step = [&](const Eigen::Vector3d& x, double z_far) {
      out = p.update(alongXInput(t, x, z_far, L));
      t += 1e-3;
    };
    PolicyInput in0;
    in0.x = Eigen::Vector3d(0.6, 0, 0.33);
    in0.object_axis = Eigen::Vector3d::UnitX();
    in0.object_axis_valid = true;
    p.start(in0);
    for (int i = 0; i < 300; ++i) step(Eigen::Vector3d(0.6, 0, 0.33), 0.33);
    for (int i = 0; i < 300; ++i) step(Eigen::Vector3d(0.6, 0, 0.489), 0.489);
    for (int i = 0; i < 300; ++i) step(Eigen::Vector3d(1.0, 0, 0.489), 0.489);
    for (int i = 0; i < 300; ++i) step(Eigen::Vector3d(1.43, 0, 0.489), 0.489);
    ASSERT_EQ(out.stage, kReproLower);
    double z = 0.489, z_far = 0.489;
    const double v = 0.04;
    for (int i = 0; i < 1000; ++i) {
      z -= v * 1e-3;
      z_far -= v * 1e-3;
      step(Eigen::Vector3d(1.43, 0, z), z_far);
    }
    ASSERT_EQ(out.stage, kReproLower);
    ASSERT_EQ(out.event, kEventNone);
    ASSERT_GT(out.phase, 0.02) << "premise: mid-lowering";
    double vg = v, vf = v, raised = -1;
    int stood_named = 0;
    const int stand_ms = 4000;  // past the lowering's 3 s time-out
    for (int i = 0; i < 500 + stand_ms; ++i) {
      if (c == kAbrupt) {
        vf = 0;
        vg = std::max(0.0, vg - v / 60.0);  // to rest in 60 ms
      } else {
        vf = vg = std::max(0.0, vg - v / 500.0);  // together, to rest in 0.5 s
      }
      z -= vg * 1e-3;
      z_far -= vf * 1e-3;
      step(Eigen::Vector3d(1.43, 0, z), z_far);
      if (out.event != kEventNone && raised < 0) raised = i * 1e-3;
      if (i >= 500 && out.event == kEventStopped) ++stood_named;
    }
    if (c == kTogether) {
      EXPECT_LT(raised, 0) << "raised " << partnerEventName(out.event) << " after " << raised << " s";
      continue;
    }
    EXPECT_GE(raised, rp.stop_detect_s);
    EXPECT_LE(raised, 0.3);
    EXPECT_EQ(stood_named, stand_ms) << "the stop lasts while the partner stands";
    EXPECT_EQ(out.stage, kReproLower) << "the stop pauses the lowering's time-out";
    // The partner lowers on (at 0.03 m/s), the robot standing until it is cleared: cleared within 0.5 s.
    int cleared = -1;
    for (int i = 0; i < 1000 && cleared < 0; ++i) {
      z_far -= 0.03 * 1e-3;
      step(Eigen::Vector3d(1.43, 0, z), z_far);
      if (out.event == kEventNone) cleared = i;
    }
    EXPECT_GE(cleared, 0);
    EXPECT_LE(cleared, 500);
  }
}

// The lift has the lowering's stop rule, upwards (lift_stop_rule): the robot lifts at 0.04 m/s with its partner;
// the partner stops their end abruptly while the learned force lifts the grasp on. partner_stopped is named within
// 0.3 s, lasts while they stand (past the lift's 5 s time-out, which it pauses) and clears once they lift on. Both
// slowing to rest together over 0.5 s names nothing, and without the rule the same stop is not named (before
// session 17 nothing named a stop in the lift: the robot lifted its end alone).
TEST(ReproductionPolicy, AStopInTheLiftIsNamedAndLastsWhileThePartnerStands) {
  const double L = 0.6;
  enum Case { kAbrupt, kTogether, kNoRule };
  for (const Case c : {kAbrupt, kTogether, kNoRule}) {
    SCOPED_TRACE(c);
    StageModels models;
    models.lift = impedanceModel(learning::kStageLift, 0.33, 0.49, 6.0);
    models.carry = carryModel();
    models.lower = impedanceModel(learning::kStageLower, 0.49, 0.33, 3.0);
    ReproductionParams rp;
    rp.monitor = true;
    rp.object_length = L;
    rp.lift_stop_rule = c != kNoRule;
    ReproductionPolicy p(models, rp);
    double t = 0;
    PolicyOutput out;
    const auto step = [&](double z, double z_far) {
      out = p.update(alongXInput(t, Eigen::Vector3d(0.6, 0, z), z_far, L));
      t += 1e-3;
    };
    PolicyInput in0;
    in0.x = Eigen::Vector3d(0.6, 0, 0.33);
    in0.object_axis = Eigen::Vector3d::UnitX();
    in0.object_axis_valid = true;
    p.start(in0);
    double z = 0.33, z_far = 0.33;
    for (int i = 0; i < 300; ++i) step(z, z_far);  // at rest: the level is taken
    const double v = 0.04;
    for (int i = 0; i < 1000; ++i) {
      z += v * 1e-3;
      z_far += v * 1e-3;
      step(z, z_far);
    }
    ASSERT_EQ(out.stage, kReproLift);
    ASSERT_EQ(out.event, kEventNone);
    ASSERT_GT(out.phase, 0.02) << "premise: mid-lift";
    double vg = v, vf = v, raised = -1;
    int stood_named = 0;
    const int stand_ms = 6000;  // past the lift's 5 s time-out
    for (int i = 0; i < 500 + stand_ms; ++i) {
      if (c == kTogether) {
        vf = vg = std::max(0.0, vg - v / 500.0);  // together, to rest in 0.5 s
      } else {
        vf = 0;
        // The grasp lifts on until the robot reacts to the named stop, then comes to rest in 100 ms.
        if (raised >= 0 || i >= 400) vg = std::max(0.0, vg - v / 100.0);
      }
      z += vg * 1e-3;
      z_far += vf * 1e-3;
      step(z, z_far);
      if (out.event != kEventNone && raised < 0) raised = i * 1e-3;
      if (i >= 500 && out.event == kEventStopped) ++stood_named;
    }
    if (c != kAbrupt) {
      EXPECT_LT(raised, 0) << "raised " << partnerEventName(out.event) << " after " << raised << " s";
      continue;
    }
    EXPECT_GE(raised, rp.stop_detect_s);
    EXPECT_LE(raised, 0.3);
    EXPECT_EQ(stood_named, stand_ms) << "the stop lasts while the partner stands";
    EXPECT_EQ(out.stage, kReproLift) << "the stop pauses the lift's time-out";
    // The partner lifts on (at 0.03 m/s), the robot standing until it is cleared: cleared within 0.5 s.
    int cleared = -1;
    for (int i = 0; i < 1000 && cleared < 0; ++i) {
      z_far += 0.03 * 1e-3;
      step(z, z_far);
      if (out.event == kEventNone) cleared = i;
    }
    EXPECT_GE(cleared, 0);
    EXPECT_LE(cleared, 500);
  }
}

namespace {

/// Starts `p` at the lift's start, the object's axis across the carry (+y), long after the controller's start
/// (restart_settle_s); `out` is the first tick's output. Returns the input, for the test to drive on.
PolicyInput startAcrossTheCarry(ReproductionPolicy& p, PolicyOutput& out) {
  PolicyInput in;
  in.x = Eigen::Vector3d(0.6, 0, 0.33);
  in.object_axis = Eigen::Vector3d::UnitY();
  in.object_axis_valid = true;
  in.since_restart_s = 10.0;
  p.start(in);
  out = p.update(in);
  return in;
}

/// A reproduction driven kinematically with the box's axis across the carry (the far end at +y of the grasp, the
/// carry along +x), for the pivot encoder's stop rules: lift and carry models as above, the object's length L.
struct AcrossCarry {
  static constexpr double kL = 0.6;
  static StageModels models() {
    StageModels m;
    m.lift = impedanceModel(learning::kStageLift, 0.33, 0.49, 6.0);
    m.carry = carryModel();
    m.lower = impedanceModel(learning::kStageLower, 0.49, 0.33, 3.0);
    return m;
  }
  static ReproductionParams params() {
    ReproductionParams rp;
    rp.monitor = true;
    rp.object_length = kL;
    return rp;
  }
  explicit AcrossCarry(const ReproductionParams& rp) : p(models(), rp) {
    PolicyInput in;
    in.x = Eigen::Vector3d(0.6, 0, 0.33);
    in.object_axis = Eigen::Vector3d::UnitY();
    in.object_axis_valid = true;
    p.start(in);
  }
  /// One tick: the grasp at x, the far end's across coordinate (x) far_x, its along one (y) keeping the length L.
  void step(const Eigen::Vector3d& x, double far_x) {
    const double dx = far_x - x.x();
    const Eigen::Vector3d far(far_x, x.y() + std::sqrt(kL * kL - dx * dx), x.z());
    PolicyInput in;
    in.t = t;
    in.x = x;
    in.object_axis = (far - x) / kL;
    in.object_axis_valid = true;
    in.since_restart_s = since_restart;
    out = p.update(in);
    t += 1e-3;
  }
  /// Lifts (0.3 s at each end height) and carries together at v for 3 s (4.5 cm, past the carry's resting start);
  /// returns where the grasp is then.
  double liftAndCarry(double v) {
    for (int i = 0; i < 300; ++i) step(Eigen::Vector3d(0.6, 0, 0.33), 0.6);
    for (int i = 0; i < 300; ++i) step(Eigen::Vector3d(0.6, 0, 0.489), 0.6);
    double x = 0.6;
    for (int i = 0; i < 3000; ++i, x += v * 1e-3) step(Eigen::Vector3d(x, 0, 0.489), x);
    return x;
  }
  ReproductionPolicy p;
  PolicyOutput out;
  double t = 0;
  double since_restart = 1e9;  // PolicyInput::since_restart_s
};

}  // namespace

TEST(ReproductionPolicy, AStopIsSeenWhereTheRobotMovesSlowlyAndAPartnerSlowingToTheirGoalIsNot) {
  // The carry with the box's axis across the motion (the far end at +y of the grasp, the carry along +x): the grasp
  // at 0.015 m/s, under the speed rule's 0.02 m/s (the carry's first and last fifth), the far end with it until it
  // stops (abruptly: the partner stands) or slows to rest over 3 s (a partner arriving at their goal). The slow rule
  // (displacements over 0.1 s windows) names the stop within 0.3 s, the same tick count as the ctest runs' 0.2 s;
  // without it (stop_slow_travel_m 1 m) nothing does; the gradual stop raises nothing.
  const double v = 0.015;
  enum Case { kAbrupt, kAbruptNoSlowRule, kGradual };
  for (const Case c : {kAbrupt, kAbruptNoSlowRule, kGradual}) {
    SCOPED_TRACE(c);
    ReproductionParams rp = AcrossCarry::params();
    if (c == kAbruptNoSlowRule) rp.stop_slow_travel_m = 1.0;
    AcrossCarry r(rp);
    double x = r.liftAndCarry(v);
    const PolicyOutput& out = r.out;
    ASSERT_EQ(out.stage, kReproCarry);
    ASSERT_EQ(out.event, kEventNone);
    ASSERT_GT(out.phase, 0.02) << "premise: past the carry's resting start";
    double far_x = x, far_v = v, raised = -1;
    for (int i = 0; i < 3500; ++i, x += v * 1e-3) {
      if (c == kGradual)
        far_v = std::max(0.0, far_v - v / 3000.0);  // to rest in 3 s
      else
        far_v = 0.0;
      far_x += far_v * 1e-3;
      r.step(Eigen::Vector3d(x, 0, 0.489), far_x);
      if (out.event != kEventNone && raised < 0) raised = i * 1e-3;
    }
    if (c == kAbrupt) {
      EXPECT_GE(raised, 0.1) << "not before the two windows and stop_detect_s";
      EXPECT_LE(raised, 0.3);
      EXPECT_EQ(out.event, kEventStopped) << "and it lasts while the partner stands";
    } else {
      EXPECT_LT(raised, 0) << "raised " << partnerEventName(out.event) << " after " << raised << " s";
    }
  }
}

TEST(ReproductionPolicy, NothingNewIsRaisedWhileTheControllersOwnRestartSettles) {
  // Mid-carry the far end swings across the object at 0.3 m/s for 0.1 s (as a push turns it; as the jerk of the
  // controller's own stop on stale inputs and restart can). Named partner_pushing within the hysteresis; not while
  // the controller's restart settles (restart_settle_s); an event already raised goes on through a restart.
  const double v = 0.03;
  enum Case { kNoRestart, kRestarting, kRaisedBefore };
  for (const Case c : {kNoRestart, kRestarting, kRaisedBefore}) {
    SCOPED_TRACE(c);
    const ReproductionParams rp = AcrossCarry::params();
    AcrossCarry r(rp);
    double x = r.liftAndCarry(v);
    ASSERT_EQ(r.out.event, kEventNone);
    double far_x = x;
    int raised = -1;
    const auto swing = [&](int ticks, bool restarting, int from) {
      for (int i = 0; i < ticks; ++i, x += v * 1e-3) {
        far_x += (v + 0.3) * 1e-3;
        r.since_restart = restarting ? (from + i) * 1e-3 : 1e9;
        r.step(Eigen::Vector3d(x, 0, 0.489), far_x);
        if (r.out.event != kEventNone && raised < 0) raised = from + i;
      }
    };
    if (c == kRaisedBefore) {
      swing(60, false, 0);
      ASSERT_EQ(r.out.event, kEventPushing);
      swing(40, true, 60);  // the controller restarts mid-push: the push goes on
      EXPECT_EQ(r.out.event, kEventPushing);
      continue;
    }
    swing(100, c == kRestarting, 0);
    ASSERT_LT(100 * 1e-3, rp.restart_settle_s) << "premise: the swing is inside the settling time";
    if (c == kNoRestart) {
      EXPECT_GE(raised, 0);
      EXPECT_LE(raised, 60);
      EXPECT_EQ(r.out.event, kEventPushing);
    } else {
      EXPECT_LT(raised, 0) << "raised " << partnerEventName(r.out.event) << " after " << raised << " ms";
    }
  }
}

namespace {

/// The carry (along +x) with the box's axis at `yaw` from it, turned by the partner: the far end at x + L (cos, sin)
/// of the object's heading, and the force at the flange given per tick.
struct ObliqueCarry {
  static constexpr double kL = 0.6;
  explicit ObliqueCarry(const ReproductionParams& rp, double yaw) : p(AcrossCarry::models(), rp), yaw0(yaw) {
    step(Eigen::Vector3d(0.6, 0, 0.33), yaw, Eigen::Vector3d::Zero());
  }
  void step(const Eigen::Vector3d& x, double yaw, const Eigen::Vector3d& force) {
    PolicyInput in;
    in.t = t;
    in.x = x;
    in.force = force;
    in.object_axis = Eigen::Vector3d(std::cos(yaw), std::sin(yaw), 0);
    in.object_axis_valid = true;
    if (!started) p.start(in);
    started = true;
    out = p.update(in);
    t += 1e-3;
  }
  /// Lifts and carries at v for 3 s as AcrossCarry does; returns the grasp's x then.
  double liftAndCarry(double v) {
    for (int i = 0; i < 300; ++i) step(Eigen::Vector3d(0.6, 0, 0.33), yaw0, Eigen::Vector3d::Zero());
    for (int i = 0; i < 300; ++i) step(Eigen::Vector3d(0.6, 0, 0.489), yaw0, Eigen::Vector3d::Zero());
    double x = 0.6;
    for (int i = 0; i < 3000; ++i, x += v * 1e-3) step(Eigen::Vector3d(x, 0, 0.489), yaw0, Eigen::Vector3d::Zero());
    return x;
  }
  ReproductionPolicy p;
  PolicyOutput out;
  double yaw0;
  double t = 0;
  bool started = false;
};

}  // namespace

TEST(ReproductionPolicy, APartnerPullingTheirEndOnAheadLeadsAndAPushAcrossOrBackIsAPush) {
  // The box 56 degrees off the carry (the scenarios' geometry), the far end ahead on the carry's right. The partner
  // pulls their end on along the carry with 15 N (push_along): the pivot passes the along-object part, 8.4 N, to the
  // flange and the across part swings the far end ahead, 4 cm at 0.3 m/s; they pull 2 s, then let it swing back as
  // they stop pulling. That is the partner leading: nothing raised, the swing back included (it had armed the stop
  // rules: partner_stopped). The same swing with no pull along the object (a push across it), or swung the other way
  // (back, away from the carry's side), is partner_pushing within the swing rule's hysteresis; so is the lead with
  // the rule off (push_lead_force_n infinite, the rule before session 20).
  const double v = 0.03, yaw = -56.0 * M_PI / 180.0, swing = 0.04 / ObliqueCarry::kL, rate = 0.3 / ObliqueCarry::kL;
  const Eigen::Vector3d a(std::cos(yaw), std::sin(yaw), 0);
  enum Case { kLead, kAcross, kBack, kRuleOff };
  for (const Case c : {kLead, kAcross, kBack, kRuleOff}) {
    SCOPED_TRACE(c);
    ReproductionParams rp = AcrossCarry::params();
    if (c == kRuleOff) rp.push_lead_force_n = std::numeric_limits<double>::infinity();
    ObliqueCarry r(rp, yaw);
    double x = r.liftAndCarry(v);
    ASSERT_EQ(r.out.stage, kReproCarry);
    ASSERT_EQ(r.out.event, kEventNone);
    const double sign = c == kBack ? -1.0 : 1.0, pull = c == kAcross ? 0.0 : 8.4;
    int raised = -1, first = kEventNone, k = 0, raises = 0, last = kEventNone;
    const auto tick = [&](double turned, double f) {
      r.step(Eigen::Vector3d(x, 0, 0.489), yaw + sign * turned, f * a);
      x += v * 1e-3;
      if (r.out.event != kEventNone && raised < 0) {
        raised = k;
        first = r.out.event;
      }
      if (r.out.event != kEventNone && last == kEventNone) ++raises;
      last = r.out.event;
      ++k;
    };
    const int n_swing = static_cast<int>(swing / rate / 1e-3);
    for (int i = 0; i < n_swing; ++i) tick(rate * i * 1e-3, pull * std::min(1.0, i / 100.0));
    for (int i = 0; i < 2000; ++i) tick(swing, pull);
    for (int i = 0; i < n_swing; ++i) tick(swing - rate * i * 1e-3, pull * (1.0 - static_cast<double>(i) / n_swing));
    for (int i = 0; i < 1500; ++i) tick(0.0, 0.0);
    if (c == kLead) {
      EXPECT_LT(raised, 0) << "raised " << partnerEventName(first) << " after " << raised << " ms";
    } else {
      EXPECT_EQ(first, kEventPushing);
      EXPECT_GE(raised, 0);
      EXPECT_LE(raised, 100) << "within the swing";
      // One event for the disturbance: the far end swinging back to where the push turned it from (as the partner
      // stops pushing) is its end, not a second push (MonitorInput::swing_returning; two before session 20).
      EXPECT_EQ(raises, 1);
    }
  }
}

TEST(ReproductionPolicy, TheFarEndThrownSidewaysInTheLoweringIsRaisedAsInTheCarry) {
  // The lowering alone (its score is not scored: monitor_lower off), both ends coming down together at 0.02 m/s for
  // 1 s, the object's axis across +x; then the far end is thrown sideways, 0.3 m/s about the grasp for 0.2 s (a
  // stumble as the carry ended: before session 21 nothing raised it). With lower_swing_events the swing rule names
  // it within its velocity window and hysteresis (~45 ms); without, nothing is raised.
  for (const bool on : {true, false}) {
    SCOPED_TRACE(on);
    ReproductionParams rp = AcrossCarry::params();
    rp.lower_swing_events = on;
    ReproductionPolicy p(AcrossCarry::models(), rp);
    PolicyOutput out;
    PolicyInput in = startAcrossTheCarry(p, out);
    double t = 0, yaw = M_PI / 2;
    // Lifted (at the lift's target, at rest), then at the carry's target at rest: the lowering begins.
    for (const Eigen::Vector3d& at : {Eigen::Vector3d(0.6, 0, 0.4899), Eigen::Vector3d(1.4, 0, 0.4899)}) {
      in.x = at;
      for (int i = 0; i < 300; ++i) {
        t += 1e-3;
        in.t = t;
        out = p.update(in);
      }
    }
    ASSERT_EQ(out.stage, kReproLower);
    ASSERT_EQ(out.event, kEventNone);
    int raised = -1, first = kEventNone;
    for (int i = 0; i < 2000; ++i) {
      t += 1e-3;
      if (i < 1000) in.x.z() -= 0.02e-3;
      if (i >= 1000 && i < 1200) yaw += 0.3 / 0.6 * 1e-3;
      in.t = t;
      in.object_axis = Eigen::Vector3d(std::cos(yaw), std::sin(yaw), 0);
      out = p.update(in);
      if (i < 1000) {
        ASSERT_EQ(out.event, kEventNone) << "lowering together, " << i << " ms";
      }
      if (out.event != kEventNone && raised < 0) {
        raised = i - 1000;
        first = out.event;
      }
    }
    if (on) {
      EXPECT_TRUE(first == kEventImpulse || first == kEventPushing) << partnerEventName(first);
      EXPECT_GE(raised, 0);
      EXPECT_LE(raised, 60) << "the velocity window (25 ms) and the hysteresis (20 ms)";
    } else {
      EXPECT_LT(raised, 0) << "raised " << partnerEventName(first) << " after " << raised << " ms";
    }
  }
}

TEST(ReproductionPolicy, TheFarEndThrownSidewaysInTheLiftIsRaisedAndAReleaseThereStaysARelease) {
  // The lift alone (unscored: monitor_lift off), both ends rising together at 0.03 m/s for 1 s, the object's axis
  // along +y; then either the far end is thrown sideways, 0.3 m/s about the grasp for 0.2 s (a stumble: before session
  // 22 nothing raised it in the lift), or the partner lets go and their end swings down about the grasp at 1.5 g (the
  // simulated release's fall). With lift_swing_events the swing names the stumble within its velocity window and
  // hysteresis; without, nothing. The release is partner_released either way, never a push or a stumble.
  enum Case { kStumble, kStumbleOff, kRelease };
  for (const Case c : {kStumble, kStumbleOff, kRelease}) {
    SCOPED_TRACE(c);
    ReproductionParams rp = AcrossCarry::params();
    rp.lift_swing_events = c != kStumbleOff;
    ReproductionPolicy p(AcrossCarry::models(), rp);
    PolicyOutput out;
    PolicyInput in = startAcrossTheCarry(p, out);
    double t = 0, yaw = M_PI / 2, pitch = 0, pitch_rate = 0;
    const double L = 0.6;
    int raised = -1, first = kEventNone;
    bool other = false;
    for (int i = 0; i < 1800; ++i) {
      t += 1e-3;
      in.x.z() += 0.03e-3;
      if (c != kRelease && i >= 1000 && i < 1200) yaw += 0.3 / L * 1e-3;
      if (c == kRelease && i >= 1000 && pitch < 1.2) {
        pitch_rate += 1.5 * 9.81 / L * std::cos(pitch) * 1e-3;
        pitch += pitch_rate * 1e-3;
      }
      in.t = t;
      in.object_axis =
          Eigen::Vector3d(std::cos(pitch) * std::cos(yaw), std::cos(pitch) * std::sin(yaw), -std::sin(pitch));
      out = p.update(in);
      if (i < 1000) {
        ASSERT_EQ(out.stage, kReproLift);
        ASSERT_EQ(out.event, kEventNone) << "lifting together, " << i << " ms";
      }
      if (out.event != kEventNone && raised < 0) {
        raised = i - 1000;
        first = out.event;
      }
      if (out.event == kEventImpulse || out.event == kEventPushing) other = c == kRelease;
    }
    if (c == kStumble) {
      EXPECT_TRUE(first == kEventImpulse || first == kEventPushing) << partnerEventName(first);
      EXPECT_GE(raised, 0);
      EXPECT_LE(raised, 60) << "the velocity window (25 ms) and the hysteresis (20 ms)";
    } else if (c == kStumbleOff) {
      EXPECT_LT(raised, 0) << "raised " << partnerEventName(first) << " after " << raised << " ms";
    } else {
      EXPECT_EQ(first, kEventReleased) << partnerEventName(first);
      EXPECT_FALSE(other) << "the release's swing named a push or a stumble";
    }
  }
}

TEST(ReproductionPolicy, APushAlongTheObjectInTheLiftIsRaisedFromTheScoresHorizontalPart) {
  // The lift, unscored (monitor_lift off: its support residual false-alarms), the stage's threshold 4 sigma and the
  // horizontal spread at its 2 N floor. Both ends rise together at 0.03 m/s for 1 s; then a force along the object's
  // axis ramps in over 200 ms (100 N/s: a push, under impulse_rate_n_s) and stays (a push along the object: the pivot
  // passes it whole to the flange and nothing swings). 20 N is 10 sigma, 1.25 times outside_horizontal_margin (2) x 4:
  // partner_pushing once the ramp passes 16 N and the hysteresis' 20 ms; 5 N (2.5 sigma, more than a normal lift's
  // 0.4-1.4) raises nothing; nor does 20 N with the rule off (before session 22).
  enum Case { kPush, kSmall, kOff };
  for (const Case c : {kPush, kSmall, kOff}) {
    SCOPED_TRACE(c);
    StageModels m = AcrossCarry::models();
    m.lift->anomaly_threshold = 4.0;
    ReproductionParams rp = AcrossCarry::params();
    if (c == kOff) rp.outside_horizontal_margin = 0;
    ReproductionPolicy p(m, rp);
    PolicyOutput out;
    PolicyInput in = startAcrossTheCarry(p, out);
    const double f = c == kSmall ? 5.0 : 20.0;
    int raised = -1, first = kEventNone;
    for (int i = 0; i < 1600; ++i) {
      in.t += 1e-3;
      in.x.z() += 0.03e-3;
      in.force = Eigen::Vector3d(0, i < 1000 ? 0.0 : f * std::min(1.0, (i - 1000) / 200.0), 0);
      out = p.update(in);
      ASSERT_EQ(out.stage, kReproLift);
      if (i < 1000) {
        ASSERT_EQ(out.event, kEventNone) << "lifting together, " << i << " ms";
      }
      if (out.event != kEventNone && raised < 0) {
        raised = i - 1000;
        first = out.event;
      }
    }
    if (c == kPush) {
      EXPECT_EQ(first, kEventPushing) << partnerEventName(first);
      EXPECT_GE(raised, 160) << "not before the ramp passes 16 N";
      EXPECT_LE(raised, 190) << "the ramp to 16 N (160 ms) and the hysteresis (20 ms)";
    } else {
      EXPECT_LT(raised, 0) << "raised " << partnerEventName(first) << " after " << raised << " ms";
    }
  }
}

TEST(ReproductionPolicy, AStopLastsWhileThePartnerStandsOrSwaysAndEndsWhenTheyWalkOn) {
  // As above (the box's axis across the carry), a stop the slow rule names; then the robot stands (the grasp still)
  // and the partner stands 3 s, sways their end +-2 mm at 0.5 Hz for 4 s (under the walk-on speed and distance), then
  // walks on across the box at 0.03 m/s: partner_stopped lasts through the standing and the sway (the rules that
  // named it fail once the grasp stands: before session 12 it cleared then, and the robot walked on) and clears
  // within the walk-on rule's stop_walk_on_s and the hysteresis' off time once they walk.
  const double v = 0.015;
  const ReproductionParams rp = AcrossCarry::params();
  AcrossCarry r(rp);
  double x = r.liftAndCarry(v);
  const PolicyOutput& out = r.out;
  const auto step = [&r](const Eigen::Vector3d& g, double far_x) { r.step(g, far_x); };
  const double far_x = x;
  int i = 0;
  for (; i < 1000 && out.event == kEventNone; ++i, x += v * 1e-3) step(Eigen::Vector3d(x, 0, 0.489), far_x);
  ASSERT_EQ(out.event, kEventStopped);
  ASSERT_LE(i, 300);
  const Eigen::Vector3d stood(x, 0, 0.489);
  for (int k = 0; k < 3000; ++k) {
    step(stood, far_x);
    ASSERT_EQ(out.event, kEventStopped) << "standing, " << k << " ms";
  }
  for (int k = 0; k < 4000; ++k) {
    step(stood, far_x + 0.002 * std::sin(M_PI * k * 1e-3));
    ASSERT_EQ(out.event, kEventStopped) << "swaying, " << k << " ms";
  }
  int cleared = -1;
  for (int k = 0; k < 2000; ++k) {
    step(stood, far_x + 0.03 * k * 1e-3);
    if (out.event == kEventNone && cleared < 0) cleared = k;
  }
  ASSERT_GE(cleared, 0) << "the partner walked 6 cm on";
  EXPECT_GE(cleared, static_cast<int>(std::lround(rp.stop_walk_on_s / 1e-3))) << "not before the walk-on time";
  EXPECT_LE(cleared, 500);
  EXPECT_EQ(out.event, kEventNone);
}

TEST(ReproductionPolicy, AReleaseHoldsWhereItBeganThroughTheSwingsPeaksAndDescendsOnlyWithoutMarginAtRest) {
  // The partner lets go mid-carry (the far end falls, encoder), then a swing's pass drives the arm to its torque limit
  // (capacity_exceeded) and the grasp yields 3 cm, then the pass is over (the release goes on: the box hangs). With
  // margin at rest (the static load 0.6 of the limit, a 5 kg box's 0.78 at joint 4 and less) the hold stays where
  // the release began through the hand-over between the two events: the spring pulls the grasp back up by the 3 cm
  // (before session 14 each hand-over re-seated it where the arm had yielded to, and the measured torque's peaks
  // lowered it). Without margin (0.95, over capacity_clear_ratio) the hold descends at descent_speed throughout.
  for (const bool margin : {true, false}) {
    SCOPED_TRACE(margin ? "margin" : "no margin");
    const ReproductionParams rp = AcrossCarry::params();
    AcrossCarry r(rp);
    const double x = r.liftAndCarry(0.02);
    const double z0 = 0.489;
    ASSERT_EQ(r.out.event, kEventNone);
    const auto tick = [&](double z, double theta, double torque_ratio) {
      PolicyInput in;
      in.t = r.t;
      in.x = Eigen::Vector3d(x, 0, z);
      in.object_axis = Eigen::Vector3d(0, std::cos(theta), -std::sin(theta));  // the far end swings down
      in.object_axis_valid = true;
      in.torque_ratio = torque_ratio;
      in.static_torque_ratio = r.out.wants_static_load ? (margin ? 0.6 : 0.95) : -1.0;
      r.out = r.p.update(in);
      r.t += 1e-3;
    };
    int k = 0, released_at = -1;
    for (; k < 300; ++k) {
      tick(z0, std::min(M_PI / 2, 3e-3 * k), 0.5);
      if (r.out.event == kEventReleased && released_at < 0) released_at = k;
    }
    ASSERT_GE(released_at, 0) << "the far end fell";
    ASSERT_LE(released_at, 300);
    EXPECT_TRUE(r.out.wants_static_load);
    bool capacity = false;
    for (int i = 0; i < 200; ++i) {  // the pass: at the limit, the grasp yielding 3 cm
      tick(z0 - 0.03 * (i + 1) / 200.0, M_PI / 2, 0.99);
      capacity = capacity || r.out.event == kEventCapacity;
    }
    ASSERT_TRUE(capacity) << "premise: the pass raised capacity_exceeded";
    for (int i = 0; i < 500; ++i) tick(z0 - 0.03, M_PI / 2, 0.5);
    ASSERT_EQ(r.out.event, kEventReleased) << "the box hangs: the release goes on";
    const double reaction_s = (300 - released_at + 700) * 1e-3;
    // force_offset = -f + hold_stiffness * (hold - x) (no force measured, no brake in the carry).
    const double hold_z = z0 - 0.03 + r.out.force_offset.z() / rp.hold_stiffness;
    if (margin)
      EXPECT_NEAR(hold_z, z0, 1e-9) << "the hold is where the release began";
    else
      EXPECT_NEAR(hold_z, z0 - rp.descent_speed * reaction_s, 2e-3 * rp.descent_speed + 1e-9)
          << "descending at descent_speed since the release";
  }
}
