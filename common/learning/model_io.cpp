#include "cocarry/learning/model_io.hpp"

#include <fstream>
#include <string>

namespace cocarry::learning {
namespace {

using nlohmann::json;

[[noreturn]] void fail(const std::string& field, const std::string& msg) {
  throw ModelError("field '" + field + "': " + msg);
}

const json& member(const json& j, const std::string& key) {
  const auto it = j.find(key);
  if (it == j.end()) fail(key, "missing");
  return *it;
}

double number(const json& v, const std::string& field) {
  if (!v.is_number()) fail(field, "expected a number, got " + std::string(v.type_name()));
  return v.get<double>();
}

long long integer(const json& v, const std::string& field) {
  if (!v.is_number_integer()) fail(field, "expected an integer, got " + std::string(v.type_name()));
  return v.get<long long>();
}

const json& array(const json& v, const std::string& field) {
  if (!v.is_array()) fail(field, "expected an array, got " + std::string(v.type_name()));
  return v;
}

Eigen::VectorXd vector(const json& v, const std::string& field, long long expected = -1) {
  array(v, field);
  if (expected >= 0 && static_cast<long long>(v.size()) != expected)
    fail(field, "expected " + std::to_string(expected) + " values, got " + std::to_string(v.size()));
  Eigen::VectorXd out(static_cast<Eigen::Index>(v.size()));
  for (size_t i = 0; i < v.size(); ++i)
    out(static_cast<Eigen::Index>(i)) = number(v[i], field + "[" + std::to_string(i) + "]");
  return out;
}

std::vector<std::string> strings(const json& v, const std::string& field) {
  array(v, field);
  std::vector<std::string> out;
  for (size_t i = 0; i < v.size(); ++i) {
    if (!v[i].is_string()) fail(field + "[" + std::to_string(i) + "]", "expected a string");
    out.push_back(v[i].get<std::string>());
  }
  return out;
}

std::vector<int> ints(const json& v, const std::string& field) {
  array(v, field);
  std::vector<int> out;
  for (size_t i = 0; i < v.size(); ++i)
    out.push_back(static_cast<int>(integer(v[i], field + "[" + std::to_string(i) + "]")));
  return out;
}

json toArray(const Eigen::VectorXd& v) {
  json a = json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(v(i));
  return a;
}

}  // namespace

json modelToJson(const GmmModel& model) {
  model.validate();
  json j;
  j["format"] = kModelFormat;
  j["format_version"] = kModelFormatVersion;
  j["stage"] = model.stage;
  j["version"] = model.version;
  j["impedance_form"] = model.impedance_form;
  j["dim"] = model.dim();
  j["num_components"] = model.numComponents();
  j["dim_names"] = model.dim_names;
  j["dim_units"] = model.dim_units;
  j["norm_offset"] = toArray(model.norm_offset);
  j["norm_scale"] = toArray(model.norm_scale);
  j["priors"] = toArray(model.priors);
  j["means"] = json::array();
  for (const auto& m : model.means) j["means"].push_back(toArray(m));
  j["covariances"] = json::array();  // row-major: covariances[k][row][col]
  for (const auto& c : model.covariances) {
    json rows = json::array();
    for (Eigen::Index r = 0; r < c.rows(); ++r) rows.push_back(toArray(c.row(r).transpose()));
    j["covariances"].push_back(rows);
  }
  j["stiffness"] = toArray(model.stiffness);
  j["inputs"] = model.inputs;
  j["outputs"] = model.outputs;
  j["target"] = toArray(model.target);
  j["start"] = toArray(model.start);
  j["duration_s"] = model.duration_s;
  j["num_demonstrations"] = model.num_demonstrations;
  j["mean_log_likelihood"] = model.mean_log_likelihood;
  j["anomaly_threshold"] = model.anomaly_threshold;
  j["anomaly_nll_threshold"] = model.anomaly_nll_threshold;
  j["force_spread"] = toArray(model.force_spread);
  return j;
}

GmmModel modelFromJson(const json& j) {
  if (!j.is_object()) fail("(root)", "expected a JSON object");
  const json& format = member(j, "format");
  if (!format.is_string() || format.get<std::string>() != kModelFormat)
    fail("format", std::string("expected \"") + kModelFormat + "\"");
  const long long fv = integer(member(j, "format_version"), "format_version");
  if (fv != kModelFormatVersion)
    fail("format_version", "unsupported version " + std::to_string(fv) + " (this build reads " +
                               std::to_string(kModelFormatVersion) + ")");
  GmmModel m;
  m.stage = static_cast<int>(integer(member(j, "stage"), "stage"));
  m.version = integer(member(j, "version"), "version");
  m.dim_names = strings(member(j, "dim_names"), "dim_names");
  m.dim_units = strings(member(j, "dim_units"), "dim_units");
  const long long d = integer(member(j, "dim"), "dim");
  const long long k = integer(member(j, "num_components"), "num_components");
  if (d < 1) fail("dim", "must be >= 1");
  if (k < 1) fail("num_components", "must be >= 1");
  m.norm_offset = vector(member(j, "norm_offset"), "norm_offset", d);
  m.norm_scale = vector(member(j, "norm_scale"), "norm_scale", d);
  m.priors = vector(member(j, "priors"), "priors", k);
  const json& means = array(member(j, "means"), "means");
  if (static_cast<long long>(means.size()) != k) fail("means", "expected " + std::to_string(k) + " means");
  for (size_t c = 0; c < means.size(); ++c) m.means.push_back(vector(means[c], "means[" + std::to_string(c) + "]", d));
  const json& covs = array(member(j, "covariances"), "covariances");
  if (static_cast<long long>(covs.size()) != k) fail("covariances", "expected " + std::to_string(k) + " covariances");
  for (size_t c = 0; c < covs.size(); ++c) {
    const std::string f = "covariances[" + std::to_string(c) + "]";
    array(covs[c], f);
    if (static_cast<long long>(covs[c].size()) != d) fail(f, "expected " + std::to_string(d) + " rows");
    Eigen::MatrixXd cov(d, d);
    for (size_t r = 0; r < covs[c].size(); ++r)
      cov.row(static_cast<Eigen::Index>(r)) = vector(covs[c][r], f + "[" + std::to_string(r) + "]", d).transpose();
    m.covariances.push_back(cov);
  }
  m.stiffness = vector(member(j, "stiffness"), "stiffness");
  m.inputs = ints(member(j, "inputs"), "inputs");
  m.outputs = ints(member(j, "outputs"), "outputs");
  if (j.contains("impedance_form")) m.impedance_form = static_cast<int>(integer(j["impedance_form"], "impedance_form"));
  if (j.contains("target")) m.target = vector(j["target"], "target", 3);
  if (j.contains("start")) m.start = vector(j["start"], "start", 3);
  if (j.contains("duration_s")) m.duration_s = number(j["duration_s"], "duration_s");
  if (j.contains("num_demonstrations"))
    m.num_demonstrations = static_cast<int>(integer(j["num_demonstrations"], "num_demonstrations"));
  if (j.contains("mean_log_likelihood"))
    m.mean_log_likelihood = number(j["mean_log_likelihood"], "mean_log_likelihood");
  if (j.contains("anomaly_threshold")) m.anomaly_threshold = number(j["anomaly_threshold"], "anomaly_threshold");
  if (j.contains("anomaly_nll_threshold"))
    m.anomaly_nll_threshold = number(j["anomaly_nll_threshold"], "anomaly_nll_threshold");
  if (j.contains("force_spread")) m.force_spread = vector(j["force_spread"], "force_spread", 3);
  m.validate();
  return m;
}

void saveModel(const GmmModel& model, const std::string& path) {
  json j;
  try {
    j = modelToJson(model);
  } catch (const ModelError& e) {
    throw ModelError(path + ": " + e.what());
  }
  std::ofstream out(path);
  if (!out) throw InputError(path + ": cannot open for writing");
  out << j.dump(2) << '\n';
  if (!out) throw InputError(path + ": write failed");
}

GmmModel loadModel(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open model file");
  json j;
  try {
    j = json::parse(in);
  } catch (const json::parse_error& e) {
    throw ModelError(path + ": not valid JSON: " + e.what());
  }
  try {
    return modelFromJson(j);
  } catch (const ModelError& e) {
    throw ModelError(path + ": " + e.what());
  }
}

}  // namespace cocarry::learning
