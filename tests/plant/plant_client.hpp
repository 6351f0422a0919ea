#pragma once
// The controller side of the plant contract (docs/plant-contract.md), for the plant tests and tools: launches
// processes, subscribes STATE / FAULT / HEALTH (and, for the simulation tests, WRENCH_ESTIMATE / GROUND_TRUTH)
// through the guarded Inbox path, records every message with its monotonic receipt time, and answers states with
// COMMANDs according to a policy. Knows nothing about which plant it talks to.
#include <array>
#include <cocarry/fault_t.hpp>
#include <cocarry/ground_truth_t.hpp>
#include <cocarry/health_t.hpp>
#include <cocarry/robot_command_t.hpp>
#include <cocarry/robot_state_t.hpp>
#include <cocarry/sim_control_t.hpp>
#include <cocarry/wrench_estimate_t.hpp>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "cocarry/bus/health.hpp"
#include "cocarry/bus/inbox.hpp"
#include "cocarry/tools/launch/process_group.hpp"  // cocarry_launch

namespace cocarry::planttest {

using Velocity = std::array<double, 11>;  // wheels FL FR RL RR, arm joints 1..7 [rad/s]

struct StateRec {
  robot_state_t m;
  int64_t recv_us;  // monotonic receipt [us]
};
struct FaultRec {
  fault_t m;
  int64_t recv_us;
  size_t states_before;  // number of states received when it arrived
};
struct HealthRec {
  health_t m;
  int64_t recv_us;
};

/// Counts of one channel in a HEALTH message (-1 when the channel is not listed).
struct ChannelCounts {
  int64_t accepted = -1, rejected_decode = -1, rejected_invalid = -1;
  std::string last_reject_reason;
};
ChannelCounts countsOf(const health_t& h, const std::string& channel);

/// The STATE channel gets a deep queue and a large socket buffer: the tests check every sequence number.
std::string testUrl(const bus::BusOptions& opt);

class PlantClient {
 public:
  /// Decides the answer to each state as it arrives (nullopt: do not answer).
  using Policy = std::function<std::optional<Velocity>(const robot_state_t&)>;

  PlantClient(const bus::BusOptions& opt, const std::string& name, bool sim_channels);
  ~PlantClient();

  bus::Bus& bus() { return bus_; }
  const bus::Channels& ch() const { return bus_.channels(); }

  // --- processes --------------------------------------------------------------------------------------------
  /// Starts `argv` (argv[0] without '/' is looked up next to this executable first, then on PATH).
  int launch(const std::string& name, std::vector<std::string> argv);
  /// Starts a shell command line (`sh -c`), e.g. the plant's launch command given to the conformance test.
  int launchShell(const std::string& name, const std::string& command);
  bool running(int index) const { return group_.running(index); }
  /// Stops one process (SIGINT, then SIGTERM, SIGKILL) and returns how it ended.
  launch::ExitStatus stop(int index) { return group_.stop(index); }
  void stopAll() { group_.stopAll(); }
  /// Processes that ended since the last call (name: how).
  const std::vector<std::string>& exits() const { return exits_; }
  /// Waits (handling the bus) until the named process has published HEALTH since the latest launch().
  bool waitHealth(const std::string& process, double timeout_s);

  // --- bus --------------------------------------------------------------------------------------------------
  void setPolicy(Policy p) { policy_ = std::move(p); }
  /// Wrench sync (sim_channels only): answer state n only once the WRENCH_ESTIMATE of state n-1 is in (or after
  /// `timeout_s` of wall time), as the controller does, so that in lockstep the observer never falls behind and
  /// skips states. 0 turns it off.
  void setWrenchSync(double timeout_s) { sync_timeout_s_ = timeout_s; }
  int64_t wrenchSyncTimeouts() const { return sync_timeouts_; }
  /// Handles the bus for up to `timeout_ms` (one message), reaps ended children.
  void pump(int timeout_ms);
  /// Pumps until pred() holds; false on wall timeout.
  bool waitUntil(const std::function<bool()>& pred, double timeout_s);
  /// Pumps for a wall-time interval.
  void pumpFor(double seconds);
  /// Sends a command answering state `s`; returns its seq.
  int64_t answer(const robot_state_t& s, const Velocity& v, int8_t mode = robot_command_t::MODE_IDLE);
  /// Sends a command with any fields (e.g. a future state_seq); assigns the next seq and returns it.
  int64_t sendCommand(robot_command_t c);
  void sendRaw(const std::string& channel, const std::vector<uint8_t>& bytes);
  void sendSimControl(int8_t action, double payload_kg);
  int64_t nextCommandSeq() const { return cmd_seq_ + 1; }

