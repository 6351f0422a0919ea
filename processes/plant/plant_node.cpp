#include "cocarry/processes/plant/plant_node.hpp"

#include <algorithm>
#include <cmath>
#include <cocarry/ft_sensor_t.hpp>
#include <cocarry/ground_truth_t.hpp>
#include <cocarry/robot_state_t.hpp>
#include <iostream>

#include "cocarry/bus/cli.hpp"
#include "cocarry/bus/convert.hpp"

namespace cocarry {

PlantNode::PlantNode(bus::Bus& bus, bus::ProcessMonitor& monitor, sim::Plant& plant, const PlantNodeOptions& opt)
    : bus_(bus),
      monitor_(monitor),
      plant_(plant),
      opt_(opt),
      // A deep queue, not 1: LCM drops the *newest* arrivals while a subscription's queue is full, so with one slot a
      // burst of commands (a client catching up after a stall, or junk before a valid answer) would leave the plant
      // with an older command than the latest. Every arrival is taken through the guarded path; the latest wins.
      commands_(bus, monitor, bus.channels().command, bus::InboxOptions{64, true}),
      controls_(bus, monitor, bus.channels().sim_control, bus::InboxOptions{32, true},
                [this](const sim_control_t& m) { onSimControl(m); }),
      period_ns_(std::llround(plant.config().dt * 1e9 / opt.realtime_factor)) {
  if (opt_.payload_kg > 0 && opt_.payload_at_s < 0) {
    plant_.attachObject(opt_.payload_kg, sim::hasUser(opt_.people));
  }
}

void PlantNode::onSimControl(const sim_control_t& m) {
  try {
    switch (m.action) {
      case sim_control_t::ACTION_ATTACH_PAYLOAD:
        plant_.attachObject(m.payload_kg, false);
        break;
      case sim_control_t::ACTION_RELEASE_PAYLOAD:
        plant_.releaseObject();
        break;
      case sim_control_t::ACTION_START_SCRIPT: {
        const sim::People p = sim::peopleFromMessage(m.people);
        if (m.payload_kg > 0 && !plant_.sample().truth.attached)
          plant_.attachObject(m.payload_kg, p != sim::People::None);
        plant_.startScript(p, static_cast<uint64_t>(m.seed));
        script_started_ = true;
        break;
      }
      case sim_control_t::ACTION_STOP_SCRIPT:
        plant_.stopScript();
        break;
      case sim_control_t::ACTION_PARTNER_BEHAVIOUR: {
        sim::PartnerBehaviour b;
        b.kind = sim::partnerKindFromCode(m.behaviour);
        b.duration_s = m.duration_s;
        b.pace = m.pace;
        b.curvature = m.curvature;
        b.regrasp_after_s = m.regrasp_after_s;
        const Eigen::Vector3d f(m.force_n[0], m.force_n[1], m.force_n[2]);
        b.force_n = f.norm();
        if (b.force_n > 0) b.direction = f / b.force_n;
        b.seed = static_cast<uint64_t>(m.seed);
        plant_.startPartnerBehaviour(b);
        std::cerr << "cocarry-plant: partner behaviour " << sim::partnerKindName(b.kind) << std::endl;
        break;
      }
      default:
        break;
    }
    std::cerr << "cocarry-plant: sim control action " << int(m.action) << " payload " << m.payload_kg << " kg"
              << std::endl;
  } catch (const std::exception& e) {
    monitor_.raise(fault_t::REASON_BAD_INPUT, "bad_sim_control", e.what());
  }
}

void PlantNode::publishState() {
  const sim::PlantSample& s = plant_.sample();
  const int64_t utime = static_cast<int64_t>(std::llround(s.time * 1e6));
  RobotStateData d;
  d.utime = utime;
  d.seq = ++seq_;
  d.q = s.q;
  d.qd = s.qd;
  d.pose = s.pose;
  d.twist = s.twist;
  d.tau_measured = s.tau_measured;
  d.tau_limit = s.tau_limit;
  d.saturated = s.saturated;
  d.holding = s.hold_active;
  d.pivot_encoder = s.pivot_encoder;
  d.pivot_encoder_valid = s.pivot_encoder_valid;
  const int8_t mode = opt_.clock == ClockMode::Lockstep ? robot_state_t::PLANT_LOCKSTEP : robot_state_t::PLANT_REALTIME;
  bus_.publish(bus_.channels().state, bus::toMessage(d, s.flange_world, mode, applied_cmd_seq_));

  const int64_t key = (static_cast<int64_t>(s.truth.stage) + 128) * 1024 +
                      (static_cast<int64_t>(s.truth.partner_behaviour) + 128) * 2 + (s.truth.attached ? 1 : 0);
  const bool monitor = seq_ % opt_.monitor_every == 0 || key != monitor_key_;
  monitor_key_ = key;
  ft_sensor_t ft{};
  ft.utime = utime;
  ft.seq = seq_;
  ft.sensor_id = ft_sensor_t::SENSOR_WRIST;
  for (int i = 0; i < 3; ++i) {
    ft.force[i] = s.ft_wrist[i];
    ft.torque[i] = s.ft_wrist[3 + i];
  }
  ft.force_noise_std = plant_.config().ft_force_noise;
  if (monitor) bus_.publish(bus_.channels().ft_sensor, ft);
  if (s.truth.demonstrator_active) {
    ft_sensor_t h{};
    h.utime = utime;
    h.seq = seq_;
    h.sensor_id = ft_sensor_t::SENSOR_DEMO_HANDLE;
    for (int i = 0; i < 3; ++i) h.force[i] = s.demo_handle_force[i];
    h.force_noise_std = plant_.config().handle_force_noise;
    bus_.publish(bus_.channels().demo_handle_ft, h);
  }
  ground_truth_t g{};
  g.utime = utime;
  g.state_seq = seq_;
  for (int i = 0; i < 3; ++i) {
    g.ext_force[i] = s.truth.wrench_flange[i];
    g.ext_torque[i] = s.truth.wrench_flange[3 + i];
    g.demo_force[i] = s.truth.demonstrator_force[i];
    g.user_force[i] = s.truth.user_force[i];
    g.user_target[i] = s.truth.user_target[i];
  }
  const Eigen::Quaterniond oq(s.truth.object_pose.linear());
  const Eigen::Vector3d op = s.truth.object_pose.translation();
  const double pose[7] = {op.x(), op.y(), op.z(), oq.w(), oq.x(), oq.y(), oq.z()};
  for (int i = 0; i < 7; ++i) g.object_pose[i] = pose[i];
  g.payload_kg = s.truth.payload_kg;
  g.object_attached = s.truth.attached;
  g.script_stage = static_cast<int8_t>(s.truth.stage);
  for (int i = 0; i < 3; ++i) {
    g.partner_force[i] = s.truth.partner_force[i];
    g.far_end_position[i] = s.truth.user_hand[i];
    g.far_end_velocity[i] = s.truth.user_hand_vel[i];
  }
  g.partner_behaviour = static_cast<int8_t>(s.truth.partner_behaviour);
  g.partner_behaviour_start_utime = s.truth.partner_behaviour_start < 0
                                        ? 0
                                        : static_cast<int64_t>(std::llround(s.truth.partner_behaviour_start * 1e6));
  g.partner_grasping = s.truth.partner_grasping;
  if (monitor) bus_.publish(bus_.channels().ground_truth, g);
}

bool PlantNode::commandFresh(int64_t now_us) const {
  if (!have_cmd_) return false;
  if (opt_.clock == ClockMode::Lockstep && !monitor_.active(fault_t::REASON_LOCKSTEP_TIMEOUT))
    return plant_.sample().time - cmd_receipt_sim_ <= opt_.watchdog_s + 1e-9;
  return now_us - cmd_receipt_wall_ <= static_cast<int64_t>(opt_.watchdog_s * 1e6);
}

void PlantNode::takeCommand() {
  // Take a newly arrived command (start guard: it must answer a state we published).
  if (commands_.takeNewCount() > 0) {
    const robot_command_t& c = commands_.latest();
    // A command answering a state older than the watchdog period is stale by definition: a controller that resumes
    // after a stall first answers the old state it had queued, with the velocity of before the stall, while this
    // plant has been holding; applied, it would step the arm.
    const int64_t max_age = std::max<int64_t>(1, std::llround(opt_.watchdog_s / plant_.config().dt));
    if (c.state_seq < 0 || c.state_seq > seq_) {
      monitor_.channel(bus_.channels().command).rejected_invalid++;
      monitor_.channel(bus_.channels().command).last_reject_reason = "answers a state not yet published";
    } else if (seq_ - c.state_seq > max_age) {
      monitor_.channel(bus_.channels().command).rejected_invalid++;
      monitor_.channel(bus_.channels().command).last_reject_reason = "answers state " + std::to_string(c.state_seq) +
                                                                     ", " + std::to_string(seq_ - c.state_seq) +
                                                                     " states old (more than the watchdog period)";
    } else if (holding_ && c.state_seq < hold_since_seq_) {
      // After a watchdog hold, resume only on a command that answers a state published during the hold: one that
      // answers an earlier state was computed for a moving robot and still carries the velocity of before the hold,
      // which would step the arm from rest.
      monitor_.channel(bus_.channels().command).rejected_invalid++;
      monitor_.channel(bus_.channels().command).last_reject_reason = "answers state " + std::to_string(c.state_seq) +
                                                                     ", from before the hold that began at state " +
                                                                     std::to_string(hold_since_seq_);
    } else {
      cmd_ = c;
      have_cmd_ = true;
      cmd_receipt_sim_ = plant_.sample().time;
      cmd_receipt_wall_ = commands_.receiptUs();
    }
  }
}

void PlantNode::stepOnce(int64_t now_us) {
  takeCommand();
  sim::PlantInput in;
  if (commandFresh(now_us)) {
    for (int i = 0; i < kNumInputs; ++i) in.v_ref[i] = cmd_.v_ref[i];
    applied_cmd_seq_ = cmd_.seq;
    holding_ = false;
    monitor_.clear(fault_t::REASON_COMMAND_TIMEOUT);
  } else {
    in.hold = true;
    if (!holding_) {
      holding_ = true;
      hold_since_seq_ = seq_ + 1;  // the first state published holding
    }
    if (have_cmd_ || seq_ > 1000)
      monitor_.raise(fault_t::REASON_COMMAND_TIMEOUT, "command_timeout",
                     "no valid COMMAND for " + std::to_string(opt_.watchdog_s) + " s: wheels stopped, arm holding");
  }
  plant_.step(in);
  const sim::PlantSample& s = plant_.sample();
  if (!script_started_ && opt_.script_start_s >= 0 && s.time >= opt_.script_start_s) {
    plant_.startScript(opt_.people, opt_.script_seed);
    script_started_ = true;
  }
  if (script_started_ && s.truth.stage == kStageDone && script_done_at_ < 0) script_done_at_ = s.time;
  if (!payload_attached_ && opt_.payload_at_s >= 0 && s.time >= opt_.payload_at_s) {
    if (opt_.payload_kg > 0) plant_.attachObject(opt_.payload_kg, false);
    payload_attached_ = true;
  }
}

bool PlantNode::lockstepActive() const {
  return opt_.clock == ClockMode::Lockstep && !monitor_.active(fault_t::REASON_LOCKSTEP_TIMEOUT);
}

bool PlantNode::answered() const {
  return commands_.has() && commands_.latest().state_seq == seq_;
}

int64_t PlantNode::lockstepWaitUs() const {
  // Before the first step the initial state is re-offered every 20 ms (at most the lockstep timeout): often enough
  // that no subscriber's stale-state check (0.1 s) fires while, e.g., a controller waits for its models.
  const bool started = plant_.sample().steps > 0 || have_cmd_;
  return static_cast<int64_t>((started ? opt_.lockstep_timeout_s : std::min(opt_.lockstep_timeout_s, 0.02)) * 1e6);
}

void PlantNode::start(int64_t now_us) {
  publishState();
  monitor_.publishHealth();
  wait_deadline_us_ = now_us + lockstepWaitUs();
  next_tick_ns_ = now_us * 1000 + period_ns_;
}

void PlantNode::stepAndPublish(int64_t now_us) {
  stepOnce(now_us);
  publishState();
  const double t = plant_.sample().time;
  if (opt_.duration_s > 0 && t >= opt_.duration_s) {
    std::cerr << "cocarry-plant: duration " << opt_.duration_s << " s reached" << std::endl;
    finished_ = true;
  } else if (opt_.exit_after_script_s >= 0 && script_done_at_ >= 0 && t >= script_done_at_ + opt_.exit_after_script_s) {
    std::cerr << "cocarry-plant: script done at " << script_done_at_ << " s" << std::endl;
    finished_ = true;
  }
  if (lockstepActive()) wait_deadline_us_ = now_us + lockstepWaitUs();
}

void PlantNode::onTime(int64_t now_us) {
  if (finished_) return;
  if (lockstepActive()) {
    // Step when the command answering the state just published is in; otherwise wait until the deadline.
    if (answered()) {
      stepAndPublish(now_us);
    } else if (now_us >= wait_deadline_us_) {
      const bool started = plant_.sample().steps > 0 || have_cmd_;
      if (started) {
        // No answer: a fault, never a hang. Free-run at real time under the watchdog (the robot holds).
        monitor_.raise(fault_t::REASON_LOCKSTEP_TIMEOUT, "lockstep_timeout",
                       "no answer to state " + std::to_string(seq_) + " within " +
                           std::to_string(opt_.lockstep_timeout_s) + " s: free-running at real time, holding");
        next_tick_ns_ = now_us * 1000 + period_ns_;
        stepAndPublish(now_us);
      } else {
        // Start guard: until the first step (which needs the first answer) the plant keeps re-offering its initial
        // state (new seq, same utime) and never times out: a client may start late.
        publishState();
        wait_deadline_us_ = now_us + lockstepWaitUs();
      }
    }
  } else if (now_us * 1000 >= next_tick_ns_) {
    // Real time (or lockstep fallback): step at every period; what arrived before the tick is applied in it.
    if (opt_.clock == ClockMode::Lockstep && answered())
      monitor_.clear(fault_t::REASON_LOCKSTEP_TIMEOUT);  // the loop is closed again
    stepAndPublish(now_us);
    next_tick_ns_ += period_ns_;
    // Never catch up after a stall (SIGSTOP, CPU starvation) by stepping faster than real time: every step of such
    // a burst would apply the last command for longer (in plant time) than the watchdog allows. More than 10
    // periods behind: re-anchor, and plant time falls behind wall time.
    if (now_us * 1000 - next_tick_ns_ > 10 * period_ns_) next_tick_ns_ = now_us * 1000;
  }
  monitor_.tick();
}

int64_t PlantNode::deadlineUs() const {
  if (finished_) return kNever;
  const int64_t due = lockstepActive() ? (answered() ? 0 : wait_deadline_us_) : (next_tick_ns_ + 999) / 1000;
  return std::min(due, monitor_.nextHealthUs());
}

}  // namespace cocarry
