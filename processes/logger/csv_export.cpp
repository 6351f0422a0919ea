#include "cocarry/processes/logger/csv_export.hpp"

#include <cstdio>
#include <fstream>
#include <functional>

#include "cocarry/bus/bus.hpp"
#include "cocarry/bus/inbox.hpp"
#include "cocarry/processes/logger/message_fields.hpp"
#include "cocarry/util/parse.hpp"

namespace cocarry::logger {

namespace {

void fmt(std::string& s, int64_t v) {
  s += std::to_string(v);
}
void fmt(std::string& s, int32_t v) {
  s += std::to_string(v);
}
void fmt(std::string& s, int8_t v) {
  s += std::to_string(static_cast<int>(v));
}
void fmt(std::string& s, double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  s += buf;
}

struct NameVisitor {
  std::string out;
  template <class X>
  void operator()(const char* n, const X&) {
    out += ',';
    out += n;
  }
  template <class X, size_t N>
  void operator()(const char* n, const X (&)[N]) {
    for (size_t i = 0; i < N; ++i) out += "," + std::string(n) + "_" + std::to_string(i);
  }
};

struct ValueVisitor {
  std::string out;
  template <class X>
  void operator()(const char*, const X& v) {
    out += ',';
    fmt(out, v);
  }
  template <class X, size_t N>
  void operator()(const char*, const X (&a)[N]) {
    for (size_t i = 0; i < N; ++i) {
      out += ',';
      fmt(out, a[i]);
    }
  }
};

struct TypeOps {
  std::string name;
  int64_t hash;
  std::function<std::string()> header;
  // Appends ",field,..." for one event; false with a reason if the guarded path rejects it.
  std::function<bool(const std::vector<uint8_t>&, std::string&, std::string&)> row;
};

template <class T>
TypeOps makeOps(const char* name) {
  TypeOps o;
  o.name = name;
  o.hash = static_cast<int64_t>(T::getHash());
  o.header = [] {
    NameVisitor v;
    visit(T{}, v);
    return v.out;
  };
  o.row = [](const std::vector<uint8_t>& data, std::string& line, std::string& why) {
    T msg;
    bool decode_error = false;
    if (!bus::guardedDecode<T>(data.data(), data.size(), msg, why, decode_error)) return false;
    ValueVisitor v;
    visit(msg, v);
    line += v.out;
    return true;
  };
  return o;
}

const std::vector<TypeOps>& registry() {
  static const std::vector<TypeOps> r = {
      makeOps<robot_state_t>("robot_state_t"),
      makeOps<robot_command_t>("robot_command_t"),
      makeOps<wrench_estimate_t>("wrench_estimate_t"),
      makeOps<ft_sensor_t>("ft_sensor_t"),
      makeOps<ground_truth_t>("ground_truth_t"),
      makeOps<task_status_t>("task_status_t"),
      makeOps<controller_mode_t>("controller_mode_t"),
      makeOps<sim_control_t>("sim_control_t"),
      makeOps<goal_t>("goal_t"),
  };
  return r;
}

const TypeOps& opsFor(const std::string& type) {
  for (const auto& o : registry())
    if (o.name == type) return o;
  std::string known;
  for (const auto& t : exportableTypes()) known += (known.empty() ? "" : ", ") + t;
  throw InputError("unknown message type '" + type + "' (exportable: " + known + ")");
}

bool endsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

std::vector<std::string> exportableTypes() {
  std::vector<std::string> out;
  for (const auto& o : registry()) out.push_back(o.name);
  return out;
}

std::string typeForChannel(const std::string& channel) {
  // The channel table's names (bus::Channels without a prefix), longest suffixes first: DEMO_HANDLE_FT before FT,
  // CONTROLLER_MODE before anything shorter.
  static const bus::Channels ch;
  static const std::vector<std::pair<std::string, std::string>> suffixes = {
      {ch.demo_handle_ft, "ft_sensor_t"},
      {ch.wrench_estimate, "wrench_estimate_t"},
      {ch.controller_mode, "controller_mode_t"},
      {ch.ground_truth, "ground_truth_t"},
      {ch.task_status, "task_status_t"},
      {ch.sim_control, "sim_control_t"},
      {ch.goal, "goal_t"},
      {ch.ft_sensor, "ft_sensor_t"},
      {ch.command, "robot_command_t"},
      {ch.state, "robot_state_t"},
  };
  for (const auto& [suffix, type] : suffixes)
    if (endsWith(channel, suffix)) return type;
  return {};
}

std::string typeForHash(const uint8_t* data, size_t size) {
  if (size < 8) return {};
  uint64_t h = 0;
  for (int i = 0; i < 8; ++i) h = (h << 8) | data[i];
  for (const auto& o : registry())
    if (static_cast<int64_t>(h) == o.hash) return o.name;
  return {};
}

std::string csvHeader(const std::string& type) {
  return "log_utime_us" + opsFor(type).header();
}

ExportResult exportCsv(const ExportOptions& opt) {
  ExportResult res;
  res.type = opt.type.empty() ? typeForChannel(opt.channel) : opt.type;
  if (!res.type.empty()) opsFor(res.type);  // unknown --type: fail before reading
  LogReader reader(opt.log_path, opt.limits);
  std::ofstream csv;
  const TypeOps* ops = nullptr;
  int64_t on_channel = 0;
  RawEvent ev;
  std::string line, why;
  while (reader.next(ev)) {
    ++res.channels[ev.channel];
    if (ev.channel != opt.channel) continue;
    ++on_channel;
    if (!ops) {
      if (res.type.empty()) res.type = typeForHash(ev.data.data(), ev.data.size());
      if (res.type.empty()) {
        ++res.rejected;
        ++res.reasons["no known type: channel suffix unknown and type hash not a cocarry type"];
        continue;
      }
      ops = &opsFor(res.type);
      csv.open(opt.csv_path);
      if (!csv) throw InputError("cannot write CSV '" + opt.csv_path + "'");
      csv << csvHeader(res.type) << '\n';
    }
    line = std::to_string(ev.timestamp_us);
    why.clear();
    if (ops->row(ev.data, line, why)) {
      csv << line << '\n';
      ++res.rows;
    } else {
      ++res.rejected;
      ++res.reasons[why];
    }
  }
  res.corrupt_records = reader.corruptRecords();
  if (on_channel == 0) {
    std::string present;
    for (const auto& [ch, n] : res.channels)
      present += (present.empty() ? "" : ", ") + ch + " (" + std::to_string(n) + ")";
    throw InputError("channel '" + opt.channel + "' has no events in '" + opt.log_path +
                     "'; channels present: " + (present.empty() ? "none" : present));
  }
  if (!ops) {
    throw InputError("channel '" + opt.channel + "': no event of a known cocarry type; pass --type");
  }
  csv.flush();
  if (!csv) throw InputError("writing CSV '" + opt.csv_path + "' failed");
  return res;
}

}  // namespace cocarry::logger
