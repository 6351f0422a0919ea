#pragma once
// The simulated plant on the bus. This is the plant contract (docs/plant-contract.md), which a hardware bridge
// must honour too:
// - publishes STATE (robot_state_t) every control period (1 kHz), FT_SENSOR, and (simulation only)
//   DEMO_HANDLE_FT while a demonstrator acts and GROUND_TRUTH;
// - applies the latest valid COMMAND; a command is valid if it decodes, is finite, and answers a state this plant
//   published (start guard: nothing moves before the first STATE, and a command naming a future state is refused);
// - watchdog timed from receipt: no valid command for `watchdog_s` (50 ms) -> wheels stop, the arm holds its
//   position, fault `command_timeout` published once; a fresh command resumes and clears it;
// - lockstep clock: state n is published, the plant steps when the command answering n arrives; if none arrives
//   within `lockstep_timeout_s` of wall time it reports `lockstep_timeout` and free-runs at real time under the
//   watchdog (the robot holds) until commands come back: a fault, never a hang.
#include <cocarry/robot_command_t.hpp>
#include <cocarry/sim_control_t.hpp>

#include "cocarry/bus/health.hpp"
#include "cocarry/bus/inbox.hpp"
#include "cocarry/bus/node.hpp"
#include "cocarry/sim/plant.hpp"

namespace cocarry {

enum class ClockMode { RealTime, Lockstep };

struct PlantNodeOptions {
  ClockMode clock = ClockMode::Lockstep;
  double watchdog_s = 0.05;         // command expiry, from receipt [s]
  double lockstep_timeout_s = 0.5;  // wall time to wait for the answer to a state [s] (sim time stands still:
                                    // a long wait is safe, and a loaded 2-core machine stalls processes ~0.1 s)
  double duration_s = 0;            // stop after this sim time (0: run until stopped) [s]
  double script_start_s = -1;       // start the people's script at this sim time (< 0: on SIM_CONTROL only)
  sim::People people = sim::People::None;
  uint64_t script_seed = 1;
  double payload_kg = 0;            // attached at start (with the user if people includes the user)
  double payload_at_s = -1;         // >= 0: attach `payload_kg` (compact, no user) at this sim time instead
  double exit_after_script_s = -1;  // exit this long after the script is done (< 0: never)
  double realtime_factor = 1.0;     // real-time mode pacing (1 = wall clock)
  // FT_SENSOR and GROUND_TRUTH (the monitoring channels: no loop process reads them) go out with every
  // `monitor_every`-th STATE, and with any STATE at which the script stage, the attachment or the partner behaviour
  // changed (so an event is never late in them); 1: with every STATE. Each message on the bus costs every receiving
  // process a wake-up, so a recorded lockstep run is cheaper with fewer (BENCHMARKS.md, "Session 7").
  int monitor_every = 1;
};

/// The plant as a clocked state machine (bus::Node): commands and SIM_CONTROL arrive through its Inboxes, time only
/// through onTime. Lockstep: steps as soon as the command answering its last state is in, or at the lockstep timeout
/// (then paced at real time, holding, until the loop closes again). Real time: steps at every period of the clock.
class PlantNode final : public bus::Node {
 public:
  PlantNode(bus::Bus& bus, bus::ProcessMonitor& monitor, sim::Plant& plant, const PlantNodeOptions& opt);
  /// Publishes the initial state.
  void start(int64_t now_us) override;
  void onTime(int64_t now_us) override;
  int64_t deadlineUs() const override;
  /// The duration was reached, or the script is done and its exit delay passed.
  bool finished() const override { return finished_; }
  /// Seq of the last STATE published.
  int64_t lastStateSeq() const { return seq_; }
  /// True while the watchdog holds the robot.
  bool holding() const { return holding_; }

 private:
  void publishState();
  void onSimControl(const sim_control_t& m);
  bool commandFresh(int64_t now_us) const;
  void takeCommand();
  void stepOnce(int64_t now_us);
  void stepAndPublish(int64_t now_us);
  bool lockstepActive() const;
  bool answered() const;
  int64_t lockstepWaitUs() const;

  bus::Bus& bus_;
  bus::ProcessMonitor& monitor_;
  sim::Plant& plant_;
  PlantNodeOptions opt_;
  bus::Inbox<robot_command_t> commands_;
  bus::Inbox<sim_control_t> controls_;
  int64_t seq_ = -1;  // last published state
  int64_t applied_cmd_seq_ = -1;
  int64_t monitor_key_ = -1;    // script stage, attachment and partner behaviour at the last monitoring publication
  bool holding_ = false;        // the watchdog holds the robot (see stepOnce)
  int64_t hold_since_seq_ = 0;  // first state published while holding
  robot_command_t cmd_{};       // last valid command
  bool have_cmd_ = false;
  double cmd_receipt_sim_ = -1;   // sim time of receipt (lockstep) [s]
  int64_t cmd_receipt_wall_ = 0;  // monotonic receipt (real time) [us]
  double script_done_at_ = -1;
  bool script_started_ = false;
  bool payload_attached_ = false;
  bool finished_ = false;
  int64_t period_ns_ = 1000000;   // real-time pacing period [ns]
  int64_t next_tick_ns_ = 0;      // paced mode: monotonic time of the next step [ns]
  int64_t wait_deadline_us_ = 0;  // lockstep: when the wait for the answer to state seq_ ends [us]
};

}  // namespace cocarry
