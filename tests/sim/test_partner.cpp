// The partner's behaviours (sim/src/people.hpp PartnerBehaviour) at the object's far end, with the robot commanded
// still: the force each applies follows its law exactly, and the far end moves as the physics of the held box says.
#include <gtest/gtest.h>

#include <cmath>

#include "cocarry/sim/plant.hpp"
#include "cocarry/sim/scenario.hpp"
#include "scenario_error.hpp"

using namespace cocarry;
using namespace cocarry::sim;

namespace {

constexpr double kG = 9.81;
constexpr double kMass = 2.0;  // [kg] box

PlantConfig quietConfig() {
  PlantConfig c;
  c.ft_force_noise = 0;
  c.ft_torque_noise = 0;
  c.handle_force_noise = 0;
  c.people.timing_variation = 0;  // known gains and timing
  c.people.gain_variation = 0;
  c.people.path_variation = 0;
  c.script.start_delay = 0.1;
  c.script.lift_duration = 0.5;
  c.script.pause = 0.2;
  c.script.carry_duration = 2.0;
  c.script.lower_duration = 0.5;
  return c;
}

// The user's hand law without a behaviour's grip scale and added force, from the state before the step.
Eigen::Vector3d handLaw(const PlantConfig& c, const GroundTruth& now, const GroundTruth& before) {
  return personForce(c.people.user_stiffness, c.people.user_damping, now.user_target, now.user_target_vel,
                     before.user_hand, before.user_hand_vel, c.people.user_weight_share * kMass * kG);
}

PartnerBehaviour behaviour(PartnerKind k) {
  PartnerBehaviour b;
  b.kind = k;
  return b;
}

}  // namespace

TEST(Partner, ImpulseAddsItsForceForItsDurationAndMovesTheFarEndAsASpringDamperOnThePivot) {
  const PlantConfig cfg = quietConfig();
  Plant p(cfg);
  p.attachObject(kMass, true);
  p.startScript(People::UserFollowing, 1);  // the robot is still: the partner's target stays where the far end is
  for (int i = 0; i < 1000; ++i) p.step(PlantInput());
  PartnerBehaviour b = behaviour(PartnerKind::Impulse);
  b.force_n = 60;
  b.direction = Eigen::Vector3d(0, 2, 0);  // normalised: 60 N along +y
  b.duration_s = 0.3;
  const double t0 = p.sample().time;
  const Eigen::Vector3d y0 = p.sample().truth.user_hand;
  p.startPartnerBehaviour(b);
  int pulse_steps = 0;
  for (int i = 0; i < 600; ++i) {
    const GroundTruth before = p.sample().truth;
    p.step(PlantInput());
    const GroundTruth& t = p.sample().truth;
    const bool on = i < 300;  // the force acts in the steps that start within [t0, t0 + 0.3 s)
    const Eigen::Vector3d expect = handLaw(cfg, t, before) + (on ? Eigen::Vector3d(0, 60, 0) : Eigen::Vector3d::Zero());
    ASSERT_LT((t.partner_force - expect).norm(), 1e-9) << "step " << i;
    ASSERT_EQ(t.partner_force, t.user_force);
    if (on) {
      ASSERT_EQ(t.partner_behaviour, PartnerKind::Impulse) << i;
      ASSERT_DOUBLE_EQ(t.partner_behaviour_start, t0);
      ++pulse_steps;
    } else {
      ASSERT_EQ(t.partner_behaviour, PartnerKind::None) << i;
    }
    ASSERT_TRUE(t.partner_grasping);
    if (i == 299) {
      // The held box turns about the pivot at the still tool: at the far end an effective mass M = I_pivot / L^2 =
      // m ((L^2 + w^2) / 12 + L^2 / 4) / L^2 = 0.672 kg on the partner's spring K = 300 N/m and damper D = 40 N s/m
      // (the target stays put: the robot is still). M y'' + D y' + K y = F, y(0) = y'(0) = 0, overdamped roots
      // s = (-D +- sqrt(D^2 - 4 K M)) / 2M = -8.89, -50.6 1/s: y(0.3 s) = F/K [1 - (s2 e^{s1 t} - s1 e^{s2 t}) /
      // (s2 - s1)] = 0.2 m x 0.915 = 0.183 m. Tolerance 8 %: the small-angle model's error at 0.3 rad (cos 0.3 =
      // 0.955 on the restoring arm, the spring pulling the far end back along x as it swings) and the arm's
      // velocity-motor compliance at the pivot.
      const double L = cfg.object.length, w = cfg.object.width, K = 300, D = 40;
      const double M = kMass * ((L * L + w * w) / 12 + L * L / 4) / (L * L);
      const double r = std::sqrt(D * D - 4 * K * M), s1 = (-D + r) / (2 * M), s2 = (-D - r) / (2 * M), tt = 0.3;
      const double y = 60 / K * (1 - (s2 * std::exp(s1 * tt) - s1 * std::exp(s2 * tt)) / (s2 - s1));
      EXPECT_NEAR(t.user_hand.y() - y0.y(), y, 0.08 * y);
    }
  }
  EXPECT_EQ(pulse_steps, 300);
}

