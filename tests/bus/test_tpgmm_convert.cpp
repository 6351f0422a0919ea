// The TP carry model on the bus (tpgmm_model_t, bus/tpgmm_convert.hpp): an exact round trip through the wire and the
// guarded decode, and a clear error for every kind of malformed model.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "cocarry/bus/inbox.hpp"
#include "cocarry/bus/tpgmm_convert.hpp"
#include "cocarry/util/error.hpp"
#include "samples.hpp"

using namespace cocarry;

namespace {

/// K components, 2 frames, [x, y, dx, dy]; every number distinct so a swapped index would show.
learning::TpGmmModel carryModel(int k) {
  learning::TpGmmModel m;
  m.dim_names = {"x", "y", "dx", "dy"};
  m.dim_units = {"m", "m", "m/s", "m/s"};
  m.priors = Eigen::VectorXd::Constant(k, 1.0 / k);
  m.means.assign(k, {});
  m.covariances.assign(k, {});
  for (int c = 0; c < k; ++c)
    for (int f = 0; f < 2; ++f) {
      Eigen::Vector4d mu;
      mu << 0.1 * c + f, -0.3 * c - 0.01 * f, 0.05 + 0.001 * c, -0.02 * f;
      Eigen::Matrix4d a = Eigen::Matrix4d::Identity() * (0.01 + 0.001 * c);
      a(0, 1) = 0.002 + 0.0001 * f;
      a(2, 3) = 0.0005 * c;
      m.means[c].push_back(mu);
      m.covariances[c].push_back(a * a.transpose() + 1e-4 * Eigen::Matrix4d::Identity());  // SPD
    }
  m.inputs = {0, 1};
  m.outputs = {2, 3};
  m.stage = kStageCarry;
  m.version = 42;
  m.num_demonstrations = 5;
  m.mean_log_likelihood = -3.25;
  return m;
}

/// Encodes, decodes through the guarded path, converts: the model a controller would get, or the reason.
std::string throughTheWire(const tpgmm_model_t& g, learning::TpGmmModel* out = nullptr) {
  const auto bytes = test::encode(g);
  tpgmm_model_t back{};
  std::string why;
  bool decode_error = false;
  if (!bus::guardedDecode<tpgmm_model_t>(bytes.data(), bytes.size(), back, why, decode_error)) return why;
  try {
    learning::TpGmmModel m = bus::fromMessage(back);
    if (out) *out = m;
  } catch (const ModelError& e) {
    return e.what();
  }
  return {};
}

}  // namespace

TEST(TpGmmConvert, RoundTripThroughTheWireIsExact) {
  for (int k : {1, 6, static_cast<int>(tpgmm_model_t::MAX_COMPONENTS)}) {
    const learning::TpGmmModel m = carryModel(k);
    learning::TpGmmModel back;
    ASSERT_EQ(throughTheWire(bus::toMessage(m, 123), &back), "") << "K " << k;
    EXPECT_EQ(back.dim_names, m.dim_names);
    EXPECT_EQ(back.dim_units, m.dim_units);
    EXPECT_EQ(back.priors, m.priors);
    for (int c = 0; c < k; ++c)
      for (int f = 0; f < 2; ++f) {
        EXPECT_EQ(back.means[c][f], m.means[c][f]);
        EXPECT_EQ(back.covariances[c][f], m.covariances[c][f]);
      }
    EXPECT_EQ(back.inputs, m.inputs);
    EXPECT_EQ(back.outputs, m.outputs);
    EXPECT_EQ(back.stage, m.stage);
    EXPECT_EQ(back.version, m.version);
    EXPECT_EQ(back.num_demonstrations, m.num_demonstrations);
    EXPECT_EQ(back.mean_log_likelihood, m.mean_log_likelihood);
  }
}

TEST(TpGmmConvert, MalformedModelsGetAClearError) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const tpgmm_model_t good = bus::toMessage(carryModel(3), 1);
  const auto reason = [&](auto change) {
    tpgmm_model_t g = good;
    change(g);
    return throughTheWire(g);
  };
  const auto has = [](const std::string& s, const char* what) { return s.find(what) != std::string::npos; };
  // Rejected by the guarded decode (the Inbox):
  EXPECT_TRUE(has(reason([&](tpgmm_model_t& g) { g.means[1][0][2] = nan; }), "non-finite mean[2]"));
  EXPECT_TRUE(has(reason([&](tpgmm_model_t& g) { g.covariances[0][1][5] = nan; }), "non-finite covariance[5]"));
  EXPECT_TRUE(has(reason([&](tpgmm_model_t& g) { g.priors[15] = nan; }), "non-finite priors[15]"));
  EXPECT_TRUE(has(reason([&](tpgmm_model_t& g) { g.num_components = 0; }), "num_components"));
  EXPECT_TRUE(has(reason([&](tpgmm_model_t& g) { g.num_components = 17; }), "num_components"));
  EXPECT_TRUE(has(reason([&](tpgmm_model_t& g) { g.stage = 1; }), "CARRY"));
  EXPECT_TRUE(has(reason([&](tpgmm_model_t& g) { g.outputs[1] = 4; }), "index"));
  EXPECT_TRUE(has(reason([&](tpgmm_model_t& g) { g.version = -1; }), "version"));
  // Rejected by the conversion (ModelError naming the field):
  EXPECT_TRUE(has(reason([&](tpgmm_model_t& g) { g.priors[0] = 0.1; }), "prior"));
  EXPECT_TRUE(has(reason([&](tpgmm_model_t& g) { g.covariances[2][0][0] = -1.0; }), "covariance"));
  EXPECT_TRUE(has(reason([&](tpgmm_model_t& g) { g.outputs[0] = 0; }), "output"));  // input and output overlap
  // A truncated buffer is a decode error, not a model.
  auto bytes = test::encode(good);
  bytes.resize(bytes.size() - 8);
  tpgmm_model_t back{};
  std::string why;
  bool decode_error = false;
  EXPECT_FALSE(bus::guardedDecode<tpgmm_model_t>(bytes.data(), bytes.size(), back, why, decode_error));
  EXPECT_FALSE(why.empty());
  // What the message cannot carry is refused on the way out, saying why.
  learning::TpGmmModel three = carryModel(2);
  for (auto& c : three.means) c.push_back(c[0]);
  for (auto& c : three.covariances) c.push_back(c[0]);
  EXPECT_THROW(
      {
        try {
          bus::toMessage(three, 1);
        } catch (const ModelError& e) {
          EXPECT_TRUE(has(e.what(), "2 frames"));
          throw;
        }
      },
      ModelError);
  learning::TpGmmModel named = carryModel(2);
  named.dim_names[0] = "z";
  EXPECT_THROW(bus::toMessage(named, 1), ModelError);
  EXPECT_THROW(bus::toMessage(carryModel(tpgmm_model_t::MAX_COMPONENTS + 1), 1), ModelError);
}
