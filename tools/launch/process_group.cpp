#include "cocarry/tools/launch/process_group.hpp"

#include <fcntl.h>
#include <linux/close_range.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstring>
#include <numeric>
#include <thread>

namespace cocarry::launch {

namespace {
constexpr auto kReapPoll = std::chrono::milliseconds(10);
}

std::string ExitStatus::describe() const {
  if (!signaled) return "exit status " + std::to_string(code);
  const char* s = strsignal(signal);
  return "killed by signal " + std::to_string(signal) + " (" + (s ? s : "?") + ")";
}

ExitStatus ExitStatus::fromWaitStatus(int wstatus) {
  ExitStatus st;
  if (WIFSIGNALED(wstatus)) {
    st.signaled = true;
    st.signal = WTERMSIG(wstatus);
  } else {
    st.code = WEXITSTATUS(wstatus);
  }
  return st;
}

ProcessGroup::ProcessGroup(StopPolicy policy) : policy_(policy) {
  // Orphaned grandchildren (e.g. the background jobs of a `sh -c` child) are re-parented to us, so we can reap
  // them and see when a child's whole process group is gone.
  prctl(PR_SET_CHILD_SUBREAPER, 1);
}

void ProcessGroup::reap(std::vector<ExitEvent>* out) {
  int ws = 0;
  pid_t r;
  while ((r = waitpid(-1, &ws, WNOHANG)) > 0) {
    for (int i = 0; i < size(); ++i) {
      Proc& p = procs_[static_cast<size_t>(i)];
      if (p.pid != r) continue;
      p.pid = -1;
      p.last = ExitStatus::fromWaitStatus(ws);
      if (out) out->push_back(ExitEvent{i, p.name, p.last});
    }
    // Any other pid was an orphaned grandchild: reaped, nothing to report.
  }
}

bool ProcessGroup::groupAlive(pid_t pgid) const {
  return pgid > 0 && ::kill(-pgid, 0) == 0;
}

ProcessGroup::~ProcessGroup() {
  stopAll();
}

int ProcessGroup::add(const std::string& name, const std::vector<std::string>& argv) {
  if (argv.empty()) throw LaunchError("process '" + name + "': empty command");
  Proc p;
  p.name = name;
  p.argv = argv;
  procs_.push_back(std::move(p));
  return size() - 1;
}

void ProcessGroup::start(int index) {
  Proc& p = procs_.at(static_cast<size_t>(index));
  if (p.pid > 0) throw LaunchError("process '" + p.name + "' is already running (pid " + std::to_string(p.pid) + ")");
  // The child reports a failed exec through a close-on-exec pipe: EOF means exec succeeded.
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) throw LaunchError("process '" + p.name + "': pipe: " + std::strerror(errno));
  std::vector<char*> args;
  for (auto& a : p.argv) args.push_back(a.data());
  args.push_back(nullptr);
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) {
    const int e = errno;
    close(fds[0]);
    close(fds[1]);
    throw LaunchError("process '" + p.name + "': fork: " + std::strerror(e));
  }
  if (pid == 0) {
    close(fds[0]);
    setpgid(0, 0);
    prctl(PR_SET_PDEATHSIG, SIGTERM);  // do not outlive a launcher that was killed
    if (getppid() != parent) _exit(127);
    // The launcher's own descriptors (its LCM sockets above all) must not leak into children: a child holding an
    // unread socket joined to the multicast group only fills it and counts drops. The exec-error pipe is already
    // close-on-exec, so marking everything close-on-exec keeps it usable until execvp.
    close_range(3, ~0U, CLOSE_RANGE_CLOEXEC);
    sigset_t none;
    sigemptyset(&none);
    sigprocmask(SIG_SETMASK, &none, nullptr);
    ::signal(SIGINT, SIG_DFL);
    ::signal(SIGTERM, SIG_DFL);
    ::signal(SIGPIPE, SIG_DFL);
    execvp(args[0], args.data());
    const int e = errno;
    (void)!write(fds[1], &e, sizeof e);
    _exit(127);
  }
  setpgid(pid, pid);  // also here, so the group exists before we ever signal it
  close(fds[1]);
  int child_errno = 0;
  ssize_t n;
  do {
    n = read(fds[0], &child_errno, sizeof child_errno);
  } while (n < 0 && errno == EINTR);
  close(fds[0]);
  if (n > 0) {
    int ws = 0;
    waitpid(pid, &ws, 0);
    throw LaunchError("process '" + p.name + "': cannot execute '" + p.argv[0] + "': " + std::strerror(child_errno));
  }
  p.pid = pid;
  p.start_seq = starts_++;
}

std::vector<ExitEvent> ProcessGroup::poll() {
  std::vector<ExitEvent> out;
  reap(&out);
  return out;
}

bool ProcessGroup::running(int index) const {
  return procs_.at(static_cast<size_t>(index)).pid > 0;
}
pid_t ProcessGroup::pid(int index) const {
  return procs_.at(static_cast<size_t>(index)).pid;
}
const std::string& ProcessGroup::name(int index) const {
  return procs_.at(static_cast<size_t>(index)).name;
}

void ProcessGroup::signal(int index, int sig) {
  const Proc& p = procs_.at(static_cast<size_t>(index));
  if (p.pid > 0 && ::kill(-p.pid, sig) != 0) ::kill(p.pid, sig);
}

bool ProcessGroup::waitFor(int index, double seconds, ExitStatus& st) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  for (;;) {
    reap(nullptr);
    if (!running(index)) {
      st = procs_[static_cast<size_t>(index)].last;
      return true;
    }
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(kReapPoll);
  }
}

bool ProcessGroup::waitGroupGone(pid_t pgid, double seconds) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  for (;;) {
    reap(nullptr);
    if (!groupAlive(pgid)) return true;
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(kReapPoll);
  }
}

ExitStatus ProcessGroup::stop(int index) {
  ExitStatus st;
  if (!running(index)) return st;
  const pid_t pgid = pid(index);
  signal(index, SIGINT);
  if (!waitFor(index, policy_.sigint_grace_s, st)) {
    signal(index, SIGTERM);
    if (!waitFor(index, policy_.sigterm_grace_s, st)) {
      signal(index, SIGKILL);
      waitFor(index, 1e9, st);
    }
  }
  // The child is gone; what it started in its group (background jobs ignore SIGINT) must go too.
  if (groupAlive(pgid)) {
    ::kill(-pgid, SIGTERM);
    if (!waitGroupGone(pgid, policy_.sigterm_grace_s)) {
      ::kill(-pgid, SIGKILL);
      waitGroupGone(pgid, policy_.sigterm_grace_s);
    }
  }
  return st;
}

std::vector<ExitEvent> ProcessGroup::stopAll() {
  std::vector<int> order(static_cast<size_t>(size()));
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [this](int a, int b) {
    return procs_[static_cast<size_t>(a)].start_seq > procs_[static_cast<size_t>(b)].start_seq;
  });
  std::vector<ExitEvent> out;
  for (int i : order)
    if (running(i)) out.push_back(ExitEvent{i, name(i), stop(i)});
  return out;
}

}  // namespace cocarry::launch
