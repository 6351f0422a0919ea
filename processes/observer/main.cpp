// cocarry-observer: subscribes STATE, publishes WRENCH_ESTIMATE (one per state). Thin main over ObserverNode.
#include <iostream>

#include "cocarry/bus/cli.hpp"
#include "cocarry/bus/run_loop.hpp"
#include "cocarry/bus/sched.hpp"
#include "cocarry/processes/observer/observer_node.hpp"

using namespace cocarry;

int main(int argc, char** argv) {
  CLI::App app{"cocarry-observer: end-effector wrench estimate from measured joint torques"};
  bus::BusOptions bus_opt;
  bus::SchedOptions sched_opt;
  ObserverParams p;
  std::string urdf = defaultUrdfPath();
  ObserverNodeOptions node_opt;
  bus::addBusOptions(app, bus_opt);
  bus::addSchedOptions(app, sched_opt);
  bus::addConfigOption(app);
  app.add_option("--urdf", urdf, "robot model")->check(CLI::ExistingFile);
  app.add_option("--cutoff-hz", p.cutoff_hz, "low-pass cut-off [Hz]");
  app.add_option("--dt", p.dt, "state period [s]");
  app.add_option("--damping", p.damping, "lambda_max of the damped pseudoinverse");
  app.add_option("--gravity", p.g, "gravity [m/s^2]: the plant's (scenario plant.gravity)")->capture_default_str();
  app.add_option("--stale-state-s", node_opt.stale_state_s, "report a fault when no state arrives for this long [s]");
  CLI11_PARSE(app, argc, argv);
  try {
    p.validate();
    const RobotModel model = RobotModel::load(urdf);
    const WmmKinematics kin(model);
    const std::string sched = bus::applySched(sched_opt);
    bus::Bus bus(bus_opt);
    bus::ProcessMonitor monitor(bus, "cocarry-observer");
    ObserverNode node(bus, monitor, kin, p, node_opt);
    bus::installStopSignals();
    std::cerr << "cocarry-observer: running on " << bus.url() << (sched.empty() ? "" : ", " + sched) << std::endl;
    bus::RunLoop(bus, node).run([] { return bus::stopFlag().load(); });
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "cocarry-observer: " << e.what() << std::endl;
    return 1;
  }
}
