#include "cocarry/processes/viewer/netns.hpp"

#include <fcntl.h>
#include <sched.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <thread>

#include "cocarry/util/error.hpp"

namespace cocarry::viewer {

namespace {
bool sameNs(const std::string& a, const std::string& b) {
  struct stat sa, sb;
  if (stat(a.c_str(), &sa) != 0 || stat(b.c_str(), &sb) != 0) return false;
  return sa.st_ino == sb.st_ino && sa.st_dev == sb.st_dev;
}
}  // namespace

void joinNetns(const std::string& path, double wait_s) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(wait_s);
  const std::string self = "/proc/thread-self/ns/net";
  while (wait_s > 0) {
    struct stat st;
    const bool exists = stat(path.c_str(), &st) == 0;
    if (exists && !sameNs(path, self)) break;
    if (std::chrono::steady_clock::now() > deadline)
      throw LaunchError("cocarry-viewer: --netns " + path +
                        (exists ? " is still this process's namespace" : " does not exist") + " after " +
                        std::to_string(wait_s) + " s");
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  const int fd = open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw LaunchError("cocarry-viewer: cannot open --netns " + path + ": " + std::strerror(errno));
  const int rc = setns(fd, CLONE_NEWNET);
  const int err = errno;
  close(fd);
  if (rc != 0)
    throw LaunchError("cocarry-viewer: cannot join the network namespace " + path + ": " + std::strerror(err) +
                      (err == EPERM ? " (needs CAP_SYS_ADMIN: run as root)" : ""));
}

}  // namespace cocarry::viewer
