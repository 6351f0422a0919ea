// Bus set-up without a network: URL resolution (the ttl rule), channel names, and the Inbox's guarded path over
// memq:// (in-process, no multicast route needed).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <map>
#include <optional>

#include "cocarry/bus/bus.hpp"
#include "cocarry/bus/health.hpp"
#include "cocarry/bus/inbox.hpp"
#include "samples.hpp"

namespace cocarry::test {
namespace {

// Restores LCM_DEFAULT_URL after a test changes it.
class EnvGuard {
 public:
  EnvGuard() {
    if (const char* v = std::getenv("LCM_DEFAULT_URL")) old_ = v;
    unsetenv("LCM_DEFAULT_URL");
  }
  ~EnvGuard() {
    if (old_)
      setenv("LCM_DEFAULT_URL", old_->c_str(), 1);
    else
      unsetenv("LCM_DEFAULT_URL");
  }

 private:
  std::optional<std::string> old_;
};

TEST(ResolveUrl, DefaultIsLocalOnlyTtl0) {
  EnvGuard env;
  std::string warning;
  const std::string url = bus::resolveUrl(bus::BusOptions{}, &warning);
  EXPECT_EQ(url, bus::kDefaultUrl);
  EXPECT_NE(url.find("ttl=0"), std::string::npos);
  EXPECT_TRUE(warning.empty());
}

TEST(ResolveUrl, TtlAboveZeroWithoutAllowNetworkThrows) {
  EnvGuard env;
  bus::BusOptions o;
  o.url = "udpm://239.255.76.67:7667?ttl=1";
  try {
    bus::resolveUrl(o, nullptr);
    FAIL() << "ttl=1 accepted without allow_network";
  } catch (const bus::BusError& e) {
    EXPECT_NE(std::string(e.what()).find("--allow-network"), std::string::npos) << e.what();
  }
  o.url = "udpm://239.255.76.67:7667?recv_buf_size=100&ttl=32";
  EXPECT_THROW(bus::resolveUrl(o, nullptr), bus::BusError);
}

TEST(ResolveUrl, TtlFromEnvironmentAlsoNeedsAllowNetwork) {
  EnvGuard env;
  setenv("LCM_DEFAULT_URL", "udpm://239.255.76.67:7667?ttl=2", 1);
  EXPECT_THROW(bus::resolveUrl(bus::BusOptions{}, nullptr), bus::BusError);
}

TEST(ResolveUrl, AllowNetworkPassesWithAWarning) {
  EnvGuard env;
  bus::BusOptions o;
  o.url = "udpm://239.255.76.67:7667?ttl=1";
  o.allow_network = true;
  std::string warning;
  EXPECT_EQ(bus::resolveUrl(o, &warning), o.url);
  EXPECT_NE(warning.find("leaves this host"), std::string::npos) << warning;
}

TEST(ResolveUrl, EnvironmentHonouredAndNonUdpmUntouched) {
  EnvGuard env;
  setenv("LCM_DEFAULT_URL", "memq://", 1);
  EXPECT_EQ(bus::resolveUrl(bus::BusOptions{}, nullptr), "memq://");
  bus::BusOptions o;
  o.url = "file:///tmp/x.lcmlog?speed=0";
  EXPECT_EQ(bus::resolveUrl(o, nullptr), o.url);
}

TEST(Channels, PrefixApplied) {
  const bus::Channels c("WMM1_");
  EXPECT_EQ(c.state, "WMM1_STATE");
  EXPECT_EQ(c.demo_handle_ft, "WMM1_DEMO_HANDLE_FT");
  EXPECT_EQ(bus::Channels().health, "HEALTH");
}

// LCM's mpudpm sends channel C to port base + djb2(C) % nports (lcm_mpudpm.c, map_channel_to_port); this is that
// function. Two channels on one port wake each other's subscribers, which is what the provider is used to avoid.
uint32_t djb2(const std::string& s) {
  uint32_t h = 5381;
  for (char ch : s) h += (h << 5) + static_cast<uint32_t>(ch);
  return h;
}

TEST(MultiPortUrl, EveryChannelOnItsOwnPortAndHostOnly) {
  const std::string url = bus::kMultiPortUrl;
  ASSERT_EQ(url.rfind("mpudpm://", 0), 0u);
  EXPECT_EQ(url.find("nports="), std::string::npos) << "the port count below is LCM's default, 500";
  const uint32_t nports = 500;
  const bus::Channels c;
  std::map<uint32_t, std::string> port_of;
  for (const std::string& ch : {c.state, c.command, c.wrench_estimate, c.ft_sensor, c.demo_handle_ft, c.ground_truth,
                                c.gmm_model, c.task_status, c.fault, c.health, c.controller_mode, c.sim_control}) {
    const uint32_t p = djb2(ch) % nports;
    EXPECT_NE(p, 0u) << ch << " would share the channel-map port";
    EXPECT_TRUE(port_of.emplace(p, ch).second) << ch << " shares port offset " << p << " with " << port_of[p];
  }
  std::string warning;
  EXPECT_EQ(bus::resolveUrl(bus::BusOptions{url, false, ""}, &warning), url);
  EXPECT_TRUE(warning.empty());
}

TEST(WithRecvBuffer, AddedToUdpmAndMpudpmOnly) {
  EXPECT_EQ(bus::withRecvBuffer("udpm://239.255.76.67:7667?ttl=0", 4096),
            "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4096");
  EXPECT_EQ(bus::withRecvBuffer("mpudpm://239.255.76.67:7668", 4096), "mpudpm://239.255.76.67:7668?recv_buf_size=4096");
  EXPECT_EQ(bus::withRecvBuffer("mpudpm://x?recv_buf_size=1", 4096), "mpudpm://x?recv_buf_size=1");
  EXPECT_EQ(bus::withRecvBuffer("memq://", 4096), "memq://");
}

bus::BusOptions memq() {
  bus::BusOptions o;
  o.url = "memq://";
  return o;
}

TEST(Inbox, CountsAcceptedAndRejectedPerChannel) {
  bus::Bus b(memq());
  bus::ProcessMonitor mon(b, "test");
  bus::InboxOptions io;
  io.queue_capacity = 100;
  int calls = 0;
  bus::Inbox<robot_state_t> in(b, mon, "STATE", io, [&calls](const robot_state_t&) { ++calls; });

  const auto good = encode(sample<robot_state_t>());
  auto nan_state = sample<robot_state_t>();
  nan_state.q[0] = std::nan("");
  const auto nan_bytes = encode(nan_state);
  const std::vector<uint8_t> junk(50, 0xab);
  b.lcm().publish("STATE", good.data(), static_cast<unsigned>(good.size()));
  b.lcm().publish("STATE", junk.data(), static_cast<unsigned>(junk.size()));
  b.lcm().publish("STATE", nan_bytes.data(), static_cast<unsigned>(nan_bytes.size()));
  b.lcm().publish("STATE", good.data(), static_cast<unsigned>(good.size() - 1));
  while (b.handleOnce(10)) {
  }
  EXPECT_EQ(in.stats().accepted, 1);
  EXPECT_EQ(in.stats().rejected_decode, 2);
  EXPECT_EQ(in.stats().rejected_invalid, 0 + 1);
  EXPECT_EQ(calls, 1);
  EXPECT_TRUE(in.has());
  EXPECT_EQ(in.latest().seq, sample<robot_state_t>().seq);
  EXPECT_FALSE(in.stats().last_reject_reason.empty());
}

TEST(Inbox, IncreasingSeqRejectsReplays) {
  bus::Bus b(memq());
  bus::ProcessMonitor mon(b, "test");
  bus::InboxOptions io;
  io.queue_capacity = 100;
  io.require_increasing_seq = true;
  io.seq_reset_silence_us = 60'000'000;
  bus::Inbox<robot_command_t> in(b, mon, "COMMAND", io);
  for (int64_t seq : {1, 2, 2, 1, 3}) {
    auto c = sample<robot_command_t>();
    c.seq = seq;
    b.publish("COMMAND", c);
  }
  while (b.handleOnce(10)) {
  }
  EXPECT_EQ(in.stats().accepted, 3);
  EXPECT_EQ(in.stats().rejected_invalid, 2);
  EXPECT_EQ(in.latest().seq, 3);
  EXPECT_NE(in.stats().last_reject_reason.find("old sequence"), std::string::npos);
}

}  // namespace
}  // namespace cocarry::test
