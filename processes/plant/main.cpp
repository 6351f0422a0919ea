// cocarry-plant: the Bullet-simulated WMM on the bus (see plant_node.hpp for the contract it implements).
#include <iostream>
#include <sstream>

#include "cocarry/bus/cli.hpp"
#include "cocarry/bus/run_loop.hpp"
#include "cocarry/bus/sched.hpp"
#include "cocarry/processes/plant/plant_node.hpp"
#include "cocarry/sim/scenario.hpp"
#include "cocarry/util/parse.hpp"

using namespace cocarry;

int main(int argc, char** argv) {
  CLI::App app{"cocarry-plant: simulated wheeled mobile manipulator (Bullet) speaking the plant contract"};
  bus::BusOptions bus_opt;
  bus::SchedOptions sched_opt;
  PlantNodeOptions opt;
  std::string scenario_path = sim::defaultScenarioPath();
  std::string clock = "lockstep", people = "none";
  std::vector<double> q_init;
  bool deg = false;
  int64_t noise_seed = -1;
  int64_t script_seed = 1;
  bool dump = false;
  bus::addBusOptions(app, bus_opt);
  bus::addSchedOptions(app, sched_opt);
  app.add_option("--scenario", scenario_path, "scenario YAML (plant, object, script, people)");
  app.add_option("--clock", clock, "lockstep or realtime")->check(CLI::IsMember({"lockstep", "realtime"}));
  app.add_option("--watchdog-s", opt.watchdog_s, "command expiry from receipt [s]");
  app.add_option("--lockstep-timeout-s", opt.lockstep_timeout_s, "wall time to wait for a command in lockstep [s]");
  app.add_option("--duration-s", opt.duration_s, "stop after this sim time [s] (0: run until stopped)");
  app.add_option("--payload", opt.payload_kg, "object mass attached at start [kg]");
  app.add_option("--payload-at-s", opt.payload_at_s, "attach --payload (compact, no user) at this sim time [s]");
  app.add_option("--people", people,
                 "none, user (scripted), follow (the user follows the robot's lead: reproduction), demo (user and "
                 "demonstrator, scripted)")
      ->check(CLI::IsMember(sim::peopleOptionNames()));
  app.add_option("--script-start-s", opt.script_start_s, "start the people's script at this sim time [s]");
  app.add_option("--script-seed", script_seed, "seed of this demonstration's variation");
  app.add_option("--exit-after-script-s", opt.exit_after_script_s, "exit this long after the script is done [s]");
  app.add_option("--q-init", q_init, "initial 11 joint values (wheels, arm) [rad, or deg with --deg]")
      ->expected(11)
      ->delimiter(',');
  app.add_flag("--deg", deg, "--q-init in degrees");
  app.add_option("--noise-seed", noise_seed, "sensor noise seed (default: the scenario's)");
  app.add_option("--realtime-factor", opt.realtime_factor, "real-time mode speed-up (1 = wall clock)");
  app.add_option("--monitor-every", opt.monitor_every,
                 "publish FT_SENSOR and GROUND_TRUTH with every N-th STATE (and whenever the script stage, the "
                 "attachment or the partner behaviour changes); 1: every STATE")
      ->check(CLI::Range(1, 1000));
  app.add_flag("--dump-scenario", dump, "print the effective scenario and exit");
  CLI11_PARSE(app, argc, argv);
  try {
    sim::Scenario sc = sim::loadScenario(scenario_path);
    if (dump) {
      std::cout << sim::dumpScenario(sc);
      return 0;
    }
    if (!q_init.empty()) {
      for (int i = 0; i < kNumInputs; ++i) sc.plant.q_init[i] = deg ? q_init[i] * M_PI / 180.0 : q_init[i];
    }
    if (noise_seed >= 0) sc.plant.seed = static_cast<uint64_t>(noise_seed);
    sc.plant.validate();
    opt.clock = clock == "realtime" ? ClockMode::RealTime : ClockMode::Lockstep;
    opt.people = sim::peopleFromOption(people);
    opt.script_seed = static_cast<uint64_t>(script_seed);
    if (!(opt.watchdog_s > 0)) throw InputError("--watchdog-s must be positive");
    if (!(opt.lockstep_timeout_s > 0)) throw InputError("--lockstep-timeout-s must be positive");
    if (!(opt.realtime_factor > 0)) throw InputError("--realtime-factor must be positive");
    if (opt.payload_kg < 0 || opt.payload_kg > kMaxObjectMass) {
      std::ostringstream why;
      why << "--payload must be within 0.." << kMaxObjectMass << " kg";
      throw InputError(why.str());
    }
    sim::Plant plant(sc.plant);
    const std::string sched = bus::applySched(sched_opt);
    bus::Bus bus(bus_opt);
    bus::ProcessMonitor monitor(bus, "cocarry-plant");
    PlantNode node(bus, monitor, plant, opt);
    bus::installStopSignals();
    std::cerr << "cocarry-plant: " << clock << " clock, dt " << sc.plant.dt << " s, people " << people << ", payload "
              << opt.payload_kg << " kg, on " << bus.url() << (sched.empty() ? "" : ", " + sched) << std::endl;
    const int rc = bus::RunLoop(bus, node).run([] { return bus::stopFlag().load(); });
    monitor.publishHealth();
    return rc;
  } catch (const std::exception& e) {
    std::cerr << "cocarry-plant: " << e.what() << std::endl;
    return 1;
  }
}
