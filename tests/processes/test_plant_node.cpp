// PlantNode's timing rules (the plant contract, docs/plant-contract.md), driven by a ManualClock on an in-process
// bus: the watchdog (hold after 50 ms without a valid command, resume on a fresh one), the refusals (a command for a
// state not yet published, older than the watchdog period, or from before a hold), the lockstep clock and its
// timeout, real-time pacing (realtime_factor, no catching up after a stall), and SIM_CONTROL.
#include <gtest/gtest.h>
#include <cocarry/ft_sensor_t.hpp>
#include <cocarry/ground_truth_t.hpp>
#include <cocarry/robot_command_t.hpp>
#include <cocarry/robot_state_t.hpp>
#include <cocarry/sim_control_t.hpp>

#include "cocarry/bus/run_loop.hpp"
#include "cocarry/processes/plant/plant_node.hpp"
#include "node_harness.hpp"

using namespace cocarry;

namespace {

constexpr int64_t kMs = 1000;

struct PlantFixture : ::testing::Test {
  test::InProcessBus io{"cocarry-plant"};
  sim::PlantConfig cfg;
  PlantNodeOptions opt;
  std::unique_ptr<sim::Plant> plant;
  std::unique_ptr<PlantNode> node;
  std::unique_ptr<test::Capture<robot_state_t>> states;
  std::unique_ptr<test::Capture<ground_truth_t>> truth;
  int64_t cmd_seq = 0;

