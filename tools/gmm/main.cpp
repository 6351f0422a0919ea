// cocarry-gmm: fit, score, regress and select (BIC) Gaussian mixture models from CSV files.
// Exit codes: 0 ok, 2 bad input (file, CSV, options, model), 1 internal error.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <limits>
#include <string>
#include <vector>

#include "cocarry/learning/csv.hpp"
#include "cocarry/learning/gmm.hpp"
#include "cocarry/learning/gmr.hpp"
#include "cocarry/learning/model_io.hpp"
#include "cocarry/learning/tpgmm.hpp"
#include "cocarry/util/parse.hpp"

namespace {

using namespace cocarry;
using namespace cocarry::learning;

std::vector<std::string> splitNames(const std::string& s, const std::string& what) {
  std::vector<std::string> out;
  for (const auto& f : splitString(s, ',')) {
    const std::string t = trim(f);
    if (t.empty()) throw InputError(what + ": empty name in '" + s + "'");
    out.push_back(t);
  }
  if (out.empty()) throw InputError(what + ": no names given");
  return out;
}

std::vector<int> modelDims(const GmmModel& m, const std::vector<std::string>& names, const std::string& model_path) {
  std::vector<int> out;
  for (const auto& n : names) {
    try {
      out.push_back(m.dimIndex(n));
    } catch (const ModelError& e) {
      throw InputError(model_path + ": " + e.what());
    }
  }
  return out;
}

struct FitArgs {
  std::string in, out, columns, units, inputs, outputs;
  GmmFitOptions fit;  // --k, --seed, --restarts, --max-iter, --tol, --reg: defaults are GmmFitOptions'
  int stage = kStageIdle;
  long long version = 0;
};

int runFit(const FitArgs& a) {
  const CsvTable t = readCsv(a.in);
  const std::vector<std::string> names = a.columns.empty() ? t.header : splitNames(a.columns, "--columns");
  const Eigen::MatrixXd data = t.select(t.columns(names));
  std::vector<std::string> units;
  if (!a.units.empty()) {
    units = splitString(a.units, ',');
    for (auto& u : units) u = trim(u);
    if (units.size() != names.size())
      throw InputError("--units: " + std::to_string(units.size()) + " units for " + std::to_string(names.size()) +
                       " columns");
  }
  const int k = a.fit.num_components;
  if (k > data.rows())
    throw InputError(a.in + ": --k " + std::to_string(k) + " is larger than the data supports (" +
                     std::to_string(data.rows()) + " rows)");
  GmmFitResult fit = fitGmm(data, a.fit, names, units);
  GmmModel& m = fit.model;
  m.stage = a.stage;
  m.version = a.version;
  if (!a.inputs.empty()) m.inputs = modelDims(m, splitNames(a.inputs, "--inputs"), a.in);
  if (!a.outputs.empty()) m.outputs = modelDims(m, splitNames(a.outputs, "--outputs"), a.in);
  saveModel(m, a.out);
  std::cerr << std::setprecision(6) << "cocarry-gmm fit: K=" << k << " N=" << data.rows() << " D=" << data.cols()
            << " mean log-likelihood " << fit.status.mean_log_likelihood << " nats/sample, "
            << (fit.status.converged ? "converged" : "NOT converged") << " after " << fit.status.iterations
            << " iterations (best of " << fit.status.restarts << " restarts) -> " << a.out << "\n";
  return 0;
}

int runScore(const std::string& model_path, const std::string& in) {
  const GmmModel m = loadModel(model_path);
  const CsvTable t = readCsv(in);
  const Eigen::MatrixXd data = t.select(t.columns(m.dim_names));
  std::cout << std::setprecision(std::numeric_limits<double>::max_digits10) << meanLogLikelihood(m, data) << "\n";
  return 0;
}

int regressModel(const GmmModel& m, const std::string& model_path, const std::string& in, const std::string& inputs,
                 const std::string& outputs, const std::string& out_path, bool with_cov) {
  const std::vector<std::string> in_names = splitNames(inputs, "--inputs");
  const std::vector<std::string> out_names = splitNames(outputs, "--outputs");
  Gmr gmr(m, modelDims(m, in_names, model_path), modelDims(m, out_names, model_path));
  const CsvTable t = readCsv(in);
  const Eigen::MatrixXd q = t.select(t.columns(in_names));
  const auto no = static_cast<Eigen::Index>(out_names.size());
  std::vector<std::string> header = out_names;
  if (with_cov)
    for (Eigen::Index a = 0; a < no; ++a)
      for (Eigen::Index b = a; b < no; ++b)
        header.push_back("cov_" + out_names[static_cast<size_t>(a)] + "_" + out_names[static_cast<size_t>(b)]);
  Eigen::MatrixXd res(q.rows(), static_cast<Eigen::Index>(header.size()));
  Eigen::VectorXd x(q.cols()), mean(no);
  Eigen::MatrixXd cov(no, no);
  long fallbacks = 0;
  for (Eigen::Index r = 0; r < q.rows(); ++r) {
    x = q.row(r).transpose();
    if (gmr.query(x, mean, cov).fallback) ++fallbacks;
    res.row(r).head(no) = mean.transpose();
    Eigen::Index c = no;
    if (with_cov)
      for (Eigen::Index a = 0; a < no; ++a)
        for (Eigen::Index b = a; b < no; ++b) res(r, c++) = cov(a, b);
  }
  if (out_path.empty()) {
    writeCsv(std::cout, header, res);
  } else {
    std::ofstream out(out_path);
    if (!out) throw InputError(out_path + ": cannot open for writing");
    writeCsv(out, header, res);
  }
  if (fallbacks > 0)
    std::cerr << "cocarry-gmm regress: " << fallbacks << " queries far from every component (nearest-component "
              << "fallback used)\n";
  return 0;
}

int runRegress(const std::string& model_path, const std::string& in, const std::string& inputs,
               const std::string& outputs, const std::string& out_path, bool with_cov) {
  return regressModel(loadModel(model_path), model_path, in, inputs, outputs, out_path, with_cov);
}

// Planar pose frames [x, y, heading] per demonstration (CSV columns demo, frame, x, y, heading; frame 0 = start,
// 1 = goal), or as text "x,y,heading;x,y,heading".
std::vector<TpFrame> parseFramesText(const std::string& s) {
  std::vector<TpFrame> out;
  for (const auto& part : splitString(s, ';')) {
    const auto f = splitString(part, ',');
    if (f.size() != 3) throw InputError("--frames: expected x,y,heading per frame, got '" + part + "'");
    out.push_back(
        planarPoseFrame(Eigen::Vector2d(parseDouble(trim(f[0]), "--frames x"), parseDouble(trim(f[1]), "--frames y")),
                        parseDouble(trim(f[2]), "--frames heading")));
  }
  if (out.empty()) throw InputError("--frames: no frames given");
  return out;
}

struct TpFitArgs {
  std::string in, out, columns = "x,y,dx,dy", units = "m,m,m/s,m/s", demo_column = "demo", frames, inputs = "x,y",
                       outputs = "dx,dy";
  TpGmmFitOptions fit;
  bool joint = false;
  int stage = kStageIdle;
  long long version = 0;
};

int runTpFit(TpFitArgs a) {
  const CsvTable t = readCsv(a.in);
  const std::vector<std::string> names = splitNames(a.columns, "--columns");
  if (names.size() != 4) throw InputError("--columns: a planar TP-GMM takes x, y, dx, dy (4 columns)");
  const Eigen::MatrixXd data = t.select(t.columns(names));
  const Eigen::VectorXd demo_id = t.select({t.column(a.demo_column)}).col(0);
  const CsvTable ft = readCsv(a.frames);
  const Eigen::MatrixXd fr = ft.select(ft.columns({"demo", "frame", "x", "y", "heading"}));
  std::vector<double> ids;
  for (Eigen::Index r = 0; r < demo_id.size(); ++r)
    if (std::find(ids.begin(), ids.end(), demo_id(r)) == ids.end()) ids.push_back(demo_id(r));
  std::vector<TpDemo> demos;
  for (const double id : ids) {
    TpDemo d;
    std::vector<Eigen::Index> rows;
    for (Eigen::Index r = 0; r < demo_id.size(); ++r)
      if (demo_id(r) == id) rows.push_back(r);
    d.data.resize(static_cast<Eigen::Index>(rows.size()), 4);
    for (size_t i = 0; i < rows.size(); ++i) d.data.row(static_cast<Eigen::Index>(i)) = data.row(rows[i]);
    std::vector<std::pair<double, TpFrame>> frames;
    for (Eigen::Index r = 0; r < fr.rows(); ++r)
      if (fr(r, 0) == id) frames.emplace_back(fr(r, 1), planarPoseFrame(Eigen::Vector2d(fr(r, 2), fr(r, 3)), fr(r, 4)));
    if (frames.empty()) throw InputError(a.frames + ": no frames for demo " + std::to_string(id));
    std::sort(frames.begin(), frames.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
    for (auto& f : frames) d.frames.push_back(f.second);
    demos.push_back(std::move(d));
  }
  std::vector<std::string> units = splitString(a.units, ',');
  for (auto& u : units) u = trim(u);
  a.fit.independent_frames = !a.joint;
  TpGmmFitResult fit = fitTpGmm(demos, a.fit, names, units);
  TpGmmModel& m = fit.model;
  m.stage = a.stage;
  m.version = a.version;
  const auto dimsOf = [&](const std::string& list, const std::string& what) {
    std::vector<int> out;
    for (const auto& n : splitNames(list, what)) {
      const auto it = std::find(names.begin(), names.end(), n);
      if (it == names.end()) throw InputError(what + ": '" + n + "' is not one of the --columns");
      out.push_back(static_cast<int>(it - names.begin()));
    }
    return out;
  };
  m.inputs = dimsOf(a.inputs, "--inputs");
  m.outputs = dimsOf(a.outputs, "--outputs");
  saveTpModel(m, a.out);
  std::cerr << std::setprecision(6) << "cocarry-gmm tp-fit: K=" << a.fit.gmm.num_components << " demos=" << demos.size()
            << " frames=" << m.numFrames() << " mean log-likelihood " << fit.status.mean_log_likelihood
            << " nats/sample (stacked), " << (fit.status.converged ? "converged" : "NOT converged") << " -> " << a.out
            << "\n";
  return 0;
}

int runTpRegress(const std::string& model_path, const std::string& frames, const std::string& in,
                 const std::string& inputs, const std::string& outputs, const std::string& out_path, bool with_cov) {
  const TpGmmModel tp = loadTpModel(model_path);
  return regressModel(tpGmmProduct(tp, parseFramesText(frames)), model_path, in, inputs, outputs, out_path, with_cov);
}

int runBic(const std::string& in, const std::string& columns, const std::string& range, const GmmFitOptions& o) {
  const auto parts = splitString(range, ':');
  if (parts.size() != 2) throw InputError("--k-range: expected MIN:MAX, got '" + range + "'");
  const long long kmin = parseInt(parts[0], "--k-range min");
  const long long kmax = parseInt(parts[1], "--k-range max");
  if (kmin < 1 || kmax < kmin) throw InputError("--k-range: need 1 <= MIN <= MAX, got '" + range + "'");
  const CsvTable t = readCsv(in);
  const std::vector<std::string> names = columns.empty() ? t.header : splitNames(columns, "--columns");
  const Eigen::MatrixXd data = t.select(t.columns(names));
  if (kmin > data.rows())
    throw InputError(in + ": --k-range min " + std::to_string(kmin) + " is larger than the data supports (" +
                     std::to_string(data.rows()) + " rows)");
  const BicResult r = bicSweep(data, static_cast<int>(kmin), static_cast<int>(kmax), o);
  std::cout << "k,bic,mean_log_likelihood,converged\n" << std::setprecision(10);
  for (const auto& e : r.entries)
    std::cout << e.k << "," << e.bic << "," << e.mean_log_likelihood << "," << (e.converged ? 1 : 0) << "\n";
  std::cout << "# best k = " << r.best_k << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"cocarry-gmm: Gaussian mixture models for cocarry (fit, score, regress, bic)"};
  app.require_subcommand(1);

  FitArgs fa;
  CLI::App* fit = app.add_subcommand("fit", "Fit a GMM by EM to CSV data (header row) and write a model file");
  fit->add_option("--in", fa.in, "input CSV with a header row")->required();
  fit->add_option("--k", fa.fit.num_components, "number of components")->required()->check(CLI::PositiveNumber);
  fit->add_option("--seed", fa.fit.seed, "random seed (std::mt19937_64)");
  fit->add_option("--columns", fa.columns, "comma-separated columns to use (default: all)");
  fit->add_option("--units", fa.units, "comma-separated units of the columns (stored in the model)");
  fit->add_option("--inputs", fa.inputs, "comma-separated input (position) dims stored in the model");
  fit->add_option("--outputs", fa.outputs, "comma-separated output (force/velocity) dims stored in the model");
  fit->add_option("--restarts", fa.fit.restarts, "number of k-means++/EM restarts")->check(CLI::PositiveNumber);
  fit->add_option("--max-iter", fa.fit.max_iterations, "EM iteration bound")->check(CLI::PositiveNumber);
  fit->add_option("--tol", fa.fit.tol, "convergence tolerance on the mean log-likelihood [nats/sample]");
  fit->add_option("--reg", fa.fit.reg_rel, "covariance regularisation relative to each dim's variance");
  fit->add_option("--stage", fa.stage, "stage code (0 none, 1 lift, 2 carry, 3 lower)")
      ->check(CLI::Range(static_cast<int>(kStageIdle), static_cast<int>(kStageLower)));
  fit->add_option("--version", fa.version, "model set version");
  fit->add_option("--out", fa.out, "output model file (JSON)")->required();

  std::string model_path, in, inputs, outputs, out_path, columns, range = "2:15";
  bool with_cov = false;
  GmmFitOptions bic;  // --seed, --restarts: defaults are GmmFitOptions'
  CLI::App* score = app.add_subcommand("score", "Print the mean log-likelihood per sample [nats] of CSV data");
  score->add_option("--model", model_path, "model file")->required();
  score->add_option("--in", in, "CSV with the model's dimension names as columns")->required();

  CLI::App* regress = app.add_subcommand("regress", "GMR: conditional mean of outputs given inputs");
  regress->add_option("--model", model_path, "model file")->required();
  regress->add_option("--in", in, "query CSV (must contain the input columns)")->required();
  regress->add_option("--inputs", inputs, "comma-separated input dims")->required();
  regress->add_option("--outputs", outputs, "comma-separated output dims")->required();
  regress->add_option("--out", out_path, "output CSV (default stdout)");
  regress->add_flag("--cov", with_cov, "also write the conditional covariance (upper triangle)");

  CLI::App* bicc = app.add_subcommand("bic", "BIC over a range of component counts");
  bicc->add_option("--in", in, "input CSV with a header row")->required();
  bicc->add_option("--k-range", range, "MIN:MAX component counts (default 2:15)");
  bicc->add_option("--columns", columns, "comma-separated columns to use (default: all)");
  bicc->add_option("--seed", bic.seed, "random seed");
  bicc->add_option("--restarts", bic.restarts, "restarts per fit")->check(CLI::PositiveNumber);

  TpFitArgs ta;
  CLI::App* tpfit = app.add_subcommand(
      "tp-fit", "Fit a task-parameterised GMM (start and goal pose frames) to planar carry demonstrations");
  tpfit->add_option("--in", ta.in, "CSV: the data columns and a demonstration id column")->required();
  tpfit->add_option("--frames", ta.frames, "CSV with columns demo,frame,x,y,heading (frame 0 start, 1 goal) [m, rad]")
      ->required();
  tpfit->add_option("--k", ta.fit.gmm.num_components, "number of components")->required()->check(CLI::PositiveNumber);
  tpfit->add_option("--columns", ta.columns, "data columns x,y,dx,dy (default x,y,dx,dy)");
  tpfit->add_option("--units", ta.units, "units of the columns (default m,m,m/s,m/s)");
  tpfit->add_option("--demo-column", ta.demo_column, "demonstration id column (default demo)");
  tpfit->add_option("--inputs", ta.inputs, "GMR inputs stored in the model (default x,y)");
  tpfit->add_option("--outputs", ta.outputs, "GMR outputs stored in the model (default dx,dy)");
  tpfit->add_option("--seed", ta.fit.gmm.seed, "random seed");
  tpfit->add_option("--restarts", ta.fit.gmm.restarts, "restarts")->check(CLI::PositiveNumber);
  tpfit->add_flag("--joint", ta.joint, "full joint-stacked covariances instead of independent frames");
  tpfit->add_option("--stage", ta.stage, "stage code")->check(CLI::Range(0, 3));
  tpfit->add_option("--version", ta.version, "model set version");
  tpfit->add_option("--out", ta.out, "output TP-GMM file (JSON)")->required();

  std::string tp_frames;
  CLI::App* tpreg =
      app.add_subcommand("tp-regress", "TP-GMM: GMR under given frames (product of the frames' Gaussians)");
  tpreg->add_option("--model", model_path, "TP-GMM file")->required();
  tpreg->add_option("--frames", tp_frames, "live frames \"x,y,heading;x,y,heading\" (start; goal) [m, rad]")
      ->required();
  tpreg->add_option("--in", in, "query CSV (must contain the input columns)")->required();
  tpreg->add_option("--inputs", inputs, "comma-separated input dims")->required();
  tpreg->add_option("--outputs", outputs, "comma-separated output dims")->required();
  tpreg->add_option("--out", out_path, "output CSV (default stdout)");
  tpreg->add_flag("--cov", with_cov, "also write the conditional covariance (upper triangle)");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }
  try {
    if (fit->parsed()) return runFit(fa);
    if (score->parsed()) return runScore(model_path, in);
    if (regress->parsed()) return runRegress(model_path, in, inputs, outputs, out_path, with_cov);
    if (bicc->parsed()) return runBic(in, columns, range, bic);
    if (tpfit->parsed()) return runTpFit(ta);
    if (tpreg->parsed()) return runTpRegress(model_path, tp_frames, in, inputs, outputs, out_path, with_cov);
  } catch (const std::invalid_argument& e) {
    std::cerr << "cocarry-gmm: error: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::exception& e) {
    const int rc = exitCodeFor(e);
    std::cerr << "cocarry-gmm: " << (rc == kExitBadInput ? "error: " : "internal error: ") << e.what() << "\n";
    return rc;
  }
  return kExitBadInput;
}
