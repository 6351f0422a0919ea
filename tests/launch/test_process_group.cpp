// The launcher's process-group and supervision logic, without a bus: real children (sleep, sh -c 'exit 3', ...),
// fake HEALTH through the supervisor's hooks.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <fstream>
#include <sstream>
#include <thread>

#include "cocarry/tools/launch/launch_file.hpp"
#include "cocarry/tools/launch/process_group.hpp"
#include "cocarry/tools/launch/supervisor.hpp"
#include "cocarry/util/parse.hpp"

namespace cocarry::launch {
namespace {

using namespace std::chrono_literals;

ExitEvent waitExit(ProcessGroup& g, std::chrono::milliseconds limit = 5000ms) {
  const auto end = std::chrono::steady_clock::now() + limit;
  while (std::chrono::steady_clock::now() < end) {
    auto ev = g.poll();
    if (!ev.empty()) return ev.front();
    std::this_thread::sleep_for(5ms);
  }
  ADD_FAILURE() << "no child ended within the limit";
  return {};
}

TEST(ProcessGroup, ExitCodeAndSignalAreReported) {
  ProcessGroup g;
  const int a = g.add("three", {"sh", "-c", "exit 3"});
  g.start(a);
  auto ev = waitExit(g);
  EXPECT_EQ(ev.name, "three");
  EXPECT_FALSE(ev.status.signaled);
  EXPECT_EQ(ev.status.code, 3);
  EXPECT_EQ(ev.status.describe(), "exit status 3");
  EXPECT_EQ(ev.status.shellCode(), 3);

  const int b = g.add("killed", {"sh", "-c", "kill -9 $$"});
  g.start(b);
  ev = waitExit(g);
  EXPECT_TRUE(ev.status.signaled);
  EXPECT_EQ(ev.status.signal, SIGKILL);
  EXPECT_EQ(ev.status.shellCode(), 128 + SIGKILL);
  EXPECT_NE(ev.status.describe().find("signal 9"), std::string::npos);
}

TEST(ProcessGroup, ExecFailureNamesProcessAndCommand) {
  ProcessGroup g;
  const int i = g.add("ghost", {"/no/such/binary-xyz"});
  try {
    g.start(i);
    FAIL() << "exec of a missing binary succeeded";
  } catch (const LaunchError& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find("'ghost'"), std::string::npos) << w;
    EXPECT_NE(w.find("/no/such/binary-xyz"), std::string::npos) << w;
    EXPECT_NE(w.find("No such file"), std::string::npos) << w;
  }
  EXPECT_FALSE(g.running(i));
}

TEST(ProcessGroup, StopSendsSigintFirst) {
  // The claim: stop() sends SIGINT first and returns as soon as the child has ended on it, without waiting out the
  // grace period. The exit signal shows the first half; the second needs a time bound, taken from the policy: a
  // stop that escalated or waited would take at least the SIGINT grace (20 s here), so anything below it proves
  // that it did not, however slow the machine (the child ends on SIGINT at once; a busy host delays that by
  // scheduling, milliseconds to a second, far below 20 s).
  constexpr double kIntGraceS = 20.0;
  ProcessGroup g(StopPolicy{kIntGraceS, 2.0});
  const int i = g.add("sleeper", {"sleep", "60"});
  g.start(i);
  EXPECT_TRUE(g.running(i));
  const auto t0 = std::chrono::steady_clock::now();
  const ExitStatus st = g.stop(i);
  EXPECT_TRUE(st.signaled);
  EXPECT_EQ(st.signal, SIGINT);
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), kIntGraceS);
  EXPECT_FALSE(g.running(i));
}

TEST(ProcessGroup, EscalatesToSigkillWhenSignalsAreIgnored) {
  ProcessGroup g(StopPolicy{0.2, 0.2});
  // The child ignores INT and TERM (trap '' ...), says so by creating a file, then sleeps in a loop. The test waits
  // for the file (not for a fixed 100 ms, which a busy machine overran: the child died of the SIGINT it had not
  // yet learned to ignore), up to 20 s.
  char tmpl[] = "/tmp/cocarry-pg-XXXXXX";
  ASSERT_NE(mkdtemp(tmpl), nullptr);
  const std::string ready = std::string(tmpl) + "/trapped";
  const int i = g.add("stubborn", {"sh", "-c", "trap '' INT TERM; touch " + ready + "; while :; do sleep 0.05; done"});
  g.start(i);
  const auto until = std::chrono::steady_clock::now() + 20s;
  while (access(ready.c_str(), F_OK) != 0 && std::chrono::steady_clock::now() < until) std::this_thread::sleep_for(5ms);
  ASSERT_EQ(access(ready.c_str(), F_OK), 0) << "the child did not install its traps within 20 s";
  const ExitStatus st = g.stop(i);
  unlink(ready.c_str());
  rmdir(tmpl);
  EXPECT_TRUE(st.signaled);
  EXPECT_EQ(st.signal, SIGKILL);
}

