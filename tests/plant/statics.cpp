// cocarry-plant-statics: plant + cocarry-observer + this client over udpm (run it inside cocarry-netns).
//
// Static holds: the simulated plant starts at --pose-deg; the client answers every state with a zero command;
// payloads are attached in turn (the first with the plant's --payload/--payload-at-s, the next by SIM_CONTROL).
// For each payload, after settling, checks
//   - the plant's measured joint torques against ArmKinematics::gravityTorques(q, {include_tool, payload})
//     (within --torque-tol of each joint's torque, plus an absolute floor for joints that carry almost nothing);
//   - the observer's WRENCH_ESTIMATE vertical force against -M g (within --force-tol of M g; |Fz| < 0.1 N
//     for M = 0);
//   or, with --expect-saturation M, that the plant reports the joint that cannot hold M as saturated.
// Motion (--motion): with a payload attached, the client commands a joint-space sinusoid and reports the RMS error
// of the observer's force against GROUND_TRUTH ext_force, with a loose bound (see --help of --motion and
// docs/plant-contract.md).
#include <algorithm>
#include <cmath>
#include <iostream>
#include <sstream>

#include "bus/cli.hpp"
#include "model/arm_kinematics.hpp"
#include "plant_client.hpp"

using namespace cocarry;
using namespace cocarry::planttest;

namespace {

struct Options {
  std::vector<double> pose_deg{0, 44, 0, 101, 0, -55, 0};  // the paper's q0
  std::vector<double> payloads{0, 1};
  std::vector<double> expect_saturation;  // payloads that must saturate a joint (reported, not checked statically)
  double first_at_s = 0.3;
  double settle_s = 0.3, average_s = 0.2;
  double torque_tol = 0.02, torque_floor = 0.02;
  double force_tol = 0.03, zero_force_tol = 0.1;
  bool motion = false;
  double motion_payload = 2.0, motion_s = 2.0, motion_amp = 0.15, motion_hz = 0.5;
  std::string urdf = defaultUrdfPath();
  std::string label = "statics";
};

constexpr int kArm0 = 4;
constexpr double kG = 9.81;

std::string joinDeg(const std::vector<double>& arm) {
  std::ostringstream s;
  s << "0,0,0,0";
  for (double v : arm) s << "," << v;
  return s.str();
}

class Statics {
 public:
  Statics(const Options& o, const bus::BusOptions& b)
      : opt_(o), cl_(b, "cocarry-plant-statics", true), model_(RobotModel::load(o.urdf)), arm_(model_) {}

  int run() {
    const int obs = cl_.launch("observer", {"cocarry-observer"});
    if (!C_.check("observer_up", cl_.waitHealth("cocarry-observer", 10), "cocarry-observer HEALTH")) return finish();
    std::vector<double> all = opt_.payloads;
    for (double m : opt_.expect_saturation) all.push_back(m);
    if (opt_.motion) all = {opt_.motion_payload};
    const double first = all.empty() ? 0.0 : all[0];
    std::vector<std::string> plant = {"cocarry-plant", "--lockstep-timeout-s", "2", "--deg",
                                      "--q-init",      joinDeg(opt_.pose_deg)};
    if (first > 0) {
      plant.insert(plant.end(), {"--payload", fmt("%g", first), "--payload-at-s", fmt("%g", opt_.first_at_s)});
    }
    plant_ = cl_.launch("plant", plant);
    cl_.setWrenchSync(0.5);  // the observer in the loop: it never skips a state (lockstep timeout of the plant: 2 s)
    cl_.setPolicy([this](const robot_state_t& s) -> std::optional<Velocity> { return policy(s); });
    if (!C_.check("plant_up", cl_.waitUntil([&] { return cl_.hasState(); }, 10), "first STATE")) return finish();
    cl_.waitUntil([&] { return cl_.latest().utime >= static_cast<int64_t>(opt_.first_at_s * 1e6); }, 10);

    for (size_t k = 0; k < all.size(); ++k) {
      const double m = all[k];
      if (k > 0) cl_.sendSimControl(sim_control_t::ACTION_ATTACH_PAYLOAD, m);
      // Wait until the plant reports the payload (GROUND_TRUTH), then settle.
      const bool attached = cl_.waitUntil(
          [&] {
            auto it = cl_.truths().rbegin();
            return it != cl_.truths().rend() && std::abs(it->second.payload_kg - m) < 1e-9 &&
                   (m == 0 || it->second.object_attached);
          },
          5.0);
      if (!C_.check(fmt("payload_%gkg_attached", m), attached, "GROUND_TRUTH payload_kg")) break;
      const bool saturating =
          std::find(opt_.expect_saturation.begin(), opt_.expect_saturation.end(), m) != opt_.expect_saturation.end();
      if (opt_.motion)
        motion(m);
      else
        plateau(m, saturating);
    }
    cl_.setPolicy(nullptr);
    cl_.stop(plant_);
    cl_.stop(obs);
    return finish();
  }

