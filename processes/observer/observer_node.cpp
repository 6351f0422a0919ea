#include "cocarry/processes/observer/observer_node.hpp"

#include <cocarry/wrench_estimate_t.hpp>

#include "cocarry/bus/convert.hpp"

namespace cocarry {

ObserverNode::ObserverNode(bus::Bus& bus, bus::ProcessMonitor& monitor, const WmmKinematics& kin,
                           const ObserverParams& p, const ObserverNodeOptions& opt)
    : bus_(bus),
      monitor_(monitor),
      observer_(kin, p),
      opt_(opt),
      // A deep queue: every state gets its estimate (the controller waits for the estimate of the previous state).
      states_(bus, monitor, bus.channels().state, bus::InboxOptions{64, true},
              [this](const robot_state_t& m) { onState(m); }) {}

void ObserverNode::onState(const robot_state_t& m) {
  const RobotStateData s = bus::fromMessage(m);
  if (s.seq < last_seq_) observer_.reset();  // plant restarted
  last_seq_ = s.seq;
  const WrenchEstimate& e = observer_.update(s);
  wrench_estimate_t out{};
  out.utime = e.utime;
  out.state_seq = e.state_seq;
  for (int i = 0; i < 3; ++i) {
    out.force[i] = e.wrench[i];
    out.torque[i] = e.wrench[3 + i];
  }
  out.residual_norm = e.residual_norm;
  out.valid = e.valid;
  bus_.publish(bus_.channels().wrench_estimate, out);
}

void ObserverNode::start(int64_t /*now_us*/) {
  monitor_.publishHealth();
}

void ObserverNode::onTime(int64_t now_us) {
  const bool stale = !states_.has() || now_us - states_.receiptUs() > opt_.stale_state_s * 1e6;
  if (stale && states_.has())
    monitor_.raise(fault_t::REASON_STALE_STATE, "stale_state",
                   "no valid STATE for " + std::to_string(opt_.stale_state_s) + " s");
  else if (!stale)
    monitor_.clear(fault_t::REASON_STALE_STATE);
  monitor_.tick();
}

int64_t ObserverNode::deadlineUs() const {
  int64_t due = monitor_.nextHealthUs();
  if (states_.has() && !monitor_.active(fault_t::REASON_STALE_STATE))
    due = std::min(due, states_.receiptUs() + static_cast<int64_t>(opt_.stale_state_s * 1e6) + 1);
  return due;
}

}  // namespace cocarry
