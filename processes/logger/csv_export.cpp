#include "cocarry/processes/logger/csv_export.hpp"

#include <charconv>
#include <fstream>
#include <functional>

#include "cocarry/bus/bus.hpp"
#include "cocarry/bus/inbox.hpp"
#include "cocarry/processes/logger/message_fields.hpp"
#include "cocarry/util/parse.hpp"

namespace cocarry::logger {

namespace {

// Numbers as text with std::to_chars: integers exactly, doubles in the shortest form that reads back to the same
// double (strtod, numpy, Python's float), without snprintf's locale and multi-precision work: the exports' largest
// cost in the main job (BENCHMARKS.md, "Session 11").
template <class I>
void fmtInt(std::string& s, I v) {
  char buf[24];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  s.append(buf, r.ptr);
}
void fmt(std::string& s, int64_t v) {
  fmtInt(s, v);
}
void fmt(std::string& s, int32_t v) {
  fmtInt(s, v);
}
void fmt(std::string& s, int8_t v) {
  fmtInt(s, static_cast<int>(v));
}
void fmt(std::string& s, double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  s.append(buf, r.ptr);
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

// The same fields as doubles (every field type is an integer or a double: exact in a double up to 2^53, which
// microsecond times and sequence numbers are far below).
struct NumberVisitor {
  std::vector<double>* out;
  template <class X>
  void operator()(const char*, const X& v) {
    out->push_back(static_cast<double>(v));
  }
  template <class X, size_t N>
  void operator()(const char*, const X (&a)[N]) {
    for (size_t i = 0; i < N; ++i) out->push_back(static_cast<double>(a[i]));
  }
};

struct TypeOps {
  std::string name;
  int64_t hash;
  std::function<std::string()> header;
  // Appends ",field,..." for one event (and, if `numbers`, the fields as doubles); false with a reason if the
  // guarded path rejects it.
  std::function<bool(const std::vector<uint8_t>&, std::string&, std::string&, std::vector<double>* numbers)> row;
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
  o.row = [](const std::vector<uint8_t>& data, std::string& line, std::string& why, std::vector<double>* numbers) {
    T msg;
    bool decode_error = false;
    if (!bus::guardedDecode<T>(data.data(), data.size(), msg, why, decode_error)) return false;
    ValueVisitor v;
    visit(msg, v);
    line += v.out;
    if (numbers) {
      NumberVisitor n{numbers};
      visit(msg, n);
    }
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

// NumPy's .npy format 1.0: magic, version, header length, a dict padded with spaces to a 16-byte boundary (a fixed
// 128-byte header here, rewritten with the final row count at the end).
constexpr size_t kNpyHeader = 128;
std::string npyHeader(int64_t rows, int64_t cols) {
  std::string dict = "{'descr': '<f8', 'fortran_order': False, 'shape': (" + std::to_string(rows) + ", " +
                     std::to_string(cols) + "), }";
  std::string h = std::string("\x93NUMPY\x01\x00", 8);
  const size_t len = kNpyHeader - 10;
  dict.resize(len - 1, ' ');
  dict += '\n';
  h += static_cast<char>(len & 0xff);
  h += static_cast<char>(len >> 8);
  return h + dict;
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

std::vector<ExportResult> exportCsvs(const std::vector<ExportOptions>& opts) {
  if (opts.empty()) return {};
  struct Out {
    const ExportOptions* opt;
    ExportResult res;
    std::ofstream csv;
    std::ofstream npy;
    int64_t cols = 0;
    const TypeOps* ops = nullptr;
    int64_t on_channel = 0;
  };
  std::vector<Out> outs(opts.size());
  std::map<std::string, std::vector<Out*>> by_channel;
  for (size_t i = 0; i < opts.size(); ++i) {
    if (opts[i].log_path != opts[0].log_path) throw InputError("exportCsvs: every export must read the same log");
    Out& o = outs[i];
    o.opt = &opts[i];
    o.res.type = opts[i].type.empty() ? typeForChannel(opts[i].channel) : opts[i].type;
    if (!o.res.type.empty()) opsFor(o.res.type);  // unknown --type: fail before reading
    by_channel[opts[i].channel].push_back(&o);
  }
  LogReader reader(opts[0].log_path, opts[0].limits);
  std::map<std::string, int64_t> channels;
  RawEvent ev;
  std::string line, why;
  std::vector<double> numbers;
  while (reader.next(ev)) {
    ++channels[ev.channel];
    auto it = by_channel.find(ev.channel);
    if (it == by_channel.end()) continue;
    for (Out* o : it->second) {
      ++o->on_channel;
      if (!o->ops) {
        if (o->res.type.empty()) o->res.type = typeForHash(ev.data.data(), ev.data.size());
        if (o->res.type.empty()) {
          ++o->res.rejected;
          ++o->res.reasons["no known type: channel suffix unknown and type hash not a cocarry type"];
          continue;
        }
        o->ops = &opsFor(o->res.type);
        o->csv.open(o->opt->csv_path);
        if (!o->csv) throw InputError("cannot write CSV '" + o->opt->csv_path + "'");
        o->csv << csvHeader(o->res.type) << '\n';
        if (!o->opt->npy_path.empty()) {
          o->npy.open(o->opt->npy_path, std::ios::binary);
          if (!o->npy) throw InputError("cannot write '" + o->opt->npy_path + "'");
          o->npy << npyHeader(0, 0);
        }
      }
      line = std::to_string(ev.timestamp_us);
      why.clear();
      numbers.clear();
      std::vector<double>* nums = o->npy.is_open() ? &numbers : nullptr;
      if (nums) nums->push_back(static_cast<double>(ev.timestamp_us));
      if (o->ops->row(ev.data, line, why, nums)) {
        o->csv << line << '\n';
        if (nums) {
          o->cols = static_cast<int64_t>(nums->size());
          o->npy.write(reinterpret_cast<const char*>(nums->data()), static_cast<std::streamsize>(nums->size() * 8));
        }
        ++o->res.rows;
      } else {
        ++o->res.rejected;
        ++o->res.reasons[why];
      }
    }
  }
  std::vector<ExportResult> results;
  for (Out& o : outs) {
    o.res.corrupt_records = reader.corruptRecords();
    o.res.channels = channels;
    if (o.on_channel == 0) {
      std::string present;
      for (const auto& [ch, n] : channels)
        present += (present.empty() ? "" : ", ") + ch + " (" + std::to_string(n) + ")";
      throw InputError("channel '" + o.opt->channel + "' has no events in '" + o.opt->log_path +
                       "'; channels present: " + (present.empty() ? "none" : present));
    }
    if (!o.ops) throw InputError("channel '" + o.opt->channel + "': no event of a known cocarry type; pass --type");
    o.csv.close();  // before the .npy is finished: csvload.py takes a .npy only if it is not older than its CSV
    if (!o.csv) throw InputError("writing CSV '" + o.opt->csv_path + "' failed");
    if (o.npy.is_open()) {
      o.npy.seekp(0);
      o.npy << npyHeader(o.res.rows, o.cols);
      o.npy.close();
      if (!o.npy) throw InputError("writing '" + o.opt->npy_path + "' failed");
    }
    results.push_back(std::move(o.res));
  }
  return results;
}

ExportResult exportCsv(const ExportOptions& opt) {
  return exportCsvs({opt}).front();
}

}  // namespace cocarry::logger
