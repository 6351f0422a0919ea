// launch::CpuLease: one core per lockstep loop, shared through lock files among independent processes.
#include <dirent.h>
#include <gtest/gtest.h>
#include <sched.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <numeric>
#include <string>
#include <thread>

#include "cocarry/tools/launch/cpu_lease.hpp"

namespace {

using cocarry::launch::CpuLease;

struct TempDir {
  std::string path;
  TempDir() {
    char t[] = "/tmp/cocarry-lease-test.XXXXXX";
    path = mkdtemp(t);
  }
  ~TempDir() { (void)!std::system(("rm -rf '" + path + "'").c_str()); }
};

std::vector<int> affinityOf(pid_t pid) {
  cpu_set_t set;
  CPU_ZERO(&set);
  std::vector<int> out;
  if (sched_getaffinity(pid, sizeof set, &set) != 0) return out;
  for (int c = 0; c < CPU_SETSIZE; ++c)
    if (CPU_ISSET(c, &set)) out.push_back(c);
  return out;
}

int total(const std::vector<int>& v) {
  return std::accumulate(v.begin(), v.end(), 0);
}

// These tests need two cores to choose between: CI's machines have two.
void needTwoCores() {
  ASSERT_GE(cocarry::launch::allowedCpus().size(), 2u) << "CpuLease's tests need two cores (CI runs on two)";
}

TEST(CpuLease, EachLeaseTakesTheCoreWithTheFewestAndTiesGoToTheLowest) {
  needTwoCores();
  TempDir d;
  const std::vector<int> cpus = cocarry::launch::allowedCpus();
  std::vector<std::unique_ptr<CpuLease>> leases;
  for (size_t i = 0; i < cpus.size(); ++i) {
    leases.push_back(CpuLease::acquire(d.path));
    ASSERT_TRUE(leases.back());
    EXPECT_EQ(leases.back()->cpu(), cpus[i]) << "lease " << i;
  }
  EXPECT_EQ(leases[0]->counts(), std::vector<int>(cpus.size(), 1));
  // Every core holds one: the next goes to the lowest.
  leases.push_back(CpuLease::acquire(d.path));
  EXPECT_EQ(leases.back()->cpu(), cpus[0]);
  std::vector<int> want(cpus.size(), 1);
  want[0] = 2;
  EXPECT_EQ(leases[0]->counts(), want);
  leases.clear();
  auto again = CpuLease::acquire(d.path);
  ASSERT_TRUE(again);
  EXPECT_EQ(again->counts()[0], 1) << "released leases still counted";
  EXPECT_EQ(total(again->counts()), 1);
}

TEST(CpuLease, ALeaseEndsWithTheProcessHoldingIt) {
  needTwoCores();
  TempDir d;
  int to_child[2], from_child[2];
  ASSERT_EQ(pipe(to_child), 0);
  ASSERT_EQ(pipe(from_child), 0);
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    auto l = CpuLease::acquire(d.path);
    const char c = l ? static_cast<char>(l->cpu()) : -1;
    (void)!write(from_child[1], &c, 1);
    char x;
    (void)!read(to_child[0], &x, 1);  // hold it until told; then die without releasing it
    _exit(0);
  }
  char child_cpu = -1;
  ASSERT_EQ(read(from_child[0], &child_cpu, 1), 1);
  ASSERT_GE(child_cpu, 0);
  {
    auto mine = CpuLease::acquire(d.path);
    ASSERT_TRUE(mine);
    EXPECT_NE(mine->cpu(), child_cpu) << "the other process's lease was not counted";
    EXPECT_EQ(total(mine->counts()), 2);
  }
  (void)!write(to_child[1], "x", 1);
  int ws = 0;
  ASSERT_EQ(waitpid(pid, &ws, 0), pid);
  auto after = CpuLease::acquire(d.path);
  ASSERT_TRUE(after);
  EXPECT_EQ(total(after->counts()), 1) << "a dead process's lease is still held";
  EXPECT_EQ(after->cpu(), cocarry::launch::allowedCpus()[0]);
}