TEST(Partner, PushRampsInAndOutLinearly) {
  const PlantConfig cfg = quietConfig();
  Plant p(cfg);
  p.attachObject(kMass, true);
  p.startScript(People::UserFollowing, 1);
  for (int i = 0; i < 500; ++i) p.step(PlantInput());
  PartnerBehaviour b = behaviour(PartnerKind::Push);
  b.force_n = 30;
  b.direction = Eigen::Vector3d(-1, 0, 0);  // pulls backwards
  b.duration_s = 1.0;                       // default ramp 0.2 s
  p.startPartnerBehaviour(b);
  for (int i = 0; i < 1200; ++i) {
    const GroundTruth before = p.sample().truth;
    p.step(PlantInput());
    const GroundTruth& t = p.sample().truth;
    const double u = i * cfg.dt;  // time since the start at which this step's force was applied
    const double a = u < 1.0 ? std::min({1.0, u / 0.2, (1.0 - u) / 0.2}) : 0.0;
    const Eigen::Vector3d expect = handLaw(cfg, t, before) + Eigen::Vector3d(-30 * a, 0, 0);
    ASSERT_LT((t.partner_force - expect).norm(), 1e-9) << "step " << i;
    ASSERT_EQ(t.partner_behaviour, u < 1.0 ? PartnerKind::Push : PartnerKind::None) << i;
  }
}