  void make(ClockMode clock) {
    opt.clock = clock;
    plant = std::make_unique<sim::Plant>(cfg);
    states = std::make_unique<test::Capture<robot_state_t>>(io.bus, io.bus.channels().state);
    truth = std::make_unique<test::Capture<ground_truth_t>>(io.bus, io.bus.channels().ground_truth);
    node = std::make_unique<PlantNode>(io.bus, io.monitor, *plant, opt);
    node->start(io.clock.monotonicUs());
    io.pump(*node);
  }
  /// A command answering state `state_seq` (zero velocity: the robot stands, but the command is fresh).
  void answer(int64_t state_seq) {
    robot_command_t c{};
    c.utime = states->last().utime;
    c.seq = ++cmd_seq;
    c.state_seq = state_seq;
    c.mode = robot_command_t::MODE_TRACK;
    io.publish(io.bus.channels().command, c);
    io.pump(*node);
  }
  void answerLatest() { answer(states->last().seq); }
  const bus::ChannelStats& commandStats() { return io.monitor.channel(io.bus.channels().command); }
  double plantTime() const { return plant->sample().time; }
};

TEST_F(PlantFixture, RealTimeWatchdogHoldsAfterFiftyMillisecondsOfSilenceAndResumesOnAFreshCommand) {
  make(ClockMode::RealTime);
  for (int k = 0; k < 20; ++k) {
    io.advance(*node, kMs);
    answerLatest();
  }
  ASSERT_FALSE(states->last().holding);
  const int64_t last_receipt = io.clock.monotonicUs();
  // Silence: the last command stays valid for 50 ms of receipt age, then the robot holds.
  int64_t hold_at = -1;
  for (int k = 1; k <= 60 && hold_at < 0; ++k) {
    io.advance(*node, kMs);
    if (states->last().holding) hold_at = io.clock.monotonicUs() - last_receipt;
  }
  EXPECT_EQ(hold_at, 51 * kMs) << "the first step with a command older than 50 ms holds";
  EXPECT_TRUE(io.faultRaised("command_timeout"));
  // A fresh command (answering a state published during the hold) resumes at the next step and clears the fault.
  answerLatest();
  io.advance(*node, kMs);
  EXPECT_FALSE(states->last().holding);
  EXPECT_TRUE(io.faultCleared("command_timeout"));
}

TEST_F(PlantFixture, RefusesCommandsForFutureStatesTooOldStatesAndStatesFromBeforeAHold) {
  make(ClockMode::RealTime);
  for (int k = 0; k < 10; ++k) {
    io.advance(*node, kMs);
    answerLatest();
  }
  const int64_t before_hold = states->last().seq;
  while (!node->holding()) io.advance(*node, kMs);  // silence: the watchdog holds after 50 ms
  const int64_t first_holding = states->last().seq;
  ASSERT_TRUE(states->last().holding);

  int64_t rejected = commandStats().rejected_invalid;
  answer(first_holding + 5);  // a state not yet published (start guard)
  io.advance(*node, kMs);
  EXPECT_EQ(commandStats().rejected_invalid, ++rejected);
  EXPECT_NE(commandStats().last_reject_reason.find("not yet published"), std::string::npos);

  // Within the watchdog period but from before the hold: refused (it was computed for a moving robot).
  answer(first_holding - 1);
  io.advance(*node, kMs);
  EXPECT_EQ(commandStats().rejected_invalid, ++rejected);
  EXPECT_NE(commandStats().last_reject_reason.find("before the hold"), std::string::npos)
      << commandStats().last_reject_reason;
  EXPECT_TRUE(states->last().holding);

  answer(before_hold);  // more than the watchdog period (50 states) old
  io.advance(*node, kMs);
  EXPECT_EQ(commandStats().rejected_invalid, ++rejected);
  EXPECT_NE(commandStats().last_reject_reason.find("states old"), std::string::npos);
  EXPECT_TRUE(states->last().holding);

  answerLatest();  // fresh: taken
  io.advance(*node, kMs);
  EXPECT_EQ(commandStats().rejected_invalid, rejected);
  EXPECT_FALSE(states->last().holding);
}

TEST_F(PlantFixture, LockstepStepsOnTheAnswerAndNeverTimesOutBeforeTheFirstStep) {
  make(ClockMode::Lockstep);
  bus::RunLoop loop(io.bus, *node);
  // Nobody answers yet: the initial state is re-offered every 20 ms, the plant does not move, no timeout.
  const int64_t t0 = io.clock.monotonicUs();
  loop.runUntil(t0 + 1000 * kMs);
  EXPECT_EQ(plant->sample().steps, 0u);
  EXPECT_GE(states->size(), 50u);
  EXPECT_FALSE(io.faultRaised("lockstep_timeout"));
  // Every answer steps the plant at once: plant time advances while the clock stands still.
  for (int k = 0; k < 100; ++k) answerLatest();
  EXPECT_EQ(plant->sample().steps, 100u);
  EXPECT_NEAR(plantTime(), 0.1, 1e-9);
  EXPECT_EQ(io.clock.monotonicUs(), t0 + 1000 * kMs);
}

TEST_F(PlantFixture, LockstepTimesOutAfterHalfASecondFreeRunsHoldingAndClosesTheLoopAgain) {
  opt.lockstep_timeout_s = 0.5;
  make(ClockMode::Lockstep);
  for (int k = 0; k < 10; ++k) answerLatest();
  bus::RunLoop loop(io.bus, *node);
  const int64_t t0 = io.clock.monotonicUs();
  loop.runUntil(t0 + 500 * kMs);
  while (io.bus.handleOnce(0)) {
  }
  EXPECT_FALSE(io.faultRaised("lockstep_timeout"));
  EXPECT_EQ(plant->sample().steps, 10u);
  loop.runUntil(t0 + 501 * kMs);
  while (io.bus.handleOnce(0)) {
  }
  EXPECT_TRUE(io.faultRaised("lockstep_timeout"));
  // Free-running at real time: 1 step per ms of the clock; the watchdog (sim time) holds the robot.
  const uint64_t steps = plant->sample().steps;
  loop.runUntil(t0 + 601 * kMs);
  EXPECT_NEAR(static_cast<double>(plant->sample().steps - steps), 100.0, 1.0);
  while (io.bus.handleOnce(0)) {
  }
  EXPECT_TRUE(states->last().holding);
  // An answer to the latest state closes the loop: the fault clears and the plant waits for answers again.
  answerLatest();
  loop.runUntil(io.clock.monotonicUs() + 2 * kMs);
  while (io.bus.handleOnce(0)) {
  }
  EXPECT_TRUE(io.faultCleared("lockstep_timeout"));
  const uint64_t closed = plant->sample().steps;
  loop.runUntil(io.clock.monotonicUs() + 100 * kMs);
  EXPECT_EQ(plant->sample().steps, closed) << "lockstep again: no step without an answer";
}

TEST_F(PlantFixture, RealTimePacesAtTheRealtimeFactorAndNeverCatchesUpAfterAStall) {
  opt.realtime_factor = 2.0;
  make(ClockMode::RealTime);
  bus::RunLoop loop(io.bus, *node);
  const int64_t t0 = io.clock.monotonicUs();
  loop.runUntil(t0 + 100 * kMs);
  EXPECT_NEAR(static_cast<double>(plant->sample().steps), 200.0, 1.0) << "factor 2: 2 ms of plant time per ms";
  // A 1 s stall (SIGSTOP, starvation): one step, then paced again from now, not 2000 steps in a burst.
  const uint64_t before = plant->sample().steps;
  io.clock.advanceUs(1000 * kMs);
  loop.runUntil(io.clock.monotonicUs() + 10 * kMs);
  EXPECT_NEAR(static_cast<double>(plant->sample().steps - before), 21.0, 2.0);
}

TEST_F(PlantFixture, SimControlAttachesReleasesAndStartsTheScriptAndRefusesAnUnknownAction) {
  make(ClockMode::RealTime);
  const auto control = [&](int8_t action, double kg, int8_t people = sim_control_t::PEOPLE_NONE) {
    sim_control_t m{};
    m.utime = 1;
    m.seq = static_cast<int64_t>(truth->size()) + 1000 * (action + 1);
    m.action = action;
    m.payload_kg = kg;
    m.people = people;
    io.publish(io.bus.channels().sim_control, m);
    io.advance(*node, kMs);
  };
  control(sim_control_t::ACTION_ATTACH_PAYLOAD, 2.0);
  EXPECT_TRUE(truth->last().object_attached);
  EXPECT_DOUBLE_EQ(truth->last().payload_kg, 2.0);
  control(sim_control_t::ACTION_RELEASE_PAYLOAD, 0);
  EXPECT_FALSE(truth->last().object_attached);
  control(sim_control_t::ACTION_START_SCRIPT, 1.0, sim_control_t::PEOPLE_USER);
  EXPECT_TRUE(truth->last().object_attached);
  EXPECT_TRUE(plant->sample().truth.user_active) << "the script runs with the user";
  control(sim_control_t::ACTION_STOP_SCRIPT, 0);
  const auto& st = io.monitor.channel(io.bus.channels().sim_control);
  const int64_t rejected = st.rejected_invalid;
  control(42, 0);  // unknown action: refused by the guarded path, nothing changes
  EXPECT_EQ(st.rejected_invalid, rejected + 1);
  control(sim_control_t::ACTION_ATTACH_PAYLOAD, 9.0);  // above the plant's object limit: refused
  EXPECT_EQ(st.rejected_invalid, rejected + 2);
}

TEST_F(PlantFixture, SimControlPartnerBehaviourStartsAtReceiptAndGroundTruthReportsIt) {
  make(ClockMode::RealTime);
  sim_control_t m{};
  m.utime = 1;
  m.seq = 1;
  m.action = sim_control_t::ACTION_START_SCRIPT;
  m.payload_kg = 2.0;
  m.people = sim_control_t::PEOPLE_USER;
  io.publish(io.bus.channels().sim_control, m);
  io.advance(*node, 10 * kMs);
  EXPECT_EQ(truth->last().partner_behaviour, sim_control_t::PARTNER_NONE);
  EXPECT_TRUE(truth->last().partner_grasping);
  m.seq = 2;
  m.action = sim_control_t::ACTION_PARTNER_BEHAVIOUR;
  m.behaviour = sim_control_t::PARTNER_IMPULSE;
  m.duration_s = 0.3;
  m.pace = 1.0;
  m.force_n[1] = 60;
  const double t_receipt = plantTime();
  io.publish(io.bus.channels().sim_control, m);
  io.advance(*node, kMs);
  const ground_truth_t& g = truth->last();
  const sim::GroundTruth& t = plant->sample().truth;
  EXPECT_EQ(g.partner_behaviour, sim_control_t::PARTNER_IMPULSE);
  // Started at the first step after receipt (real-time pacing: within the 1 ms advance, i.e. 2 plant steps).
  EXPECT_NEAR(g.partner_behaviour_start_utime * 1e-6, t_receipt, 2.5e-3);
  EXPECT_TRUE(g.partner_grasping);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(g.partner_force[i], t.partner_force[i]);
    EXPECT_EQ(g.far_end_position[i], t.user_hand[i]);
    EXPECT_EQ(g.far_end_velocity[i], t.user_hand_vel[i]);
  }
  // 60 N on the 1 kg share of the held box: within a few ms the hand's spring and damper take back less than 10 N.
  EXPECT_GT(g.partner_force[1], 50.0);
  const auto& st = io.monitor.channel(io.bus.channels().sim_control);
  const int64_t rejected = st.rejected_invalid;
  m.seq = 3;
  m.behaviour = 9;  // no such behaviour: refused by the guarded path
  io.publish(io.bus.channels().sim_control, m);
  io.advance(*node, kMs);
  EXPECT_EQ(st.rejected_invalid, rejected + 1);
  m.seq = 4;
  m.behaviour = sim_control_t::PARTNER_LEAD;
  m.pace = 0.3;  // outside 0.6 .. 1.5: the plant refuses it with a named fault
  io.publish(io.bus.channels().sim_control, m);
  io.advance(*node, kMs);
  EXPECT_TRUE(io.monitor.active(fault_t::REASON_BAD_INPUT));
  EXPECT_EQ(truth->last().partner_behaviour, sim_control_t::PARTNER_IMPULSE);
}

