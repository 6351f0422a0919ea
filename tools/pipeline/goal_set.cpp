#include "cocarry/tools/pipeline/goal_set.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "cocarry/util/error.hpp"
#include "cocarry/util/limits.hpp"
#include "cocarry/util/parse.hpp"
#include "cocarry/util/paths.hpp"

namespace cocarry::pipeline {

std::string defaultGoalSetPath() {
  return builtConfigDir() + "/goals_default.yaml";
}

namespace {

std::string flow(const YAML::Node& n) {
  YAML::Emitter e;
  e << YAML::Flow << n;
  return e.c_str();
}

double number(const YAML::Node& n, const std::string& key) {
  if (!n.IsScalar()) throw InputError(key + ": expected a number, got '" + flow(n) + "'");
  return parseDouble(n.Scalar(), key);
}

std::array<double, 3> goal(const YAML::Node& n, const std::string& key) {
  if (!n.IsSequence() || n.size() != 3) throw InputError(key + ": expected [dx, dy, dz], got '" + flow(n) + "'");
  std::array<double, 3> g{};
  for (int i = 0; i < 3; ++i) g[i] = number(n[i], key + "[" + std::to_string(i) + "]");
  if (std::abs(g[0]) > 10 || std::abs(g[1]) > 10) throw InputError(key + ": dx, dy must be within +-10 m");
  // The placing surface: what the scenario's script.place_dz takes (a test goal beyond it is refused by the robot).
  if (std::abs(g[2]) > 0.5) throw InputError(key + ": dz must be within +-0.5 m");
  return g;
}

std::vector<std::array<double, 3>> goals(const YAML::Node& n, const std::string& key) {
  if (!n.IsSequence()) throw InputError(key + ": expected a list of [dx, dy, dz], got '" + flow(n) + "'");
  std::vector<std::array<double, 3>> out;
  for (std::size_t i = 0; i < n.size(); ++i) out.push_back(goal(n[i], key + "[" + std::to_string(i) + "]"));
  return out;
}

GoalSet parseNode(const YAML::Node& root, const std::string& source) {
  GoalSet s;
  s.source = source;
  if (!root.IsMap()) throw InputError("expected a map with demonstrate and test");
  for (const auto& kv : root) {
    const std::string key = kv.first.as<std::string>();
    if (key == "payload_kg") {
      s.payload_kg = number(kv.second, key);
      if (!(s.payload_kg > 0) || s.payload_kg > kMaxObjectMass)
        throw InputError("payload_kg: must be in (0, " + std::to_string(kMaxObjectMass) + "]");
    } else if (key == "demonstrate") {
      s.demonstrate = goals(kv.second, key);
    } else if (key == "test") {
      s.test = goals(kv.second, key);
    } else if (key == "jumps") {
      if (!kv.second.IsSequence()) throw InputError("jumps: expected a list (one per test goal, null for none)");
      for (std::size_t i = 0; i < kv.second.size(); ++i) {
        const std::string k = "jumps[" + std::to_string(i) + "]";
        const YAML::Node j = kv.second[i];
        GoalJump g;
        if (!j.IsNull()) {
          if (!j.IsMap()) throw InputError(k + ": expected {at_s: S, to: [dx, dy, dz]} or null");
          for (const auto& jk : j) {
            const std::string n = jk.first.as<std::string>();
            if (n == "at_s")
              g.at_s = number(jk.second, k + ".at_s");
            else if (n == "to")
              g.to = goal(jk.second, k + ".to");
            else
              throw InputError("unknown key '" + k + "." + n + "': at_s or to");
          }
          if (!(g.at_s >= 0)) throw InputError(k + ".at_s: must be >= 0 (carry time of the jump [s])");
        }
        s.jumps.push_back(g);
      }
    } else if (key == "hides") {
      if (!kv.second.IsSequence()) throw InputError("hides: expected a list (one per test goal, null for none)");
      for (std::size_t i = 0; i < kv.second.size(); ++i) {
        const std::string k = "hides[" + std::to_string(i) + "]";
        const YAML::Node j = kv.second[i];
        GoalHide h;
        if (!j.IsNull()) {
          if (!j.IsMap()) throw InputError(k + ": expected {at_s: S, for_s: D} or null");
          for (const auto& jk : j) {
            const std::string n = jk.first.as<std::string>();
            if (n == "at_s")
              h.at_s = number(jk.second, k + ".at_s");
            else if (n == "for_s")
              h.for_s = number(jk.second, k + ".for_s");
            else
              throw InputError("unknown key '" + k + "." + n + "': at_s or for_s");
          }
          if (!(h.at_s >= 0)) throw InputError(k + ".at_s: must be >= 0 (carry time at which it is hidden [s])");
          if (!(h.for_s > 0) || h.for_s > 60) throw InputError(k + ".for_s: must be in (0, 60] s");
        }
        s.hides.push_back(h);
      }
    } else if (key == "obstacles") {
      if (!kv.second.IsSequence()) throw InputError("obstacles: expected a list of [dx, dy, r]");
      for (std::size_t i = 0; i < kv.second.size(); ++i) {
        const std::string k = "obstacles[" + std::to_string(i) + "]";
        const YAML::Node& n = kv.second[i];
        if (!n.IsSequence() || n.size() != 3) throw InputError(k + ": expected [dx, dy, r], got '" + flow(n) + "'");
        std::array<double, 3> o{};
        for (int j = 0; j < 3; ++j) o[j] = number(n[j], k + "[" + std::to_string(j) + "]");
        if (std::abs(o[0]) > 10 || std::abs(o[1]) > 10) throw InputError(k + ": dx, dy must be within +-10 m");
        if (!(o[2] > 0) || o[2] > 10) throw InputError(k + ": r must be in (0, 10] m");
        s.obstacles.push_back(o);
      }
    } else {
      throw InputError("unknown key '" + key + "' (value '" + flow(kv.second) +
                       "'): payload_kg, demonstrate, test, jumps, hides or obstacles");
    }
  }
  if (s.demonstrate.size() < 2) throw InputError("demonstrate: needs >= 2 goals (the TP carry's goal frame)");
  if (s.test.empty()) throw InputError("test: needs >= 1 goal");
  for (const auto& g : s.demonstrate)
    if (std::abs(g[2]) > 0.1) throw InputError("demonstrate: dz must be within +-0.1 m (script.place_dz)");
  if (s.jumps.size() > s.test.size()) throw InputError("jumps: more entries than test goals");
  s.jumps.resize(s.test.size());
  if (s.hides.size() > s.test.size()) throw InputError("hides: more entries than test goals");
  s.hides.resize(s.test.size());
  return s;
}

}  // namespace

GoalSet parseGoalSet(const std::string& yaml_text, const std::string& source) {
  try {
    return parseNode(YAML::Load(yaml_text), source);
  } catch (const YAML::Exception& e) {
    throw InputError("goal set '" + source + "': not valid YAML: " + e.what());
  } catch (const InputError& e) {
    throw InputError("goal set '" + source + "': " + e.what());
  }
}

GoalSet loadGoalSet(const std::string& path_in) {
  const std::string path = path_in == "default" ? defaultGoalSetPath() : path_in;
  std::ifstream in(path);
  if (!in) throw InputError("goal set '" + path + "': cannot open the file");
  std::stringstream text;
  text << in.rdbuf();
  return parseGoalSet(text.str(), path);
}

}  // namespace cocarry::pipeline
