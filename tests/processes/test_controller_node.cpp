// ControllerNode's timing and safety rules, driven by a ManualClock on an in-process bus: the wrench-sync wait, stale
// wrench and stale state, holding states answered from rest, model hot-swap, the safe-stop latch.
#include <gtest/gtest.h>
#include <cocarry/controller_mode_t.hpp>
#include <cocarry/gmm_model_t.hpp>
#include <cocarry/goal_t.hpp>
#include <cocarry/robot_command_t.hpp>
#include <cocarry/task_status_t.hpp>

#include "cocarry/bus/convert.hpp"
#include "cocarry/bus/gmm_convert.hpp"
#include "cocarry/bus/run_loop.hpp"
#include "cocarry/bus/tpgmm_convert.hpp"
#include "cocarry/processes/controller/controller_node.hpp"
#include "node_harness.hpp"
#include "sample_models.hpp"
#include "test_util.hpp"

using namespace cocarry;

namespace {

constexpr int64_t kPeriodUs = 1000;  // the plant's 1 kHz

struct ControllerFixture : ::testing::Test {
  test::InProcessBus io{"cocarry-controller"};
  WmmKinematics kin{test::model()};
  ControllerParams params;
  ControllerNodeOptions opt;
  ReproductionParams repro;
  std::unique_ptr<ControllerNode> node;
  std::unique_ptr<test::Capture<robot_command_t>> commands;
  std::unique_ptr<test::Capture<task_status_t>> status;
  int64_t seq = 0, utime = 1000000, mode_seq = 0;

