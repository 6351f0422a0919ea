#pragma once
// The observer process's node: one WRENCH_ESTIMATE per STATE (WrenchObserver does the maths), a stale-state fault
// when states stop. A clocked state machine (bus::Node): states arrive through its Inbox, time through onTime.
#include <cocarry/robot_state_t.hpp>

#include "cocarry/bus/health.hpp"
#include "cocarry/bus/inbox.hpp"
#include "cocarry/bus/node.hpp"
#include "cocarry/observer/wrench_observer.hpp"

namespace cocarry {

struct ObserverNodeOptions {
  double stale_state_s = 0.1;  // report a fault when no state arrives for this long [s]
};

class ObserverNode final : public bus::Node {
 public:
  ObserverNode(bus::Bus& bus, bus::ProcessMonitor& monitor, const WmmKinematics& kin, const ObserverParams& p,
               const ObserverNodeOptions& opt);
  void start(int64_t now_us) override;
  void onTime(int64_t now_us) override;
  int64_t deadlineUs() const override;

 private:
  void onState(const robot_state_t& m);

  bus::Bus& bus_;
  bus::ProcessMonitor& monitor_;
  WrenchObserver observer_;
  ObserverNodeOptions opt_;
  bus::Inbox<robot_state_t> states_;
  int64_t last_seq_ = -1;
};

}  // namespace cocarry
