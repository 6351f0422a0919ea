#include "cocarry/bus/validate.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <cocarry/controller_mode_t.hpp>
#include <cocarry/fault_t.hpp>
#include <cocarry/ft_sensor_t.hpp>
#include <cocarry/gmm_model_t.hpp>
#include <cocarry/goal_t.hpp>
#include <cocarry/ground_truth_t.hpp>
#include <cocarry/health_t.hpp>
#include <cocarry/robot_command_t.hpp>
#include <cocarry/robot_state_t.hpp>
#include <cocarry/sim_control_t.hpp>
#include <cocarry/task_status_t.hpp>
#include <cocarry/tpgmm_model_t.hpp>
#include <cocarry/wrench_estimate_t.hpp>
#include <sstream>

#include "cocarry/util/limits.hpp"

namespace cocarry::bus {
namespace {
template <size_t N>
bool finite(const double (&a)[N], const char* name, std::string& why) {
  for (size_t i = 0; i < N; ++i)
    if (!std::isfinite(a[i])) {
      why = std::string("non-finite ") + name + "[" + std::to_string(i) + "]";
      return false;
    }
  return true;
}
bool finite(double v, const char* name, std::string& why) {
  if (std::isfinite(v)) return true;
  why = std::string("non-finite ") + name;
  return false;
}
bool nonNegativeTime(int64_t utime, std::string& why) {
  if (utime >= 0) return true;
  why = "negative utime";
  return false;
}
}  // namespace

template <>
bool validate<robot_state_t>(const robot_state_t& m, std::string& why) {
  if (!nonNegativeTime(m.utime, why)) return false;
  if (m.seq < 0) return (why = "negative seq", false);
  if (!finite(m.q, "q", why) || !finite(m.qd, "qd", why) || !finite(m.platform_pose, "platform_pose", why) ||
      !finite(m.platform_twist, "platform_twist", why) || !finite(m.tau_measured, "tau_measured", why) ||
      !finite(m.tau_limit, "tau_limit", why) || !finite(m.ee_pose_task, "ee_pose_task", why) ||
      !finite(m.pivot_encoder, "pivot_encoder", why))
    return false;
  for (double l : m.tau_limit)
    if (!(l > 0)) return (why = "tau_limit must be positive", false);
  return true;
}

template <>
bool validate<robot_command_t>(const robot_command_t& m, std::string& why) {
  if (!nonNegativeTime(m.utime, why)) return false;
  if (!finite(m.v_ref, "v_ref", why)) return false;
  if (m.mode < robot_command_t::MODE_IDLE || m.mode > robot_command_t::MODE_SAFE_STOP)
    return (why = "unknown mode " + std::to_string(m.mode), false);
  return true;
}

template <>
bool validate<wrench_estimate_t>(const wrench_estimate_t& m, std::string& why) {
  return nonNegativeTime(m.utime, why) && finite(m.force, "force", why) && finite(m.torque, "torque", why) &&
         finite(m.residual_norm, "residual_norm", why);
}

template <>
bool validate<ft_sensor_t>(const ft_sensor_t& m, std::string& why) {
  return nonNegativeTime(m.utime, why) && finite(m.force, "force", why) && finite(m.torque, "torque", why);
}

template <>
bool validate<ground_truth_t>(const ground_truth_t& m, std::string& why) {
  return nonNegativeTime(m.utime, why) && finite(m.ext_force, "ext_force", why) &&
         finite(m.ext_torque, "ext_torque", why) && finite(m.demo_force, "demo_force", why) &&
         finite(m.user_force, "user_force", why) && finite(m.object_pose, "object_pose", why) &&
         finite(m.payload_kg, "payload_kg", why) && finite(m.partner_force, "partner_force", why) &&
         finite(m.far_end_position, "far_end_position", why) && finite(m.far_end_velocity, "far_end_velocity", why);
}

template <>
bool validate<task_status_t>(const task_status_t& m, std::string& why) {
  return nonNegativeTime(m.utime, why) && finite(m.ee_position, "ee_position", why) &&
         finite(m.ee_velocity, "ee_velocity", why);
}

template <>
bool validate<controller_mode_t>(const controller_mode_t& m, std::string& why) {
  if (!nonNegativeTime(m.utime, why) || !finite(m.x_target, "x_target", why) || !finite(m.max_speed, "max_speed", why))
    return false;
  if (m.mode < robot_command_t::MODE_IDLE || m.mode > robot_command_t::MODE_SAFE_STOP)
    return (why = "unknown mode " + std::to_string(m.mode), false);
  if (m.max_speed < 0) return (why = "negative max_speed", false);
  return true;
}

template <>
bool validate<sim_control_t>(const sim_control_t& m, std::string& why) {
  if (!nonNegativeTime(m.utime, why) || !finite(m.payload_kg, "payload_kg", why)) return false;
  if (m.payload_kg < 0 || m.payload_kg > kMaxObjectMass) {
    std::ostringstream o;
    o << "payload_kg outside 0.." << kMaxObjectMass;
    return (why = o.str(), false);
  }
  const bool move_goal = m.action == sim_control_t::ACTION_MOVE_GOAL;
  const bool hide_goal = m.action == sim_control_t::ACTION_HIDE_GOAL;
  if (hide_goal && (!finite(m.duration_s, "duration_s", why) || !(m.duration_s > 0)))
    return (why = why.empty() ? "duration_s must be > 0 to hide the goal" : why, false);
  if (!move_goal && !hide_goal &&
      (m.action < sim_control_t::ACTION_ATTACH_PAYLOAD || m.action > sim_control_t::ACTION_PARTNER_BEHAVIOUR))
    return (why = "unknown action", false);
  if (move_goal && !finite(m.goal_position, "goal_position", why)) return false;
  if (m.action == sim_control_t::ACTION_PARTNER_BEHAVIOUR) {
    // The ranges themselves are the simulator's (sim::PartnerBehaviour::validate); here only what every reader needs.
    if (!finite(m.duration_s, "duration_s", why) || !finite(m.pace, "pace", why) ||
        !finite(m.curvature, "curvature", why) || !finite(m.regrasp_after_s, "regrasp_after_s", why) ||
        !finite(m.force_n, "force_n", why))
      return false;
    if (m.behaviour < sim_control_t::PARTNER_LEAD || m.behaviour > sim_control_t::PARTNER_PUSH)
      return (why = "unknown partner behaviour " + std::to_string(m.behaviour), false);
  }
  return true;
}

template <>
bool validate<goal_t>(const goal_t& m, std::string& why) {
  if (!nonNegativeTime(m.utime, why)) return false;
  if (m.seq < 0) return (why = "negative seq", false);
  if (!finite(m.position, "position", why) || !finite(m.covariance, "covariance", why) ||
      !finite(m.heading, "heading", why))
    return false;
  const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> c(m.covariance);
  if ((c - c.transpose()).cwiseAbs().maxCoeff() > 1e-9 * (1.0 + c.cwiseAbs().maxCoeff()))
    return (why = "covariance not symmetric", false);
  // Positive semi-definite within rounding: a perfectly known axis (variance 0) is allowed.
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(c);
  if (es.eigenvalues().minCoeff() < -1e-12 * (1.0 + c.cwiseAbs().maxCoeff()))
    return (why = "covariance not positive semi-definite", false);
  return true;
}

template <>
bool validate<fault_t>(const fault_t& m, std::string& why) {
  return nonNegativeTime(m.utime, why);
}

template <>
bool validate<health_t>(const health_t& m, std::string& why) {
  return nonNegativeTime(m.utime, why) && finite(m.uptime_s, "uptime_s", why);
}

// Model numbers: bounds of magnitude, smallest variance, smallest correlation eigenvalue ratio (see below).
constexpr double kMaxAbs = 1e6, kMinVar = 1e-12, kMinRcond = 1e-12;

// The TP carry: sizes, ranges and finite numbers here (the Inbox rejects the message); priors summing to 1 and
// positive-definite covariances are checked by the conversion (bus/tpgmm_convert.hpp, ModelError naming the field).
template <>
bool validate<tpgmm_model_t>(const tpgmm_model_t& m, std::string& why) {
  if (!nonNegativeTime(m.utime, why)) return false;
  if (m.version < 0) return (why = "negative version", false);
  if (m.stage != gmm_model_t::STAGE_CARRY) return (why = "stage is not CARRY", false);
  if (m.num_components < 1 || m.num_components > tpgmm_model_t::MAX_COMPONENTS)
    return (why = "num_components outside 1.." + std::to_string(tpgmm_model_t::MAX_COMPONENTS), false);
  for (int i = 0; i < 2; ++i)
    if (m.inputs[i] < 0 || m.inputs[i] >= tpgmm_model_t::DIM || m.outputs[i] < 0 || m.outputs[i] >= tpgmm_model_t::DIM)
      return (why = "input/output index outside 0..3", false);
  if (!finite(m.priors, "priors", why) || !finite(m.mean_log_likelihood, "mean_log_likelihood", why)) return false;
  for (int c = 0; c < tpgmm_model_t::MAX_COMPONENTS; ++c)
    for (int f = 0; f < tpgmm_model_t::NUM_FRAMES; ++f) {
      if (!finite(m.means[c][f], "mean", why) || !finite(m.covariances[c][f], "covariance", why)) return false;
      for (double v : m.means[c][f])
        if (std::abs(v) > kMaxAbs) return (why = "mean beyond 1e6", false);
    }
  if (m.num_demonstrations < 0) return (why = "negative num_demonstrations", false);
  return true;
}

template <>
bool validate<gmm_model_t>(const gmm_model_t& m, std::string& why) {
  if (!nonNegativeTime(m.utime, why)) return false;
  if (m.stage < gmm_model_t::STAGE_LIFT || m.stage > gmm_model_t::STAGE_LOWER) return (why = "unknown stage", false);
  if (m.dim < 1 || m.num_components < 1) return (why = "empty model", false);
  if (m.cov_size != m.dim * m.dim) return (why = "cov_size != dim*dim", false);
  if (m.version < 0) return (why = "negative version", false);
  double psum = 0;
  for (double p : m.priors) {
    if (!std::isfinite(p) || p < 0) return (why = "prior not finite or negative", false);
    psum += p;
  }
  if (std::abs(psum - 1.0) > 1e-6) return (why = "priors sum to " + std::to_string(psum), false);
  for (const auto& mu : m.means)
    for (double v : mu)
      if (!std::isfinite(v)) return (why = "non-finite mean", false);
  for (int k = 0; k < m.num_components; ++k) {
    Eigen::MatrixXd c(m.dim, m.dim);
    for (int i = 0; i < m.dim * m.dim; ++i) {
      const double v = m.covariances[k][i];
      if (!std::isfinite(v)) return (why = "non-finite covariance", false);
      c(i / m.dim, i % m.dim) = v;
    }
    if ((c - c.transpose()).cwiseAbs().maxCoeff() > 1e-9 * std::max(1.0, c.cwiseAbs().maxCoeff()))
      return (why = "covariance " + std::to_string(k) + " not symmetric", false);
    if (Eigen::LLT<Eigen::MatrixXd>(c).info() != Eigen::Success)
      return (why = "covariance " + std::to_string(k) + " not positive definite", false);
    // Numerically usable: variances within [kMinVar, kMaxAbs] and a well-conditioned correlation matrix, so the
    // GMR's inverses stay far from overflow. Symmetric positive definite is not enough: extreme variances side by
    // side (e.g. 1e300 next to 5e-315) pass the checks above and make the reproduction policy output NaN, which
    // would then stick in the controller's rate limiter.
    const Eigen::VectorXd d = c.diagonal();
    if (d.minCoeff() < kMinVar || d.maxCoeff() > kMaxAbs || c.cwiseAbs().maxCoeff() > kMaxAbs)
      return (why = "covariance " + std::to_string(k) + " has a variance outside [1e-12, 1e6]", false);
    const Eigen::VectorXd is = d.cwiseSqrt().cwiseInverse();
    const Eigen::MatrixXd r = is.asDiagonal() * (0.5 * (c + c.transpose())) * is.asDiagonal();
    const Eigen::VectorXd ev = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(r, Eigen::EigenvaluesOnly).eigenvalues();
    if (!(ev.minCoeff() >= kMinRcond * ev.maxCoeff()))
      return (why = "covariance " + std::to_string(k) + " is ill-conditioned (correlation eigenvalues " +
                    std::to_string(ev.minCoeff()) + " .. " + std::to_string(ev.maxCoeff()) + ")",
              false);
  }
  // Every other number within what a learned model in SI units can hold (m, m/s, N, N/m, s).
  const auto bounded = [&](double v, const char* name) {
    if (std::abs(v) <= kMaxAbs) return true;
    why = std::string(name) + " outside +-1e6";
    return false;
  };
  for (const auto& mu : m.means)
    for (double v : mu)
      if (!bounded(v, "mean")) return false;
  for (double v : m.stiffness)
    if (!bounded(v, "stiffness")) return false;
  for (int i = 0; i < m.dim; ++i)
    if (!bounded(m.norm_offset[i], "norm_offset") || !bounded(m.norm_scale[i], "norm_scale")) return false;
  for (int i = 0; i < 3; ++i)
    if (!bounded(m.target[i], "target") || !bounded(m.start[i], "start")) return false;
  if (!bounded(m.duration_s, "duration_s")) return false;
  for (double s : m.stiffness)
    if (!std::isfinite(s)) return (why = "non-finite stiffness", false);
  for (int i : m.inputs)
    if (i < 0 || i >= m.dim) return (why = "input index out of range", false);
  for (int i : m.outputs)
    if (i < 0 || i >= m.dim) return (why = "output index out of range", false);
  for (int i = 0; i < m.dim; ++i)
    if (!std::isfinite(m.norm_offset[i]) || !(m.norm_scale[i] > 0) || !std::isfinite(m.norm_scale[i]))
      return (why = "bad normalisation", false);
  if (!finite(m.target, "target", why) || !finite(m.start, "start", why) || !finite(m.duration_s, "duration_s", why))
    return false;
  if (!(m.duration_s > 0)) return (why = "duration_s must be positive", false);
  if (m.impedance_form != gmm_model_t::IMPEDANCE_PAPER && m.impedance_form != gmm_model_t::IMPEDANCE_BIASED)
    return (why = "unknown impedance_form", false);
  return true;
}

}  // namespace cocarry::bus