 private:
  std::optional<Velocity> policy(const robot_state_t& s) {
    Velocity v{};
    if (motion_t0_ >= 0 && s.utime >= motion_t0_ && s.utime < motion_t1_) {
      // Joint-space sinusoid q_j = q_j0 + A_j (1 - cos(w t)): commanded velocity A_j w sin(w t), continuous at
      // the start and at the end (whole periods).
      const double t = (s.utime - motion_t0_) * 1e-6, w = 2 * M_PI * opt_.motion_hz;
      const double amp[7] = {1.0, 1.0, 0.0, 1.0, 0.0, 0.5, 0.0};
      for (int j = 0; j < 7; ++j) v[static_cast<size_t>(kArm0 + j)] = opt_.motion_amp * amp[j] * w * std::sin(w * t);
    }
    return v;
  }

  bool waitSim(double dt_s) {
    const int64_t u = cl_.latest().utime + static_cast<int64_t>(dt_s * 1e6);
    return cl_.waitUntil([&] { return cl_.latest().utime >= u; }, 20.0);
  }

  void plateau(double m, bool saturating) {
    waitSim(opt_.settle_s);
    const size_t from = cl_.states().size();
    waitSim(opt_.average_s);
    const auto& s = cl_.states();
    const size_t to = s.size();
    Vector7d tau = Vector7d::Zero(), q = Vector7d::Zero();
    std::array<bool, 7> sat{};
    Eigen::Vector3d f = Eigen::Vector3d::Zero(), truth = Eigen::Vector3d::Zero();
    int nf = 0, nt = 0;
    for (size_t k = from; k < to; ++k) {
      for (int i = 0; i < 7; ++i) {
        tau[i] += s[k].m.tau_measured[i];
        q[i] += s[k].m.q[kArm0 + i];
        sat[static_cast<size_t>(i)] = sat[static_cast<size_t>(i)] || s[k].m.saturated[i];
      }
      const auto w = cl_.wrenches().find(s[k].m.seq);
      if (w != cl_.wrenches().end() && w->second.valid) {
        f += Eigen::Vector3d(w->second.force[0], w->second.force[1], w->second.force[2]);
        ++nf;
      }
      const auto g = cl_.truths().find(s[k].m.seq);
      if (g != cl_.truths().end()) {
        truth += Eigen::Vector3d(g->second.ext_force[0], g->second.ext_force[1], g->second.ext_force[2]);
        ++nt;
      }
    }
    const double n = static_cast<double>(to - from);
    tau /= n;
    q /= n;
    if (nf) f /= nf;
    if (nt) truth /= nt;
    GravityOptions go;
    go.include_tool = true;
    go.payload_kg = m;
    const Vector7d ref = arm_.gravityTorques(q, go);
    const Vector7d lim = model_.effortLimits();
    if (saturating) {
      int j_sat = -1;
      for (int i = 0; i < 7; ++i)
        if (std::abs(ref[i]) > lim[i] && j_sat < 0) j_sat = i;
      const bool flagged = j_sat >= 0 && sat[static_cast<size_t>(j_sat)] &&
                           std::abs(std::abs(tau[j_sat]) - lim[j_sat]) <= 0.01 * lim[j_sat];
      C_.check(fmt("%s_%gkg_saturates", opt_.label.c_str(), m), flagged,
               j_sat < 0 ? "no joint needs more than its limit: not a saturation case"
                         : fmt("expected behaviour: joint %d needs %.2f N m (limit %.0f N m): the plant reports it "
                               "saturated (%s) at |tau| %.2f N m, the arm sags; observer Fz %.2f N (weight %.2f N)",
                               j_sat + 1, ref[j_sat], lim[j_sat], sat[static_cast<size_t>(j_sat)] ? "yes" : "NO",
                               std::abs(tau[j_sat]), f.z(), -m * kG));
      return;
    }
    bool ok = true;
    std::string per;
    double worst = 0;
    for (int i = 0; i < 7; ++i) {
      const double err = tau[i] - ref[i];
      const double rel = std::abs(ref[i]) > 1e-9 ? std::abs(err) / std::abs(ref[i]) : 0.0;
      ok = ok && std::abs(err) <= opt_.torque_tol * std::abs(ref[i]) + opt_.torque_floor;
      if (std::abs(ref[i]) > 0.5) worst = std::max(worst, rel);
      per += fmt(" j%d %.4f/%.4f (%+.3f %%)", i + 1, tau[i], ref[i], 100 * rel * (err < 0 ? -1 : 1));
    }
    C_.check(fmt("%s_%gkg_torques", opt_.label.c_str(), m), ok,
             fmt("measured/model [N m]:%s; worst %.4f %% on joints above 0.5 N m (limit %.0f %% + %.2f N m)",
                 per.c_str(), 100 * worst, 100 * opt_.torque_tol, opt_.torque_floor));
    const double weight = m * kG;
    const double ferr = f.z() + weight;
    const bool fok =
        nf > 0 && (m == 0 ? std::abs(ferr) < opt_.zero_force_tol : std::abs(ferr) <= opt_.force_tol * weight);
    C_.check(
        fmt("%s_%gkg_observer_fz", opt_.label.c_str(), m), fok,
        fmt("observer Fz %.4f N vs -M g %.4f N: error %.4f N (%s), |F_xy| %.4f N, ground truth Fz %.4f N "
            "(%d estimates)",
            f.z(), -weight, ferr,
            m == 0 ? fmt("limit %.2f N", opt_.zero_force_tol).c_str()
                   : fmt("%.3f %% of the weight, limit %.0f %%", 100 * std::abs(ferr) / weight, 100 * opt_.force_tol)
                         .c_str(),
            std::hypot(f.x(), f.y()), truth.z(), nf));
  }

