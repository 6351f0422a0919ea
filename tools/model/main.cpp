// cocarry-model: the robot model from the URDF on the command line. Prints JSON.
//   cocarry-model fk|jacobian|gravity|capability --q 0,0,0,0,0,44,0,101,0,-55,0 --deg [--payload KG] [--urdf F]
// Exit codes: 0 ok, 2 bad input (options, robot model), 1 internal error.
#include <CLI/CLI.hpp>
#include <iostream>

#include "cocarry/tools/model/model_cli.hpp"
#include "cocarry/util/parse.hpp"

int main(int argc, char** argv) {
  using namespace cocarry;
  CLI::App app{"cocarry-model: kinematics, dynamics and force capability of the WMM, from the URDF (JSON out)"};
  app.require_subcommand(1);
  std::string urdf = defaultUrdfPath(), q_text;
  bool deg = false;
  double payload = 0.0;
  const auto common = [&](CLI::App* c, bool with_payload) {
    c->add_option("--q", q_text, "11 values: wheel angles FL,FR,RL,RR then arm joints 1-7")->required();
    c->add_flag("--deg", deg, "--q in degrees (default radians)");
    c->add_option("--urdf", urdf, "robot model");
    if (with_payload) c->add_option("--payload", payload, "mass at the tool frame [kg]");
  };
  CLI::App* fk = app.add_subcommand("fk", "flange pose in the task frame");
  CLI::App* jac = app.add_subcommand("jacobian", "6x11 whole-body Jacobian, 6x7 arm Jacobian, G");
  CLI::App* grav = app.add_subcommand("gravity", "gravity torques of arm + tool (+ payload)");
  CLI::App* cap = app.add_subcommand("capability", "sigma1, sigma2, sigma and its gradient; load torques");
  common(fk, false);
  common(jac, false);
  common(grav, true);
  common(cap, true);
  CLI11_PARSE(app, argc, argv);
  try {
    const RobotModel m = RobotModel::load(urdf);
    const Vector11d q = tools::parseQ(q_text, deg);
    nlohmann::json out;
    if (*fk) out = tools::fk(m, q);
    if (*jac) out = tools::jacobian(m, q);
    if (*grav) out = tools::gravity(m, q, payload);
    if (*cap) out = tools::capability(m, q, payload);
    std::cout << out.dump(2) << std::endl;
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "cocarry-model: " << e.what() << std::endl;
    return exitCodeFor(e);
  }
}
