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

Recorder::Recorder(bus::Bus& bus, bus::ProcessMonitor& monitor, const std::string& path, const RecorderOptions& opt)
    : bus_(bus), monitor_(monitor), opt_(opt), path_(path) {
  log_ = std::make_unique<lcm::LogFile>(path_, "w");
  if (!log_->good()) throw InputError("cannot create log file '" + path_ + "': " + std::strerror(errno));
  sub_ = bus_.lcm().subscribe(opt_.channels, &Recorder::onRaw, this);
  if (!sub_) throw InputError("--channels '" + opt_.channels + "': LCM refused the subscription (bad regex?)");
  sub_->setQueueCapacity(opt_.queue_capacity);
}

Recorder::~Recorder() {
  if (sub_) bus_.lcm().unsubscribe(sub_);
  flush();
}

void Recorder::flush() {
  if (log_ && log_->getFilePtr()) std::fflush(log_->getFilePtr());
}

void Recorder::onRaw(const lcm::ReceiveBuffer* rbuf, const std::string& channel) {
  lcm::LogEvent ev;
  ev.eventnum = 0;  // lcm numbers events itself
  ev.timestamp = rbuf->recv_utime;
  ev.channel = channel;
  ev.datalen = static_cast<int32_t>(rbuf->data_size);
  ev.data = rbuf->data;
  if (log_->writeEvent(&ev) != 0) ++write_errors_;
  ChannelCount& c = counts_[channel];
  ++c.events;
  c.bytes += rbuf->data_size;
  ++total_.events;
  total_.bytes += rbuf->data_size;
  auto it = stats_.find(channel);
  if (it == stats_.end()) {
    const bool own = static_cast<int>(stats_.size()) < opt_.max_stat_channels;
    it = stats_.emplace(channel, &monitor_.channel(own ? channel : "(other)")).first;
  }
  ++it->second->accepted;
}

}  // namespace cocarry::logger
