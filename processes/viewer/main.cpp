// cocarry-viewer: a live 3D view of the robot, the object, the partner and the forces in the browser, and a
// Foxglove WebSocket server (foxglove.websocket.v1) for Foxglove and Lichtblick. Live from the bus, or --log FILE.
// Thin main: options, then web server (bound where the process starts), then the bus (maybe in another namespace).
#include <fstream>
#include <iostream>
#include <sstream>
#include <thread>

#include "cocarry/bus/cli.hpp"
#include "cocarry/bus/run_loop.hpp"
#include "cocarry/processes/viewer/log_player.hpp"
#include "cocarry/processes/viewer/netns.hpp"
#include "cocarry/processes/viewer/viewer_node.hpp"
#include "cocarry/processes/viewer/web_server.hpp"

#ifndef COCARRY_VIEWER_WEB_ROOT
#define COCARRY_VIEWER_WEB_ROOT ""
#endif

using namespace cocarry;
using namespace cocarry::viewer;

namespace {
std::string readFile(const std::string& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"cocarry-viewer: live 3D view in the browser (and a Foxglove WebSocket server), live or from a log"};
  bus::BusOptions bus_opt;
  WebServerOptions web;
  web.web_root = COCARRY_VIEWER_WEB_ROOT;
  HubOptions hub_opt;
  ViewerOptions vopt;
  std::string urdf = defaultUrdfPath(), log_path, netns;
  double netns_wait_s = 0, bus_wait_s = 10;
  std::vector<double> object_size;
  PlaybackLimits lim;
  bus::addBusOptions(app, bus_opt);
  app.add_option("--port", web.port, "HTTP and WebSocket port")->capture_default_str()->check(CLI::Range(1, 65535));
  app.add_option("--host", web.host, "listen address (keep the loopback unless you mean it)")->capture_default_str();
  app.add_option("--web-root", web.web_root, "folder of the page and its assets")
      ->capture_default_str()
      ->check(CLI::ExistingDirectory);
  app.add_option("--urdf", urdf, "robot model")->check(CLI::ExistingFile);
  app.add_option("--log", log_path, "serve this recorded run (.lcmlog) instead of the bus")->check(CLI::ExistingFile);
  app.add_option("--netns", netns,
                 "join this network namespace (e.g. /proc/PID/ns/net) for the bus after opening the web port here")
      ->check(CLI::ExistingFile);
  app.add_option("--netns-wait-s", netns_wait_s,
                 "wait up to this long for --netns to become a namespace other than ours (0: do not wait) [s]")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 3600.0));
  app.add_option("--bus-wait-s", bus_wait_s,
                 "retry opening the bus this long (a namespace's multicast route may not be up yet) [s]")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 600.0));
  app.add_option("--stream-max-rate-hz", vopt.stream_max_rate_hz,
                 "forward the 1 kHz channels (STATE, GROUND_TRUTH, ...) at most this often (0: all) [Hz]")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 100000.0));
  app.add_option("--derived-rate-hz", vopt.derived_rate_hz, "FrameTransform and SceneUpdate rate [Hz]")
      ->capture_default_str()
      ->check(CLI::Range(0.1, 1000.0));
  app.add_option("--queue-frames", hub_opt.queue_frames, "per-client queue; the oldest is dropped when full [frames]")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000000));
  app.add_option("--max-clients", hub_opt.max_clients, "connections beyond this are refused")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  app.add_option("--threads", web.threads, "web server threads (each open WebSocket holds one)")
      ->capture_default_str()
      ->check(CLI::Range(4, 1000));
  app.add_option("--write-timeout-ms", web.write_timeout_ms, "drop a client that takes no data for this long [ms]")
      ->capture_default_str()
      ->check(CLI::Range(100, 600000));
  app.add_option("--object-size", object_size, "object box length,width,height [m] (scenario object.*)")
      ->delimiter(',')
      ->expected(3)
      ->check(CLI::PositiveNumber);
  app.add_option("--floor-z", vopt.scene.floor_z, "floor height in the task frame [m]")->capture_default_str();
  app.add_option("--force-scale", vopt.scene.force_scale_m_per_n, "arrow length per newton [m/N]")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_flag("!--no-loop", lim.loop, "pause at the end of the log instead of starting again");
  app.add_option("--min-speed", lim.min_speed, "slowest log playback [-]")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--max-speed", lim.max_speed, "fastest log playback [-]")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  CLI11_PARSE(app, argc, argv);
  try {
    if (object_size.size() == 3)
      vopt.scene.object_size = Eigen::Vector3d(object_size[0], object_size[1], object_size[2]);
    if (!log_path.empty() && !netns.empty())
      throw InputError("cocarry-viewer: --log serves a file; --netns is for the bus");
    if (web.threads < hub_opt.max_clients + 4)
      throw InputError("cocarry-viewer: --threads must be at least --max-clients + 4 (each WebSocket holds a thread)");
    vopt.channel_prefix = bus_opt.channel_prefix;
    const RobotModel model = RobotModel::load(urdf);
    const RobotFrames frames(urdf, model);
    Hub hub(hub_opt);
    ViewerCore core(hub, frames, vopt);
    std::unique_ptr<LogPlayer> player;
    if (!log_path.empty()) player = std::make_unique<LogPlayer>(log_path, core, lim);
    // The web port first: here, in the namespace the viewer was started in.
    WebServer server(hub, web);
    const std::string urdf_text = readFile(urdf);
    server.handle("/robot.urdf", [&](const std::string&, const std::string&, const std::string&) {
      return HttpReply{200, "application/xml", urdf_text};
    });
    server.handle("/api/playback", [&](const std::string& method, const std::string&, const std::string& body) {
      if (!player) return HttpReply{200, "application/json", nlohmann::json{{"mode", "live"}}.dump()};
      if (method == "POST") {
        const auto req = nlohmann::json::parse(body, nullptr, false);
        if (req.is_discarded()) return HttpReply{400, "text/plain", "playback control: body is not JSON"};
        try {
          return HttpReply{200, "application/json", player->control(req).dump()};
        } catch (const InputError& e) {
          return HttpReply{400, "text/plain", e.what()};
        }
      }
      return HttpReply{200, "application/json", player->status().dump()};
    });
    server.handle("/api/stats", [&](const std::string&, const std::string&, const std::string&) {
      const auto s = hub.stats();
      return HttpReply{200, "application/json",
                       nlohmann::json{{"clients", s.clients},
                                      {"refused_clients", s.refused_clients},
                                      {"frames_sent", s.frames_sent},
                                      {"frames_dropped", s.frames_dropped},
                                      {"bad_requests", s.bad_requests},
                                      {"dropped_clients", s.dropped_clients}}
                           .dump()};
    });
    std::cout << "cocarry-viewer: open " << server.url() << (player ? " (log " + log_path + ")" : "") << std::endl;
    bus::installStopSignals();
    if (player) {
      player->run([] { return bus::stopFlag().load(); });
      return 0;
    }
    if (!netns.empty()) {
      joinNetns(netns, netns_wait_s);
      std::cerr << "cocarry-viewer: joined the network namespace " << netns << " for the bus" << std::endl;
    }
    // A namespace just made may not have its multicast route yet: retry for --bus-wait-s.
    std::unique_ptr<bus::Bus> bus;
    const int64_t give_up = bus::monotonicUs() + static_cast<int64_t>(bus_wait_s * 1e6);
    for (;;) {
      try {
        bus = std::make_unique<bus::Bus>(bus_opt);
        break;
      } catch (const BusError&) {
        if (bus::monotonicUs() > give_up || bus::stopFlag().load()) throw;
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
      }
    }
    bus::ProcessMonitor monitor(*bus, "cocarry-viewer");
    ViewerNode node(*bus, monitor, core);
    std::cerr << "cocarry-viewer: on " << bus->url() << ", " << core.specs().size() << " bus channels, "
              << frames.links().size() << " link frames" << std::endl;
    bus::RunLoop(*bus, node).run([] { return bus::stopFlag().load(); });
    return 0;
  } catch (const std::exception& e) {
    std::cerr << e.what() << std::endl;
    return exitCodeFor(e);
  }
}
