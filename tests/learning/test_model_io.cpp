#include <gtest/gtest.h>

#include <cstring>
#include <fstream>

#include "cocarry/learning/gmm.hpp"
#include "cocarry/learning/model_io.hpp"
#include "test_util.hpp"

namespace cocarry::learning {
namespace {

std::string tmp(const std::string& name) {
  return std::string(COCARRY_TEST_TMPDIR) + "/" + name;
}

bool bitEqual(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

void expectBitEqual(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  ASSERT_EQ(a.rows(), b.rows());
  ASSERT_EQ(a.cols(), b.cols());
  for (Eigen::Index i = 0; i < a.size(); ++i) EXPECT_TRUE(bitEqual(a(i), b(i))) << i << ": " << a(i) << " vs " << b(i);
}

GmmModel fittedModel() {
  Eigen::MatrixXd x =
      test::sampleMixture({Eigen::Vector3d(0.1, 0.0, 10.0), Eigen::Vector3d(0.3, 0.2, -5.0)},
                          {Eigen::Matrix3d::Identity() * 1e-3, Eigen::Matrix3d::Identity() * 2e-3}, {300, 200}, 77);
  GmmFitOptions o;
  o.num_components = 2;
  GmmModel m = fitGmm(x, o, {"z", "dz", "f_z"}, {"m", "m/s", "N"}).model;
  m.stiffness = Eigen::Vector2d(1.0 / 3.0, 1234.5678901234567);
  m.inputs = {0};
  m.outputs = {2};
  m.stage = kStageLift;
  m.version = 9007199254740993LL;
  m.target = Eigen::Vector3d(0.1, 0.2, 0.30000000000000004);
  m.duration_s = 3.25;
  m.num_demonstrations = 12;
  m.mean_log_likelihood = -1.2345678901234567;
  return m;
}

void writeFile(const std::string& path, const std::string& text) {
  std::ofstream(path) << text;
}

std::string loadError(const std::string& path) {
  try {
    loadModel(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(ModelIo, RoundTripIsBitExact) {
  const GmmModel m = fittedModel();
  const std::string path = tmp("roundtrip.json");
  saveModel(m, path);
  const GmmModel r = loadModel(path);
  EXPECT_EQ(r.dim_names, m.dim_names);
  EXPECT_EQ(r.dim_units, m.dim_units);
  expectBitEqual(r.priors, m.priors);
  for (size_t c = 0; c < 2; ++c) {
    expectBitEqual(r.means[c], m.means[c]);
    expectBitEqual(r.covariances[c], m.covariances[c]);
  }
  expectBitEqual(r.norm_offset, m.norm_offset);
  expectBitEqual(r.norm_scale, m.norm_scale);
  expectBitEqual(r.stiffness, m.stiffness);
  expectBitEqual(r.target, m.target);
  EXPECT_TRUE(bitEqual(r.mean_log_likelihood, m.mean_log_likelihood));
  EXPECT_EQ(r.inputs, m.inputs);
  EXPECT_EQ(r.outputs, m.outputs);
  EXPECT_EQ(r.stage, m.stage);
  EXPECT_EQ(r.version, m.version);
  EXPECT_EQ(r.num_demonstrations, 12);
  // Saving again produces the identical file.
  saveModel(r, tmp("roundtrip2.json"));
  std::ifstream a(path), b(tmp("roundtrip2.json"));
  const std::string sa((std::istreambuf_iterator<char>(a)), {}), sb((std::istreambuf_iterator<char>(b)), {});
  EXPECT_EQ(sa, sb);
  const nlohmann::json j = modelToJson(m);
  EXPECT_EQ(j["format"], "cocarry-gmm");
  EXPECT_EQ(j["format_version"], 1);
}

TEST(ModelIo, ValidationErrorsNameFileAndField) {
  const nlohmann::json good = modelToJson(fittedModel());
  const std::string path = tmp("bad.json");
  auto check = [&](nlohmann::json j, const std::string& field) {
    writeFile(path, j.dump());
    const std::string e = loadError(path);
    EXPECT_NE(e.find(path), std::string::npos) << e;
    EXPECT_NE(e.find("'" + field), std::string::npos) << field << " -> " << e;
  };
  nlohmann::json j = good;
  j["priors"][0] = j["priors"][0].get<double>() + 1e-6;
  check(j, "priors");
  j = good;
  j["covariances"][1][0][0] = -1.0;
  check(j, "covariances[1]");
  j = good;
  j["covariances"][0][0][1] = j["covariances"][0][0][1].get<double>() + 1.0;
  check(j, "covariances[0]");
  j = good;
  j["means"][1] = {1.0, 2.0};
  check(j, "means[1]");
  j = good;
  j["means"][0][1] = "x";
  check(j, "means[0][1]");
  j = good;
  j["format"] = "other";
  check(j, "format");
  j = good;
  j["format_version"] = 2;
  check(j, "format_version");
  j = good;
  j.erase("norm_scale");
  check(j, "norm_scale");
  j = good;
  j["norm_scale"][2] = 0.0;
  check(j, "norm_scale[2]");
  j = good;
  j["stiffness"] = {1.0, 2.0, 3.0};
  check(j, "stiffness");
  j = good;
  j["inputs"] = {5};
  check(j, "inputs[0]");
  j = good;
  j["outputs"] = {0};
  check(j, "outputs[0]");
  writeFile(path, "{ not json");
  EXPECT_NE(loadError(path).find(path), std::string::npos);
  EXPECT_NE(loadError(tmp("missing.json")).find("cannot open"), std::string::npos);
}

TEST(ModelIo, ValidateRejectsNonFinite) {
  GmmModel m = fittedModel();
  m.means[1](0) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(m.validate(), ModelError);
  EXPECT_THROW(saveModel(m, tmp("nan.json")), ModelError);
}

}  // namespace
}  // namespace cocarry::learning