TEST(Partner, ReleaseDuringTheLiftRampsTheGripToZeroIn100msTheFarEndFallsAndARegraspRestoresIt) {
  PlantConfig cfg = quietConfig();
  PartnerBehaviour b = behaviour(PartnerKind::Release);
  b.stage = kStageLift;
  b.at_s = 0.2;
  b.regrasp_after_s = 1.0;
  b.timing = PartnerTiming::Script;  // the robot is still here: a following partner's `seen` clock never starts
  cfg.partner.behaviours = {b};
  Plant p(cfg);
  p.attachObject(kMass, true);
  p.startScript(People::UserFollowing, 1);
  const double t_release = cfg.script.start_delay + b.at_s;  // the lift starts at start_delay (no time variation)
  double v_at_full_release = 0, v_later = 0;
  bool saw_release = false;
  // The re-grasp's swing back up: the target stays on the arc of the object's length about the robot's end as the
  // following partner sees it (the tool user_follow_delay late, extrapolated over it; the velocity-motored arm
  // sinks under the released load here), turning towards level at most regrasp_peak_rate fast.
  const Eigen::Vector3d level = p.sample().truth.user_hand - p.sample().truth.tool_pos;  // where the partner holds it
  const int n_late = static_cast<int>(std::lround(cfg.people.user_follow_delay / cfg.dt));
  std::vector<GroundTruth> seen = {p.sample().truth};  // the state before each step
  double last_angle = -1, peak_rate = 0;
  for (int i = 0; i < 5000; ++i) {
    const GroundTruth before = p.sample().truth;
    const GroundTruth& late = seen[static_cast<size_t>(std::max(0, i - n_late))];
    const Eigen::Vector3d base = late.tool_pos + cfg.people.user_follow_delay * late.tool_vel;
    p.step(PlantInput());
    seen.push_back(p.sample().truth);
    const GroundTruth& t = p.sample().truth;
    const double u = p.sample().time - cfg.dt - t_release;  // time of this step's force since the release
    if (u < -1e-9) {
      ASSERT_LT((t.partner_force - handLaw(cfg, t, before)).norm(), 1e-9) << i;
      ASSERT_TRUE(t.partner_grasping);
      continue;
    }
    if (u < 1.0 - 1e-9) {
      saw_release = true;
      const double grip = std::max(0.0, 1.0 - u / 0.1);  // linear ramp over 0.1 s
      ASSERT_LT((t.partner_force - grip * handLaw(cfg, t, before)).norm(), 1e-9) << i;
      ASSERT_FALSE(t.partner_grasping) << i << " u " << u << " b " << int(t.partner_behaviour);
      ASSERT_EQ(t.partner_behaviour, PartnerKind::Release);
      ASSERT_NEAR(t.partner_behaviour_start, t_release, 1e-9);
      if (u > 0.1) {
        ASSERT_EQ(t.partner_force.norm(), 0.0) << "nothing after the ramp, step " << i;
      }
      if (std::abs(u - 0.1) < 0.5e-3) {
        v_at_full_release = t.user_hand_vel.z();
      }
      if (std::abs(u - 0.15) < 0.5e-3) v_later = t.user_hand_vel.z();
      continue;
    }
    ASSERT_TRUE(t.partner_grasping) << i;
    const double grip = std::min(1.0, (u - 1.0) / 0.1);
    ASSERT_LT((t.partner_force - grip * handLaw(cfg, t, before)).norm(), 1e-9) << i;
    const Eigen::Vector3d arm = t.user_target - base;
    ASSERT_NEAR(arm.norm(), level.norm(), 1e-6) << "on the arc, step " << i;
    const double angle = std::atan2(arm.cross(level).norm(), arm.dot(level));
    if (last_angle >= 0) {
      ASSERT_LE(angle, last_angle + 1e-9) << "towards level, step " << i;
      peak_rate = std::max(peak_rate, (last_angle - angle) / cfg.dt);
    }
    last_angle = angle;
  }
  EXPECT_TRUE(saw_release);
  EXPECT_LT(last_angle, 1e-6) << "back to level";
  EXPECT_LE(peak_rate, 1.01 * cfg.people.regrasp_peak_rate);
  EXPECT_GT(peak_rate, 0.5 * cfg.people.regrasp_peak_rate) << "a swing that did turn";
  // Let go, the box swings down about the pivot: alpha = m g (L/2) / I_pivot, I_pivot = m ((L^2 + w^2)/12 + L^2/4),
  // so the far end starts down at a = alpha L = 14.6 m/s^2 (1.5 g for a thin rod) while nearly level (the swing
  // after 0.15 s is under 0.05 rad: cos > 0.998). Tolerance 10 %: the pivot on the velocity-motored arm yields
  // under the doubled load, and the ramp's last part overlaps the window's start.
  const double L = cfg.object.length, w = cfg.object.width;
  const double a = kG * (L / 2) * L / ((L * L + w * w) / 12 + L * L / 4);
  EXPECT_NEAR((v_later - v_at_full_release) / 0.05, -a, 0.1 * a);
  // After the re-grasp and the swing the partner holds the far end up again, level with the robot's end (which the
  // still-commanded arm let sink under the load meanwhile).
  const GroundTruth& t = p.sample().truth;
  EXPECT_LT((t.user_hand - (t.tool_pos + level)).norm(), 0.02);
  EXPECT_EQ(t.partner_behaviour, PartnerKind::None);
}

