#include "cocarry/bus/tpgmm_convert.hpp"

#include <string>

#include "cocarry/util/error.hpp"

namespace cocarry::bus {

namespace {
constexpr int kDim = tpgmm_model_t::DIM, kFrames = tpgmm_model_t::NUM_FRAMES;
const std::vector<std::string> kNames = {"x", "y", "dx", "dy"};
const std::vector<std::string> kUnits = {"m", "m", "m/s", "m/s"};

void indexSet(const int32_t (&a)[2], const char* name) {
  for (int32_t v : a)
    if (v < 0 || v >= kDim) throw ModelError(std::string("tpgmm_model_t ") + name + " index outside 0..3");
}
}  // namespace

tpgmm_model_t toMessage(const learning::TpGmmModel& m, int64_t utime) {
  m.validate();
  const int k = m.numComponents();
  if (m.dim_names != kNames || m.dim_units != kUnits)
    throw ModelError("tpgmm_model_t carries planar carry models only: dims x, y, dx, dy in m, m, m/s, m/s");
  if (m.numFrames() != kFrames)
    throw ModelError("tpgmm_model_t carries 2 frames (start, goal), got " + std::to_string(m.numFrames()));
  if (k > tpgmm_model_t::MAX_COMPONENTS)
    throw ModelError("tpgmm_model_t carries at most " + std::to_string(tpgmm_model_t::MAX_COMPONENTS) +
                     " components, got " + std::to_string(k));
  if (m.inputs.size() != 2 || m.outputs.size() != 2)
    throw ModelError("tpgmm_model_t carries 2 GMR inputs and 2 outputs");
  if (m.stage != kStageCarry) throw ModelError("tpgmm_model_t carries the carry stage only");
  tpgmm_model_t g{};
  g.utime = utime;
  g.version = m.version;
  g.stage = static_cast<int8_t>(m.stage);
  g.num_components = k;
  for (int c = 0; c < k; ++c) {
    g.priors[c] = m.priors[c];
    for (int f = 0; f < kFrames; ++f)
      for (int i = 0; i < kDim; ++i) {
        g.means[c][f][i] = m.means[c][f][i];
        for (int j = 0; j < kDim; ++j) g.covariances[c][f][i * kDim + j] = m.covariances[c][f](i, j);
      }
  }
  for (int i = 0; i < 2; ++i) {
    g.inputs[i] = m.inputs[i];
    g.outputs[i] = m.outputs[i];
  }
  g.num_demonstrations = m.num_demonstrations;
  g.mean_log_likelihood = m.mean_log_likelihood;
  return g;
}

learning::TpGmmModel fromMessage(const tpgmm_model_t& g) {
  const int k = g.num_components;
  if (k < 1 || k > tpgmm_model_t::MAX_COMPONENTS)
    throw ModelError("tpgmm_model_t num_components " + std::to_string(k) + " outside 1.." +
                     std::to_string(tpgmm_model_t::MAX_COMPONENTS));
  if (g.stage != kStageCarry) throw ModelError("tpgmm_model_t stage " + std::to_string(g.stage) + " is not CARRY");
  indexSet(g.inputs, "inputs");
  indexSet(g.outputs, "outputs");
  learning::TpGmmModel m;
  m.dim_names = kNames;
  m.dim_units = kUnits;
  m.priors.resize(k);
  m.means.assign(k, std::vector<Eigen::VectorXd>(kFrames, Eigen::VectorXd(kDim)));
  m.covariances.assign(k, std::vector<Eigen::MatrixXd>(kFrames, Eigen::MatrixXd(kDim, kDim)));
  for (int c = 0; c < k; ++c) {
    m.priors[c] = g.priors[c];
    for (int f = 0; f < kFrames; ++f)
      for (int i = 0; i < kDim; ++i) {
        m.means[c][f][i] = g.means[c][f][i];
        for (int j = 0; j < kDim; ++j) m.covariances[c][f](i, j) = g.covariances[c][f][i * kDim + j];
      }
  }
  m.inputs.assign(g.inputs, g.inputs + 2);
  m.outputs.assign(g.outputs, g.outputs + 2);
  m.stage = g.stage;
  m.version = g.version;
  m.num_demonstrations = g.num_demonstrations;
  m.mean_log_likelihood = g.mean_log_likelihood;
  m.validate();  // priors sum to 1, covariances SPD, index sets disjoint: ModelError naming the field
  return m;
}

}  // namespace cocarry::bus