TEST(CpuLease, ALeaseMovesWhenAnotherCoreHasTwoFewerAndNotForOne) {
  needTwoCores();
  TempDir d;
  const std::vector<int> cpus = cocarry::launch::allowedCpus();
  std::vector<std::unique_ptr<CpuLease>> leases;
  for (size_t i = 0; i < cpus.size() + 1; ++i) leases.push_back(CpuLease::acquire(d.path));
  // cpus[0] holds two (leases 0 and the last), every other core one: one fewer is no reason to move.
  EXPECT_FALSE(leases[0]->rebalance());
  EXPECT_FALSE(leases.back()->rebalance());
  EXPECT_EQ(leases.back()->cpu(), cpus[0]);
  leases[1].reset();  // cpus[1]'s loop ended: two on cpus[0], none on cpus[1]
  EXPECT_TRUE(leases.back()->rebalance());
  EXPECT_EQ(leases.back()->cpu(), cpus[1]);
  EXPECT_FALSE(leases[0]->rebalance()) << "both moved for one free core";
  EXPECT_EQ(leases[0]->cpu(), cpus[0]);
  std::vector<int> want(cpus.size(), 1);
  EXPECT_EQ(leases[0]->counts(), want);
}

TEST(CpuLease, PinTreePinsAChildsThreadsAndUnpinTreeGivesTheCoresBack) {
  needTwoCores();
  const std::vector<int> cpus = cocarry::launch::allowedCpus();
  int go[2];
  ASSERT_EQ(pipe(go), 0);
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    close(go[1]);
    std::thread t([&] {
      char x;
      (void)!read(go[0], &x, 1);
    });
    t.join();
    _exit(0);
  }
  close(go[0]);
  // Its second thread exists once /proc lists two tasks.
  for (int i = 0; i < 200; ++i) {
    std::string n = "/proc/" + std::to_string(pid) + "/task";
    int tasks = 0;
    if (DIR* dd = opendir(n.c_str())) {
      while (const dirent* e = readdir(dd)) tasks += e->d_name[0] != '.';
      closedir(dd);
    }
    if (tasks == 2) break;
    usleep(5000);
  }
  EXPECT_EQ(CpuLease::pinTree(pid, cpus[1]), 2);
  EXPECT_EQ(affinityOf(pid), std::vector<int>{cpus[1]});
  EXPECT_EQ(CpuLease::unpinTree(pid, cpus), 2);
  EXPECT_EQ(affinityOf(pid), cpus);
  close(go[1]);
  int ws = 0;
  waitpid(pid, &ws, 0);
}

TEST(CpuLease, OnOneCoreThereIsNothingToLease) {
  TempDir d;
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    cpu_set_t one;
    CPU_ZERO(&one);
    CPU_SET(cocarry::launch::allowedCpus().at(0), &one);
    if (sched_setaffinity(0, sizeof one, &one) != 0) _exit(2);
    _exit(CpuLease::acquire(d.path) == nullptr ? 0 : 1);
  }
  int ws = 0;
  ASSERT_EQ(waitpid(pid, &ws, 0), pid);
  ASSERT_TRUE(WIFEXITED(ws));
  EXPECT_EQ(WEXITSTATUS(ws), 0) << "a lease was taken where only one core is allowed";
}

TEST(CpuLease, ADirectoryThatCannotBeMadeIsAnErrorNamingIt) {
  needTwoCores();
  try {
    CpuLease::acquire("/proc/cocarry-no-such/leases");
    FAIL() << "no error";
  } catch (const cocarry::LaunchError& e) {
    EXPECT_NE(std::string(e.what()).find("/proc/cocarry-no-such/leases"), std::string::npos) << e.what();
  }
}

}  // namespace
