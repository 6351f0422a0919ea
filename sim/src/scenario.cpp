#include "cocarry/sim/scenario.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>

#include "cocarry/util/parse.hpp"
#include "cocarry/util/paths.hpp"

namespace cocarry::sim {
namespace {

constexpr double kDeg = M_PI / 180.0;

std::string show(const YAML::Node& n) {
  if (n.IsScalar()) return n.Scalar();
  YAML::Emitter e;
  e << YAML::Flow << n;
  return e.c_str();
}

std::string scalar(const YAML::Node& n, const std::string& key) {
  if (!n.IsScalar()) throw InputError(key + ": expected a single value, got '" + show(n) + "'");
  return n.Scalar();
}
double number(const YAML::Node& n, const std::string& key) {
  return parseDouble(scalar(n, key), key);
}
int integer(const YAML::Node& n, const std::string& key, long long lo, long long hi) {
  const long long v = parseInt(scalar(n, key), key);
  if (v < lo || v > hi)
    throw InputError(key + ": " + std::to_string(v) + " must be in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                     "]");
  return static_cast<int>(v);
}
std::uint64_t seed(const YAML::Node& n, const std::string& key) {
  const std::string t = trim(scalar(n, key));
  const std::string bad = key + ": '" + t + "' is not a seed (an integer in [0, 2^64))";
  if (t.empty() || t.find_first_not_of("0123456789") != std::string::npos || t.size() > 20) throw InputError(bad);
  try {
    return std::stoull(t);
  } catch (const std::exception&) {
    throw InputError(bad);
  }
}
std::vector<double> numbers(const YAML::Node& n, const std::string& key, int expected) {
  if (!n.IsSequence()) throw InputError(key + ": expected a list, got '" + show(n) + "'");
  if (expected >= 0 && static_cast<int>(n.size()) != expected)
    throw InputError(key + ": expected " + std::to_string(expected) + " values, got " + std::to_string(n.size()) +
                     " ('" + show(n) + "')");
  std::vector<double> out;
  for (std::size_t i = 0; i < n.size(); ++i) out.push_back(number(n[i], key + "[" + std::to_string(i) + "]"));
  return out;
}

using Setter = std::function<void(const YAML::Node&, const std::string&)>;

void readMap(const YAML::Node& node, const std::string& prefix, const std::map<std::string, Setter>& keys) {
  if (!node.IsMap()) throw InputError(prefix + ": expected a map of keys, got '" + show(node) + "'");
  for (const auto& kv : node) {
    const std::string name = kv.first.as<std::string>();
    const std::string key = prefix.empty() ? name : prefix + "." + name;
    const auto it = keys.find(name);
    if (it == keys.end()) throw InputError("unknown key '" + key + "' (value '" + show(kv.second) + "')");
    it->second(kv.second, key);
  }
}

Scenario parseNode(const YAML::Node& root, const std::string& base_dir) {
  Scenario s;
  PlantConfig& p = s.plant;
  auto num = [](double& target) {
    return Setter([&target](const YAML::Node& n, const std::string& k) { target = number(n, k); });
  };

  const std::map<std::string, Setter> plant_keys = {
      {"urdf",
       [&](const YAML::Node& n, const std::string& k) {
         const std::string v = trim(scalar(n, k));
         if (v.empty()) {
           p.urdf = defaultUrdfPath();
         } else {
           std::filesystem::path path(v);
           if (path.is_relative() && !base_dir.empty()) path = std::filesystem::path(base_dir) / path;
           p.urdf = path.lexically_normal().string();
         }
       }},
      {"dt", num(p.dt)},
      {"solver",
       [&](const YAML::Node& n, const std::string& k) {
         const std::string v = trim(scalar(n, k));
         if (v == "dantzig")
           p.solver = SolverType::Dantzig;
         else if (v == "pgs")
           p.solver = SolverType::PGS;
         else
           throw InputError(k + ": '" + v + "' is not a solver (dantzig or pgs)");
       }},
      {"solver_iterations",
       [&](const YAML::Node& n, const std::string& k) { p.solver_iterations = integer(n, k, 1, 10000); }},
      {"q_init_deg",
       [&](const YAML::Node& n, const std::string& k) {
         const auto v = numbers(n, k, kNumInputs);
         for (int i = 0; i < kNumInputs; ++i) p.q_init[i] = v[i] * kDeg;
       }},
      {"pose_init",
       [&](const YAML::Node& n, const std::string& k) {
         double yaw_deg = p.pose_init.yaw / kDeg;
         readMap(n, k, {{"x", num(p.pose_init.x)}, {"y", num(p.pose_init.y)}, {"yaw_deg", num(yaw_deg)}});
         p.pose_init.yaw = yaw_deg * kDeg;
       }},
      {"hold_kp", num(p.hold_kp)},
      {"max_wheel_accel", num(p.max_wheel_accel)},
      {"ft_force_noise", num(p.ft_force_noise)},
      {"ft_torque_noise", num(p.ft_torque_noise)},
      {"handle_force_noise", num(p.handle_force_noise)},
      {"pivot_encoder_noise", num(p.pivot_encoder_noise)},
      {"noise_seed", [&](const YAML::Node& n, const std::string& k) { p.seed = seed(n, k); }},
      {"platform_motor_force", num(p.platform_motor_force)},
      {"gravity", num(p.gravity)},
  };
  const std::map<std::string, Setter> object_keys = {
      {"length", num(p.object.length)},
      {"width", num(p.object.width)},
      {"height", num(p.object.height)},
      {"payload_size", num(p.object.payload_size)},
      {"grasp",
       [&](const YAML::Node& n, const std::string& k) {
         const std::string v = trim(scalar(n, k));
         if (v == "pivot")
           p.object.pivot_grasp = true;
         else if (v == "rigid")
           p.object.pivot_grasp = false;
         else
           throw InputError(k + ": '" + v + "' is not a grasp (pivot or rigid)");
       }},
  };
  ScriptConfig& sc = p.script;
  const std::map<std::string, Setter> script_keys = {
      {"start_delay", num(sc.start_delay)},
      {"lift_height", num(sc.lift_height)},
      {"carry_dx", num(sc.carry_dx)},
      {"carry_dy", num(sc.carry_dy)},
      {"place_dz", num(sc.place_dz)},
      {"lift_duration", num(sc.lift_duration)},
      {"carry_duration", num(sc.carry_duration)},
      {"lower_duration", num(sc.lower_duration)},
      {"pause", num(sc.pause)},
  };
  PeopleConfig& pc = p.people;
  const std::map<std::string, Setter> people_keys = {
      {"user_stiffness", num(pc.user_stiffness)},
      {"user_damping", num(pc.user_damping)},
      {"user_weight_share", num(pc.user_weight_share)},
      {"demonstrator_stiffness", num(pc.demonstrator_stiffness)},
      {"demonstrator_damping", num(pc.demonstrator_damping)},
      {"timing_variation", num(pc.timing_variation)},
      {"path_variation", num(pc.path_variation)},
      {"gain_variation", num(pc.gain_variation)},
      {"user_follow_delay", num(pc.user_follow_delay)},
      {"regrasp_peak_rate", num(pc.regrasp_peak_rate)},
      {"seen_rise_m", num(pc.seen_rise_m)},
      {"seen_move_m", num(pc.seen_move_m)},
      {"seen_drop_m", num(pc.seen_drop_m)},
      {"walk_on_step_m", num(pc.walk_on_step_m)},
      {"walk_on_dir_speed", num(pc.walk_on_dir_speed)},
  };
  ExperimentConfig& ex = s.experiment;
  const std::map<std::string, Setter> experiment_keys = {
      {"payloads_kg", [&](const YAML::Node& n, const std::string& k) { ex.payloads_kg = numbers(n, k, -1); }},
      {"demonstrations",
       [&](const YAML::Node& n, const std::string& k) { ex.demonstrations = integer(n, k, 1, 1000); }},
      {"demonstration_seed", [&](const YAML::Node& n, const std::string& k) { ex.demonstration_seed = seed(n, k); }},
      {"demonstration_goals",
       [&](const YAML::Node& n, const std::string& k) {
         ex.demonstration_goals.clear();
         if (n.IsNull()) return;
         if (!n.IsSequence()) throw InputError(k + ": expected a list of [dx, dy, dz], got '" + show(n) + "'");
         for (std::size_t i = 0; i < n.size(); ++i) {
           const auto v = numbers(n[i], k + "[" + std::to_string(i) + "]", 3);
           ex.demonstration_goals.push_back({v[0], v[1], v[2]});
         }
       }},
  };
  const auto section = [](const std::map<std::string, Setter>& keys) {
    return Setter([&keys](const YAML::Node& n, const std::string& k) { readMap(n, k, keys); });
  };
  // partner: a list of behaviours, each a map (people.hpp PartnerBehaviour).
  const Setter partner_list = [&](const YAML::Node& n, const std::string& k) {
    if (n.IsNull()) return;
    if (!n.IsSequence()) throw InputError(k + ": expected a list of behaviours, got '" + show(n) + "'");
    for (std::size_t i = 0; i < n.size(); ++i) {
      const std::string key = k + "[" + std::to_string(i) + "]";
      PartnerBehaviour b;
      bool have_kind = false;
      readMap(n[i], key,
              {{"kind",
                [&](const YAML::Node& v, const std::string& kk) {
                  b.kind = partnerKindFromName(trim(scalar(v, kk)), kk);
                  have_kind = true;
                }},
               {"stage",
                [&](const YAML::Node& v, const std::string& kk) {
                  const std::string name = trim(scalar(v, kk));
                  const int st = stageFromName(name);
                  if (st != kStageLift && st != kStageCarry && st != kStageLower)
                    throw InputError(kk + ": '" + name + "' is not a stage (lift, carry or lower)");
                  b.stage = st;
                }},
               {"at_s", num(b.at_s)},
               {"timing", [&](const YAML::Node& v,
                              const std::string& kk) { b.timing = partnerTimingFromName(trim(scalar(v, kk)), kk); }},
               {"duration_s", num(b.duration_s)},
               {"pace", num(b.pace)},
               {"curvature", num(b.curvature)},
               {"regrasp_after_s", num(b.regrasp_after_s)},
               {"force_n", num(b.force_n)},
               {"direction",
                [&](const YAML::Node& v, const std::string& kk) {
                  const auto d = numbers(v, kk, 3);
                  b.direction = Eigen::Vector3d(d[0], d[1], d[2]);
                }},
               {"ramp_s", num(b.ramp_s)},
               {"resume_s", num(b.resume_s)},
               {"jitter_s", num(b.jitter_s)},
               {"seed", [&](const YAML::Node& v, const std::string& kk) { b.seed = seed(v, kk); }}});
      if (!have_kind) throw InputError(key + ".kind: missing (lead, stop, release, impulse or push)");
      b.validate(key);
      p.partner.behaviours.push_back(b);
    }
  };
  if (root.IsNull()) throw InputError("empty scenario");
  readMap(root, "",
          {{"partner", partner_list},
           {"plant", section(plant_keys)},
           {"object", section(object_keys)},
           {"script", section(script_keys)},
           {"people", section(people_keys)},
           {"experiment", section(experiment_keys)}});
  s.validate();
  return s;
}

}  // namespace

void ExperimentConfig::validate() const {
  if (payloads_kg.empty()) throw InputError("experiment.payloads_kg: empty list");
  for (std::size_t i = 0; i < payloads_kg.size(); ++i) {
    const double m = payloads_kg[i];
    if (!std::isfinite(m) || m < 0 || m > kMaxObjectMass) {
      std::ostringstream why;
      why << "experiment.payloads_kg[" << i << "]: " << std::to_string(m) << " kg must be in [0, " << kMaxObjectMass
          << "]";
      throw InputError(why.str());
    }
  }
  if (demonstrations < 1 || demonstrations > 1000)
    throw InputError("experiment.demonstrations: " + std::to_string(demonstrations) + " must be in [1, 1000]");
  for (std::size_t i = 0; i < demonstration_goals.size(); ++i) {
    const auto& g = demonstration_goals[i];
    const std::string key = "experiment.demonstration_goals[" + std::to_string(i) + "]";
    // The same ranges as the script's carry_dx, carry_dy and place_dz, which each goal becomes.
    if (!std::isfinite(g[0]) || !std::isfinite(g[1]) || std::abs(g[0]) > 10 || std::abs(g[1]) > 10)
      throw InputError(key + ": dx, dy must be finite and within +-10 m");
    if (!std::isfinite(g[2]) || std::abs(g[2]) > 0.1)
      throw InputError(key + ": dz " + std::to_string(g[2]) + " m must be within +-0.1 m of the start height");
  }
}

ScriptConfig ExperimentConfig::scriptToGoal(const ScriptConfig& script, int demo) const {
  ScriptConfig s = script;
  if (demonstration_goals.empty()) return s;
  const auto& g = demonstration_goals[static_cast<std::size_t>(demo - 1) % demonstration_goals.size()];
  s.carry_dx = g[0];
  s.carry_dy = g[1];
  s.place_dz = g[2];
  s.validate();
  return s;
}

void Scenario::validate() const {
  plant.validate();
  experiment.validate();
}

std::string defaultScenarioPath() {
  return builtConfigDir() + "/scenario_default.yaml";
}

Scenario parseScenario(const std::string& yaml_text, const std::string& source, const std::string& base_dir) {
  try {
    return parseNode(YAML::Load(yaml_text), base_dir);
  } catch (const YAML::Exception& e) {
    throw InputError("scenario '" + source + "': not valid YAML: " + e.what());
  } catch (const InputError& e) {
    throw InputError("scenario '" + source + "': " + e.what());
  }
}

Scenario loadScenario(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError("scenario '" + path + "': cannot open the file");
  std::stringstream text;
  text << in.rdbuf();
  return parseScenario(text.str(), path, std::filesystem::path(path).parent_path().string());
}

std::string dumpScenario(const Scenario& s) {
  const PlantConfig& p = s.plant;
  YAML::Emitter e;
  e.SetDoublePrecision(17);
  e << YAML::BeginMap;
  e << YAML::Key << "plant" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "urdf" << YAML::Value << p.urdf;
  e << YAML::Key << "dt" << YAML::Value << p.dt;
  e << YAML::Key << "solver" << YAML::Value << (p.solver == SolverType::Dantzig ? "dantzig" : "pgs");
  e << YAML::Key << "solver_iterations" << YAML::Value << p.solver_iterations;
  e << YAML::Key << "q_init_deg" << YAML::Value << YAML::Flow << YAML::BeginSeq;
  for (int i = 0; i < kNumInputs; ++i) e << p.q_init[i] / kDeg;
  e << YAML::EndSeq;
  e << YAML::Key << "pose_init" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key << "x" << YAML::Value
    << p.pose_init.x << YAML::Key << "y" << YAML::Value << p.pose_init.y << YAML::Key << "yaw_deg" << YAML::Value
    << p.pose_init.yaw / kDeg << YAML::EndMap;
  e << YAML::Key << "hold_kp" << YAML::Value << p.hold_kp;
  e << YAML::Key << "max_wheel_accel" << YAML::Value << p.max_wheel_accel;
  e << YAML::Key << "ft_force_noise" << YAML::Value << p.ft_force_noise;
  e << YAML::Key << "ft_torque_noise" << YAML::Value << p.ft_torque_noise;
  e << YAML::Key << "handle_force_noise" << YAML::Value << p.handle_force_noise;
  e << YAML::Key << "pivot_encoder_noise" << YAML::Value << p.pivot_encoder_noise;
  e << YAML::Key << "noise_seed" << YAML::Value << p.seed;
  e << YAML::Key << "platform_motor_force" << YAML::Value << p.platform_motor_force;
  e << YAML::Key << "gravity" << YAML::Value << p.gravity;
  e << YAML::EndMap;
  e << YAML::Key << "object" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "length" << YAML::Value << p.object.length;
  e << YAML::Key << "width" << YAML::Value << p.object.width;
  e << YAML::Key << "height" << YAML::Value << p.object.height;
  e << YAML::Key << "payload_size" << YAML::Value << p.object.payload_size;
  e << YAML::Key << "grasp" << YAML::Value << (p.object.pivot_grasp ? "pivot" : "rigid");
  e << YAML::EndMap;
  const ScriptConfig& sc = p.script;
  e << YAML::Key << "script" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "start_delay" << YAML::Value << sc.start_delay;
  e << YAML::Key << "lift_height" << YAML::Value << sc.lift_height;
  e << YAML::Key << "carry_dx" << YAML::Value << sc.carry_dx;
  e << YAML::Key << "carry_dy" << YAML::Value << sc.carry_dy;
  e << YAML::Key << "place_dz" << YAML::Value << sc.place_dz;
  e << YAML::Key << "lift_duration" << YAML::Value << sc.lift_duration;
  e << YAML::Key << "carry_duration" << YAML::Value << sc.carry_duration;
  e << YAML::Key << "lower_duration" << YAML::Value << sc.lower_duration;
  e << YAML::Key << "pause" << YAML::Value << sc.pause;
  e << YAML::EndMap;
  const PeopleConfig& pc = p.people;
  e << YAML::Key << "people" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "user_stiffness" << YAML::Value << pc.user_stiffness;
  e << YAML::Key << "user_damping" << YAML::Value << pc.user_damping;
  e << YAML::Key << "user_weight_share" << YAML::Value << pc.user_weight_share;
  e << YAML::Key << "demonstrator_stiffness" << YAML::Value << pc.demonstrator_stiffness;
  e << YAML::Key << "demonstrator_damping" << YAML::Value << pc.demonstrator_damping;
  e << YAML::Key << "timing_variation" << YAML::Value << pc.timing_variation;
  e << YAML::Key << "path_variation" << YAML::Value << pc.path_variation;
  e << YAML::Key << "gain_variation" << YAML::Value << pc.gain_variation;
  e << YAML::Key << "user_follow_delay" << YAML::Value << pc.user_follow_delay;
  e << YAML::Key << "regrasp_peak_rate" << YAML::Value << pc.regrasp_peak_rate;
  e << YAML::Key << "seen_rise_m" << YAML::Value << pc.seen_rise_m;
  e << YAML::Key << "seen_move_m" << YAML::Value << pc.seen_move_m;
  e << YAML::Key << "seen_drop_m" << YAML::Value << pc.seen_drop_m;
  e << YAML::Key << "walk_on_step_m" << YAML::Value << pc.walk_on_step_m;
  e << YAML::Key << "walk_on_dir_speed" << YAML::Value << pc.walk_on_dir_speed;
  e << YAML::EndMap;
  e << YAML::Key << "partner" << YAML::Value << YAML::BeginSeq;
  for (const PartnerBehaviour& b : p.partner.behaviours) {
    e << YAML::BeginMap;
    e << YAML::Key << "kind" << YAML::Value << partnerKindName(b.kind);
    e << YAML::Key << "stage" << YAML::Value << stageName(b.stage);
    e << YAML::Key << "at_s" << YAML::Value << b.at_s;
    e << YAML::Key << "timing" << YAML::Value << partnerTimingName(b.timing);
    e << YAML::Key << "duration_s" << YAML::Value << b.duration_s;
    e << YAML::Key << "pace" << YAML::Value << b.pace;
    e << YAML::Key << "curvature" << YAML::Value << b.curvature;
    e << YAML::Key << "regrasp_after_s" << YAML::Value << b.regrasp_after_s;
    e << YAML::Key << "force_n" << YAML::Value << b.force_n;
    e << YAML::Key << "direction" << YAML::Value << YAML::Flow << YAML::BeginSeq << b.direction.x() << b.direction.y()
      << b.direction.z() << YAML::EndSeq;
    e << YAML::Key << "ramp_s" << YAML::Value << b.ramp_s;
    e << YAML::Key << "resume_s" << YAML::Value << b.resume_s;
    e << YAML::Key << "jitter_s" << YAML::Value << b.jitter_s;
    e << YAML::Key << "seed" << YAML::Value << b.seed;
    e << YAML::EndMap;
  }
  e << YAML::EndSeq;
  e << YAML::Key << "experiment" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "payloads_kg" << YAML::Value << YAML::Flow << s.experiment.payloads_kg;
  e << YAML::Key << "demonstrations" << YAML::Value << s.experiment.demonstrations;
  e << YAML::Key << "demonstration_seed" << YAML::Value << s.experiment.demonstration_seed;
  e << YAML::Key << "demonstration_goals" << YAML::Value << YAML::BeginSeq;
  for (const auto& g : s.experiment.demonstration_goals)
    e << YAML::Flow << YAML::BeginSeq << g[0] << g[1] << g[2] << YAML::EndSeq;
  e << YAML::EndSeq;
  e << YAML::EndMap;
  e << YAML::EndMap;
  return std::string(e.c_str()) + "\n";
}

}  // namespace cocarry::sim
