#include "cocarry/tools/launch/cpu_lease.hpp"

#include <dirent.h>
#include <fcntl.h>
#include <sched.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>

namespace cocarry::launch {

namespace {

std::string slotPath(const std::string& dir, int cpu, int k) {
  return dir + "/cpu" + std::to_string(cpu) + "." + std::to_string(k);
}

/// Whether someone holds the lock of `path` (a slot file that exists).
bool held(const std::string& path) {
  const int fd = open(path.c_str(), O_RDWR | O_CLOEXEC);
  if (fd < 0) return false;
  const bool busy = flock(fd, LOCK_EX | LOCK_NB) != 0 && errno == EWOULDBLOCK;
  close(fd);  // releases the lock if we got it
  return busy;
}

/// The slot files of `dir`: cpu number -> slot numbers present.
std::map<int, std::vector<int>> slotFiles(const std::string& dir) {
  std::map<int, std::vector<int>> out;
  DIR* d = opendir(dir.c_str());
  if (!d) return out;
  while (const dirent* e = readdir(d)) {
    int cpu = -1, k = -1;
    char tail = 0;
    if (std::sscanf(e->d_name, "cpu%d.%d%c", &cpu, &k, &tail) == 2 && cpu >= 0 && k >= 0) out[cpu].push_back(k);
  }
  closedir(d);
  return out;
}

int setAffinity(pid_t tid, const std::vector<int>& cpus) {
  cpu_set_t set;
  CPU_ZERO(&set);
  for (int c : cpus) CPU_SET(c, &set);
  return sched_setaffinity(tid, sizeof set, &set) == 0 ? 1 : 0;
}

/// `root` and its descendants (by /proc/<pid>/stat's parent pid).
std::vector<pid_t> tree(pid_t root) {
  std::map<pid_t, std::vector<pid_t>> kids;
  if (DIR* d = opendir("/proc")) {
    while (const dirent* e = readdir(d)) {
      char* end = nullptr;
      const long pid = std::strtol(e->d_name, &end, 10);
      if (pid <= 0 || *end) continue;
      std::ifstream f("/proc/" + std::string(e->d_name) + "/stat");
      std::string s((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
      const size_t rp = s.rfind(')');  // the command name may hold spaces and parentheses
      if (rp == std::string::npos) continue;
      std::istringstream rest(s.substr(rp + 1));
      char state = 0;
      long ppid = 0;
      if (rest >> state >> ppid) kids[static_cast<pid_t>(ppid)].push_back(static_cast<pid_t>(pid));
    }
    closedir(d);
  }
  std::vector<pid_t> out = {root};
  for (size_t i = 0; i < out.size(); ++i)
    for (pid_t c : kids[out[i]]) out.push_back(c);
  return out;
}

int setTree(pid_t pid, const std::vector<int>& cpus) {
  int n = 0;
  for (pid_t p : tree(pid == 0 ? getpid() : pid)) {
    DIR* d = opendir(("/proc/" + std::to_string(p) + "/task").c_str());
    if (!d) continue;  // ended meanwhile
    while (const dirent* e = readdir(d)) {
      const long tid = std::strtol(e->d_name, nullptr, 10);
      if (tid > 0) n += setAffinity(static_cast<pid_t>(tid), cpus);
    }
    closedir(d);
  }
  return n;
}

}  // namespace

std::vector<int> allowedCpus() {
  cpu_set_t set;
  CPU_ZERO(&set);
  std::vector<int> out;
  if (sched_getaffinity(0, sizeof set, &set) != 0) return out;
  for (int c = 0; c < CPU_SETSIZE; ++c)
    if (CPU_ISSET(c, &set)) out.push_back(c);
  return out;
}

CpuLease::CpuLease(std::string dir, std::vector<int> cpus) : dir_(std::move(dir)), cpus_(std::move(cpus)) {}

std::unique_ptr<CpuLease> CpuLease::acquire(const std::string& dir) {
  std::vector<int> cpus = launch::allowedCpus();
  if (cpus.size() < 2) return nullptr;
  if (mkdir(dir.c_str(), 0777) != 0 && errno != EEXIST)
    throw LaunchError("CPU lease directory '" + dir + "': " + std::strerror(errno));
  std::unique_ptr<CpuLease> lease(new CpuLease(dir, std::move(cpus)));
  const int lk = lease->lockDir();
  const std::vector<int> n = lease->countLocked(false);
  const size_t best = static_cast<size_t>(std::min_element(n.begin(), n.end()) - n.begin());
  try {
    lease->slot_fd_ = lease->takeSlot(lease->cpus_[best]);
  } catch (...) {
    close(lk);
    throw;
  }
  lease->cpu_ = lease->cpus_[best];
  close(lk);
  return lease;
}

CpuLease::~CpuLease() {
  if (slot_fd_ >= 0) close(slot_fd_);
}

int CpuLease::lockDir() const {
  const std::string p = dir_ + "/lock";
  const int fd = open(p.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
  if (fd < 0) throw LaunchError("CPU lease lock '" + p + "': " + std::strerror(errno));
  while (flock(fd, LOCK_EX) != 0) {
    if (errno == EINTR) continue;
    const int e = errno;
    close(fd);
    throw LaunchError("CPU lease lock '" + p + "': " + std::strerror(e));
  }
  return fd;
}

std::vector<int> CpuLease::countLocked(bool exclude_own) const {
  const auto files = slotFiles(dir_);
  std::vector<int> n(cpus_.size(), 0);
  for (size_t i = 0; i < cpus_.size(); ++i) {
    const auto it = files.find(cpus_[i]);
    if (it == files.end()) continue;
    for (int k : it->second) {
      const std::string p = slotPath(dir_, cpus_[i], k);
      if (exclude_own && p == slot_path_) continue;
      // Our own slot is held by our descriptor: a second open of it cannot lock it either, so it counts.
      if (held(p)) ++n[i];
    }
  }
  return n;
}

int CpuLease::takeSlot(int cpu) {
  for (int k = 0;; ++k) {
    const std::string p = slotPath(dir_, cpu, k);
    const int fd = open(p.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
    if (fd < 0) throw LaunchError("CPU lease '" + p + "': " + std::strerror(errno));
    if (flock(fd, LOCK_EX | LOCK_NB) == 0) {
      slot_path_ = p;
      return fd;
    }
    close(fd);
  }
}

std::vector<int> CpuLease::counts() const {
  const int lk = lockDir();
  std::vector<int> n = countLocked(false);
  close(lk);
  return n;
}

bool CpuLease::rebalance() {
  const int lk = lockDir();
  const std::vector<int> n = countLocked(false);
  const size_t own = static_cast<size_t>(std::find(cpus_.begin(), cpus_.end(), cpu_) - cpus_.begin());
  const size_t best = static_cast<size_t>(std::min_element(n.begin(), n.end()) - n.begin());
  bool moved = false;
  if (own < n.size() && n[own] - n[best] >= 2) {
    const int old_fd = slot_fd_;
    try {
      slot_fd_ = takeSlot(cpus_[best]);
      close(old_fd);
      cpu_ = cpus_[best];
      moved = true;
    } catch (...) {
      close(lk);
      throw;
    }
  }
  close(lk);
  return moved;
}

int CpuLease::pinTree(pid_t pid, int cpu) {
  return setTree(pid, {cpu});
}

int CpuLease::unpinTree(pid_t pid, const std::vector<int>& cpus) {
  return setTree(pid, cpus);
}

}  // namespace cocarry::launch