TEST(Partner, StopFreezesTheTargetForItsDurationThenWalksOnToTheScriptedTimetable) {
  PlantConfig cfg = quietConfig();
  PartnerBehaviour b = behaviour(PartnerKind::Stop);
  b.stage = kStageCarry;
  b.at_s = 0.5;
  b.duration_s = 0.6;
  b.resume_s = 0.4;
  cfg.partner.behaviours = {b};
  Plant p(cfg), ref([&] {
    PlantConfig c = cfg;
    c.partner.behaviours.clear();
    return c;
  }());
  for (Plant* x : {&p, &ref}) {
    x->attachObject(kMass, true);
    x->startScript(People::User, 1);  // the scripted user: its own timetable
  }
  const double t_stop = cfg.script.start_delay + cfg.script.lift_duration + cfg.script.pause + b.at_s;
  Eigen::Vector3d frozen = Eigen::Vector3d::Zero();
  bool have_frozen = false;
  for (int i = 0; i < 3000; ++i) {
    p.step(PlantInput());
    ref.step(PlantInput());
    const GroundTruth& t = p.sample().truth;
    const GroundTruth& r = ref.sample().truth;
    const double u = p.sample().time - cfg.dt - t_stop;
    if (u < -1e-9) {
      ASSERT_LT((t.user_target - r.user_target).norm(), 1e-12) << i;  // identical until the stop
    } else if (u < b.duration_s - 1e-9) {
      if (!have_frozen) {  // the target of the stop's first step is where the partner stands
        frozen = t.user_target;
        have_frozen = true;
        ASSERT_LT((t.user_target - r.user_target).norm(), 1e-12) << i;
      }
      ASSERT_EQ(t.user_target, frozen) << i;
      ASSERT_EQ(t.user_target_vel.norm(), 0.0);
      ASSERT_EQ(t.partner_behaviour, PartnerKind::Stop);
    } else if (u > b.duration_s + b.resume_s + 1e-9) {
      ASSERT_LT((t.user_target - r.user_target).norm(), 1e-12) << "back on the timetable, step " << i;
      ASSERT_EQ(t.partner_behaviour, PartnerKind::None);
    }
  }
}

