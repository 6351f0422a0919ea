#include "cocarry/tools/pipeline/partner_suite.hpp"

#include <yaml-cpp/yaml.h>

#include <fstream>
#include <set>
#include <sstream>

#include "cocarry/sim/scenario.hpp"
#include "cocarry/util/limits.hpp"
#include "cocarry/util/parse.hpp"
#include "cocarry/util/paths.hpp"

namespace cocarry::pipeline {

std::string defaultPartnerSuitePath() {
  return builtConfigDir() + "/partner_suite.yaml";
}

namespace {

std::string flow(const YAML::Node& n) {
  YAML::Emitter e;
  e << YAML::Flow << n;
  return e.c_str();
}

PartnerSuite parseNode(const YAML::Node& root, const std::string& source) {
  PartnerSuite s;
  s.source = source;
  if (!root.IsMap()) throw InputError("expected a map with payloads_kg and cases");
  for (const auto& kv : root) {
    const std::string key = kv.first.as<std::string>();
    if (key != "payloads_kg" && key != "cases")
      throw InputError("unknown key '" + key + "' (value '" + flow(kv.second) + "'): payloads_kg or cases");
  }
  if (const YAML::Node p = root["payloads_kg"]) {
    if (!p.IsSequence()) throw InputError("payloads_kg: expected a list, got '" + flow(p) + "'");
    for (std::size_t i = 0; i < p.size(); ++i) {
      const std::string k = "payloads_kg[" + std::to_string(i) + "]";
      if (!p[i].IsScalar()) throw InputError(k + ": expected a number, got '" + flow(p[i]) + "'");
      const double m = parseDouble(p[i].Scalar(), k);
      if (!(m > 0) || m > kMaxObjectMass)
        throw InputError(k + ": " + p[i].Scalar() + " kg must be in (0, " + std::to_string(kMaxObjectMass) + "]");
      s.payloads_kg.push_back(m);
    }
  }
  const YAML::Node cases = root["cases"];
  if (!cases || !cases.IsSequence() || cases.size() == 0)
    throw InputError("cases: expected a non-empty list of {name, partner}");
  std::set<std::string> names;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const std::string key = "cases[" + std::to_string(i) + "]";
    const YAML::Node c = cases[i];
    if (!c.IsMap()) throw InputError(key + ": expected {name, partner}, got '" + flow(c) + "'");
    for (const auto& kv : c) {
      const std::string k = kv.first.as<std::string>();
      if (k != "name" && k != "partner") throw InputError("unknown key '" + key + "." + k + "': name or partner");
    }
    PartnerCase pc;
    if (!c["name"] || !c["name"].IsScalar()) throw InputError(key + ".name: missing");
    pc.name = trim(c["name"].Scalar());
    if (pc.name.empty() || pc.name.find_first_not_of(
                               "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-") != std::string::npos)
      throw InputError(key + ".name: '" + pc.name + "' must be letters, digits, _ or - (it names files)");
    if (!names.insert(pc.name).second) throw InputError(key + ".name: '" + pc.name + "' is used twice");
    const YAML::Node b = c["partner"];
    if (!b) throw InputError(key + ".partner: missing");
    // The scenario parser validates each behaviour (the same keys and errors as a scenario's partner: block). A
    // yaml-cpp Node is a reference: the list is a new node, never `b` reassigned.
    YAML::Node list(YAML::NodeType::Sequence);
    if (b.IsMap()) {
      list.push_back(b);
    } else if (b.IsSequence()) {
      for (std::size_t j = 0; j < b.size(); ++j) list.push_back(b[j]);
    } else {
      throw InputError(key + ".partner: expected a behaviour or a list of them, got '" + flow(b) + "'");
    }
    YAML::Node doc(YAML::NodeType::Map);
    doc["partner"] = list;
    try {
      pc.behaviours = sim::parseScenario(flow(doc), key).plant.partner.behaviours;
    } catch (const InputError& e) {
      throw InputError(std::string(e.what()));
    }
    if (pc.behaviours.empty()) throw InputError(key + ".partner: no behaviour");
    s.cases.push_back(pc);
  }
  return s;
}

}  // namespace

PartnerSuite parsePartnerSuite(const std::string& yaml_text, const std::string& source) {
  try {
    return parseNode(YAML::Load(yaml_text), source);
  } catch (const YAML::Exception& e) {
    throw InputError("partner suite '" + source + "': not valid YAML: " + e.what());
  } catch (const InputError& e) {
    throw InputError("partner suite '" + source + "': " + e.what());
  }
}

PartnerSuite loadPartnerSuite(const std::string& path_in) {
  const std::string path = path_in == "default" ? defaultPartnerSuitePath() : path_in;
  std::ifstream in(path);
  if (!in) throw InputError("partner suite '" + path + "': cannot open the file");
  std::stringstream text;
  text << in.rdbuf();
  return parsePartnerSuite(text.str(), path);
}

}  // namespace cocarry::pipeline