  void make(ControlMode initial) {
    commands = std::make_unique<test::Capture<robot_command_t>>(io.bus, io.bus.channels().command);
    status = std::make_unique<test::Capture<task_status_t>>(io.bus, io.bus.channels().task_status);
    node = std::make_unique<ControllerNode>(io.bus, io.monitor, kin, params, initial, opt, repro);
  }
  RobotStateData stateData() const {
    RobotStateData s;
    s.utime = utime;
    s.seq = seq;
    s.q.tail<7>() = test::q0Arm();
    s.tau_limit = test::model().effortLimits();
    return s;
  }
  robot_state_t stateMsg(const RobotStateData& s, int8_t plant_mode) const {
    return bus::toMessage(s, kin.flangeWorld(s.pose, s.qArm()), plant_mode, 0);
  }
  /// Publishes the next state (1 ms of plant time later) and delivers it.
  void sendState(int8_t plant_mode = robot_state_t::PLANT_REALTIME, bool holding = false) {
    ++seq;
    utime += kPeriodUs;
    RobotStateData s = stateData();
    s.holding = holding;
    io.publish(io.bus.channels().state, stateMsg(s, plant_mode));
    io.pump(*node);
  }
  void sendWrench(int64_t state_seq, const Eigen::Vector3d& f = Eigen::Vector3d::Zero()) {
    wrench_estimate_t w{};
    w.utime = utime;
    w.state_seq = state_seq;
    for (int i = 0; i < 3; ++i) w.force[i] = f[i];
    w.valid = true;
    io.publish(io.bus.channels().wrench_estimate, w);
    io.pump(*node);
  }
  void sendMode(ControlMode m, const Eigen::Vector3d& target = Eigen::Vector3d::Zero(), double speed = 0.05) {
    controller_mode_t c{};
    c.utime = utime;
    c.seq = ++mode_seq;
    c.mode = static_cast<int8_t>(m);
    for (int i = 0; i < 3; ++i) c.x_target[i] = target[i];
    c.max_speed = speed;
    io.publish(io.bus.channels().controller_mode, c);
    io.pump(*node);
  }
  Eigen::Vector3d flange() const {
    const RobotStateData s = stateData();
    return kin.flangeWorld(s.pose, s.qArm()).translation();
  }
  static double norm(const robot_command_t& c) {
    double n = 0;
    for (double v : c.v_ref) n += v * v;
    return std::sqrt(n);
  }
};

TEST_F(ControllerFixture, RealTimeStateWaitsForTheWrenchOfThePreviousStateThenTheSyncTimeout) {
  opt.wrench_sync_timeout_s = 0.002;
  make(ControlMode::Idle);
  sendState();  // no estimate yet: the observer is not alive, nothing to wait for
  ASSERT_EQ(commands->size(), 1u);
  sendWrench(1);
  sendState();  // seq 2: the estimate of state 1 is in
  ASSERT_EQ(commands->size(), 2u);
  EXPECT_EQ(commands->last().state_seq, 2);

  sendState();  // seq 3, the estimate of state 2 missing: held back
  EXPECT_EQ(commands->size(), 2u);
  io.advance(*node, 1000);
  EXPECT_EQ(commands->size(), 2u);
  sendWrench(2);  // the estimate arrives: state 3 answered at once
  ASSERT_EQ(commands->size(), 3u);
  EXPECT_EQ(commands->last().state_seq, 3);
  EXPECT_EQ(node->wrenchSyncTimeouts(), 0);

  sendState();  // seq 4, the estimate of state 3 never comes: answered once 2 ms have passed, not before
  io.advance(*node, 2000);
  EXPECT_EQ(commands->size(), 3u);
  io.advance(*node, 1);
  ASSERT_EQ(commands->size(), 4u);
  EXPECT_EQ(commands->last().state_seq, 4);
  EXPECT_EQ(node->wrenchSyncTimeouts(), 1);
}

TEST_F(ControllerFixture, LockstepSyncTimeoutIsReachedByTheRunLoopWithoutAnyMessage) {
  opt.lockstep_wrench_sync_timeout_s = 0.3;
  make(ControlMode::Idle);
  const int8_t lock = robot_state_t::PLANT_LOCKSTEP;
  sendState(lock);
  sendWrench(1);
  sendState(lock);
  sendState(lock);  // seq 3 waits for the estimate of state 2
  ASSERT_EQ(commands->size(), 2u);
  bus::RunLoop loop(io.bus, *node);
  const int64_t t0 = io.clock.monotonicUs();
  loop.runUntil(t0 + 300000);
  EXPECT_EQ(commands->size(), 2u);
  loop.runUntil(t0 + 300002);  // the node's deadline (t0 + 0.3 s + 1 us) wakes it
  while (io.bus.handleOnce(0)) {
  }
  ASSERT_EQ(commands->size(), 3u);
  EXPECT_EQ(commands->last().state_seq, 3);
}

// Admittance with a 10 N push, then no new estimate while states keep coming, the clock advancing clock_step_us per
// 1 ms state: returns the estimate's receipt age and plant-time lag [us] at the state that first raised stale_wrench,
// after checking that the command then ramps down to rest (never a step) and resumes on a fresh estimate.
struct StaleOnset {
  int64_t age_us = -1, lag_us = -1;
};

TEST_F(ControllerFixture, StaleWrenchByPlantTimeLagAboveTwentyMilliseconds) {
  opt.wrench_sync_timeout_s = 0;  // answer every state at once: the staleness rules alone decide
  make(ControlMode::Admittance);
  const Eigen::Vector3d push(10, 0, 0);
  sendState();
  sendWrench(seq, push);
  const int64_t wrench_utime = utime, wrench_at = io.clock.monotonicUs();
  sendState();
  ASSERT_GT(norm(commands->last()), 0.0) << "a 10 N push moves the admittance controller";
  StaleOnset onset;
  double before_stop = 0;
  for (int k = 0; k < 40 && onset.lag_us < 0; ++k) {
    before_stop = norm(commands->last());
    io.clock.advanceUs(kPeriodUs);  // a real-time plant keeping time: receipt age = lag - 1 ms
    sendState();
    if (io.faultRaised("stale_wrench")) onset = {io.clock.monotonicUs() - wrench_at, utime - wrench_utime};
  }
  EXPECT_EQ(onset.lag_us, 21000) << "the estimate of a state more than 20 ms (plant time) older than the state";
  EXPECT_EQ(onset.age_us, 20000);
  EXPECT_LT(norm(commands->last()), before_stop);
  for (int k = 0; k < 200 && norm(commands->last()) > 0; ++k) {
    const double prev = norm(commands->last());
    io.clock.advanceUs(kPeriodUs);
    sendState();
    ASSERT_LT(norm(commands->last()), prev) << "monotone ramp to rest";
  }
  EXPECT_EQ(norm(commands->last()), 0.0);
  sendWrench(seq, push);
  sendState();
  EXPECT_GT(norm(commands->last()), 0.0);
  EXPECT_TRUE(io.faultCleared("stale_wrench"));
}

TEST_F(ControllerFixture, StaleWrenchByReceiptAgeAboveTwentyMilliseconds) {
  opt.wrench_sync_timeout_s = 0;
  make(ControlMode::Admittance);
  const Eigen::Vector3d push(10, 0, 0);
  sendState();
  sendWrench(seq, push);
  const int64_t wrench_utime = utime, wrench_at = io.clock.monotonicUs();
  sendState();
  ASSERT_GT(norm(commands->last()), 0.0);
  StaleOnset onset;
  for (int k = 0; k < 40 && onset.age_us < 0; ++k) {
    io.clock.advanceUs(3 * kPeriodUs);  // states arrive every 3 ms of our clock: receipt age grows 3x as fast
    sendState();
    if (io.faultRaised("stale_wrench")) onset = {io.clock.monotonicUs() - wrench_at, utime - wrench_utime};
  }
  EXPECT_EQ(onset.age_us, 21000) << "first state whose estimate was received more than 20 ms earlier";
  EXPECT_EQ(onset.lag_us, 8000);
}

TEST_F(ControllerFixture, StaleStateFaultFiresAtItsDeadlineAndClearsOnTheNextState) {
  opt.stale_state_fault_s = 0.1;
  make(ControlMode::Idle);
  sendState();
  bus::RunLoop loop(io.bus, *node);
  const int64_t t0 = io.clock.monotonicUs();
  loop.runUntil(t0 + 100000);
  while (io.bus.handleOnce(0)) {
  }
  EXPECT_FALSE(io.faultRaised("stale_state"));
  loop.runUntil(t0 + 100002);
  while (io.bus.handleOnce(0)) {
  }
  EXPECT_TRUE(io.faultRaised("stale_state"));
  sendState();
  EXPECT_TRUE(io.faultCleared("stale_state"));
}

TEST_F(ControllerFixture, HoldingStatesAreAnsweredFromRestHoweverLongTheBacklog) {
  opt.wrench_sync_timeout_s = 0;
  make(ControlMode::Idle);
  sendState();
  sendMode(ControlMode::Track, flange() + Eigen::Vector3d(0.2, 0, 0), 0.1);
  for (int k = 0; k < 300; ++k) sendState();
  ASSERT_GT(norm(commands->last()), 1e-3) << "TRACK moves before the hold";
  for (int k = 0; k < 1000; ++k) {
    sendState(robot_state_t::PLANT_REALTIME, /*holding=*/true);
    ASSERT_EQ(norm(commands->last()), 0.0) << "holding state " << k;
  }
  sendState();  // the plant moves again: the first command is one rate-limit step from rest at most
  const robot_command_t& c = commands->last();
  for (int i = 0; i < kNumWheels; ++i) EXPECT_LE(std::abs(c.v_ref[i]), params.max_wheel_accel * params.dt + 1e-12);
  for (int i = kNumWheels; i < kNumInputs; ++i)
    EXPECT_LE(std::abs(c.v_ref[i]), params.max_arm_accel * params.dt + 1e-12);
}

TEST_F(ControllerFixture, SafeStopIsAcknowledgedByIdleOnly) {
  opt.wrench_sync_timeout_s = 0;
  make(ControlMode::Idle);
  sendState();
  sendMode(ControlMode::Track, flange() + Eigen::Vector3d(0.2, 0, 0), 0.1);
  // A state at the torque limit of joint 2: safe stop, latched.
  ++seq;
  utime += kPeriodUs;
  RobotStateData s = stateData();
  s.tau_measured[1] = s.tau_limit[1];
  io.publish(io.bus.channels().state, stateMsg(s, robot_state_t::PLANT_REALTIME));
  io.pump(*node);
  ASSERT_EQ(node->controller().mode(), ControlMode::SafeStop);
  EXPECT_TRUE(io.faultRaised("torque_saturation"));
  sendMode(ControlMode::Track, flange() + Eigen::Vector3d(0.2, 0, 0), 0.1);  // refused
  sendState();
  EXPECT_EQ(node->controller().mode(), ControlMode::SafeStop);
  EXPECT_EQ(norm(commands->last()), 0.0);
  sendMode(ControlMode::Idle);  // the acknowledgement
  EXPECT_EQ(node->controller().mode(), ControlMode::Idle);
  sendMode(ControlMode::Track, flange() + Eigen::Vector3d(0.2, 0, 0), 0.1);
  EXPECT_EQ(node->controller().mode(), ControlMode::Track);
}

TEST_F(ControllerFixture, ModelHotSwapTakesNewerValidModelsOnlyAndKeepsTheModelInUse) {
  opt.status_every = 1;
  opt.wrench_sync_timeout_s = 0;
  make(ControlMode::Idle);
  const auto versions = [&] {
    sendState();
    const auto& v = status->last().model_versions;
    return std::array<int64_t, 3>{v[0], v[1], v[2]};
  };
  const auto publish = [&](const learning::GmmModel& m) {
    io.publish(io.bus.channels().gmm_model, bus::toMessage(m, utime));
    io.pump(*node);
  };
  publish(test::impedanceModel(learning::kStageLift, 0.33, 0.49, 6.0, 5));
  publish(test::carryModel(5));
  publish(test::impedanceModel(learning::kStageLower, 0.49, 0.33, 3.0, 5));
  EXPECT_EQ(versions(), (std::array<int64_t, 3>{5, 5, 5}));
  EXPECT_TRUE(node->controller().hasPolicy());

  publish(test::impedanceModel(learning::kStageLift, 0.33, 0.60, 6.0, 4));  // older: ignored
  EXPECT_EQ(versions(), (std::array<int64_t, 3>{5, 5, 5}));

  // Newer but unusable (a lift model without the stiffness its impedance needs): refused, v5 kept, FAULT.
  learning::GmmModel bad = test::impedanceModel(learning::kStageLift, 0.33, 0.60, 6.0, 7);
  bad.stiffness.resize(0);
  publish(bad);
  EXPECT_EQ(versions(), (std::array<int64_t, 3>{5, 5, 5}));
  EXPECT_TRUE(io.faultRaised("model_rejected"));

  publish(test::impedanceModel(learning::kStageLift, 0.33, 0.60, 6.0, 8));  // newer and valid: replaces, fault cleared
  EXPECT_EQ(versions(), (std::array<int64_t, 3>{8, 5, 5}));
  EXPECT_TRUE(io.faultCleared("model_rejected"));
}

// --- Carrying to a goal seen at run time (GOAL; docs/goals.md) ----------------------------------------------------

/// A minimal valid TP carry model (one component, frames start and goal): the goal rules, not the carry, are tested.
learning::TpGmmModel tinyTpCarry() {
  learning::TpGmmModel m;
  m.dim_names = {"x", "y", "dx", "dy"};
  m.dim_units = {"m", "m", "m/s", "m/s"};
  m.priors = Eigen::VectorXd::Ones(1);
  m.means = {{Eigen::VectorXd::Zero(4), Eigen::VectorXd::Zero(4)}};
  m.covariances = {{Eigen::MatrixXd::Identity(4, 4) * 0.01, Eigen::MatrixXd::Identity(4, 4) * 0.01}};
  m.inputs = {0, 1};
  m.outputs = {2, 3};
  m.stage = learning::kStageCarry;
  m.version = 1;
  return m;
}

struct GoalFixture : ControllerFixture {
  int64_t goal_seq = 0;
  void SetUp() override {
    opt.status_every = 1;
    opt.wrench_sync_timeout_s = 0;
    opt.carry_tp = tinyTpCarry();
    make(ControlMode::Idle);
    const auto publish = [&](const learning::GmmModel& m) {
      io.publish(io.bus.channels().gmm_model, bus::toMessage(m, utime));
      io.pump(*node);
    };
    publish(test::impedanceModel(learning::kStageLift, 0.33, 0.49, 6.0, 5));
    publish(test::carryModel(5));
    publish(test::impedanceModel(learning::kStageLower, 0.49, 0.33, 3.0, 5));
    sendState();  // the flange position the reachability is judged from
  }
  void sendGoal(const Eigen::Vector3d& p, bool valid = true) {
    goal_t g{};
    g.utime = utime;
    g.seq = ++goal_seq;
    for (int i = 0; i < 3; ++i) g.position[i] = p[i];
    g.valid = valid;
    io.publish(io.bus.channels().goal, g);
    io.pump(*node);
  }
  const task_status_t& statusNow() {
    sendState();
    return status->last();
  }
};

TEST_F(GoalFixture, SilenceOfOneSecondIsFlaggedStaleAndFiveSecondsLostHoldsTheCarry) {
  ASSERT_NE(node->goalHold(), nullptr);
  EXPECT_EQ(statusNow().goal_state, task_status_t::GOAL_NONE);
  EXPECT_TRUE(node->goalHold()->holdRequested());  // a TP carry with no goal has nowhere to go
  const Eigen::Vector3d goal = flange() + Eigen::Vector3d(0.8, -0.5, 0.0);
  sendGoal(goal);
  const task_status_t& fresh = statusNow();
  EXPECT_EQ(fresh.goal_state, task_status_t::GOAL_FRESH);
  EXPECT_EQ(fresh.goal_reason, task_status_t::GOAL_REASON_NONE);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(fresh.goal_position[i], goal[i], 1e-9);  // the filter starts there
  EXPECT_FALSE(node->goalHold()->holdRequested());

  // Invalid frames (out of view) are silence: the rules count from the last valid observation (t = 0).
  io.advance(*node, 500000);
  sendGoal(goal, false);
  io.advance(*node, 499000);  // 0.999 s
  EXPECT_EQ(statusNow().goal_state, task_status_t::GOAL_FRESH);
  io.advance(*node, 2000);  // 1.001 s: flagged, last goal kept, carry still heading there
  const task_status_t& stale = statusNow();
  EXPECT_EQ(stale.goal_state, task_status_t::GOAL_STALE);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(stale.goal_position[i], goal[i], 1e-9);
  EXPECT_FALSE(node->goalHold()->holdRequested());
  io.advance(*node, 3998000);  // 4.999 s
  EXPECT_EQ(statusNow().goal_state, task_status_t::GOAL_STALE);
  io.advance(*node, 2000);  // 5.001 s: lost, the carry stops and holds
  EXPECT_EQ(statusNow().goal_state, task_status_t::GOAL_LOST);
  EXPECT_TRUE(node->goalHold()->holdRequested());

  sendGoal(goal);  // seen again: fresh, released
  EXPECT_EQ(statusNow().goal_state, task_status_t::GOAL_FRESH);
  EXPECT_FALSE(node->goalHold()->holdRequested());
}

TEST_F(GoalFixture, RefusedGoalIsPublishedWithItsReasonAndFaultUnreachable) {
  const Eigen::Vector3d far = flange() + Eigen::Vector3d(opt.goal.max_base_travel_m + 0.5, 0.0, 0.0);
  sendGoal(far);
  const task_status_t& refused = statusNow();
  EXPECT_EQ(refused.goal_state, task_status_t::GOAL_REFUSED);
  EXPECT_EQ(refused.goal_reason, task_status_t::GOAL_REASON_TRAVEL);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(refused.goal_position[i], far[i], 1e-9);
  EXPECT_TRUE(io.faultRaised("unreachable"));
  EXPECT_TRUE(node->goalHold()->holdRequested());

  const Eigen::Vector3d high = flange() + Eigen::Vector3d(0.5, 0.0, opt.goal.max_height_offset_m + 0.05);
  sendGoal(high);
  EXPECT_EQ(statusNow().goal_reason, task_status_t::GOAL_REASON_HEIGHT);

  const Eigen::Vector3d ok = flange() + Eigen::Vector3d(0.5, 0.0, 0.0);
  sendGoal(ok);  // reachable: taken, the refusal cleared
  const task_status_t& taken = statusNow();
  EXPECT_EQ(taken.goal_state, task_status_t::GOAL_FRESH);
  EXPECT_EQ(taken.goal_reason, task_status_t::GOAL_REASON_NONE);
  EXPECT_TRUE(io.faultCleared("unreachable"));
  EXPECT_FALSE(node->goalHold()->holdRequested());
}

// A payload beyond the arm's capability: the robot's share of 5 kg (2.5 kg at the tool) needs 107 % of joint 2's
// limit at q0 (tests/control: GoalTracker.HoldTorqueAtThePlacingHeightFromTheModel), so a goal on the start height
// is refused with reason PAYLOAD; 3 kg (88 %) is taken. Judged from the arm's configuration on the node's states.
struct PayloadGoalFixture : GoalFixture {
  void SetUp() override {}
  void makeWith(double payload_kg) {
    opt.payload_kg = payload_kg;
    GoalFixture::SetUp();
  }
};

TEST_F(PayloadGoalFixture, GoalIsRefusedWhenTheArmCannotHoldThePayloadThere) {
  makeWith(5.0);
  sendGoal(flange() + Eigen::Vector3d(0.5, -0.5, 0.0));
  const task_status_t& refused = statusNow();
  EXPECT_EQ(refused.goal_state, task_status_t::GOAL_REFUSED);
  EXPECT_EQ(refused.goal_reason, task_status_t::GOAL_REASON_PAYLOAD);
  EXPECT_TRUE(io.faultRaised("unreachable"));
  EXPECT_TRUE(node->goalHold()->holdRequested());
}

TEST_F(PayloadGoalFixture, GoalIsTakenWhenTheArmCanHoldThePayloadThere) {
  makeWith(3.0);
  sendGoal(flange() + Eigen::Vector3d(0.5, -0.5, 0.0));
  const task_status_t& taken = statusNow();
  EXPECT_EQ(taken.goal_state, task_status_t::GOAL_FRESH);
  EXPECT_EQ(taken.goal_reason, task_status_t::GOAL_REASON_NONE);
}

// Reproducing with a TP carry, the task waits for a reachable goal (the start gate): a goal refused before the task
// began moves nothing - the idle stage on TASK_STATUS, REFUSED with its reason, every command exactly zero (no task
// velocity, and the null space's reconfiguration off while waiting, though the mode asked for it) - and a reachable
// goal then begins the task (the lift) with the null space back on.
TEST_F(GoalFixture, RefusedGoalBeforeTheTaskBeganMovesNothing) {
  controller_mode_t c{};
  c.utime = utime;
  c.seq = ++mode_seq;
  c.mode = static_cast<int8_t>(ControlMode::Reproduce);
  c.nullspace = 1;
  io.publish(io.bus.channels().controller_mode, c);
  io.pump(*node);
  const Eigen::Vector3d far = flange() + Eigen::Vector3d(opt.goal.max_base_travel_m + 0.5, 0.0, 0.0);
  double largest = 0;
  for (int k = 0; k < 500; ++k) {  // 0.5 s at 1 kHz, the goal seen at 15 Hz
    if (k % 66 == 0) sendGoal(far);
    sendState();
    sendWrench(seq);
    if (k > 0) largest = std::max(largest, norm(commands->last()));
  }
  const task_status_t& st = status->last();
  EXPECT_EQ(st.goal_state, task_status_t::GOAL_REFUSED);
  EXPECT_EQ(st.goal_reason, task_status_t::GOAL_REASON_TRAVEL);
  EXPECT_EQ(st.stage, kStageIdle);
  EXPECT_EQ(st.mode, static_cast<int8_t>(ControlMode::Reproduce));
  EXPECT_LT(largest, 1e-12);  // zero up to rounding in the solve (measured 5e-20)
  EXPECT_FALSE(node->goalHold()->begun());
  EXPECT_FALSE(node->controller().params().nullspace);
  sendGoal(flange() + Eigen::Vector3d(0.5, -0.3, 0.0));  // reachable: the task begins
  for (int k = 0; k < 20; ++k) {
    sendState();
    sendWrench(seq);
  }
  EXPECT_TRUE(node->goalHold()->begun());
  EXPECT_EQ(status->last().stage, kStageLift);
  EXPECT_TRUE(node->controller().params().nullspace);
}

TEST_F(GoalFixture, TpCarryModelOnTheBusReplacesOnlyWithNewerValidModels) {
  EXPECT_EQ(node->tpModelVersion(), 1);  // the option's model
  const auto publish = [&](const tpgmm_model_t& m) {
    io.publish(io.bus.channels().tpgmm_model, m);
    io.pump(*node);
  };
  learning::TpGmmModel m = tinyTpCarry();
  m.version = 3;
  publish(bus::toMessage(m, utime));
  EXPECT_EQ(node->tpModelVersion(), 3);
  const GoalHoldPolicy* installed = node->goalHold();
  m.version = 2;  // older: ignored
  publish(bus::toMessage(m, utime));
  EXPECT_EQ(node->tpModelVersion(), 3);
  tpgmm_model_t bad = bus::toMessage(m, utime);
  bad.version = 4;
  bad.priors[0] = 0.5;  // passes the Inbox (finite), refused by the conversion: priors do not sum to 1
  publish(bad);
  EXPECT_EQ(node->tpModelVersion(), 3);
  EXPECT_EQ(node->goalHold(), installed);  // the policy in use kept
  EXPECT_TRUE(io.faultRaised("model_rejected"));
  m.version = 5;
  publish(bus::toMessage(m, utime));
  EXPECT_EQ(node->tpModelVersion(), 5);
  EXPECT_TRUE(io.faultCleared("model_rejected"));
}

}  // namespace