  void motion(double m) {
    waitSim(opt_.settle_s);
    motion_t0_ = cl_.latest().utime + 10000;
    motion_t1_ = motion_t0_ + static_cast<int64_t>(opt_.motion_s * 1e6);
    const size_t from = cl_.states().size();
    cl_.waitUntil([&] { return cl_.latest().utime >= motion_t1_ + 200000; }, 30.0);
    const auto& s = cl_.states();
    // RMS of (observer - ground truth) over the motion, skipping the first 0.1 s (filter transient).
    double se[3] = {0, 0, 0}, sn = 0, peak = 0, a_peak = 0;
    int n = 0;
    bool saturated = false;
    for (size_t k = from; k < s.size(); ++k) {
      const int64_t u = s[k].m.utime;
      if (u < motion_t0_ + 100000 || u > motion_t1_) continue;
      for (int i = 0; i < 7; ++i) saturated = saturated || s[k].m.saturated[i];
      const auto w = cl_.wrenches().find(s[k].m.seq);
      const auto g = cl_.truths().find(s[k].m.seq);
      if (w == cl_.wrenches().end() || g == cl_.truths().end() || !w->second.valid) continue;
      const Eigen::Vector3d e(w->second.force[0] - g->second.ext_force[0], w->second.force[1] - g->second.ext_force[1],
                              w->second.force[2] - g->second.ext_force[2]);
      for (int i = 0; i < 3; ++i) se[i] += e[i] * e[i];
      sn += e.squaredNorm();
      peak = std::max(peak, e.norm());
      ++n;
      // Flange acceleration by central differences over +-10 states (10 ms), for the bound.
      if (k >= from + 10 && k + 10 < s.size() && s[k + 10].m.utime <= motion_t1_) {
        Eigen::Vector3d p[3];
        for (int d = 0; d < 3; ++d) {
          const auto& r = s[k - 10 + 10 * static_cast<size_t>(d)].m;
          p[d] = Eigen::Vector3d(r.ee_pose_task[0], r.ee_pose_task[1], r.ee_pose_task[2]);
        }
        a_peak = std::max(a_peak, ((p[2] - 2 * p[1] + p[0]) / (0.01 * 0.01)).norm());
      }
    }
    const double rms = n ? std::sqrt(sn / n) : 0.0;
    // Bound: the observer leaves out the arm's own inertial and Coriolis torques. Expressed as a flange force, they
    // are at most of the order of the moving arm's mass (links + tool) times the largest acceleration in the arm,
    // that of the flange; plus 0.5 N for the filter lag and noise.
    double m_arm = model_.toolMass();
    for (const auto& j : model_.joints) m_arm += j.link.mass;
    const double bound = m_arm * a_peak + 0.5;
    C_.check(fmt("%s_%gkg_motion_rms", opt_.label.c_str(), m), n > 0 && rms <= bound && !saturated,
             fmt("sinusoid %.2f rad at %.2f Hz on joints 1,2,4 (and half on 6) for %.1f s: observer force error "
                 "vs GROUND_TRUTH RMS %.3f N (x %.3f, y %.3f, z %.3f), peak %.3f N over %d samples; bound "
                 "m_arm %.2f kg x peak flange acceleration %.3f m/s^2 + 0.5 N = %.3f N; saturated %s",
                 opt_.motion_amp, opt_.motion_hz, opt_.motion_s, rms, n ? std::sqrt(se[0] / n) : 0.0,
                 n ? std::sqrt(se[1] / n) : 0.0, n ? std::sqrt(se[2] / n) : 0.0, peak, n, m_arm, a_peak, bound,
                 saturated ? "YES" : "no"));
  }

