#include "synthetic.hpp"

#include <cmath>
#include <random>
#include <string>

namespace cocarry::lfd::test {
namespace {
double mj(double tau) {
  if (tau <= 0) return 0;
  if (tau >= 1) return 1;
  return tau * tau * tau * (10 - 15 * tau + 6 * tau * tau);
}
double mjRate(double tau) {
  if (tau <= 0 || tau >= 1) return 0;
  return 30 * tau * tau * (1 - tau) * (1 - tau);
}
}  // namespace

Script makeScript(const SynthOptions& o) {
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Script s;
  s.o = o;
  s.k = o.time_scale > 0 ? o.time_scale : 1.0 + 0.1 * u(rng);
  s.bump = Eigen::Vector3d(o.path_bump * u(rng), o.path_bump * u(rng), 0.0);
  s.t1 = o.start_delay * s.k;
  s.t2 = s.t1 + (o.lift + o.pause) * s.k;
  s.t3 = s.t2 + (o.carry + o.pause) * s.k;
  s.t4 = s.t3 + o.lower * s.k;
  return s;
}

void Script::at(double t, Eigen::Vector3d& p, Eigen::Vector3d& v) const {
  const Eigen::Vector3d c(o.carry_dx, o.carry_dy, 0.0);
  p.setZero();
  v.setZero();
  const double Tl = o.lift * k, Tc = o.carry * k, Tw = o.lower * k;
  // Lift.
  p.z() = o.height * mj((t - t1) / Tl);
  v.z() = o.height * mjRate((t - t1) / Tl) / Tl;
  // Carry.
  const double s = mj((t - t2) / Tc), sd = mjRate((t - t2) / Tc) / Tc;
  p += c * s + bump * std::sin(M_PI * s);
  v += c * sd + bump * (M_PI * std::cos(M_PI * s) * sd);
  // Lower.
  p.z() -= o.height * mj((t - t3) / Tw);
  v.z() -= o.height * mjRate((t - t3) / Tw) / Tw;
}

SynthDemo makeDemo(const SynthOptions& o) {
  const Script sc = makeScript(o);
  std::mt19937_64 rng(o.seed * 7919 + 17);
  std::normal_distribution<double> g(0.0, 1.0);
  SynthDemo out;
  out.time_scale = sc.k;
  out.lift[0] = sc.t1;
  out.lift[1] = sc.t1 + o.lift * sc.k;
  out.carry[0] = sc.t2;
  out.carry[1] = sc.t2 + o.carry * sc.k;
  out.lower[0] = sc.t3;
  out.lower[1] = sc.t4;
  const double t_end = sc.t4 + o.end_rest;
  const auto n = static_cast<size_t>(std::floor(t_end * o.rate_hz)) + 1;
  out.demo.source = "synthetic-" + std::to_string(o.seed);
  out.demo.samples.reserve(n);
  const double support = 0.5 * o.payload_kg * 9.81;
  Eigen::Vector3d p, v, ph, vh;
  for (size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / o.rate_hz;
    sc.at(t, p, v);
    sc.at(t + o.lead_s, ph, vh);
    DemoSample s;
    s.t = t;
    s.x = o.start + p + o.pos_noise * Eigen::Vector3d(g(rng), g(rng), g(rng));
    s.xdot = v + o.vel_noise * Eigen::Vector3d(g(rng), g(rng), g(rng));
    s.f_demo = o.stiffness * (ph - p) + o.damping * (vh - v) + Eigen::Vector3d(0, 0, support) +
               o.force_noise * Eigen::Vector3d(g(rng), g(rng), g(rng));
    s.f_ext = -s.f_demo;
    out.demo.samples.push_back(s);
  }
  Eigen::Vector3d dummy;
  sc.at(out.lift[1], p, dummy);
  out.end_lift = o.start + p;
  sc.at(out.carry[1], p, dummy);
  out.end_carry = o.start + p;
  sc.at(out.lower[1] + 1e-9, p, dummy);
  out.end_lower = o.start + p;
  return out;
}

}  // namespace cocarry::lfd::test