TEST_F(PlantFixture, MonitorEveryPublishesGroundTruthAndFtSensorWithEveryNthStateAndAtEveryChange) {
  opt.monitor_every = 10;
  test::Capture<ft_sensor_t> ft(io.bus, io.bus.channels().ft_sensor);
  make(ClockMode::Lockstep);
  for (int k = 0; k < 100; ++k) answerLatest();
  // States 0..100 (101 of them): the monitoring channels with seq 0, 10, ..., 100 only, each with its state's seq
  // and plant time.
  ASSERT_EQ(states->last().seq, 100);
  ASSERT_EQ(truth->size(), 11u);
  ASSERT_EQ(ft.size(), 11u);
  for (size_t i = 0; i < truth->size(); ++i) {
    EXPECT_EQ(truth->all[i].state_seq, static_cast<int64_t>(10 * i));
    EXPECT_EQ(ft.all[i].seq, static_cast<int64_t>(10 * i));
    EXPECT_EQ(ft.all[i].utime, truth->all[i].utime);
  }
  // A change of the attachment goes out with the very next state, off the 10-state grid.
  sim_control_t m{};
  m.utime = 1;
  m.seq = 1;
  m.action = sim_control_t::ACTION_ATTACH_PAYLOAD;
  m.payload_kg = 2.0;
  io.publish(io.bus.channels().sim_control, m);
  io.pump(*node);
  answerLatest();  // state 101
  ASSERT_EQ(states->last().seq, 101);
  EXPECT_EQ(truth->last().state_seq, 101);
  EXPECT_TRUE(truth->last().object_attached);
  answerLatest();  // state 102: nothing changed, off the grid
  EXPECT_EQ(truth->last().state_seq, 101);
}

}  // namespace
