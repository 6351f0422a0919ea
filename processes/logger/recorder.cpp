#include "cocarry/processes/logger/recorder.hpp"

#include <dirent.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>
#include <fstream>
#include <set>
#include <sstream>
#include <vector>

#include "cocarry/util/parse.hpp"

namespace cocarry::logger {

namespace {
bool isDir(const std::string& p) {
  struct stat st {};
  return stat(p.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}
bool exists(const std::string& p) {
  struct stat st {};
  return stat(p.c_str(), &st) == 0;
}
void makeDirs(const std::string& dir) {
  std::string cur;
  std::istringstream parts(dir);
  std::string part;
  if (!dir.empty() && dir[0] == '/') cur = "/";
  while (std::getline(parts, part, '/')) {
    if (part.empty()) continue;
    cur += part + "/";
    if (!isDir(cur) && mkdir(cur.c_str(), 0775) != 0 && errno != EEXIST)
      throw InputError("--out: cannot create directory '" + cur + "': " + std::strerror(errno));
  }
}
}  // namespace

std::string resolveOutPath(const std::string& out, bool force) {
  if (out.empty()) throw InputError("--out: empty path");
  if (out.back() == '/' || isDir(out)) {
    makeDirs(out);
    const std::string dir = out.back() == '/' ? out : out + "/";
    char stamp[32];
    const std::time_t t = std::time(nullptr);
    std::tm tm{};
    localtime_r(&t, &tm);
    std::strftime(stamp, sizeof stamp, "%Y%m%d-%H%M%S", &tm);
    std::string path = dir + "cocarry-" + stamp + ".lcmlog";
    for (int n = 1; exists(path); ++n) path = dir + "cocarry-" + stamp + "-" + std::to_string(n) + ".lcmlog";
    return path;
  }
  if (exists(out) && !force) throw InputError("--out: '" + out + "' exists (pass --force to overwrite)");
  const auto slash = out.rfind('/');
  if (slash != std::string::npos && slash > 0 && !isDir(out.substr(0, slash)))
    throw InputError("--out: directory '" + out.substr(0, slash) + "' does not exist");
  return out;
}

int64_t ownUdpDrops() {
  // Socket inodes of this process.
  std::set<std::string> inodes;
  if (DIR* d = opendir("/proc/self/fd")) {
    while (const dirent* e = readdir(d)) {
      char target[64];
      const std::string fd = std::string("/proc/self/fd/") + e->d_name;
      const ssize_t n = readlink(fd.c_str(), target, sizeof target - 1);
      if (n <= 0) continue;
      target[n] = 0;
      const std::string t(target);
      if (t.rfind("socket:[", 0) == 0) inodes.insert(t.substr(8, t.size() - 9));
    }
    closedir(d);
  } else {
    return -1;
  }
  std::ifstream in("/proc/net/udp");
  if (!in) return -1;
  std::string line;
  std::getline(in, line);  // header: sl local rem st tx:rx tr:tm retrnsmt uid timeout inode ref pointer drops
  int64_t drops = 0;
  while (std::getline(in, line)) {
    std::istringstream f(line);
    std::vector<std::string> col;
    for (std::string c; f >> c;) col.push_back(c);
    if (col.size() >= 13 && inodes.count(col[9])) drops += std::stoll(col[12]);
  }
  return drops;
}

Recorder::Recorder(bus::Bus& bus, bus::ProcessMonitor& monitor, const std::string& path, const RecorderOptions& opt,
                   Source source)
    : bus_(bus), monitor_(monitor), opt_(opt), path_(path) {
  log_ = std::make_unique<lcm::LogFile>(path_, "w");
  if (!log_->good()) throw InputError("cannot create log file '" + path_ + "': " + std::strerror(errno));
  if (opt_.write_buffer_bytes > 0) {
    // Before any I/O on the stream (setvbuf's rule): nothing is written until this many bytes are buffered.
    file_buf_.reset(new char[static_cast<size_t>(opt_.write_buffer_bytes)]);
    std::setvbuf(log_->getFilePtr(), file_buf_.get(), _IOFBF, static_cast<size_t>(opt_.write_buffer_bytes));
  }
  if (source == Source::kSubscription) {
    sub_ = bus_.lcm().subscribe(opt_.channels, &Recorder::onRaw, this);
    if (!sub_) throw InputError("--channels '" + opt_.channels + "': LCM refused the subscription (bad regex?)");
    sub_->setQueueCapacity(opt_.queue_capacity);
  } else {
    // LCM's rule: the regex must match the whole channel name.
    const std::string whole = "^(" + opt_.channels + ")$";
    if (regcomp(&regex_, whole.c_str(), REG_EXTENDED | REG_NOSUB) != 0)
      throw InputError("--channels '" + opt_.channels + "': not a POSIX extended regex");
    regex_ok_ = true;
  }
}

Recorder::~Recorder() {
  if (sub_) bus_.lcm().unsubscribe(sub_);
  flush();
  if (regex_ok_) regfree(&regex_);
}

void Recorder::flush() {
  if (log_ && log_->getFilePtr()) std::fflush(log_->getFilePtr());
}

Recorder::Entry& Recorder::entry(const std::string& channel, bool matched) {
  auto it = entries_.find(channel);
  if (it != entries_.end()) return it->second;
  Entry e;
  e.match = matched || (regex_ok_ && regexec(&regex_, channel.c_str(), 0, nullptr, 0) == 0);
  if (e.match) {
    e.count = &counts_[channel];
    const bool own = own_stats_ < opt_.max_stat_channels;
    if (own) ++own_stats_;
    e.stats = &monitor_.channel(own ? channel : "(other)");
  }
  return entries_.emplace(channel, e).first->second;
}

void Recorder::write(Entry& e, const std::string& channel, const uint8_t* data, size_t size, int64_t recv_utime) {
  lcm::LogEvent ev;
  ev.eventnum = 0;  // lcm numbers events itself
  ev.timestamp = recv_utime;
  ev.channel = channel;
  ev.datalen = static_cast<int32_t>(size);
  ev.data = const_cast<uint8_t*>(data);
  if (log_->writeEvent(&ev) != 0) ++write_errors_;
  ++e.count->events;
  e.count->bytes += static_cast<int64_t>(size);
  ++total_.events;
  total_.bytes += static_cast<int64_t>(size);
  ++e.stats->accepted;
}

bool Recorder::record(const std::string& channel, const uint8_t* data, size_t size, int64_t recv_utime) {
  Entry& e = entry(channel, false);
  if (!e.match) return false;
  write(e, channel, data, size, recv_utime);
  return true;
}

void Recorder::onRaw(const lcm::ReceiveBuffer* rbuf, const std::string& channel) {
  write(entry(channel, true), channel, static_cast<const uint8_t*>(rbuf->data), rbuf->data_size, rbuf->recv_utime);
}

}  // namespace cocarry::logger