TEST(Partner, AFollowingPartnerWhoStoppedWalksOnAStepThoughTheRobotStandsAndFollowsAgainOnceItMoves) {
  // The robot stands still (zero commands): following it alone would take the partner back to where they stopped,
  // and a robot standing for them would wait with them for ever. They lead walk_on_step_m on along their stage's way
  // (the robot gave them no motion to take it from): the carry, the script's carry direction; the lift, up; the
  // lowering, down but never below the placing height (3 cm below the start here: a 3 cm step). They hold the lead
  // while the robot stands and blend back to following once it has come the step on (driven on its wheels).
  for (int stage : {kStageCarry, kStageLift, kStageLower}) {
    SCOPED_TRACE(stage);
    PlantConfig cfg = quietConfig();
    cfg.script.place_dz = -0.03;
    Plant p(cfg);
    p.attachObject(kMass, true);
    p.startScript(People::UserFollowing, 1);
    const GroundTruth& t = p.sample().truth;
    const double z_place = t.user_hand.z() + cfg.script.place_dz;
    const Eigen::Vector3d offset = t.user_hand - t.tool_pos;  // where following the robot puts the hand
    for (int i = 0; i < 500; ++i) p.step(PlantInput());
    PartnerBehaviour b = behaviour(PartnerKind::Stop);
    b.stage = stage;
    b.duration_s = 0.3;
    b.resume_s = 0.4;
    p.startPartnerBehaviour(b);
    p.step(PlantInput());
    const Eigen::Vector3d frozen = t.user_target;
    const Eigen::Vector3d dir = stage == kStageLift    ? Eigen::Vector3d(0, 0, 1)
                                : stage == kStageLower ? Eigen::Vector3d(0, 0, -1)
                                                       : Eigen::Vector3d(0.9, -1.35, 0).normalized();
    const double step = stage == kStageLower ? std::min(0.05, frozen.z() - z_place) : 0.05;
    ASSERT_GT(step, 0.02) << "premise: the step is not the robot's walk-on distance by accident";
    // Stop 0.3 s, lead built up over 0.4 s, held 1 s with the robot still.
    for (int i = 1; i < 1700; ++i) {
      p.step(PlantInput());
      const double u = i * cfg.dt;
      if (u < b.duration_s - 1e-9) {
        ASSERT_EQ(t.user_target, frozen) << i;
      } else if (u > b.duration_s + b.resume_s + 1e-9) {
        ASSERT_NEAR((t.user_target - frozen).dot(dir), step, 1e-9) << "the lead is held, step " << i;
        ASSERT_EQ(t.partner_behaviour, PartnerKind::None) << "walking on is no behaviour of its own";
      }
    }
    ASSERT_NEAR((t.user_target - (t.tool_pos + offset)).norm(), step, 0.005) << "the lead, against following";
    // The robot walks on: after its tool came the step on and the blend's 0.4 s, the partner follows again.
    const Eigen::Vector3d stood = t.tool_pos;
    PlantInput in;
    in.v_ref.head<4>().setConstant(4.0);
    double moved_at = -1;
    for (int i = 0; i < 2000; ++i) {
      p.step(in);
      if (moved_at < 0 && (t.tool_pos - stood).norm() >= cfg.people.walk_on_step_m) moved_at = p.sample().time;
      if (moved_at >= 0 && p.sample().time > moved_at + b.resume_s + 0.2) break;
    }
    ASSERT_GE(moved_at, 0) << "premise: the wheels drive the tool the step on";
    EXPECT_LT((t.user_target - (t.tool_pos + offset)).norm(), 0.005) << "following the robot again";
  }
}

TEST(Partner, LeadCarriesOnTheOwnTimetableWithPaceAndCurvature) {
  for (double pace : {0.6, 1.5}) {
    PlantConfig cfg = quietConfig();
    PartnerBehaviour b = behaviour(PartnerKind::Lead);
    b.stage = kStageCarry;
    b.pace = pace;
    b.curvature = 0.1;
    b.timing = PartnerTiming::Script;  // the robot is still: nothing to see
    cfg.partner.behaviours = {b};
    Plant p(cfg);
    p.attachObject(kMass, true);
    p.startScript(People::UserFollowing, 1);  // the robot is still: without the lead the partner would stay
    const double z_start = p.sample().truth.user_hand.z();
    const ScriptConfig& sc = cfg.script;
    const double t_lead = sc.start_delay + sc.lift_duration + sc.pause;
    const double Tc = pace * sc.carry_duration, Tp = pace * sc.pause, Tl = pace * sc.lower_duration;
    const Eigen::Vector3d carry(sc.carry_dx, sc.carry_dy, 0);
    const Eigen::Vector3d left = Eigen::Vector3d::UnitZ().cross(carry.normalized());
    Eigen::Vector3d from = Eigen::Vector3d::Zero();
    bool have_from = false, checked_mid = false, checked_end = false;
    const int steps = static_cast<int>((t_lead + Tc + Tp + Tl + 0.5) / cfg.dt);
    for (int i = 0; i < steps; ++i) {
      p.step(PlantInput());
      const GroundTruth& t = p.sample().truth;
      const double u = p.sample().time - cfg.dt - t_lead;
      if (u < -1e-9) continue;
      if (!have_from) {
        from = t.user_target;  // the lead starts where the hand was heading
        have_from = true;
      }
      if (std::abs(u - Tc / 2) < 0.5e-3) {
        // Half-way in time is half-way in distance (minimum jerk is symmetric), with the full lateral bump.
        const Eigen::Vector3d d(carry.x() * 0.5, carry.y() * 0.5, 0);
        EXPECT_LT((t.user_target - (from + d + 0.1 * left)).norm(), 1e-3) << "pace " << pace;
        // Peak speed along the carry is 1.875 |carry| / Tc; the bump's rate is zero at mid-carry.
        EXPECT_NEAR(t.user_target_vel.norm(), 1.875 * carry.norm() / Tc, 1e-3 * carry.norm() / Tc);
        checked_mid = true;
      }
      if (u < Tc + Tp + Tl - 1e-9) {
        ASSERT_EQ(t.partner_behaviour, PartnerKind::Lead) << u;
      } else {
        ASSERT_EQ(t.partner_behaviour, PartnerKind::None) << u;
        // Carried to the script's end point and lowered back to the start height.
        // (The robot is still: the lead starts above the far end's start, at its height, so the lower is 0 m.)
        const Eigen::Vector3d end(from.x() + carry.x(), from.y() + carry.y(), z_start);
        EXPECT_LT((t.user_target - end).norm(), 1e-9);
        checked_end = true;
      }
    }
    EXPECT_TRUE(checked_mid && checked_end) << pace;
  }
}