  // --- what arrived -----------------------------------------------------------------------------------------
  const std::vector<StateRec>& states() const { return states_; }
  const robot_state_t& latest() const { return states_.back().m; }
  bool hasState() const { return !states_.empty(); }
  const std::vector<FaultRec>& faults() const { return faults_; }
  /// HEALTH of other processes (this client's own is not recorded).
  const std::vector<HealthRec>& health() const { return health_; }
  /// Latest WRENCH_ESTIMATE / GROUND_TRUTH per state seq (sim_channels only).
  const std::map<int64_t, wrench_estimate_t>& wrenches() const { return wrenches_; }
  const std::map<int64_t, ground_truth_t>& truths() const { return truths_; }
  const bus::ChannelStats& stateStats() const { return state_in_.stats(); }
  /// Every command this client sent, by seq, with the seq of the state it answered.
  const std::map<int64_t, robot_command_t>& sent() const { return sent_; }
  /// Clears the recorded states (not faults/health), e.g. between runs.
  void clearStates() { states_.clear(); }
  /// Clears the recorded states, estimates, ground truth and sent commands, and restarts the command seq at 1:
  /// for repeated runs.
  void clearRecords() {
    states_.clear();
    wrenches_.clear();
    truths_.clear();
    sent_.clear();
    cmd_seq_ = 0;
  }

 private:
  void onState(const robot_state_t& m);
  void respond(const robot_state_t& m);
  void releasePending(bool timed_out);

  bus::Bus bus_;
  bus::ProcessMonitor monitor_;
  launch::ProcessGroup group_;
  std::string name_;
  Policy policy_;
  std::vector<StateRec> states_;
  std::vector<FaultRec> faults_;
  std::vector<HealthRec> health_;
  std::map<int64_t, wrench_estimate_t> wrenches_;
  std::map<int64_t, ground_truth_t> truths_;
  std::map<int64_t, robot_command_t> sent_;
  std::vector<std::string> exits_;
  double sync_timeout_s_ = 0;
  bool pending_ = false;
  robot_state_t pending_state_{};
  int64_t pending_since_us_ = 0;
  int64_t sync_timeouts_ = 0;
  int64_t cmd_seq_ = 0;
  int64_t last_launch_us_ = 0;
  int64_t sim_control_seq_ = 0;
  bus::Inbox<robot_state_t> state_in_;
  bus::Inbox<fault_t> fault_in_;
  bus::Inbox<health_t> health_in_;
  std::optional<bus::Inbox<wrench_estimate_t>> wrench_in_;
  std::optional<bus::Inbox<ground_truth_t>> truth_in_;
};

/// A named check printed as "[PASS] name: detail" / "[FAIL] name: detail"; counts failures.
class Checks {
 public:
  bool check(const std::string& name, bool pass, const std::string& detail);
  void info(const std::string& name, const std::string& detail);
  int failures() const { return failures_; }
  int total() const { return total_; }
  /// Prints the summary and returns the exit status (0 all passed, 1 otherwise).
  int finish(const std::string& program) const;

 private:
  int failures_ = 0, total_ = 0;
};

/// printf-style formatting into a std::string.
std::string fmt(const char* f, ...) __attribute__((format(printf, 1, 2)));

}  // namespace cocarry::planttest
