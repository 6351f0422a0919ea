#include "cocarry/tools/launch/launch_file.hpp"

#include <yaml-cpp/yaml.h>

#include <fstream>
#include <set>

#include "cocarry/util/parse.hpp"

namespace cocarry::launch {

namespace {

const std::set<std::string> kKeys = {"name",    "cmd",      "wait_health",  "timeout_s",
                                     "restart", "critical", "max_restarts", "backoff_s"};

std::string where(const std::string& path, const YAML::Node& n) {
  return path + ":" + std::to_string(n.Mark().line + 1);
}

template <class T>
T scalar(const YAML::Node& n, const std::string& ctx, const std::string& key, const char* type) {
  if (!n.IsScalar()) throw InputError(ctx + ": key '" + key + "' must be " + type);
  try {
    return n.as<T>();
  } catch (const YAML::Exception&) {
    throw InputError(ctx + ": key '" + key + "' must be " + type + ", got '" + n.Scalar() + "'");
  }
}

ProcSpec parseEntry(const YAML::Node& e, const std::string& path, size_t i, const LaunchDefaults& d) {
  std::string ctx = where(path, e) + ": process #" + std::to_string(i + 1);
  if (!e.IsMap()) throw InputError(ctx + ": must be a map with at least 'name' and 'cmd'");
  ProcSpec s;
  s.timeout_s = d.timeout_s;
  s.max_restarts = d.max_restarts;
  s.backoff_s = d.backoff_s;
  if (!e["name"]) throw InputError(ctx + ": missing key 'name'");
  s.name = scalar<std::string>(e["name"], ctx, "name", "a string");
  ctx += " ('" + s.name + "')";
  for (const auto& kv : e) {
    const std::string key = kv.first.as<std::string>();
    if (!kKeys.count(key)) {
      std::string known;
      for (const auto& k : kKeys) known += (known.empty() ? "" : ", ") + k;
      throw InputError(ctx + ": unknown key '" + key + "' (known keys: " + known + ")");
    }
  }
  const YAML::Node cmd = e["cmd"];
  if (!cmd) throw InputError(ctx + ": missing key 'cmd'");
  if (!cmd.IsSequence() || cmd.size() == 0)
    throw InputError(ctx + ": key 'cmd' must be a non-empty list of argv strings, e.g. [cocarry-logger, record]");
  for (const auto& a : cmd) s.cmd.push_back(scalar<std::string>(a, ctx, "cmd", "a list of strings"));
  if (e["wait_health"]) s.wait_health = scalar<bool>(e["wait_health"], ctx, "wait_health", "true or false");
  if (e["critical"]) s.critical = scalar<bool>(e["critical"], ctx, "critical", "true or false");
  if (e["timeout_s"]) s.timeout_s = scalar<double>(e["timeout_s"], ctx, "timeout_s", "a number of seconds");
  if (e["backoff_s"]) s.backoff_s = scalar<double>(e["backoff_s"], ctx, "backoff_s", "a number of seconds");
  if (e["max_restarts"]) s.max_restarts = scalar<int>(e["max_restarts"], ctx, "max_restarts", "an integer");
  if (e["restart"]) {
    const std::string r = scalar<std::string>(e["restart"], ctx, "restart", "never or on-failure");
    if (r == "never")
      s.restart = Restart::Never;
    else if (r == "on-failure")
      s.restart = Restart::OnFailure;
    else
      throw InputError(ctx + ": key 'restart' must be never or on-failure, got '" + r + "'");
  }
  try {
    checkSpecs({s});
  } catch (const InputError& err) {
    throw InputError(ctx + ": " + err.what());
  }
  return s;
}

}  // namespace

std::vector<ProcSpec> loadLaunchFile(const std::string& path, const LaunchDefaults& defaults) {
  if (!std::ifstream(path)) throw InputError("launch file '" + path + "' cannot be read (missing or no permission)");
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw InputError("launch file '" + path + "': YAML error: " + e.what());
  }
  YAML::Node list = root;
  if (root.IsMap()) {
    for (const auto& kv : root)
      if (kv.first.as<std::string>() != "processes")
        throw InputError(where(path, kv.first) + ": unknown top-level key '" + kv.first.as<std::string>() +
                         "' (expected 'processes')");
    list = root["processes"];
  }
  if (!list || !list.IsSequence() || list.size() == 0)
    throw InputError("launch file '" + path + "': expected a non-empty list of processes (or 'processes:' list)");
  std::vector<ProcSpec> out;
  for (size_t i = 0; i < list.size(); ++i) out.push_back(parseEntry(list[i], path, i, defaults));
  try {
    checkSpecs(out);
  } catch (const InputError& e) {
    throw InputError("launch file '" + path + "': " + e.what());
  }
  return out;
}

ProcSpec parseProcArg(const std::string& arg, const LaunchDefaults& d) {
  const auto eq = arg.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 >= arg.size())
    throw InputError("--proc '" + arg + "': expected NAME[:OPTS]=COMMAND");
  std::string head = arg.substr(0, eq);
  ProcSpec s;
  s.timeout_s = d.timeout_s;
  s.max_restarts = d.max_restarts;
  s.backoff_s = d.backoff_s;
  const auto colon = head.find(':');
  s.name = head.substr(0, colon);
  if (colon != std::string::npos) {
    for (const auto& o : splitString(head.substr(colon + 1), ',')) {
      const std::string opt = trim(o);
      if (opt == "nowait")
        s.wait_health = false;
      else if (opt == "optional")
        s.critical = false;
      else if (opt == "restart")
        s.restart = Restart::OnFailure;
      else
        throw InputError("--proc '" + arg + "': unknown option '" + opt + "' (known: nowait, optional, restart)");
    }
  }
  s.cmd = {"/bin/sh", "-c", "exec " + arg.substr(eq + 1)};
  checkSpecs({s});
  return s;
}

void checkSpecs(const std::vector<ProcSpec>& specs) {
  std::set<std::string> names;
  for (const auto& s : specs) {
    if (s.name.empty()) throw InputError("a process has an empty name");
    if (!names.insert(s.name).second) throw InputError("process name '" + s.name + "' is used twice");
    if (s.cmd.empty() || s.cmd[0].empty()) throw InputError("process '" + s.name + "': empty command");
    if (!(s.timeout_s > 0)) throw InputError("process '" + s.name + "': timeout_s must be > 0");
    if (s.max_restarts < 0) throw InputError("process '" + s.name + "': max_restarts must be >= 0");
    if (!(s.backoff_s >= 0)) throw InputError("process '" + s.name + "': backoff_s must be >= 0");
  }
}

}  // namespace cocarry::launch
