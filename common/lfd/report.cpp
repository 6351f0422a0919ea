#include "cocarry/lfd/report.hpp"

#include <cmath>
#include <fstream>
#include <iomanip>
#include <sstream>

namespace cocarry::lfd {
namespace {
nlohmann::json vec3(const Eigen::Vector3d& v) {
  return nlohmann::json::array({v.x(), v.y(), v.z()});
}
// JSON has no infinity: an infinite condition number (rank deficient) is written as null.
nlohmann::json finiteOrNull(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
}
}  // namespace

nlohmann::json stageReportToJson(const StageReport& r) {
  nlohmann::json j;
  j["stage"] = r.stage;
  j["stage_code"] = r.stage_code;
  j["demonstrations"] = r.demonstrations;
  j["samples"] = r.samples;
  j["k"] = r.k;
  if (!r.bic.empty()) {
    nlohmann::json b = nlohmann::json::array();
    for (const auto& e : r.bic)
      b.push_back(
          {{"k", e.k}, {"bic", e.bic}, {"mean_log_likelihood", e.mean_log_likelihood}, {"converged", e.converged}});
    j["bic"] = b;
  }
  j["converged"] = r.converged;
  j["iterations"] = r.iterations;
  j["mean_log_likelihood"] = r.mean_log_likelihood;
  j["fit_time_s"] = r.fit_time_s;
  j["duration_s"] = r.duration_s;
  j["mean_duration_s"] = r.mean_duration_s;
  j["start"] = vec3(r.start);
  j["target"] = vec3(r.target);
  if (r.stage_code != 2) {
    j["stiffness"] = {{"condition_number", finiteOrNull(r.stiffness_condition_number)},
                      {"rank", r.stiffness_rank},
                      {"residual_rms_N", r.stiffness_residual_rms},
                      {"clamped", r.stiffness_clamped}};
    j["training_force_error"] = {
        {"mae_N", r.force_mae}, {"max_abs_N", r.force_max_abs}, {"mae_percent_of_max", r.force_mae_percent}};
  } else {
    j["training_velocity_error"] = {{"mae_m_s", r.velocity_mae},
                                    {"max_abs_m_s", r.velocity_max_abs},
                                    {"mae_percent_of_max", r.velocity_mae_percent},
                                    {"max_speed_m_s", r.max_speed}};
  }
  return j;
}

nlohmann::json trainReportToJson(const TrainReport& r) {
  nlohmann::json j;
  j["format"] = "cocarry-training-report";
  j["format_version"] = 1;
  const TrainOptions& o = r.options;
  j["options"] = {{"k_lift", o.k_lift},
                  {"k_carry", o.k_carry},
                  {"k_lower", o.k_lower},
                  {"use_bic", o.use_bic},
                  {"bic_k_min", o.bic_k_min},
                  {"bic_k_max", o.bic_k_max},
                  {"seed", o.seed},
                  {"sample_rate_hz", o.sample_rate_hz},
                  {"version", o.version},
                  {"min_samples_per_component", o.min_samples_per_component},
                  {"restarts", o.base.restarts},
                  {"tol", o.base.tol},
                  {"max_iterations", o.base.max_iterations},
                  {"stiffness_non_negative", o.stiffness_non_negative}};
  nlohmann::json demos = nlohmann::json::array();
  for (size_t i = 0; i < r.sources.size(); ++i) {
    nlohmann::json d{{"source", r.sources[i]}};
    if (i < r.segments.size()) {
      const Segments& s = r.segments[i];
      d["lift"] = {s.lift[0], s.lift[1]};
      d["carry"] = {s.carry[0], s.carry[1]};
      d["lower"] = {s.lower[0], s.lower[1]};
      d["segmentation"] = s.method;
    }
    demos.push_back(d);
  }
  j["demonstrations"] = demos;
  nlohmann::json st = nlohmann::json::array();
  for (const auto& s : r.stages) st.push_back(stageReportToJson(s));
  j["stages"] = st;
  j["total_time_s"] = r.total_time_s;
  return j;
}

void writeTrainReport(const TrainReport& r, const std::string& path) {
  std::ofstream out(path);
  if (!out) throw InputError(path + ": cannot write the training report");
  out << trainReportToJson(r).dump(2) << "\n";
  if (!out) throw InputError(path + ": write failed");
}

std::string trainReportSummary(const TrainReport& r) {
  std::ostringstream o;
  o << std::fixed;
  for (const auto& s : r.stages) {
    o << std::setprecision(0) << "  " << std::left << std::setw(6) << s.stage << std::right << " K=" << s.k << "  "
      << s.samples << " samples  " << (s.converged ? "converged" : "NOT converged") << " in " << s.iterations
      << " it  mean LL " << std::setprecision(3) << s.mean_log_likelihood << "  duration " << s.duration_s << " s  "
      << std::setprecision(2) << s.fit_time_s << " s fit\n";
    if (s.stage_code != 2)
      o << std::setprecision(3) << "         stiffness: cond " << s.stiffness_condition_number << ", rank "
        << s.stiffness_rank << ", residual RMS " << s.stiffness_residual_rms << " N, clamped " << s.stiffness_clamped
        << ";  force MAE " << s.force_mae << " N = " << std::setprecision(1) << s.force_mae_percent << " % of max "
        << std::setprecision(2) << s.force_max_abs << " N\n";
    else
      o << std::setprecision(4) << "         GMR velocity MAE " << s.velocity_mae << " m/s = " << std::setprecision(1)
        << s.velocity_mae_percent << " % of max |v_i| " << std::setprecision(3) << s.velocity_max_abs
        << " m/s (max speed " << s.max_speed << " m/s)\n";
  }
  return o.str();
}

}  // namespace cocarry::lfd
