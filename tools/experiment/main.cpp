// cocarry-experiment: reproduces the paper's experiments in simulation, each as separate processes on the bus.
//   cocarry-experiment force-capability [--out DIR] ...
// Exit status: 0 all targets met, 3 a target missed (kExitTargetMissed), 1 any error (kExitFailure).
#include <chrono>
#include <ctime>
#include <iostream>

#include "cocarry/bus/cli.hpp"
#include "cocarry/tools/experiment/force_capability.hpp"
#include "cocarry/tools/session/session.hpp"

using namespace cocarry;

int main(int argc, char** argv) {
  CLI::App app{"cocarry-experiment: the paper's experiments, simulated, as separate processes"};
  app.require_subcommand(1);
  experiment::ForceCapabilityOptions fc;
  auto* cmd =
      app.add_subcommand("force-capability", "IV-B: null-space reconfiguration, then payloads at both configurations");
  cmd->add_option("--out", fc.out_dir, "output folder (default runs/force-capability-<time>)");
  cmd->add_option("--scenario", fc.scenario, "plant scenario file");
  cmd->add_option("--kn", fc.k_n, "null-space gain k_N");
  cmd->add_option("--weights", fc.weights, "pseudoinverse weights W (11 values)")->expected(11)->delimiter(',');
  cmd->add_option("--max-reconfig-s", fc.max_reconfig_s, "sim time bound of the reconfiguration [s]");
  cmd->add_option("--converge-window-s", fc.converge_window_s, "convergence window [s]");
  cmd->add_option("--converge-rel", fc.converge_rel, "relative rise of sigma over the window counted as converged");
  cmd->add_option("--payloads", fc.payloads, "two payloads [kg]")->expected(2)->delimiter(',');
  cmd->add_option("--hold-s", fc.hold_s, "duration of each payload run [s]");
  cmd->add_option("--wall-timeout-s", fc.wall_timeout_s, "wall-clock bound per run [s]");
  cmd->add_option("--pin-loop", fc.pin_loop,
                  "auto: each (lockstep) run's processes on one core, leased among the machine's cocarry runs "
                  "(--cpu-lease-dir); shared: the same, but only while another lease is held; off: the kernel "
                  "places them")
      ->check(CLI::IsMember({"auto", "shared", "off"}))
      ->capture_default_str();
  cmd->add_option("--cpu-lease-dir", fc.cpu_lease_dir, "directory of the core leases (--pin-loop auto, shared)");
  cmd->add_flag("!--no-plots", fc.plots, "skip the PNG figures");
  CLI11_PARSE(app, argc, argv);
  try {
    session::ensureNetns(argc, argv);
    bus::installStopSignals();
    if (fc.out_dir.empty()) {
      const std::time_t t = std::time(nullptr);
      char buf[32];
      std::strftime(buf, sizeof buf, "%Y%m%d-%H%M%S", std::localtime(&t));
      fc.out_dir = std::string("runs/force-capability-") + buf;
    }
    if (!(fc.k_n > 0) || !(fc.max_reconfig_s > 0) || !(fc.hold_s > 1.0) || fc.payloads.size() != 2)
      throw InputError("bad option: --kn and --max-reconfig-s must be positive, --hold-s > 1 s");
    const int rc = experiment::runForceCapability(fc);
    std::cout << "results in " << fc.out_dir << (rc == 0 ? " (all targets met)" : " (a target was missed)")
              << std::endl;
    return rc;
  } catch (const std::exception& e) {
    std::cerr << "cocarry-experiment: " << e.what() << std::endl;
    return kExitFailure;
  }
}
