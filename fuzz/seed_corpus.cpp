// cocarry-fuzz-seed OUT_DIR: writes the seed corpus of every fuzz target into OUT_DIR/<target>/ (valid inputs of
// every kind and the nasty cases the guards exist for). Re-run after a message or file format changes:
//   build/bin/cocarry-fuzz-seed fuzz/corpus
// Files are named seed_<what>; inputs the fuzzer found are added by `-merge=1` runs (see RELIABILITY.md).
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <sstream>

#include "cocarry/util/paths.hpp"
#include "fault_messages.hpp"
#ifdef COCARRY_HAVE_LEARNING
#include "cocarry/bus/gmm_convert.hpp"
#include "cocarry/learning/model_io.hpp"
#endif

using namespace cocarry;
using namespace cocarry::faults;

namespace {

std::string g_dir;
int g_count = 0;

void put(const std::string& target, const std::string& name, const std::vector<uint8_t>& bytes) {
  const std::filesystem::path dir = std::filesystem::path(g_dir) / target;
  std::filesystem::create_directories(dir);
  std::ofstream f(dir / ("seed_" + name), std::ios::binary);
  f.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  ++g_count;
}
void putText(const std::string& target, const std::string& name, const std::string& text) {
  put(target, name, std::vector<uint8_t>(text.begin(), text.end()));
}

template <class T>
void messageSeeds(const std::string& tname, std::mt19937_64& rng) {
  T m = plausible<T>(rng);
  const auto b = encode(m);
  put("bus_decode", tname + "_valid", b);
  auto trunc = b;
  trunc.resize(b.size() / 2);
  put("bus_decode", tname + "_truncated", trunc);
  auto ext = b;
  ext.push_back(0x42);
  put("bus_decode", tname + "_extra_byte", ext);
  auto hash_only = b;
  hash_only.resize(8);
  put("bus_decode", tname + "_hash_only", hash_only);
  auto f = doubleFields(m);
  if (!f.empty()) {
    T n = m;
    *doubleFields(n)[0] = std::numeric_limits<double>::quiet_NaN();
    put("bus_decode", tname + "_nan", encode(n));
    T i = m;
    *doubleFields(i).back() = -std::numeric_limits<double>::infinity();
    put("bus_decode", tname + "_neg_inf", encode(i));
  }
  T neg = m;
  neg.utime = -1;
  put("bus_decode", tname + "_negative_utime", encode(neg));
}

template <class T>
void absurdSeeds(const std::string& tname, const T& m) {
  const auto b = encode(m);
  const auto offs = countOffsets(m);
  for (size_t k = 0; k < offs.size(); ++k)
    for (uint32_t v : {0x7fffffffu, 0xffffffffu, 0x80000000u}) {
      auto c = b;
      putI32(c, offs[k], v);
      std::ostringstream name;
      name << tname << "_count" << k << "_" << std::hex << v;
      put("bus_decode", name.str(), c);
      if (std::is_same_v<T, gmm_model_t>) put("gmm_model", name.str(), c);
    }
}

void gmmSeeds() {
  for (int8_t st = 1; st <= 3; ++st)
    put("gmm_model", "stage" + std::to_string(st) + "_valid", encode(stageModel(st, 7)));
  gmm_model_t g = stageModel(1, 8);
  g.num_stiffness = 0;
  g.stiffness.clear();
  put("gmm_model", "lift_no_stiffness", encode(g));
  g = stageModel(1, 8);
  g.outputs = {0};
  put("gmm_model", "lift_input_is_output", encode(g));
  g = stageModel(2, 8);
  g.covariances[0][0] = -1;
  put("gmm_model", "carry_not_pd", encode(g));
  g = stageModel(2, 8);
  g.covariances[0][1] = 0.3;
  put("gmm_model", "carry_not_symmetric", encode(g));
  g = stageModel(3, 8);
  g.priors = {0.2, 0.3};
  put("gmm_model", "lower_priors_0.5", encode(g));
  // Valid but extreme: tiny and huge covariances, far means (underflow / overflow in the weights and GMR).
  g = stageModel(1, 9);
  for (auto& c : g.covariances)
    for (int i = 0; i < 3; ++i) c[static_cast<size_t>(i * 4)] = 1e-300;
  put("gmm_model", "lift_tiny_covariance", encode(g));
  g = stageModel(2, 9);
  for (auto& c : g.covariances)
    for (int i = 0; i < 4; ++i) c[static_cast<size_t>(i * 5)] = 1e300;
  put("gmm_model", "carry_huge_covariance", encode(g));
  // Found by fuzz_gmm_model (before bus validation bounded variances and conditioning): variances 1e300 next to
  // a denormal one passed every check and made the carry GMR output NaN.
  g = stageModel(2, 9);
  g.covariances[1] = {1e300, 0, 0, 0, 0, 5.2e-315, 0, 0, 0, 0, 1e300, 0, 0, 0, 0, 1e300};
  put("gmm_model", "carry_ill_conditioned", encode(g));
  g = stageModel(3, 9);
  g.means[0] = {1e150, 0, -1e150};
  put("gmm_model", "lower_far_mean", encode(g));
  g = stageModel(2, 9);
  g.num_components = 1;
  g.priors = {1.0};
  g.means.resize(1);
  g.covariances.resize(1);
  put("gmm_model", "carry_one_component", encode(g));
  g = stageModel(1, 9);
  g.duration_s = 1e-300;
  put("gmm_model", "lift_tiny_duration", encode(g));
  for (int8_t st = 1; st <= 3; ++st) put("bus_decode", "gmm_stage" + std::to_string(st), encode(stageModel(st, 3)));
}

void jsonSeeds() {
#ifdef COCARRY_HAVE_LEARNING
  for (int8_t st = 1; st <= 3; ++st) {
    const learning::GmmModel m = bus::fromMessage(stageModel(st, 5));
    putText("model_json", "stage" + std::to_string(st) + "_valid.json", learning::modelToJson(m).dump(1));
  }
  nlohmann::json j = learning::modelToJson(bus::fromMessage(stageModel(1, 5)));
  nlohmann::json k = j;
  k.erase("priors");
  putText("model_json", "missing_priors.json", k.dump());
  k = j;
  k["priors"] = "0.5,0.5";
  putText("model_json", "priors_string.json", k.dump());
  k = j;
  k["dim"] = 1e9;
  putText("model_json", "dim_huge.json", k.dump());
  k = j;
  k["num_components"] = -1;
  putText("model_json", "k_negative.json", k.dump());
  k = j;
  k["format_version"] = 99;
  putText("model_json", "future_format.json", k.dump());
  k = j;
  k["inputs"] = nlohmann::json::array({0.5});
  putText("model_json", "input_not_int.json", k.dump());
  k = j;
  k["means"][0] = nlohmann::json::object();
  putText("model_json", "mean_object.json", k.dump());
  k = j;
  k["inputs"] = nlohmann::json::array({9223372036854775807LL});
  putText("model_json", "input_int64_max.json", k.dump());
#endif
  putText("model_json", "empty_object.json", "{}");
  putText("model_json", "not_json.json", "format: cocarry-gmm");
  putText("model_json", "nan_literal.json", "{\"format\":\"cocarry-gmm\",\"format_version\":1,\"priors\":[NaN]}");
  putText("model_json", "deep_nesting.json", std::string(20000, '[') + std::string(20000, ']'));
  putText("model_json", "number_1e999.json", "{\"format\":\"cocarry-gmm\",\"format_version\":1,\"dim\":1e999}");
}

void scenarioSeeds() {
  const std::string path = builtConfigDir() + "/scenario_default.yaml";
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string def = ss.str();
  putText("scenario", "default.yaml", def);
  putText("scenario", "empty.yaml", "");
  putText("scenario", "plant_dt_only.yaml", "plant:\n  dt: 0.002\n");
  putText("scenario", "unknown_key.yaml", "plant:\n  dtt: 0.001\n");
  putText("scenario", "nan.yaml", "plant:\n  dt: .nan\n");
  putText("scenario", "inf.yaml", "plant:\n  gravity: .inf\n");
  putText("scenario", "negative_payload.yaml", "experiment:\n  payloads_kg: [-1]\n");
  putText("scenario", "mass_string.yaml", "object:\n  length: heavy\n");
  putText("scenario", "list_for_scalar.yaml", "plant:\n  dt: [1, 2]\n");
  putText("scenario", "map_key.yaml", "? [a, b]\n: 1\n");
  putText("scenario", "q_init_short.yaml", "plant:\n  q_init_deg: [0, 0, 0]\n");
  putText("scenario", "seed_huge.yaml", "plant:\n  noise_seed: 99999999999999999999999\n");
  putText("scenario", "solver_bad.yaml", "plant:\n  solver: magic\n");
  putText("scenario", "tab_indent.yaml", "plant:\n\tdt: 0.001\n");
  putText("scenario", "deep_nesting.yaml", std::string(5000, '[') + std::string(5000, ']'));
  // Billion laughs: aliases expanding exponentially (under an unknown key, whose value the error message shows).
  std::string lol = "a: &a [x, x, x, x, x, x, x, x, x]\n";
  std::string prev = "a";
  for (int i = 0; i < 8; ++i) {
    const std::string name(1, static_cast<char>('b' + i));
    lol += name + ": &" + name + " [*" + prev + ", *" + prev + ", *" + prev + ", *" + prev + ", *" + prev + ", *" +
           prev + ", *" + prev + ", *" + prev + ", *" + prev + "]\n";
    prev = name;
  }
  putText("scenario", "billion_laughs.yaml", lol);
  putText("scenario", "urdf_missing.yaml", "plant:\n  urdf: no_such.urdf\n");
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: cocarry-fuzz-seed OUT_DIR (e.g. fuzz/corpus)" << std::endl;
    return 2;
  }
  g_dir = argv[1];
  std::mt19937_64 rng(12345);
  messageSeeds<robot_state_t>("state", rng);
  messageSeeds<robot_command_t>("command", rng);
  messageSeeds<wrench_estimate_t>("wrench", rng);
  messageSeeds<ft_sensor_t>("ft", rng);
  messageSeeds<ground_truth_t>("truth", rng);
  messageSeeds<gmm_model_t>("gmm", rng);
  messageSeeds<task_status_t>("status", rng);
  messageSeeds<fault_t>("fault", rng);
  messageSeeds<health_t>("health", rng);
  messageSeeds<controller_mode_t>("mode", rng);
  messageSeeds<sim_control_t>("simctl", rng);
  absurdSeeds("gmm", stageModel(2, 1));
  absurdSeeds("fault", plausible<fault_t>(rng));
  absurdSeeds("health", plausible<health_t>(rng));
  put("bus_decode", "empty", {});
  std::vector<uint8_t> rnd(333);
  for (auto& x : rnd) x = static_cast<uint8_t>(rng());
  put("bus_decode", "random_333", rnd);
  gmmSeeds();
  jsonSeeds();
  scenarioSeeds();
  std::cout << "cocarry-fuzz-seed: wrote " << g_count << " files under " << g_dir << std::endl;
  return 0;
}
