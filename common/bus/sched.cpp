#include "cocarry/bus/sched.hpp"

#include <sched.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <stdexcept>

namespace cocarry::bus {
namespace {
// CAP_SYS_NICE in the effective set (/proc/self/status CapEff, bit 23).
bool hasCapSysNice() {
  std::ifstream f("/proc/self/status");
  std::string key;
  while (f >> key) {
    if (key == "CapEff:") {
      std::string hex;
      f >> hex;
      return (std::stoull(hex, nullptr, 16) >> 23) & 1ULL;
    }
    f.ignore(4096, '\n');
  }
  return false;
}
}  // namespace

void addSchedOptions(CLI::App& app, SchedOptions& opt) {
  app.add_option("--rt-priority", opt.rt_priority,
                 "run this control-loop process under SCHED_FIFO at this priority (1-99; 0: the ordinary scheduler). "
                 "Needs root, CAP_SYS_NICE or an RLIMIT_RTPRIO of at least the priority")
      ->check(CLI::Range(0, 99))
      ->capture_default_str();
}

bool mayUseFifo(int priority) {
  if (priority <= 0) return true;
  if (geteuid() == 0 || hasCapSysNice()) return true;
  rlimit r{};
  return getrlimit(RLIMIT_RTPRIO, &r) == 0 && (r.rlim_cur == RLIM_INFINITY || r.rlim_cur >= rlim_t(priority));
}

std::string applySched(const SchedOptions& opt) {
  if (opt.rt_priority <= 0) return "";
  if (opt.rt_priority > 99) throw std::runtime_error("--rt-priority " + std::to_string(opt.rt_priority) + ": 1-99");
  sched_param sp{};
  sp.sched_priority = opt.rt_priority;
  if (sched_setscheduler(0, SCHED_FIFO, &sp) != 0) {
    const int e = errno;
    throw std::runtime_error("--rt-priority " + std::to_string(opt.rt_priority) + ": cannot run under SCHED_FIFO (" +
                             std::strerror(e) +
                             "): run as root, give the binary CAP_SYS_NICE (setcap cap_sys_nice+ep), or raise "
                             "RLIMIT_RTPRIO (ulimit -r); --rt-priority 0 runs it with the ordinary scheduler");
  }
  return "SCHED_FIFO priority " + std::to_string(opt.rt_priority);
}

}  // namespace cocarry::bus
