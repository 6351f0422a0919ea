// cocarry-observer: subscribes STATE, publishes WRENCH_ESTIMATE (one per state). Thin main over WrenchObserver.
#include <cocarry/wrench_estimate_t.hpp>
#include <iostream>

#include "bus/cli.hpp"
#include "bus/convert.hpp"
#include "bus/inbox.hpp"
#include "observer/wrench_observer.hpp"

using namespace cocarry;

int main(int argc, char** argv) {
  CLI::App app{"cocarry-observer: end-effector wrench estimate from measured joint torques"};
  bus::BusOptions bus_opt;
  ObserverParams p;
  std::string urdf = defaultUrdfPath();
  double stale_s = 0.1;
  bus::addBusOptions(app, bus_opt);
  bus::addConfigOption(app);
  app.add_option("--urdf", urdf, "robot model")->check(CLI::ExistingFile);
  app.add_option("--cutoff-hz", p.cutoff_hz, "low-pass cut-off [Hz]");
  app.add_option("--dt", p.dt, "state period [s]");
  app.add_option("--damping", p.damping, "lambda_max of the damped pseudoinverse");
  app.add_option("--stale-state-s", stale_s, "report a fault when no state arrives for this long [s]");
  CLI11_PARSE(app, argc, argv);
  try {
    p.validate();
    const RobotModel model = RobotModel::load(urdf);
    const WmmKinematics kin(model);
    WrenchObserver observer(kin, p);
    bus::Bus bus(bus_opt);
    bus::ProcessMonitor monitor(bus, "cocarry-observer");
    const auto& ch = bus.channels();
    int64_t last_seq = -1;
    bus::Inbox<robot_state_t> states(bus, monitor, ch.state, bus::InboxOptions{64, true}, [&](const robot_state_t& m) {
      const RobotStateData s = bus::fromMessage(m);
      if (s.seq < last_seq) observer.reset();  // plant restarted
      last_seq = s.seq;
      const WrenchEstimate& e = observer.update(s);
      wrench_estimate_t out{};
      out.utime = e.utime;
      out.state_seq = e.state_seq;
      for (int i = 0; i < 3; ++i) {
        out.force[i] = e.wrench[i];
        out.torque[i] = e.wrench[3 + i];
      }
      out.residual_norm = e.residual_norm;
      out.valid = e.valid;
      bus.publish(ch.wrench_estimate, out);
    });
    bus::installStopSignals();
    monitor.publishHealth();
    std::cerr << "cocarry-observer: running on " << bus.url() << std::endl;
    while (!bus::stopFlag()) {
      bus.handleOnce(10);
      monitor.tick();
      const bool stale = !states.has() || bus::monotonicUs() - states.receiptUs() > stale_s * 1e6;
      if (stale && states.has())
        monitor.raise(fault_t::REASON_STALE_STATE, "stale_state",
                      "no valid STATE for " + std::to_string(stale_s) + " s");
      else if (!stale)
        monitor.clear(fault_t::REASON_STALE_STATE);
    }
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "cocarry-observer: " << e.what() << std::endl;
    return 1;
  }
}
