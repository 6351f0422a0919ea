// cocarry-perception: the simulated goal detector. Subscribes STATE and SIM_CONTROL, publishes GOAL. Thin main over
// PerceptionNode.
#include <iostream>

#include "cocarry/bus/cli.hpp"
#include "cocarry/bus/run_loop.hpp"
#include "cocarry/processes/perception/perception_node.hpp"

using namespace cocarry;

int main(int argc, char** argv) {
  CLI::App app{"cocarry-perception: simulated goal-marker detector publishing GOAL"};
  bus::BusOptions bus_opt;
  PerceptionOptions o;
  std::vector<double> marker{o.marker.x(), o.marker.y(), o.marker.z()};
  bus::addBusOptions(app, bus_opt);
  bus::addConfigOption(app);
  app.add_option("--rate-hz", o.rate_hz, "camera frame rate [Hz]")->capture_default_str();
  app.add_option("--latency-min-s", o.latency_min_s, "observation to publication, lower bound [s]")
      ->capture_default_str();
  app.add_option("--latency-max-s", o.latency_max_s, "observation to publication, upper bound [s]")
      ->capture_default_str();
  app.add_option("--noise-std-m", o.noise_std_m, "position noise per axis [m]")->capture_default_str();
  app.add_option("--heading-noise-std-rad", o.heading_noise_std_rad, "heading noise [rad]")->capture_default_str();
  app.add_option("--dropout-prob", o.dropout_prob, "probability a frame is lost [-]")->capture_default_str();
  app.add_option("--range-m", o.range_m, "detection range from the platform [m]")->capture_default_str();
  app.add_option("--fov-half-angle-rad", o.fov_half_angle_rad, "half field of view about the camera's axis [rad]")
      ->capture_default_str();
  app.add_option("--pan-rate-rad-s", o.pan_rate_rad_s,
                 "mast camera's pan unit: top rate towards the last detection (0: fixed along the platform heading) "
                 "[rad/s]")
      ->capture_default_str();
  app.add_option("--pan-limit-rad", o.pan_limit_rad,
                 "pan range about the platform heading (pi: continuous rotation) [rad]")
      ->capture_default_str();
  app.add_option("--near-range-m", o.near_range_m,
                 "closer than this to the mast the marker is seen whatever its bearing (the camera tilts down) [m]")
      ->capture_default_str();
  app.add_option("--marker", marker, "goal marker x,y,z in the task frame [m]")->expected(3)->delimiter(',');
  app.add_option("--marker-heading", o.marker_heading, "goal marker heading [rad]")->capture_default_str();
  app.add_flag("--heading-known", o.heading_known, "publish the marker's heading as the carry's final heading");
  app.add_option("--source-id", o.source_id, "marker / detector id")->capture_default_str();
  app.add_option("--seed", o.seed, "random seed")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  try {
    o.marker = Eigen::Vector3d(marker[0], marker[1], marker[2]);
    o.validate();
    bus::Bus bus(bus_opt);
    bus::ProcessMonitor monitor(bus, "cocarry-perception");
    PerceptionNode node(bus, monitor, o);
    bus::installStopSignals();
    std::cerr << "cocarry-perception: running on " << bus.url() << std::endl;
    bus::RunLoop(bus, node).run([] { return bus::stopFlag().load(); });
    return 0;
  } catch (const InputError& e) {
    std::cerr << "cocarry-perception: error: " << e.what() << std::endl;
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << "cocarry-perception: " << e.what() << std::endl;
    return 1;
  }
}
