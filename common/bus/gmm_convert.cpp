#include "cocarry/bus/gmm_convert.hpp"

namespace cocarry::bus {

gmm_model_t toMessage(const learning::GmmModel& m, int64_t utime) {
  m.validate();
  gmm_model_t g;
  const int d = m.dim(), k = m.numComponents();
  g.utime = utime;
  g.version = m.version;
  g.stage = static_cast<int8_t>(m.stage);
  g.dim = d;
  g.num_components = k;
  g.dim_names = m.dim_names;
  g.dim_units = m.dim_units;
  g.dim_names.resize(d);
  g.dim_units.resize(d);
  g.priors.assign(m.priors.data(), m.priors.data() + k);
  g.means.resize(k);
  g.cov_size = d * d;
  g.covariances.resize(k);
  for (int c = 0; c < k; ++c) {
    g.means[c].assign(m.means[c].data(), m.means[c].data() + d);
    g.covariances[c].resize(d * d);
    for (int i = 0; i < d; ++i)
      for (int j = 0; j < d; ++j) g.covariances[c][i * d + j] = m.covariances[c](i, j);
  }
  g.num_stiffness = static_cast<int32_t>(m.stiffness.size());
  g.stiffness.assign(m.stiffness.data(), m.stiffness.data() + m.stiffness.size());
  g.num_inputs = static_cast<int32_t>(m.inputs.size());
  g.inputs.assign(m.inputs.begin(), m.inputs.end());
  g.num_outputs = static_cast<int32_t>(m.outputs.size());
  g.outputs.assign(m.outputs.begin(), m.outputs.end());
  g.norm_offset.assign(m.norm_offset.data(), m.norm_offset.data() + d);
  g.norm_scale.assign(m.norm_scale.data(), m.norm_scale.data() + d);
  for (int i = 0; i < 3; ++i) {
    g.target[i] = m.target[i];
    g.start[i] = m.start[i];
  }
  g.duration_s = m.duration_s;
  g.num_demonstrations = m.num_demonstrations;
  g.mean_log_likelihood = m.mean_log_likelihood;
  g.impedance_form = static_cast<int8_t>(m.impedance_form);
  g.anomaly_threshold = m.anomaly_threshold;
  g.anomaly_nll_threshold = m.anomaly_nll_threshold;
  for (int i = 0; i < 3; ++i) g.force_spread[i] = m.force_spread[i];
  return g;
}

learning::GmmModel fromMessage(const gmm_model_t& g) {
  learning::GmmModel m;
  const int d = g.dim, k = g.num_components;
  m.dim_names = g.dim_names;
  m.dim_units = g.dim_units;
  m.priors = Eigen::Map<const Eigen::VectorXd>(g.priors.data(), k);
  for (int c = 0; c < k; ++c) {
    m.means.push_back(Eigen::Map<const Eigen::VectorXd>(g.means[c].data(), d));
    Eigen::MatrixXd cov(d, d);
    for (int i = 0; i < d; ++i)
      for (int j = 0; j < d; ++j) cov(i, j) = g.covariances[c][i * d + j];
    m.covariances.push_back(cov);
  }
  m.norm_offset = Eigen::Map<const Eigen::VectorXd>(g.norm_offset.data(), d);
  m.norm_scale = Eigen::Map<const Eigen::VectorXd>(g.norm_scale.data(), d);
  m.stiffness = Eigen::Map<const Eigen::VectorXd>(g.stiffness.data(), g.num_stiffness);
  m.inputs.assign(g.inputs.begin(), g.inputs.end());
  m.outputs.assign(g.outputs.begin(), g.outputs.end());
  m.stage = g.stage;
  m.version = g.version;
  m.target = Eigen::Vector3d(g.target[0], g.target[1], g.target[2]);
  m.start = Eigen::Vector3d(g.start[0], g.start[1], g.start[2]);
  m.duration_s = g.duration_s;
  m.num_demonstrations = g.num_demonstrations;
  m.mean_log_likelihood = g.mean_log_likelihood;
  m.impedance_form = g.impedance_form;
  m.anomaly_threshold = g.anomaly_threshold;
  m.anomaly_nll_threshold = g.anomaly_nll_threshold;
  m.force_spread = Eigen::Vector3d(g.force_spread[0], g.force_spread[1], g.force_spread[2]);
  m.validate();
  return m;
}

}  // namespace cocarry::bus
