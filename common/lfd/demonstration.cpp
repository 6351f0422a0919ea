#include "cocarry/lfd/demonstration.hpp"

#include <algorithm>
#include <cmath>

namespace cocarry::lfd {
namespace {

template <class R>
void sortByTime(std::vector<R>& v) {
  std::stable_sort(v.begin(), v.end(), [](const R& a, const R& b) { return a.utime < b.utime; });
}

}  // namespace

Demonstration assembleDemonstration(const std::string& source, std::vector<StateRecord> states,
                                    std::vector<ForceRecord> demo_forces, std::vector<ForceRecord> wrench_forces,
                                    const AssembleOptions& options, AssembleStats* stats_out) {
  AssembleStats stats;
  stats.states = states.size();
  stats.demo_forces = demo_forces.size();
  stats.wrench_forces = wrench_forces.size();
  if (states.empty()) throw InputError(source + ": no robot state (STATE) in it");
  if (demo_forces.empty())
    throw InputError(source + ": no demonstration in it (no demonstrator handle force, DEMO_HANDLE_FT)");
  if (!(options.fd_half_window_s > 0) || !(options.max_force_age_s > 0))
    throw InputError("assembleDemonstration: fd_half_window_s and max_force_age_s must be positive");
  sortByTime(states);
  sortByTime(demo_forces);
  sortByTime(wrench_forces);

  // Drop states that do not advance in time (duplicates, replays).
  {
    std::vector<StateRecord> unique;
    unique.reserve(states.size());
    for (const auto& s : states) {
      if (!unique.empty() && s.utime <= unique.back().utime) {
        ++stats.duplicate_states;
        continue;
      }
      unique.push_back(s);
    }
    states.swap(unique);
  }
  for (size_t i = 1; i < demo_forces.size(); ++i)
    stats.max_force_gap_s =
        std::max(stats.max_force_gap_s, 1e-6 * static_cast<double>(demo_forces[i].utime - demo_forces[i - 1].utime));

  const std::int64_t t_first = states.front().utime;
  const std::int64_t f_begin = demo_forces.front().utime, f_end = demo_forces.back().utime;
  const auto max_age_us = static_cast<std::int64_t>(std::llround(options.max_force_age_s * 1e6));

  // Finite-difference velocities over the whole state stream (before cutting), if asked for.
  std::vector<Eigen::Vector3d> fd;
  if (options.velocity == VelocitySource::FiniteDifference) {
    fd.assign(states.size(), Eigen::Vector3d::Zero());
    const auto half = static_cast<std::int64_t>(std::llround(options.fd_half_window_s * 1e6));
    size_t lo = 0, hi = 0;
    for (size_t i = 0; i < states.size(); ++i) {
      while (lo < i && states[i].utime - states[lo].utime > half) ++lo;
      if (hi < i) hi = i;
      while (hi + 1 < states.size() && states[hi + 1].utime - states[i].utime <= half) ++hi;
      if (hi > lo)
        fd[i] = (states[hi].x - states[lo].x) / (1e-6 * static_cast<double>(states[hi].utime - states[lo].utime));
    }
  }

  Demonstration demo;
  demo.source = source;
  demo.has_f_ext = !wrench_forces.empty();
  demo.samples.reserve(states.size());
  size_t fi = 0, wi = 0;
  for (size_t i = 0; i < states.size(); ++i) {
    const StateRecord& s = states[i];
    if (s.utime < f_begin || s.utime > f_end) continue;
    while (fi + 1 < demo_forces.size() && demo_forces[fi + 1].utime <= s.utime) ++fi;
    if (s.utime - demo_forces[fi].utime > max_age_us) {
      ++stats.dropped_stale_force;
      continue;
    }
    DemoSample d;
    d.t = 1e-6 * static_cast<double>(s.utime - t_first);
    d.x = s.x;
    if (options.velocity == VelocitySource::Jacobian) {
      if (!s.has_xdot)
        throw InputError(source + ": state seq " + std::to_string(s.seq) +
                         " has no Jacobian velocity (use the finite-difference velocity)");
      d.xdot = s.xdot;
    } else {
      d.xdot = fd[i];
    }
    d.f_demo = demo_forces[fi].f;
    if (!wrench_forces.empty()) {
      while (wi + 1 < wrench_forces.size() && wrench_forces[wi + 1].utime <= s.utime) ++wi;
      if (wrench_forces[wi].utime <= s.utime) d.f_ext = wrench_forces[wi].f;
    }
    if (!d.x.allFinite() || !d.xdot.allFinite() || !d.f_demo.allFinite() || !d.f_ext.allFinite())
      throw InputError(source + ": non-finite value at state seq " + std::to_string(s.seq));
    demo.samples.push_back(d);
  }
  stats.samples = demo.samples.size();
  if (stats_out) *stats_out = stats;
  if (demo.samples.empty())
    throw InputError(source + ": no robot state while the demonstrator acted (" + std::to_string(states.size()) +
                     " states, " + std::to_string(demo_forces.size()) + " demonstrator force readings)");
  return demo;
}

FlangeKinematics::FlangeKinematics(const RobotModel& model) : kin_(model) {}

Eigen::Vector3d FlangeKinematics::velocity(const PlatformPose& pose, const Vector11d& q, const Vector11d& qd) {
  kin_.compute(pose, q.tail<kNumArmJoints>(), state_);
  return state_.jacobian.topRows<3>() * qd;
}

Eigen::Vector3d FlangeKinematics::position(const PlatformPose& pose, const Vector11d& q) {
  return kin_.flangeWorld(pose, q.tail<kNumArmJoints>()).translation();
}

}  // namespace cocarry::lfd