  int finish() {
    for (const auto& e : cl_.exits()) C_.info("process_exit", e);
    if (cl_.wrenchSyncTimeouts() > 0)
      C_.info("wrench_sync", fmt("%lld states answered without the previous estimate (0.5 s timeout)",
                                 static_cast<long long>(cl_.wrenchSyncTimeouts())));
    return C_.finish("cocarry-plant-statics");
  }

  Options opt_;
  PlantClient cl_;
  RobotModel model_;
  ArmKinematics arm_;
  Checks C_;
  int plant_ = -1;
  int64_t motion_t0_ = -1, motion_t1_ = -1;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"cocarry-plant-statics: plant + observer static holds (torques, wrench estimate) and motion RMS"};
  Options o;
  bus::BusOptions b;
  bus::addBusOptions(app, b);
  app.add_option("--pose-deg", o.pose_deg, "arm joints 1..7 [deg]")->expected(7)->delimiter(',');
  app.add_option("--payloads", o.payloads, "payloads held in turn [kg]")->delimiter(',');
  app.add_option("--expect-saturation", o.expect_saturation, "payloads (after --payloads) that must saturate")
      ->delimiter(',');
  app.add_option("--torque-tol", o.torque_tol, "relative torque tolerance");
  app.add_option("--force-tol", o.force_tol, "relative vertical force tolerance");
  app.add_flag("--motion", o.motion, "joint sinusoid with --motion-payload: RMS error against ground truth");
  app.add_option("--motion-payload", o.motion_payload, "[kg]");
  app.add_option("--motion-s", o.motion_s, "[s]");
  app.add_option("--motion-amp", o.motion_amp, "joint amplitude [rad]");
  app.add_option("--motion-hz", o.motion_hz, "[Hz]");
  app.add_option("--label", o.label, "prefix of the check names");
  CLI11_PARSE(app, argc, argv);
  try {
    bus::installStopSignals();
    Statics s(o, b);
    return s.run();
  } catch (const std::exception& e) {
    std::cerr << "cocarry-plant-statics: " << e.what() << std::endl;
    return 2;
  }
}
