// The bus's direct receive path (bus/direct_receiver.hpp): without a network, the URL rules (which subscriptions
// stay with liblcm, mpudpm's port of a channel); in a network namespace with a multicast route (DirectReceiveNetns.*,
// ctest multiproc.bus_direct), messages published by liblcm itself on udpm and mpudpm reach Inboxes on a bus that
// reads the sockets itself: byte for byte, small and fragmented, in publication order per channel (and across
// channels on udpm's one socket), with liblcm's queue rule
// (a full queue drops its oldest), mpudpm's kernel-side filtering (no datagram of an unsubscribed channel is read),
// regex subscriptions through liblcm beside it, and the same results through liblcm's receive thread.
#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include <chrono>
#include <cstdlib>
#include <thread>

#include "cocarry/bus/bus.hpp"
#include "cocarry/bus/direct_receiver.hpp"
#include "cocarry/bus/health.hpp"
#include "cocarry/bus/inbox.hpp"
#include "cocarry/bus/lcm_wire.hpp"
#include "samples.hpp"

namespace cocarry::test {
namespace {

uint32_t djb2(const std::string& s) {
  uint32_t h = 5381;
  for (char c : s) h = h * 33 + static_cast<uint32_t>(c);
  return h;
}

TEST(DirectReceive, RegexSubscriptionsStayWithLiblcm) {
  EXPECT_FALSE(bus::isRegexChannel("STATE"));
  EXPECT_FALSE(bus::isRegexChannel("WMM1_WRENCH_ESTIMATE"));
  EXPECT_TRUE(bus::isRegexChannel(".*"));
  EXPECT_TRUE(bus::isRegexChannel("STATE|COMMAND"));
  EXPECT_TRUE(bus::isRegexChannel("WMM1_.*"));
  EXPECT_TRUE(bus::isRegexChannel(""));
}

TEST(DirectReceive, ChannelPortIsLcmsHash) {
  const auto mp = bus::multicastEndpoint("mpudpm://239.255.76.67:7668?ttl=0");
  ASSERT_TRUE(mp && mp->multi_port);
  for (const std::string ch : {"STATE", "COMMAND", "WRENCH_ESTIMATE", "WMM1_STATE"})
    EXPECT_EQ(bus::channelPort(*mp, ch), 7668 + djb2(ch) % 500) << ch;
  const auto few = bus::multicastEndpoint("mpudpm://239.255.76.67:9000?nports=7");
  EXPECT_EQ(bus::channelPort(*few, "STATE"), 9000 + djb2("STATE") % 7);
  const auto u = bus::multicastEndpoint("udpm://239.255.76.67:7667?ttl=0");
  ASSERT_TRUE(u && !u->multi_port);
  EXPECT_EQ(bus::channelPort(*u, "STATE"), 7667);
  EXPECT_EQ(bus::channelPort(*u, "COMMAND"), 7667);
}

TEST(DirectReceive, MemqAndLiblcmOptionKeepLiblcm) {
  bus::BusOptions o;
  o.url = "memq://";
  bus::Bus b(o);
  EXPECT_FALSE(b.directReceive());
}

TEST(DirectReceive, BadEnvironmentValueIsRefused) {
  setenv("COCARRY_LCM_RECEIVE", "threads", 1);
  bus::BusOptions o;
  o.url = "memq://";
  EXPECT_THROW(bus::Bus b(o), BusError);
  unsetenv("COCARRY_LCM_RECEIVE");
}

class DirectReceiveNetns : public ::testing::TestWithParam<std::string> {};

std::vector<uint8_t> pattern(size_t n, uint8_t seed) {
  std::vector<uint8_t> v(n);
  for (size_t i = 0; i < n; ++i) v[i] = static_cast<uint8_t>(seed + i * 7 + (i >> 9));
  return v;
}

struct Got {
  std::string channel;
  std::vector<uint8_t> data;
};

// Handles until `want` messages arrived or 3 s passed.
void handleUntil(bus::Bus& b, const std::vector<Got>& got, size_t want) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(3);
  while (got.size() < want && std::chrono::steady_clock::now() < deadline) b.handleOnce(10);
}

TEST_P(DirectReceiveNetns, LiblcmPublicationsArriveWholeAndInOrder) {
  for (const bool via_lcm : {false, true}) {
    SCOPED_TRACE(via_lcm ? "through liblcm" : "direct");
    bus::BusOptions o;
    o.url = GetParam() + "&recv_buf_size=4194304";
    o.lcm_receive = via_lcm;
    bus::Bus b(o);
    ASSERT_EQ(b.directReceive(), !via_lcm);
    lcm::LCM pub(GetParam());
    ASSERT_TRUE(pub.good()) << "no multicast route: run inside cocarry-netns";
    std::vector<Got> got;
    std::vector<int> ids;
    for (const std::string ch : {"STATE", "GMM_MODEL", "COMMAND"})
      ids.push_back(b.subscribe(ch, 1000, [&got](const uint8_t* d, size_t n, const std::string& c) {
        got.push_back({c, std::vector<uint8_t>(d, d + n)});
      }));
    if (!via_lcm && GetParam().rfind("mpudpm", 0) == 0) {
      EXPECT_EQ(b.directReceiver()->sockets(), 3u);
    }
    std::vector<Got> sent;
    constexpr int kRounds = 10;
    for (int r = 0; r < kRounds; ++r) {
      for (const auto& [ch, n] :
           {std::pair<std::string, size_t>{"STATE", 433}, {"GMM_MODEL", 300000}, {"COMMAND", 200}, {"OTHER", 100}}) {
        const auto d = pattern(n, static_cast<uint8_t>(r));
        ASSERT_EQ(pub.publish(ch, d.data(), static_cast<unsigned>(n)), 0);
        if (ch != "OTHER") sent.push_back({ch, d});
      }
      while (b.handleOnce(0)) {
      }
    }
    handleUntil(b, got, sent.size());
    ASSERT_EQ(got.size(), sent.size());
    // Each channel's messages in publication order; on udpm (one socket) all of them. mpudpm's channels arrive on
    // sockets of their own, between which neither liblcm nor this bus promises an order.
    const bool one_socket = GetParam().rfind("udpm", 0) == 0;
    for (const std::string ch : {"STATE", "GMM_MODEL", "COMMAND"}) {
      std::vector<const Got*> s1, g1;
      for (const auto& m : sent)
        if (m.channel == ch) s1.push_back(&m);
      for (const auto& m : got)
        if (m.channel == ch) g1.push_back(&m);
      ASSERT_EQ(g1.size(), s1.size()) << ch;
      for (size_t i = 0; i < s1.size(); ++i)
        EXPECT_TRUE(g1[i]->data == s1[i]->data) << ch << " message " << i << " differs or is out of order";
    }
    if (one_socket) {
      for (size_t i = 0; i < sent.size(); ++i)
        EXPECT_EQ(got[i].channel, sent[i].channel) << "message " << i << " out of publication order";
    }
    if (!via_lcm) {
      const auto& c = b.directReceiver()->counts();
      EXPECT_EQ(c.delivered, static_cast<int64_t>(sent.size()));
      EXPECT_EQ(c.bad, 0);
      // mpudpm: OTHER's port is not bound, so its datagrams never reach this process; udpm: all of them do.
      EXPECT_EQ(c.other_channel, GetParam().rfind("mpudpm", 0) == 0 ? 0 : kRounds);
      for (int id : ids) b.unsubscribe(id);
      EXPECT_EQ(b.directReceiver()->sockets(), 0u) << "the last subscriber of a port closes its socket";
    }
  }
}

TEST_P(DirectReceiveNetns, InboxKeepsTheLatestAndADeepQueueKeepsAll) {
  bus::BusOptions o;
  o.url = GetParam();
  bus::Bus b(o);
  ASSERT_TRUE(b.directReceive());
  bus::ProcessMonitor mon(b, "test");
  bus::Inbox<robot_state_t> latest(b, mon, "STATE");  // capacity 1, as every state/command channel
  int commands = 0;
  bus::InboxOptions deep;
  deep.queue_capacity = 100;
  bus::Inbox<robot_command_t> all(b, mon, "COMMAND", deep, [&commands](const robot_command_t&) { ++commands; });
  lcm::LCM pub(GetParam());
  for (int64_t seq = 1; seq <= 5; ++seq) {
    auto s = sample<robot_state_t>();
    s.seq = seq;
    auto c = sample<robot_command_t>();
    c.seq = seq;
    pub.publish("STATE", &s);
    pub.publish("COMMAND", &c);
  }
  // Everything is queued in the kernel before the first handle: the state queue keeps only the last.
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  while (b.handleOnce(50)) {
  }
  EXPECT_EQ(latest.stats().accepted, 1);
  EXPECT_EQ(latest.latest().seq, 5);
  EXPECT_EQ(commands, 5);
  EXPECT_EQ(all.latest().seq, 5);
  EXPECT_EQ(b.directReceiver()->counts().queue_dropped, 4);
  // A malformed datagram on a subscribed channel is counted as a rejection, as through liblcm.
  const std::vector<uint8_t> junk(40, 0xab);
  pub.publish("STATE", junk.data(), static_cast<unsigned>(junk.size()));
  while (b.handleOnce(50)) {
  }
  EXPECT_EQ(latest.stats().rejected_decode, 1);
  EXPECT_EQ(latest.latest().seq, 5);
}

// After a stall (everything queued before the first handle), the latest of each channel is handed on in arrival
// order across sockets, as liblcm queues them: an estimate that arrived before the state comes before it.
TEST_P(DirectReceiveNetns, AfterAStallTheLatestMessagesComeInArrivalOrder) {
  for (const bool wrench_first : {true, false}) {
    SCOPED_TRACE(wrench_first ? "wrench, state, ..." : "state, wrench, ...");
    bus::BusOptions o;
    o.url = GetParam();
    bus::Bus b(o);
    std::vector<std::string> order;
    const auto rec = [&order](const uint8_t*, size_t, const std::string& c) { order.push_back(c); };
    b.subscribe("STATE", 1, rec);
    b.subscribe("WRENCH_ESTIMATE", 1, rec);
    lcm::LCM pub(GetParam());
    const std::vector<uint8_t> d(64, 1);
    // The other channel's socket becomes readable first (one message), then the pairs: reading socket by socket in
    // the order they became readable would hand on the latest pair the wrong way round.
    const char* a = wrench_first ? "WRENCH_ESTIMATE" : "STATE";
    const char* z = wrench_first ? "STATE" : "WRENCH_ESTIMATE";
    pub.publish(z, d.data(), static_cast<unsigned>(d.size()));
    for (int i = 0; i < 5; ++i) {
      pub.publish(a, d.data(), static_cast<unsigned>(d.size()));
      pub.publish(z, d.data(), static_cast<unsigned>(d.size()));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    ASSERT_TRUE(b.waitReadable(1000000));
    b.handleReady();
    while (b.handleOnce(20)) {
    }
    ASSERT_EQ(order.size(), 2u) << "the latest of each channel only";
    EXPECT_EQ(order[0], wrench_first ? "WRENCH_ESTIMATE" : "STATE");
    EXPECT_EQ(order[1], wrench_first ? "STATE" : "WRENCH_ESTIMATE");
  }
}

TEST_P(DirectReceiveNetns, RegexSubscriptionThroughLiblcmBesideDirect) {
  bus::BusOptions o;
  o.url = GetParam();
  bus::Bus b(o);
  ASSERT_TRUE(b.directReceive());
  int direct = 0, regex = 0;
  b.subscribe("STATE", 100, [&direct](const uint8_t*, size_t, const std::string&) { ++direct; });
  b.subscribe("ST.*", 100, [&regex](const uint8_t*, size_t, const std::string&) { ++regex; });
  lcm::LCM pub(GetParam());
  const std::vector<uint8_t> d(64, 1);
  // mpudpm's regex subscriber learns STATE's port from the publisher's channel-map broadcast, sent just before the
  // first message, and binds it in liblcm's receive thread: it may miss that first one (bus.hpp, kMultiPortUrl).
  pub.publish("STATE", d.data(), static_cast<unsigned>(d.size()));
  const auto settle = std::chrono::steady_clock::now() + std::chrono::milliseconds(200);
  while (std::chrono::steady_clock::now() < settle) b.handleOnce(10);
  for (int i = 0; i < 5; ++i) pub.publish("STATE", d.data(), static_cast<unsigned>(d.size()));
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(3);
  while ((direct < 6 || regex < 5) && std::chrono::steady_clock::now() < deadline) b.handleOnce(10);
  EXPECT_EQ(direct, 6);
  EXPECT_GE(regex, 5);
}

TEST_P(DirectReceiveNetns, WaitReadableWakesForASubscribedChannelOnly) {
  bus::BusOptions o;
  o.url = GetParam();
  bus::Bus b(o);
  int n = 0;
  b.subscribe("COMMAND", 1, [&n](const uint8_t*, size_t, const std::string&) { ++n; });
  lcm::LCM pub(GetParam());
  const std::vector<uint8_t> d(64, 1);
  pub.publish("OTHER", d.data(), static_cast<unsigned>(d.size()));
  if (GetParam().rfind("mpudpm", 0) == 0) {
    EXPECT_FALSE(b.waitReadable(50000)) << "another channel woke it";
  }
  EXPECT_FALSE(b.handleOnce(20));  // udpm: the datagram is read and dropped, nothing is handed on
  pub.publish("COMMAND", d.data(), static_cast<unsigned>(d.size()));
  EXPECT_TRUE(b.waitReadable(1000000));
  EXPECT_TRUE(b.handleOnce(0));
  EXPECT_EQ(n, 1);
}

// A subscription that does not wake (Bus::setWake): on mpudpm its datagrams wake no wait, and are handed on, in
// arrival order before the one that woke it, when another channel wakes the bus; waking again, it wakes the wait.
// On udpm's one shared socket a waking subscription keeps the socket in the wait.
TEST_P(DirectReceiveNetns, ASubscriptionThatDoesNotWakeIsReadWhenAnotherWakesTheBus) {
  const bool mp = GetParam().rfind("mpudpm", 0) == 0;
  bus::BusOptions o;
  o.url = GetParam();
  bus::Bus b(o);
  std::vector<std::string> order;
  b.subscribe("STATE", 8, [&order](const uint8_t*, size_t, const std::string& c) { order.push_back(c); });
  const int w =
      b.subscribe("WRENCH_ESTIMATE", 8, [&order](const uint8_t*, size_t, const std::string& c) { order.push_back(c); });
  b.setWake(w, false);
  lcm::LCM pub(GetParam());
  const std::vector<uint8_t> d(64, 1);
  pub.publish("WRENCH_ESTIMATE", d.data(), static_cast<unsigned>(d.size()));
  if (mp) {
    EXPECT_FALSE(b.waitReadable(50000)) << "the estimate woke the wait";
  } else {
    EXPECT_TRUE(b.waitReadable(1000000)) << "udpm: the shared socket wakes for every channel";
  }
  pub.publish("STATE", d.data(), static_cast<unsigned>(d.size()));
  ASSERT_TRUE(b.waitReadable(1000000));
  b.handleReady();
  ASSERT_EQ(order.size(), 2u);
  EXPECT_EQ(order[0], "WRENCH_ESTIMATE");  // arrival order, not the order the sockets were read in
  EXPECT_EQ(order[1], "STATE");
  order.clear();
  b.setWake(w, true);
  pub.publish("WRENCH_ESTIMATE", d.data(), static_cast<unsigned>(d.size()));
  ASSERT_TRUE(b.waitReadable(1000000));
  b.handleReady();
  ASSERT_EQ(order.size(), 1u);
  EXPECT_EQ(order[0], "WRENCH_ESTIMATE");
  // Not waking, then unsubscribed: its socket is closed (mpudpm) and nothing else changes.
  b.setWake(w, false);
  b.unsubscribe(w);
  order.clear();
  pub.publish("WRENCH_ESTIMATE", d.data(), static_cast<unsigned>(d.size()));
  pub.publish("STATE", d.data(), static_cast<unsigned>(d.size()));
  ASSERT_TRUE(b.waitReadable(1000000));
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(200);
  while (order.empty() && std::chrono::steady_clock::now() < deadline) b.handleOnce(10);
  ASSERT_EQ(order.size(), 1u);
  EXPECT_EQ(order[0], "STATE");
}

INSTANTIATE_TEST_SUITE_P(Providers, DirectReceiveNetns,
                         ::testing::Values("udpm://239.255.76.67:7667?ttl=0", "mpudpm://239.255.76.67:7668?ttl=0"),
                         [](const ::testing::TestParamInfo<std::string>& p) {
                           return std::string(p.param.rfind("mpudpm", 0) == 0 ? "mpudpm" : "udpm");
                         });

}  // namespace
}  // namespace cocarry::test