TEST(ProcessGroup, StopAllIsReverseStartOrder) {
  ProcessGroup g;
  const int a = g.add("a", {"sleep", "30"});
  const int b = g.add("b", {"sleep", "30"});
  const int c = g.add("c", {"sleep", "30"});
  g.start(a);
  g.start(c);
  g.start(b);
  const auto evs = g.stopAll();
  ASSERT_EQ(evs.size(), 3u);
  EXPECT_EQ(evs[0].name, "b");
  EXPECT_EQ(evs[1].name, "c");
  EXPECT_EQ(evs[2].name, "a");
}

TEST(ProcessGroup, SignalReachesTheWholeGroup) {
  // sh starts a grandchild; stopping the child's group must end the grandchild too.
  char tmpl[] = "/tmp/cocarry-pg-XXXXXX";
  ASSERT_NE(mkdtemp(tmpl), nullptr);
  const std::string pidfile = std::string(tmpl) + "/gc.pid";
  ProcessGroup g;
  const int i = g.add("parent", {"sh", "-c", "sleep 30 & echo $! > " + pidfile + "; wait"});
  g.start(i);
  pid_t gc = 0;
  for (int k = 0; k < 200 && gc == 0; ++k) {
    std::this_thread::sleep_for(10ms);
    std::ifstream(pidfile) >> gc;
  }
  ASSERT_GT(gc, 0);
  g.stop(i);
  bool gone = false;
  for (int k = 0; k < 200 && !gone; ++k) {
    gone = kill(gc, 0) != 0;
    if (!gone) std::this_thread::sleep_for(10ms);
  }
  EXPECT_TRUE(gone) << "grandchild " << gc << " survived";
  std::remove(pidfile.c_str());
  rmdir(tmpl);
}

// --- Supervisor with fake health ---------------------------------------------------------------------------------

ProcSpec spec(const std::string& name, std::vector<std::string> cmd, bool wait = false) {
  ProcSpec s;
  s.name = name;
  s.cmd = std::move(cmd);
  s.wait_health = wait;
  s.timeout_s = 1.0;
  s.backoff_s = 0.05;
  return s;
}

SupervisorOptions fast() {
  SupervisorOptions o;
  o.poll_s = 0.005;
  o.stop = StopPolicy{1.0, 1.0};
  return o;
}

TEST(Supervisor, CriticalDeathFailsAndNamesIt) {
  std::ostringstream log;
  Supervisor s({spec("long", {"sleep", "30"}), spec("crash", {"sh", "-c", "exit 3"})}, fast(), {}, log);
  EXPECT_EQ(s.run(), kExitFailure);
  EXPECT_NE(log.str().find("FATAL: critical process 'crash' ended (exit status 3)"), std::string::npos) << log.str();
  EXPECT_NE(log.str().find("stopped 'long'"), std::string::npos) << log.str();
}

TEST(Supervisor, NonCriticalDeathIsReportedAndTheRestGoesOn) {
  std::ostringstream log;
  auto opt = fast();
  opt.until = "main";
  auto helper = spec("helper", {"sh", "-c", "exit 5"});
  helper.critical = false;
  Supervisor s({helper, spec("main", {"sh", "-c", "sleep 0.3; exit 7"})}, opt, {}, log);
  EXPECT_EQ(s.run(), 7);  // --until: main's status
  EXPECT_NE(log.str().find("'helper' ended (exit status 5); not critical"), std::string::npos) << log.str();
}

TEST(Supervisor, UntilReturnsSignalAsShellCode) {
  std::ostringstream log;
  auto opt = fast();
  opt.until = "k";
  Supervisor s({spec("k", {"sh", "-c", "kill -TERM $$"})}, opt, {}, log);
  EXPECT_EQ(s.run(), 128 + SIGTERM);
}