// A partner who follows the robot (the reproductions) times a behaviour from the stage they see the robot begin: the
// tool 1 cm up (lift), then 5 cm along (carry), then 1 cm below its highest (lower). Here the robot's joints are
// commanded up, along and down far off the script's timetable: each stage is seen at the first step its rule
// holds, and a behaviour of each stage starts at_s after that; the same behaviour on the script's clock starts at
// the script's time, and nothing is seen while the robot stands.
TEST(Partner, AFollowingPartnerTimesBehavioursFromTheStageItSeesTheRobotBegin) {
  PlantConfig cfg = quietConfig();
  cfg.script.start_delay = 0.1;
  std::vector<PartnerBehaviour> bs;
  for (int stage : {kStageLift, kStageCarry, kStageLower}) {
    PartnerBehaviour b = behaviour(PartnerKind::Impulse);
    b.stage = stage;
    b.at_s = 0.05;
    b.duration_s = 0.01;
    b.force_n = 1.0;
    bs.push_back(b);
  }
  PartnerBehaviour scripted = bs[1];
  scripted.timing = PartnerTiming::Script;
  scripted.at_s = 0.02;
  for (int variant = 0; variant < 2; ++variant) {
    PlantConfig c = cfg;
    c.partner.behaviours = variant == 0 ? bs : std::vector<PartnerBehaviour>{scripted};
    Plant p(c);
    p.attachObject(kMass, true);
    p.startScript(People::UserFollowing, 1);
    const Eigen::Vector3d o = p.sample().truth.tool_pos;
    const double t_begin = p.sample().time;
    double seen[3] = {-1, -1, -1}, peak = o.z();
    std::vector<double> starts;  // each behaviour's start, in order
    int phase = 0;               // 0 still, 1 up, 2 along, 3 down
    double phase_t = 0;
    for (int i = 0; i < 6000; ++i) {
      const double t_now = p.sample().time - t_begin;
      PlantInput in;
      // Still for 1 s (past the script's lift and carry starts), then up, along on the wheels, down.
      if (phase < 3 && t_now - phase_t > (phase == 0 ? 1.0 : 0.6)) phase += 1, phase_t = t_now;
      if (phase == 1) in.v_ref[5] = -0.2;
      if (phase == 2) in.v_ref.head<4>().setConstant(4.0);
      if (phase == 3) in.v_ref[5] = 0.2;
      p.step(in);
      const GroundTruth& t = p.sample().truth;
      if (t.partner_behaviour == PartnerKind::Impulse && (starts.empty() || starts.back() != t.partner_behaviour_start))
        starts.push_back(t.partner_behaviour_start);
      // The rules on this sample's tool, which the plant's next step sees.
      const Eigen::Vector3d q = t.tool_pos;
      const double now = p.sample().time;
      if (seen[0] < 0) {
        if (q.z() - o.z() >= 0.01) seen[0] = now;
        continue;
      }
      peak = std::max(peak, q.z());
      if (seen[1] < 0) {
        if ((q - o).head<2>().norm() >= 0.05) seen[1] = now;
      } else if (seen[2] < 0 && peak - q.z() >= 0.01) {
        seen[2] = now;
      }
    }
    if (variant == 1) {
      ASSERT_EQ(starts.size(), 1u);
      EXPECT_NEAR(starts[0], t_begin + c.script.start_delay + c.script.lift_duration + c.script.pause + 0.02,
                  1.5 * c.dt)
          << "timing: script counts from the script's carry start, robot or not";
      continue;
    }
    ASSERT_GT(peak - o.z(), 0.03) << "premise: the commanded joint lifts the tool";
    ASSERT_EQ(starts.size(), 3u);
    for (int s = 0; s < 3; ++s) {
      SCOPED_TRACE(s);
      ASSERT_GT(seen[s], t_begin + 1.0) << "seen only once the robot moves (the script's stages began before)";
      EXPECT_NEAR(starts[s], seen[s] + 0.05, 1.5 * c.dt);
    }
  }
}

