#include "cocarry/learning/tpgmm.hpp"

#include <cmath>
#include <fstream>
#include <string>

#include "cocarry/learning/model_io.hpp"

namespace cocarry::learning {
namespace {

[[noreturn]] void fail(const std::string& field, const std::string& msg) {
  throw ModelError("field '" + field + "': " + msg);
}

std::string idx(const std::string& f, size_t i) {
  return f + "[" + std::to_string(i) + "]";
}

void checkFrame(const TpFrame& f, Eigen::Index d, const std::string& what) {
  if (f.A.rows() != d || f.A.cols() != d || f.b.size() != d)
    throw InputError(what + ": frame is not of dimension " + std::to_string(d));
  if (!f.A.allFinite() || !f.b.allFinite()) throw InputError(what + ": frame has non-finite values");
}

// Frame j's Gaussians as a GmmModel (priors shared), the unit the model files are made of.
GmmModel frameModel(const TpGmmModel& m, int j) {
  GmmModel g;
  g.dim_names = m.dim_names;
  g.dim_units = m.dim_units;
  g.priors = m.priors;
  for (int i = 0; i < m.numComponents(); ++i) {
    g.means.push_back(m.means[static_cast<size_t>(i)][static_cast<size_t>(j)]);
    g.covariances.push_back(m.covariances[static_cast<size_t>(i)][static_cast<size_t>(j)]);
  }
  g.norm_offset = Eigen::VectorXd::Zero(m.dim());
  g.norm_scale = Eigen::VectorXd::Ones(m.dim());
  g.inputs = m.inputs;
  g.outputs = m.outputs;
  g.stage = m.stage;
  g.version = m.version;
  g.num_demonstrations = m.num_demonstrations;
  g.mean_log_likelihood = m.mean_log_likelihood;
  return g;
}

}  // namespace

TpFrame planarPoseFrame(const Eigen::Vector2d& p, double theta) {
  if (!p.allFinite() || !std::isfinite(theta)) throw InputError("planarPoseFrame: non-finite pose");
  TpFrame f;
  const double c = std::cos(theta), s = std::sin(theta);
  Eigen::Matrix2d r;
  r << c, -s, s, c;
  f.A = Eigen::MatrixXd::Zero(4, 4);
  f.A.topLeftCorner<2, 2>() = r;
  f.A.bottomRightCorner<2, 2>() = r;
  f.b = Eigen::VectorXd::Zero(4);
  f.b.head<2>() = p;
  return f;
}

Eigen::MatrixXd toFrame(const TpFrame& frame, const Eigen::MatrixXd& data) {
  checkFrame(frame, data.cols(), "toFrame");
  const Eigen::FullPivLU<Eigen::MatrixXd> lu(frame.A);
  if (!lu.isInvertible()) throw InputError("toFrame: singular frame matrix A");
  // Rows: X^T = (xi - b)^T A^-T, i.e. X = A^-1 (xi - b) per row.
  const Eigen::MatrixXd centred = data.rowwise() - frame.b.transpose();
  return lu.solve(centred.transpose()).transpose();
}

Eigen::MatrixXd fromFrame(const TpFrame& frame, const Eigen::MatrixXd& local) {
  checkFrame(frame, local.cols(), "fromFrame");
  return (local * frame.A.transpose()).rowwise() + frame.b.transpose();
}

Gaussian gaussianProduct(const std::vector<Eigen::VectorXd>& means, const std::vector<Eigen::MatrixXd>& covs) {
  if (means.empty() || means.size() != covs.size())
    throw InputError("gaussianProduct: need as many covariances as means, at least one");
  const Eigen::Index d = means[0].size();
  Eigen::MatrixXd lambda = Eigen::MatrixXd::Zero(d, d);  // sum of precisions
  Eigen::VectorXd eta = Eigen::VectorXd::Zero(d);        // sum of precision-weighted means
  for (size_t j = 0; j < means.size(); ++j) {
    if (means[j].size() != d || covs[j].rows() != d || covs[j].cols() != d)
      throw InputError("gaussianProduct: Gaussian " + std::to_string(j) + " is not of dimension " + std::to_string(d));
    const Eigen::LLT<Eigen::MatrixXd> llt(covs[j]);
    if (llt.info() != Eigen::Success)
      throw InputError("gaussianProduct: covariance " + std::to_string(j) + " is not positive definite");
    const Eigen::MatrixXd prec = llt.solve(Eigen::MatrixXd::Identity(d, d));
    lambda += prec;
    eta += prec * means[j];
  }
  const Eigen::LLT<Eigen::MatrixXd> llt(lambda);
  Gaussian g;
  g.cov = llt.solve(Eigen::MatrixXd::Identity(d, d));
  g.cov = 0.5 * (g.cov + g.cov.transpose()).eval();
  g.mean = llt.solve(eta);
  return g;
}

void TpGmmModel::validate() const {
  const int k = numComponents();
  const int d = dim();
  if (k < 1) fail("priors", "no components");
  if (d < 1) fail("dim_names", "no dimensions");
  if (static_cast<int>(dim_units.size()) != d) fail("dim_units", "size differs from dim_names");
  if (static_cast<int>(means.size()) != k) fail("means", "not one entry per component");
  if (static_cast<int>(covariances.size()) != k) fail("covariances", "not one entry per component");
  const int p = numFrames();
  if (p < 1) fail("means", "no frames");
  for (int j = 0; j < p; ++j) frameModel(*this, j).validate();  // sizes, priors, SPD, index sets
  for (size_t i = 0; i < static_cast<size_t>(k); ++i)
    if (static_cast<int>(means[i].size()) != p || static_cast<int>(covariances[i].size()) != p)
      fail(idx("means", i), "not " + std::to_string(p) + " frames");
}

Eigen::MatrixXd stackFrames(const std::vector<TpDemo>& demos) {
  if (demos.empty()) throw InputError("TP-GMM: no demonstrations");
  const Eigen::Index d = demos[0].data.cols();
  const size_t p = demos[0].frames.size();
  if (d < 1 || p < 1) throw InputError("TP-GMM: demonstrations need data columns and at least one frame");
  Eigen::Index n = 0;
  for (size_t i = 0; i < demos.size(); ++i) {
    if (demos[i].data.cols() != d)
      throw InputError("TP-GMM: demonstration " + std::to_string(i) + " has " + std::to_string(demos[i].data.cols()) +
                       " columns, the first has " + std::to_string(d));
    if (demos[i].frames.size() != p)
      throw InputError("TP-GMM: demonstration " + std::to_string(i) + " has " + std::to_string(demos[i].frames.size()) +
                       " frames, the first has " + std::to_string(p));
    if (!demos[i].data.allFinite())
      throw InputError("TP-GMM: demonstration " + std::to_string(i) + " has non-finite values");
    n += demos[i].data.rows();
  }
  Eigen::MatrixXd x(n, static_cast<Eigen::Index>(p) * d);
  Eigen::Index row = 0;
  for (const TpDemo& demo : demos) {
    for (size_t j = 0; j < p; ++j)
      x.block(row, static_cast<Eigen::Index>(j) * d, demo.data.rows(), d) = toFrame(demo.frames[j], demo.data);
    row += demo.data.rows();
  }
  return x;
}

TpGmmFitResult fitTpGmm(const std::vector<TpDemo>& demos, const TpGmmFitOptions& options,
                        const std::vector<std::string>& names, const std::vector<std::string>& units) {
  const Eigen::MatrixXd x = stackFrames(demos);
  const int d = static_cast<int>(demos[0].data.cols());
  const int p = static_cast<int>(demos[0].frames.size());
  if (!names.empty() && static_cast<int>(names.size()) != d)
    throw InputError("TP-GMM: " + std::to_string(names.size()) + " names for " + std::to_string(d) + " dims");
  if (!units.empty() && static_cast<int>(units.size()) != d)
    throw InputError("TP-GMM: " + std::to_string(units.size()) + " units for " + std::to_string(d) + " dims");
  if (!(options.min_variance >= 0) || !std::isfinite(options.min_variance))
    throw InputError("TP-GMM: min_variance must be finite and >= 0");
  GmmFitOptions fo = options.gmm;
  fo.covariance_blocks.clear();
  if (options.independent_frames) fo.covariance_blocks.assign(static_cast<size_t>(p), d);
  const GmmFitResult fit = fitGmm(x, fo);
  TpGmmFitResult out;
  out.status = fit.status;
  TpGmmModel& m = out.model;
  for (int i = 0; i < d; ++i) {
    m.dim_names.push_back(names.empty() ? "x" + std::to_string(i) : names[static_cast<size_t>(i)]);
    m.dim_units.push_back(units.empty() ? "" : units[static_cast<size_t>(i)]);
  }
  m.priors = fit.model.priors;
  for (int i = 0; i < fit.model.numComponents(); ++i) {
    std::vector<Eigen::VectorXd> mu;
    std::vector<Eigen::MatrixXd> cov;
    for (int j = 0; j < p; ++j) {
      mu.push_back(fit.model.means[static_cast<size_t>(i)].segment(j * d, d));
      Eigen::MatrixXd c = fit.model.covariances[static_cast<size_t>(i)].block(j * d, j * d, d, d);
      c = (0.5 * (c + c.transpose())).eval();
      c.diagonal().array() += options.min_variance;
      cov.push_back(c);
    }
    m.means.push_back(mu);
    m.covariances.push_back(cov);
  }
  m.num_demonstrations = static_cast<int>(demos.size());
  m.mean_log_likelihood = fit.status.mean_log_likelihood;
  m.validate();
  return out;
}

GmmModel tpGmmProduct(const TpGmmModel& model, const std::vector<TpFrame>& frames) {
  const int p = model.numFrames();
  const int d = model.dim();
  if (static_cast<int>(frames.size()) != p)
    throw InputError("TP-GMM product: " + std::to_string(frames.size()) + " frames for a model of " +
                     std::to_string(p));
  for (const TpFrame& f : frames) checkFrame(f, d, "TP-GMM product");
  GmmModel g = frameModel(model, 0);
  std::vector<Eigen::VectorXd> mu(static_cast<size_t>(p));
  std::vector<Eigen::MatrixXd> cov(static_cast<size_t>(p));
  for (int i = 0; i < model.numComponents(); ++i) {
    for (int j = 0; j < p; ++j) {
      const TpFrame& f = frames[static_cast<size_t>(j)];
      mu[static_cast<size_t>(j)] = f.A * model.means[static_cast<size_t>(i)][static_cast<size_t>(j)] + f.b;
      cov[static_cast<size_t>(j)] =
          f.A * model.covariances[static_cast<size_t>(i)][static_cast<size_t>(j)] * f.A.transpose();
    }
    const Gaussian prod = gaussianProduct(mu, cov);
    g.means[static_cast<size_t>(i)] = prod.mean;
    g.covariances[static_cast<size_t>(i)] = prod.cov;
  }
  g.validate();
  return g;
}

nlohmann::json tpModelToJson(const TpGmmModel& model) {
  model.validate();
  nlohmann::json j;
  j["format"] = kTpModelFormat;
  j["format_version"] = kTpModelFormatVersion;
  j["num_frames"] = model.numFrames();
  j["frames"] = nlohmann::json::array();
  for (int f = 0; f < model.numFrames(); ++f) j["frames"].push_back(modelToJson(frameModel(model, f)));
  return j;
}

TpGmmModel tpModelFromJson(const nlohmann::json& j) {
  if (!j.is_object()) fail("(root)", "expected an object");
  if (!j.contains("format") || j["format"] != kTpModelFormat)
    fail("format", std::string("expected \"") + kTpModelFormat + "\"");
  if (!j.contains("format_version") || !j["format_version"].is_number_integer() ||
      j["format_version"].get<int>() != kTpModelFormatVersion)
    fail("format_version", "expected " + std::to_string(kTpModelFormatVersion));
  if (!j.contains("frames") || !j["frames"].is_array() || j["frames"].empty())
    fail("frames", "expected a non-empty array");
  const auto& fr = j["frames"];
  std::vector<GmmModel> frames;
  for (size_t f = 0; f < fr.size(); ++f) {
    try {
      frames.push_back(modelFromJson(fr[f]));
    } catch (const ModelError& e) {
      throw ModelError(idx("frames", f) + ": " + e.what());
    }
  }
  TpGmmModel m;
  const GmmModel& g0 = frames[0];
  m.dim_names = g0.dim_names;
  m.dim_units = g0.dim_units;
  m.priors = g0.priors;
  m.inputs = g0.inputs;
  m.outputs = g0.outputs;
  m.stage = g0.stage;
  m.version = g0.version;
  m.num_demonstrations = g0.num_demonstrations;
  m.mean_log_likelihood = g0.mean_log_likelihood;
  for (size_t f = 1; f < frames.size(); ++f) {
    if (frames[f].dim() != g0.dim() || frames[f].numComponents() != g0.numComponents())
      fail(idx("frames", f), "dimension or component count differs from frames[0]");
    if ((frames[f].priors - g0.priors).cwiseAbs().maxCoeff() > 0.0)
      fail(idx("frames", f), "priors differ from frames[0] (the frames share one prior per component)");
  }
  for (int i = 0; i < g0.numComponents(); ++i) {
    std::vector<Eigen::VectorXd> mu;
    std::vector<Eigen::MatrixXd> cov;
    for (const GmmModel& g : frames) {
      mu.push_back(g.means[static_cast<size_t>(i)]);
      cov.push_back(g.covariances[static_cast<size_t>(i)]);
    }
    m.means.push_back(mu);
    m.covariances.push_back(cov);
  }
  m.validate();
  return m;
}

void saveTpModel(const TpGmmModel& model, const std::string& path) {
  const nlohmann::json j = tpModelToJson(model);
  std::ofstream out(path);
  if (!out) throw InputError(path + ": cannot open for writing");
  out << j.dump(2) << "\n";
  if (!out) throw InputError(path + ": write failed");
}

TpGmmModel loadTpModel(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open");
  nlohmann::json j;
  try {
    in >> j;
  } catch (const nlohmann::json::exception& e) {
    throw ModelError(path + ": not JSON: " + e.what());
  }
  try {
    return tpModelFromJson(j);
  } catch (const ModelError& e) {
    throw ModelError(path + ": " + e.what());
  }
}

}  // namespace cocarry::learning