TEST(Supervisor, RestartOnFailureWithBackoffThenGivesUp) {
  std::ostringstream log;
  auto r = spec("flaky", {"sh", "-c", "exit 4"});
  r.restart = Restart::OnFailure;
  r.max_restarts = 3;
  const auto t0 = std::chrono::steady_clock::now();
  Supervisor s({r}, fast(), {}, log);
  EXPECT_EQ(s.run(), kExitFailure);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(s.restarts()[0], 3);
  EXPECT_GE(secs, 0.05 + 0.1 + 0.2);  // back-off doubles: 0.05, 0.1, 0.2 s
  EXPECT_NE(log.str().find("restarting in 0.05 s (restart 1 of 3)"), std::string::npos) << log.str();
  EXPECT_NE(log.str().find("restarting in 0.20 s (restart 3 of 3)"), std::string::npos) << log.str();
  EXPECT_NE(log.str().find("giving up"), std::string::npos);
}

TEST(Supervisor, RestartedProcessThatRecoversKeepsRunning) {
  char tmpl[] = "/tmp/cocarry-sup-XXXXXX";
  ASSERT_NE(mkdtemp(tmpl), nullptr);
  const std::string marker = std::string(tmpl) + "/once";
  std::ostringstream log;
  auto r = spec("recovers",
                {"sh", "-c", "if [ -e " + marker + " ]; then sleep 0.3; exit 0; fi; touch " + marker + "; exit 1"});
  r.restart = Restart::OnFailure;
  auto opt = fast();
  opt.until = "recovers";
  Supervisor s({r}, opt, {}, log);
  EXPECT_EQ(s.run(), 0);
  EXPECT_EQ(s.restarts()[0], 1);
  std::remove(marker.c_str());
  rmdir(tmpl);
}

TEST(Supervisor, WaitsForHealthBeforeStartingTheNext) {
  std::ostringstream log;
  // "second" may start only once "first" is healthy; health for "first" appears 0.3 s after it starts.
  int64_t first_start = 0;
  SupervisorHooks h;
  h.health_seen = [&](const std::string& name, int64_t since) {
    if (name != "first") return false;
    if (first_start == 0) first_start = since;
    return steadyUs() - since > 300000;
  };
  auto opt = fast();
  opt.until = "second";
  Supervisor s({spec("first", {"sleep", "30"}, true), spec("second", {"true"})}, opt, h, log);
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(s.run(), 0);
  EXPECT_GE(std::chrono::steady_clock::now() - t0, 300ms);
  const std::string out = log.str();
  EXPECT_LT(out.find("'first' is up"), out.find("started 'second'")) << out;
}

TEST(Supervisor, HealthTimeoutIsFatalForCritical) {
  std::ostringstream log;
  SupervisorHooks h;
  h.health_seen = [](const std::string&, int64_t) { return false; };
  h.health_names = [] { return std::vector<std::string>{"cocarry-logger"}; };
  auto p = spec("logger", {"sleep", "30"}, true);
  p.timeout_s = 0.2;
  Supervisor s({p}, fast(), h, log);
  EXPECT_EQ(s.run(), kExitFailure);
  EXPECT_NE(log.str().find("'logger' published no HEALTH"), std::string::npos) << log.str();
  EXPECT_NE(log.str().find("HEALTH was seen from: cocarry-logger"), std::string::npos) << log.str();
}

TEST(Supervisor, StopRequestStopsEverythingWithSignalCode) {
  std::ostringstream log;
  SupervisorHooks h;
  const auto t0 = std::chrono::steady_clock::now();
  h.stop_requested = [t0] { return std::chrono::steady_clock::now() - t0 > 200ms ? SIGINT : 0; };
  Supervisor s({spec("a", {"sleep", "30"}), spec("b", {"sleep", "30"})}, fast(), h, log);
  EXPECT_EQ(s.run(), 128 + SIGINT);
  const std::string out = log.str();
  EXPECT_LT(out.find("stopped 'b'"), out.find("stopped 'a'")) << out;
}

TEST(Supervisor, UnknownUntilIsBadInput) {
  std::ostringstream log;
  auto opt = fast();
  opt.until = "nobody";
  EXPECT_THROW(Supervisor({spec("a", {"true"})}, opt, {}, log), InputError);
}

// --- Launch files and --proc ---------------------------------------------------------------------------------------

std::string writeTemp(const std::string& text) {
  char tmpl[] = "/tmp/cocarry-launch-XXXXXX.yaml";
  const int fd = mkstemps(tmpl, 5);
  EXPECT_GE(fd, 0);
  EXPECT_EQ(write(fd, text.data(), text.size()), static_cast<ssize_t>(text.size()));
  close(fd);
  return tmpl;
}