TEST(Partner, SameScenarioGivesBitIdenticalRunsAndTheSeedMovesOnlyTheJitteredStart) {
  auto run = [](std::uint64_t seed) {
    PlantConfig cfg = quietConfig();
    PartnerBehaviour b = behaviour(PartnerKind::Impulse);
    b.stage = kStageLift;
    b.at_s = 0.1;
    b.duration_s = 0.1;
    b.jitter_s = 0.2;
    b.seed = seed;
    cfg.partner.behaviours = {b};
    Plant p(cfg);
    p.attachObject(kMass, true);
    p.startScript(People::User, 1);
    double start = -1;
    for (int i = 0; i < 800; ++i) {
      p.step(PlantInput());
      if (start < 0 && p.sample().truth.partner_behaviour == PartnerKind::Impulse)
        start = p.sample().truth.partner_behaviour_start;
    }
    return std::make_pair(start, p.sample().truth.user_hand);
  };
  const auto a = run(5), b = run(5), c = run(6);
  EXPECT_EQ(a.first, b.first);
  EXPECT_EQ(a.second, b.second);
  EXPECT_NE(a.first, c.first);
  for (double s : {a.first, c.first}) {  // lift start 0.1 + at 0.1 + jitter in [0, 0.2)
    EXPECT_GE(s, 0.2 - 1e-9);
    EXPECT_LT(s, 0.4 + 1e-3);
  }
}

using test::errorOf;

