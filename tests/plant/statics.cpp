// cocarry-plant-statics: plant + cocarry-observer + this client over udpm (run it inside cocarry-netns).
//
// Static holds: the simulated plant starts at --pose-deg; the client answers every state with a zero command;
// payloads are attached in turn (the first with the plant's --payload/--payload-at-s, the next by SIM_CONTROL).
// For each payload, after settling, checks
//   - the plant's measured joint torques against ArmKinematics::gravityTorques(q, {include_tool, payload}),
//     within --torque-tol-nm on every joint (derived below from the constraint solver's accuracy);
//   - the observer's WRENCH_ESTIMATE force against (0, 0, -M g), within the bound that the torque tolerance implies
//     through the observer's pseudoinverse (derived below);
//   or, with --expect-saturation M, that the plant reports the joint that cannot hold M as saturated.
// Motion (--motion): with a payload attached, the client commands a joint-space sinusoid and reports the RMS error
// of the observer's force against GROUND_TRUTH ext_force, with a loose bound (see --help of --motion and
// docs/plant-contract.md).
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <iostream>
#include <sstream>

#include "cocarry/bus/cli.hpp"
#include "cocarry/model/arm_kinematics.hpp"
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
  // Torque tolerance [N m], absolute, the same on every joint. What may legitimately differ between the plant's
  // measured torque and the gravity model at rest is the constraint solver's residual: the plant's direct
  // (Dantzig) LCP solve leaves ~2e-5 N m (measured); Bullet's iterative PGS fallback with 50 iterations holds
  // gravity torques to ~3e-4 N m (platform notes). The arm is at rest after settle_s (velocity motors at zero
  // command), so no inertial term. 1e-3 N m is 3x the PGS figure. What it catches: a 1 % error of a 1 kg payload
  // changes joint 2's torque at q0 by 0.01 * 9.81 N * 0.78 m = 0.077 N m (77x the tolerance), a 1 % error of the
  // arm's own link masses changes it by ~0.2 N m; the former 2 %-of-torque tolerance (0.6 N m on joint 2 at q0)
  // let an 8 % payload error pass.
  double torque_tol_nm = 1e-3;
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
      ok = ok && std::abs(err) <= opt_.torque_tol_nm;
      worst = std::max(worst, std::abs(err));
      per += fmt(" j%d %.5f/%.5f (%+.1e)", i + 1, tau[i], ref[i], err);
    }
    C_.check(fmt("%s_%gkg_torques", opt_.label.c_str(), m), ok,
             fmt("measured/model [N m] (error):%s; worst %.2e N m (limit %.1e N m)", per.c_str(), worst,
                 opt_.torque_tol_nm));
    // Observer force bound. At rest the observer's estimate is F = P (tau_measured - tau_g(q)) (P: force rows of
    // pinv(J^T), J the 6x7 flange Jacobian; undamped away from singularities; the low-pass has settled: 0.3 s is
    // 38 time constants at 20 Hz). The true flange force is P (tau_model - tau_g(q)) with tau_model the reference
    // above, so |F - F_true| <= ||P||_2 ||tau_measured - tau_model||_2 <= ||P||_2 sqrt(7) torque_tol_nm.
    ArmState st;
    arm_.forward(q, st);
    const Matrix6x7d j = arm_.flangeJacobian(st);
    const Eigen::Matrix<double, 6, 7> pinv_jt = (j * j.transpose()).inverse() * j;  // pinv(J^T) = (J J^T)^-1 J
    const double p_norm = Eigen::JacobiSVD<Eigen::MatrixXd>(pinv_jt.topRows<3>()).singularValues()(0);
    const double force_bound = p_norm * std::sqrt(7.0) * opt_.torque_tol_nm;
    const Eigen::Vector3d ferr = f - Eigen::Vector3d(0, 0, -m * kG);
    C_.check(fmt("%s_%gkg_observer_force", opt_.label.c_str(), m), nf > 0 && ferr.norm() <= force_bound,
             fmt("observer F (%.5f, %.5f, %.5f) N vs (0, 0, %.4f) N: error %.2e N (limit ||pinv(J^T)_F|| %.2f /m x "
                 "sqrt(7) x %.1e N m = %.2e N; a 1 %% payload error would be %.3f N); ground truth Fz %.4f N "
                 "(%d estimates)",
                 f.x(), f.y(), f.z(), -m * kG, ferr.norm(), p_norm, opt_.torque_tol_nm, force_bound, 0.01 * m * kG,
                 truth.z(), nf));
  }

  void motion(double m) {
    waitSim(opt_.settle_s);
    motion_t0_ = cl_.latest().utime + 10000;
    motion_t1_ = motion_t0_ + static_cast<int64_t>(opt_.motion_s * 1e6);
    const size_t from = cl_.states().size();
    cl_.waitUntil([&] { return cl_.latest().utime >= motion_t1_ + 200000; }, 30.0);
    const auto& s = cl_.states();
    // The observer is quasi-static: it leaves out the arm's own inertial and Coriolis torques M(q) qdd + C qd.
    // Expressed as a flange force they are of the order of the moving arm's mass (links + tool) times its
    // accelerations, the largest of which is the flange's: m_arm |a(t)|. Its first-order low-pass (cut-off f_c)
    // lags a changing force by tau_f = 1 / (2 pi f_c): tau_f |dF/dt| (F: the ground truth). And at rest it is
    // exact to the static bound of plateau(). Per sample: b(t) = m_arm |a(t)| + tau_f |dF_true/dt| + static.
    // The RMS of the error is compared with the RMS of b over the same samples, the peak with the peak: each
    // statistic against the same statistic of its bound (RMS against a peak-based bound was loose by the
    // crest factor of the motion). Accelerations and force rates by central differences over +-10 states
    // (10 ms, below the 2 s period by 200x: the sinusoid's second derivative is then exact to 0.01 %).
    double m_arm = model_.toolMass();
    for (const auto& j : model_.joints) m_arm += j.link.mass;
    const double tau_f = 1.0 / (2 * M_PI * 20.0);  // ObserverParams::cutoff_hz default, as cocarry-observer runs
    const double h = 0.01;
    double se = 0, sb = 0, peak = 0, b_peak = 0, a_peak = 0, se_xyz[3] = {0, 0, 0};
    int n = 0;
    bool saturated = false;
    double static_bound = -1;
    for (size_t k = from + 10; k + 10 < s.size(); ++k) {
      const int64_t u = s[k].m.utime;
      if (u < motion_t0_ + 100000 || u > motion_t1_) continue;  // skip the filter's start transient
      for (int i = 0; i < 7; ++i) saturated = saturated || s[k].m.saturated[i];
      const auto w = cl_.wrenches().find(s[k].m.seq);
      const auto g = cl_.truths().find(s[k].m.seq);
      const auto g0 = cl_.truths().find(s[k - 10].m.seq), g1 = cl_.truths().find(s[k + 10].m.seq);
      if (w == cl_.wrenches().end() || g == cl_.truths().end() || g0 == cl_.truths().end() ||
          g1 == cl_.truths().end() || !w->second.valid)
        continue;
      if (static_bound < 0) {
        Vector7d q;
        for (int i = 0; i < 7; ++i) q[i] = s[k].m.q[kArm0 + i];
        ArmState st;
        arm_.forward(q, st);
        const Matrix6x7d j = arm_.flangeJacobian(st);
        const Eigen::Matrix<double, 6, 7> pinv_jt = (j * j.transpose()).inverse() * j;
        static_bound = Eigen::JacobiSVD<Eigen::MatrixXd>(pinv_jt.topRows<3>()).singularValues()(0) * std::sqrt(7.0) *
                       opt_.torque_tol_nm;
      }
      const Eigen::Vector3d e(w->second.force[0] - g->second.ext_force[0], w->second.force[1] - g->second.ext_force[1],
                              w->second.force[2] - g->second.ext_force[2]);
      Eigen::Vector3d p[3], f[2];
      for (int d = 0; d < 3; ++d) {
        const auto& r = s[k - 10 + 10 * static_cast<size_t>(d)].m;
        p[d] = Eigen::Vector3d(r.ee_pose_task[0], r.ee_pose_task[1], r.ee_pose_task[2]);
      }
      f[0] = Eigen::Vector3d(g0->second.ext_force[0], g0->second.ext_force[1], g0->second.ext_force[2]);
      f[1] = Eigen::Vector3d(g1->second.ext_force[0], g1->second.ext_force[1], g1->second.ext_force[2]);
      const double a = ((p[2] - 2 * p[1] + p[0]) / (h * h)).norm();
      const double fdot = ((f[1] - f[0]) / (2 * h)).norm();
      const double b = m_arm * a + tau_f * fdot + static_bound;
      for (int i = 0; i < 3; ++i) se_xyz[i] += e[i] * e[i];
      se += e.squaredNorm();
      sb += b * b;
      peak = std::max(peak, e.norm());
      b_peak = std::max(b_peak, b);
      a_peak = std::max(a_peak, a);
      ++n;
    }
    const double rms = n ? std::sqrt(se / n) : 0.0, b_rms = n ? std::sqrt(sb / n) : 0.0;
    C_.check(fmt("%s_%gkg_motion_rms", opt_.label.c_str(), m), n > 1000 && rms <= b_rms && !saturated,
             fmt("sinusoid %.2f rad at %.2f Hz on joints 1,2,4 (and half on 6) for %.1f s: observer force error "
                 "vs GROUND_TRUTH RMS %.3f N (x %.3f, y %.3f, z %.3f) over %d samples; bound RMS of m_arm %.2f kg x "
                 "|a| + %.1f ms x |dF/dt| + %.1e N = %.3f N; saturated %s",
                 opt_.motion_amp, opt_.motion_hz, opt_.motion_s, rms, n ? std::sqrt(se_xyz[0] / n) : 0.0,
                 n ? std::sqrt(se_xyz[1] / n) : 0.0, n ? std::sqrt(se_xyz[2] / n) : 0.0, n, m_arm, 1e3 * tau_f,
                 static_bound, b_rms, saturated ? "YES" : "no"));
    C_.check(fmt("%s_%gkg_motion_peak", opt_.label.c_str(), m), n > 1000 && peak <= b_peak,
             fmt("peak error %.3f N; bound peak %.3f N (peak flange acceleration %.3f m/s^2)", peak, b_peak, a_peak));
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
  app.add_option("--settle-s", o.settle_s, "plant time from a payload change to the averaging window [s]");
  app.add_option("--torque-tol-nm", o.torque_tol_nm,
                 "absolute joint torque tolerance [N m] (also sets the force bound)");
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