std::string loadError(const std::string& yaml) {
  const std::string path = writeTemp(yaml);
  try {
    loadLaunchFile(path, {});
  } catch (const InputError& e) {
    std::remove(path.c_str());
    return e.what();
  }
  std::remove(path.c_str());
  return "";
}

TEST(LaunchFile, ParsesAllKeys) {
  const std::string path = writeTemp(R"(processes:
  - name: cocarry-logger
    cmd: [cocarry-logger, record, --out, /tmp/logs/]
  - name: plant
    cmd: [cocarry-plant]
    wait_health: false
    timeout_s: 4.5
    restart: on-failure
    critical: false
    max_restarts: 7
    backoff_s: 0.25
)");
  LaunchDefaults d;
  d.timeout_s = 9;
  const auto specs = loadLaunchFile(path, d);
  std::remove(path.c_str());
  ASSERT_EQ(specs.size(), 2u);
  EXPECT_EQ(specs[0].name, "cocarry-logger");
  EXPECT_EQ(specs[0].cmd.size(), 4u);
  EXPECT_TRUE(specs[0].wait_health);
  EXPECT_TRUE(specs[0].critical);
  EXPECT_EQ(specs[0].timeout_s, 9);
  EXPECT_EQ(specs[0].restart, Restart::Never);
  EXPECT_FALSE(specs[1].wait_health);
  EXPECT_FALSE(specs[1].critical);
  EXPECT_EQ(specs[1].timeout_s, 4.5);
  EXPECT_EQ(specs[1].restart, Restart::OnFailure);
  EXPECT_EQ(specs[1].max_restarts, 7);
  EXPECT_EQ(specs[1].backoff_s, 0.25);
}

TEST(LaunchFile, ErrorsNameFileLineProcessAndKey) {
  std::string e = loadError("- name: a\n  cmd: [x]\n- name: b\n  cmd: [y]\n  wait_heath: true\n");
  EXPECT_NE(e.find(":3: process #2 ('b'): unknown key 'wait_heath'"), std::string::npos) << e;
  e = loadError("- name: a\n");
  EXPECT_NE(e.find("('a'): missing key 'cmd'"), std::string::npos) << e;
  e = loadError("- name: a\n  cmd: x y\n");
  EXPECT_NE(e.find("'cmd' must be a non-empty list"), std::string::npos) << e;
  e = loadError("- name: a\n  cmd: [x]\n  restart: always\n");
  EXPECT_NE(e.find("'restart' must be never or on-failure, got 'always'"), std::string::npos) << e;
  e = loadError("- name: a\n  cmd: [x]\n  timeout_s: soon\n");
  EXPECT_NE(e.find("'timeout_s' must be a number of seconds, got 'soon'"), std::string::npos) << e;
  e = loadError("- name: a\n  cmd: [x]\n- name: a\n  cmd: [y]\n");
  EXPECT_NE(e.find("'a' is used twice"), std::string::npos) << e;
  e = loadError("procs:\n  - name: a\n");
  EXPECT_NE(e.find("unknown top-level key 'procs'"), std::string::npos) << e;
  e = loadError("- name: [a\n");
  EXPECT_NE(e.find("YAML error"), std::string::npos) << e;
  try {
    loadLaunchFile("/no/such/launch.yaml", {});
    FAIL();
  } catch (const InputError& err) {
    EXPECT_NE(std::string(err.what()).find("/no/such/launch.yaml"), std::string::npos);
  }
}

TEST(ProcArg, NameOptionsAndCommand) {
  const ProcSpec s = parseProcArg("pub:nowait,optional,restart=cocarry-test-publisher --count 5", {});
  EXPECT_EQ(s.name, "pub");
  EXPECT_FALSE(s.wait_health);
  EXPECT_FALSE(s.critical);
  EXPECT_EQ(s.restart, Restart::OnFailure);
  ASSERT_EQ(s.cmd.size(), 3u);
  EXPECT_EQ(s.cmd[2], "exec cocarry-test-publisher --count 5");
  EXPECT_TRUE(parseProcArg("x=y", {}).wait_health);
  EXPECT_THROW(parseProcArg("novalue", {}), InputError);
  EXPECT_THROW(parseProcArg("=cmd", {}), InputError);
  EXPECT_THROW(parseProcArg("a:bogus=cmd", {}), InputError);
}

}  // namespace
}  // namespace cocarry::launch
