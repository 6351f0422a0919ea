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
  // Appends ",field,..." for one event to `line` if given, and the fields as doubles to `numbers` if given; false
  // with a reason if the guarded path rejects it.
  std::function<bool(const std::vector<uint8_t>&, std::string* line, std::string&, std::vector<double>* numbers)> row;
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
  o.row = [](const std::vector<uint8_t>& data, std::string* line, std::string& why, std::vector<double>* numbers) {
    T msg;
    bool decode_error = false;
    if (!bus::guardedDecode<T>(data.data(), data.size(), msg, why, decode_error)) return false;
    if (line) {
      ValueVisitor v;
      visit(msg, v);
      *line += v.out;
    }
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

// NumPy's .npy format 1.0: magic, version, header length, then a Python dict literal padded with spaces to a 64-byte
// boundary. The table is a structured array, one float64 field per CSV column under the column's name, so that a
// .npy describes itself: np.load(f)["q_0"], or np.load(f).view("<f8").reshape(rows, -1) for the plain matrix.
// The header is written with room for any row count and rewritten with the final one, at the same length.
std::string npyDescr(const std::vector<std::string>& names) {
  std::string d = "[";
  for (const auto& n : names) d += "('" + n + "', '<f8'), ";
  return d + "]";
}
std::string npyDict(const std::string& descr, int64_t rows) {
  return "{'descr': " + descr + ", 'fortran_order': False, 'shape': (" + std::to_string(rows) + ",), }";
}
/// The header's total length for this descr: room for a 20-digit row count, a multiple of 64.
size_t npyHeaderSize(const std::string& descr) {
  const size_t need = 10 + npyDict(descr, 0).size() + 20 + 1;
  return (need + 63) / 64 * 64;
}
std::string npyHeader(const std::string& descr, int64_t rows, size_t total) {
  std::string dict = npyDict(descr, rows);
  const size_t len = total - 10;
  if (len > 0xffff || dict.size() + 1 > len)
    throw InputError("npy header too long for " + std::to_string(rows) + " rows");
  dict.resize(len - 1, ' ');
  dict += '\n';
  std::string h = std::string("\x93NUMPY\x01\x00", 8);
  h += static_cast<char>(len & 0xff);
  h += static_cast<char>(len >> 8);
  return h + dict;
}
std::vector<std::string> splitCommas(const std::string& s) {
  std::vector<std::string> out;
  size_t b = 0;
  for (size_t e; (e = s.find(',', b)) != std::string::npos; b = e + 1) out.push_back(s.substr(b, e - b));
  out.push_back(s.substr(b));
  return out;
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
    int64_t cols = 0;   // columns of the type (the CSV header's)
    std::string descr;  // the .npy's fields
    size_t npy_header = 0;
    const TypeOps* ops = nullptr;
    int64_t on_channel = 0;
  };
  std::vector<Out> outs(opts.size());
  std::map<std::string, std::vector<Out*>> by_channel;
  for (size_t i = 0; i < opts.size(); ++i) {
    if (opts[i].log_path != opts[0].log_path) throw InputError("exportCsvs: every export must read the same log");
    if (opts[i].csv_path.empty() && opts[i].npy_path.empty())
      throw InputError("export of '" + opts[i].channel + "': neither a CSV nor a .npy to write");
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
        const std::string header = csvHeader(o->res.type);
        o->cols = static_cast<int64_t>(splitCommas(header).size());
        if (!o->opt->csv_path.empty()) {
          o->csv.open(o->opt->csv_path);
          if (!o->csv) throw InputError("cannot write CSV '" + o->opt->csv_path + "'");
          o->csv << header << '\n';
        }
        if (!o->opt->npy_path.empty()) {
          o->descr = npyDescr(splitCommas(header));
          o->npy_header = npyHeaderSize(o->descr);
          o->npy.open(o->opt->npy_path, std::ios::binary);
          if (!o->npy) throw InputError("cannot write '" + o->opt->npy_path + "'");
          o->npy << npyHeader(o->descr, 0, o->npy_header);
        }
      }
      std::string* text = o->csv.is_open() ? &line : nullptr;
      if (text) line = std::to_string(ev.timestamp_us);
      why.clear();
      numbers.clear();
      std::vector<double>* nums = o->npy.is_open() ? &numbers : nullptr;
      if (nums) nums->push_back(static_cast<double>(ev.timestamp_us));
      if (o->ops->row(ev.data, text, why, nums)) {
        if (o->csv.is_open()) o->csv << line << '\n';
        if (nums) {
          if (static_cast<int64_t>(nums->size()) != o->cols)
            throw std::logic_error("export: " + o->res.type + " gave " + std::to_string(nums->size()) +
                                   " numbers for " + std::to_string(o->cols) + " columns");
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
    if (o.csv.is_open()) {
      o.csv.close();  // before the .npy is finished: csvload.py takes a .npy only if it is not older than its CSV
      if (!o.csv) throw InputError("writing CSV '" + o.opt->csv_path + "' failed");
    }
    if (o.npy.is_open()) {
      o.npy.seekp(0);
      o.npy << npyHeader(o.descr, o.res.rows, o.npy_header);
      o.npy.close();
      if (!o.npy) throw InputError("writing '" + o.opt->npy_path + "' failed");
    }
    results.push_back(std::move(o.res));
  }
  return results;
}

size_t NpyTable::column(const std::string& name) const {
  for (size_t i = 0; i < columns.size(); ++i)
    if (columns[i] == name) return i;
  throw InputError("'" + path + "' has no column '" + name + "'");
}

NpyTable readNpyTable(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("cannot read '" + path + "'");
  char pre[10];
  if (!in.read(pre, sizeof pre) || std::string(pre, 6) != "\x93NUMPY" || pre[6] != 1 || pre[7] != 0)
    throw InputError("'" + path + "' is not a .npy file of format 1.0");
  const size_t len =
      static_cast<unsigned char>(pre[8]) | (static_cast<size_t>(static_cast<unsigned char>(pre[9])) << 8);
  std::string dict(len, '\0');
  if (!in.read(dict.data(), static_cast<std::streamsize>(len))) throw InputError("'" + path + "': truncated header");
  NpyTable t;
  t.path = path;
  const auto bad = [&](const std::string& why) {
    return InputError("'" + path + "': " + why + " (header " + dict + ")");
  };
  if (dict.find("'fortran_order': False") == std::string::npos) throw bad("not C order");
  const size_t d0 = dict.find("'descr': [");
  const size_t d1 = d0 == std::string::npos ? d0 : dict.find(']', d0);
  if (d1 == std::string::npos) throw bad("not a structured array");
  for (size_t p = dict.find("('", d0); p != std::string::npos && p < d1; p = dict.find("('", p + 1)) {
    const size_t q = dict.find("', '", p + 2);
    if (q == std::string::npos || dict.compare(q, 9, "', '<f8')") != 0) throw bad("a field that is not '<f8'");
    t.columns.push_back(dict.substr(p + 2, q - p - 2));
  }
  if (t.columns.empty()) throw bad("no fields");
  const size_t s0 = dict.find("'shape': (");
  if (s0 == std::string::npos) throw bad("no shape");
  const std::string shape = dict.substr(s0 + 10, dict.find(')', s0) - s0 - 10);
  t.rows = parseInt(shape.substr(0, shape.find(',')), "shape");
  if (t.rows < 0 || shape.find(',') == std::string::npos ||
      shape.find_first_not_of(" ", shape.find(',') + 1) != std::string::npos)
    throw bad("not a one-dimensional shape");
  t.values.resize(static_cast<size_t>(t.rows) * t.columns.size());
  if (!in.read(reinterpret_cast<char*>(t.values.data()), static_cast<std::streamsize>(t.values.size() * 8)))
    throw InputError("'" + path + "': truncated: the header says " + std::to_string(t.rows) + " rows");
  return t;
}

ExportResult exportCsv(const ExportOptions& opt) {
  return exportCsvs({opt}).front();
}

}  // namespace cocarry::logger