TEST(Partner, ScenarioBlockParsesDumpsAndRejectsBadBehavioursByName) {
  const Scenario none = parseScenario("script:\n  lift_height: 0.2\n");
  EXPECT_TRUE(none.plant.partner.behaviours.empty());  // no block: today's partner
  const Scenario s = parseScenario(
      "partner:\n"
      "  - {kind: lead, stage: carry, pace: 0.6, curvature: -0.1}\n"
      "  - {kind: release, stage: lift, at_s: 1.5, regrasp_after_s: 2}\n"
      "  - {kind: impulse, stage: carry, at_s: 10, duration_s: 0.3, force_n: 60, direction: [0, 1, 0], seed: 3}\n"
      "  - {kind: stop, stage: lower, at_s: 1, duration_s: 2, timing: seen}\n"
      "  - {kind: push, stage: carry, at_s: 5, duration_s: 3, force_n: 25, direction: [-1, 0, 0], timing: script}\n");
  ASSERT_EQ(s.plant.partner.behaviours.size(), 5u);
  EXPECT_EQ(s.plant.partner.behaviours[0].kind, PartnerKind::Lead);
  EXPECT_DOUBLE_EQ(s.plant.partner.behaviours[0].pace, 0.6);
  EXPECT_EQ(s.plant.partner.behaviours[1].stage, kStageLift);
  EXPECT_DOUBLE_EQ(s.plant.partner.behaviours[1].ramp(), 0.1);
  EXPECT_EQ(s.plant.partner.behaviours[2].seed, 3u);
  EXPECT_LT((s.plant.partner.behaviours[2].force() - Eigen::Vector3d(0, 60, 0)).norm(), 1e-12);
  EXPECT_DOUBLE_EQ(s.plant.partner.behaviours[4].ramp(), 0.2);
  EXPECT_EQ(s.plant.partner.behaviours[0].timing, PartnerTiming::Auto);
  EXPECT_EQ(s.plant.partner.behaviours[3].timing, PartnerTiming::Seen);
  EXPECT_EQ(s.plant.partner.behaviours[4].timing, PartnerTiming::Script);
  const std::string text = dumpScenario(s);
  EXPECT_EQ(dumpScenario(parseScenario(text, "dump")), text);

  const struct {
    const char* yaml;
    const char* says;
  } bad[] = {
      {"partner:\n  - {kind: sneeze}\n", "partner[0].kind"},
      {"partner:\n  - {stage: carry}\n", "partner[0].kind: missing"},
      {"partner:\n  - {kind: lead, stage: lift}\n", "partner[0].stage"},
      {"partner:\n  - {kind: stop, stage: sideways}\n", "sideways"},
      {"partner:\n  - {kind: lead, pace: 2.0}\n", "partner[0].pace"},
      {"partner:\n  - {kind: lead, curvature: .nan}\n", "partner[0].curvature"},
      {"partner:\n  - {kind: stop, duration_s: 0}\n", "partner[0].duration_s"},
      {"partner:\n  - {kind: impulse, direction: [0, 0, 0]}\n", "partner[0].direction"},
      {"partner:\n  - {kind: impulse, direction: [0, 1]}\n", "partner[0].direction"},
      {"partner:\n  - {kind: push, force_n: -5}\n", "partner[0].force_n"},
      {"partner:\n  - {kind: push, duration_s: 0.3}\n", "partner[0].ramp_s"},
      {"partner:\n  - {kind: release, regrasp_after_s: 0.05}\n", "partner[0].regrasp_after_s"},
      {"partner:\n  - {kind: stop, at_s: -1}\n", "partner[0].at_s"},
      {"partner:\n  - {kind: stop, when: 3}\n", "partner[0].when"},
      {"partner:\n  - {kind: stop, timing: later}\n", "partner[0].timing: 'later' is not a timing"},
      {"people:\n  seen_drop_m: 0\n", "people.seen_drop_m"},
      {"partner:\n  - {kind: stop}\n  - {kind: push, seed: -1}\n", "partner[1].seed"},
      {"partner: {kind: stop}\n", "a list of behaviours"},
  };
  for (const auto& c : bad) {
    const std::string e = errorOf(c.yaml);
    EXPECT_NE(e.find(c.says), std::string::npos) << c.yaml << " -> '" << e << "'";
    EXPECT_NE(e.find("test.yaml"), std::string::npos) << e;
  }
  Plant p(quietConfig());
  PartnerBehaviour b = behaviour(PartnerKind::Lead);
  b.pace = 0.3;
  EXPECT_THROW(p.startPartnerBehaviour(b), InputError);
  EXPECT_THROW(partnerKindFromCode(9), InputError);
}
