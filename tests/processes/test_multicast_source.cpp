// The recorder's own reader of LCM's udpm/mpudpm traffic: the URL's endpoint, LCM's wire format reassembled
// (LcmDefragmenter, datagrams built here from the format's description), the recorder's channel filter and file;
// and, in a network namespace with a multicast route (LcmWireNetns.*, ctest multiproc.logger_wire), messages
// published by liblcm itself on udpm and mpudpm, small and fragmented, received byte for byte in publication order.
#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <thread>

#include "cocarry/processes/logger/multicast_source.hpp"
#include "cocarry/processes/logger/record_node.hpp"
#include "cocarry/processes/logger/recorder.hpp"
#include "cocarry/util/error.hpp"
#include "node_harness.hpp"

using namespace cocarry;
using logger::LcmDefragmenter;

namespace {

void put32(std::vector<uint8_t>& b, uint32_t v) {
  for (int s = 24; s >= 0; s -= 8) b.push_back(static_cast<uint8_t>(v >> s));
}
void put16(std::vector<uint8_t>& b, uint16_t v) {
  b.push_back(static_cast<uint8_t>(v >> 8));
  b.push_back(static_cast<uint8_t>(v));
}
std::vector<uint8_t> shortDatagram(uint32_t seq, const std::string& ch, const std::vector<uint8_t>& data) {
  std::vector<uint8_t> b;
  put32(b, 0x4c433032);
  put32(b, seq);
  b.insert(b.end(), ch.begin(), ch.end());
  b.push_back(0);
  b.insert(b.end(), data.begin(), data.end());
  return b;
}
// The fragments of one message as LCM cuts them: fragment 0 carries the channel, each at most `frag` bytes.
std::vector<std::vector<uint8_t>> fragments(uint32_t seq, const std::string& ch, const std::vector<uint8_t>& data,
                                            size_t frag) {
  const size_t first = frag - ch.size() - 1;
  const size_t n = 1 + (data.size() - first + frag - 1) / frag;
  std::vector<std::vector<uint8_t>> out;
  size_t off = 0;
  for (size_t k = 0; k < n; ++k) {
    std::vector<uint8_t> b;
    put32(b, 0x4c433033);
    put32(b, seq);
    put32(b, static_cast<uint32_t>(data.size()));
    put32(b, static_cast<uint32_t>(off));
    put16(b, static_cast<uint16_t>(k));
    put16(b, static_cast<uint16_t>(n));
    size_t len = std::min(k == 0 ? first : frag, data.size() - off);
    if (k == 0) {
      b.insert(b.end(), ch.begin(), ch.end());
      b.push_back(0);
    }
    b.insert(b.end(), data.begin() + static_cast<std::ptrdiff_t>(off),
             data.begin() + static_cast<std::ptrdiff_t>(off + len));
    off += len;
    out.push_back(b);
  }
  return out;
}
std::vector<uint8_t> pattern(size_t n, uint8_t seed) {
  std::vector<uint8_t> d(n);
  for (size_t i = 0; i < n; ++i) d[i] = static_cast<uint8_t>(seed + i * 7 + (i >> 9));
  return d;
}

struct Got {
  std::string channel;
  std::vector<uint8_t> data;
  int64_t stamp;
};
struct Collect {
  std::vector<Got> got;
  LcmDefragmenter::Done fn() {
    return [this](std::string&& c, std::vector<uint8_t>&& d, int64_t t) { got.push_back({c, d, t}); };
  }
};

}  // namespace

TEST(MulticastEndpoint, UdpmAndMpudpmWithLcmsDefaultsOthersNone) {
  auto u = logger::multicastEndpoint("udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304");
  ASSERT_TRUE(u);
  EXPECT_EQ(u->group, "239.255.76.67");
  EXPECT_EQ(u->port, 7667);
  EXPECT_EQ(u->nports, 1);
  EXPECT_EQ(u->recv_buf_bytes, 4194304);
  auto m = logger::multicastEndpoint("mpudpm://239.255.76.67:7668?ttl=0");
  ASSERT_TRUE(m);
  EXPECT_EQ(m->port, 7668);
  EXPECT_EQ(m->nports, 500) << "LCM's default";
  EXPECT_EQ(m->recv_buf_bytes, 0);
  EXPECT_EQ(logger::multicastEndpoint("mpudpm://239.255.76.67:7668?nports=20,ttl=0")->nports, 20);
  auto d = logger::multicastEndpoint("udpm://");
  ASSERT_TRUE(d);
  EXPECT_EQ(d->group, "239.255.76.67");
  EXPECT_EQ(d->port, 7667);
  EXPECT_FALSE(logger::multicastEndpoint("memq://"));
  EXPECT_FALSE(logger::multicastEndpoint("tcpq://localhost:7700"));
  EXPECT_THROW(logger::multicastEndpoint("udpm://10.0.0.1:7667"), InputError) << "not a multicast group";
  EXPECT_THROW(logger::multicastEndpoint("udpm://239.255.76.67:x"), InputError);
  EXPECT_THROW(logger::multicastEndpoint("mpudpm://239.255.76.67:65500?nports=500"), InputError);
}

TEST(LcmDefragmenter, ShortMessageInternalChannelsAndJunk) {
  LcmDefragmenter f;
  Collect c;
  const auto a = shortDatagram(1, "STATE", pattern(433, 1));
  f.feed(a.data(), a.size(), 1, 10, c.fn());
  const auto internal = shortDatagram(2, "#!mpudpm_CH2PRT_UPD", pattern(40, 2));
  f.feed(internal.data(), internal.size(), 1, 11, c.fn());
  const uint8_t junk[12] = {'X', 'Y', 'Z', 'W', 0, 0, 0, 1, 'A', 0, 1, 2};
  f.feed(junk, sizeof junk, 1, 12, c.fn());
  f.feed(junk, 5, 1, 13, c.fn());
  ASSERT_EQ(c.got.size(), 1u);
  EXPECT_EQ(c.got[0].channel, "STATE");
  EXPECT_EQ(c.got[0].data, pattern(433, 1));
  EXPECT_EQ(c.got[0].stamp, 10);
  EXPECT_EQ(f.counts().internal, 1);
  EXPECT_EQ(f.counts().bad, 2);
  EXPECT_EQ(f.counts().datagrams, 4);
}

TEST(LcmDefragmenter, FragmentsInAnyOrderFromTwoSendersStampedWithTheLast) {
  LcmDefragmenter f;
  Collect c;
  const auto big = pattern(300000, 3), other = pattern(150000, 4);
  auto fa = fragments(7, "GMM_MODEL", big, 65423);
  auto fb = fragments(7, "TPGMM_MODEL", other, 65423);  // same seqno, another sender
  ASSERT_EQ(fa.size(), 5u);
  // Interleaved, fragment 0 of A last: the channel arrives after the data.
  const int order_a[] = {1, 3, 2, 4, 0};
  for (int k = 0; k < 5; ++k) {
    f.feed(fa[order_a[k]].data(), fa[order_a[k]].size(), 1, 100 + k, c.fn());
    if (k < static_cast<int>(fb.size())) f.feed(fb[k].data(), fb[k].size(), 2, 200 + k, c.fn());
  }
  ASSERT_EQ(c.got.size(), 2u);
  EXPECT_EQ(c.got[0].channel, "TPGMM_MODEL");
  EXPECT_EQ(c.got[0].data, other);
  EXPECT_EQ(c.got[0].stamp, 202);
  EXPECT_EQ(c.got[1].channel, "GMM_MODEL");
  EXPECT_EQ(c.got[1].data, big);
  EXPECT_EQ(c.got[1].stamp, 104) << "a fragmented message is stamped with its last datagram, as LCM does";
  EXPECT_EQ(f.partialMessages(), 0u);
}

TEST(LcmDefragmenter, HeldBytesAreBoundedAndAJunkSizeAllocatesNothing) {
  bus::DefragOptions opt;
  opt.max_partial_bytes = 1 << 20;  // 1 MiB
  LcmDefragmenter f(opt);
  Collect c;
  // A fragment header declaring 200 MB (under LCM's 256 MB limit, over the bound): refused, nothing held.
  auto huge = fragments(1, "GMM_MODEL", pattern(200000, 1), 65423);
  huge[0][8] = 0x0b;  // msg_size 0x0b...: ~190 MB
  f.feed(huge[0].data(), huge[0].size(), 1, 0, c.fn());
  EXPECT_EQ(f.counts().bad, 1);
  EXPECT_EQ(f.partialBytes(), 0);
  // Five 300 kB messages each missing a fragment: at most three fit in 1 MiB; the oldest are dropped for the newer.
  for (uint32_t seq = 10; seq < 15; ++seq) {
    auto fr = fragments(seq, "GMM_MODEL", pattern(300000, 2), 65423);
    f.feed(fr[0].data(), fr[0].size(), 1, seq, c.fn());
  }
  EXPECT_EQ(f.partialMessages(), 3u);
  EXPECT_EQ(f.partialBytes(), 3 * 300000);
  EXPECT_EQ(f.counts().incomplete_dropped, 2);
  // A complete message still goes through (the oldest waiting one makes room) and releases what it held.
  auto whole = fragments(20, "GMM_MODEL", pattern(300000, 3), 65423);
  for (auto& d : whole) f.feed(d.data(), d.size(), 1, 20, c.fn());
  ASSERT_EQ(c.got.size(), 1u);
  EXPECT_EQ(c.got[0].data, pattern(300000, 3));
  EXPECT_EQ(f.partialMessages(), 2u);
  EXPECT_EQ(f.partialBytes(), 2 * 300000);
}

TEST(LcmDefragmenter, LostFragmentNeverCompletesAndIsDroppedWhenTheSeqnoIsReusedOrTooManyWait) {
  LcmDefragmenter::Counts counts;
  {
    logger::MulticastSourceOptions opt;
    opt.max_partial_messages = 2;
    LcmDefragmenter f(opt);
    Collect c;
    for (uint32_t seq = 0; seq < 4; ++seq) {
      auto fr = fragments(seq, "GMM_MODEL", pattern(100000, 5), 65423);
      f.feed(fr[0].data(), fr[0].size(), 1, seq, c.fn());  // fragment 1 lost
    }
    EXPECT_TRUE(c.got.empty());
    EXPECT_EQ(f.partialMessages(), 2u);
    EXPECT_EQ(f.counts().incomplete_dropped, 2) << "the oldest two evicted";
    // A duplicate fragment changes nothing; the seqno reused for another size drops the old one.
    auto again = fragments(3, "GMM_MODEL", pattern(100000, 5), 65423);
    f.feed(again[0].data(), again[0].size(), 1, 9, c.fn());
    auto other = fragments(3, "GMM_MODEL", pattern(90000, 6), 65423);
    for (auto& d : other) f.feed(d.data(), d.size(), 1, 10, c.fn());
    ASSERT_EQ(c.got.size(), 1u);
    EXPECT_EQ(c.got[0].data, pattern(90000, 6));
    counts = f.counts();
  }
  EXPECT_EQ(counts.incomplete_dropped, 3);
}

TEST(RecorderExternal, RecordsOnlyWholeNameMatchesWithTheirStampsInLcmLoggersFormat) {
  test::InProcessBus io{"cocarry-logger"};
  const std::string path =
      (std::filesystem::temp_directory_path() / ("cocarry-test-recext-" + std::to_string(::getpid()) + ".lcmlog"))
          .string();
  {
    logger::RecorderOptions opt;
    opt.channels = "STATE|HEALTH";
    logger::Recorder rec(io.bus, io.monitor, path, opt, logger::Recorder::Source::kExternal);
    const auto d = pattern(433, 9);
    EXPECT_TRUE(rec.record("STATE", d.data(), d.size(), 1000));
    EXPECT_FALSE(rec.record("STATEX", d.data(), d.size(), 1001)) << "the regex matches the whole name";
    EXPECT_FALSE(rec.record("COMMAND", d.data(), 10, 1002));
    EXPECT_TRUE(rec.record("HEALTH", d.data(), 50, 1003));
    EXPECT_TRUE(rec.record("STATE", d.data(), d.size(), 1004));
    EXPECT_EQ(rec.totalEvents(), 3);
    EXPECT_EQ(rec.counts().at("STATE").events, 2);
    EXPECT_EQ(rec.counts().count("COMMAND"), 0u);
  }
  lcm::LogFile log(path, "r");
  std::vector<std::tuple<int64_t, std::string, int64_t, int32_t>> ev;
  while (const lcm::LogEvent* e = log.readNextEvent())
    ev.emplace_back(e->eventnum, e->channel, e->timestamp, e->datalen);
  std::filesystem::remove(path);
  ASSERT_EQ(ev.size(), 3u);
  EXPECT_EQ(ev[0], std::make_tuple(int64_t{0}, std::string("STATE"), int64_t{1000}, 433));
  EXPECT_EQ(ev[1], std::make_tuple(int64_t{1}, std::string("HEALTH"), int64_t{1003}, 50));
  EXPECT_EQ(ev[2], std::make_tuple(int64_t{2}, std::string("STATE"), int64_t{1004}, 433));
  test::InProcessBus io2{"x"};
  logger::RecorderOptions bad;
  bad.channels = "(";
  EXPECT_THROW(logger::Recorder(io2.bus, io2.monitor, path + ".bad", bad, logger::Recorder::Source::kExternal),
               InputError);
  std::filesystem::remove(path + ".bad");
}

// Needs a multicast route (run inside cocarry-netns: ctest multiproc.logger_wire).
class LcmWireNetns : public ::testing::TestWithParam<std::string> {};

TEST_P(LcmWireNetns, MessagesPublishedByLiblcmArriveWholeInOrderWithKernelStamps) {
  const std::string url = GetParam();
  logger::MulticastSource src(*logger::multicastEndpoint(url + "&recv_buf_size=4194304"));
  lcm::LCM lcm(url);
  ASSERT_TRUE(lcm.good()) << "no multicast route: run inside cocarry-netns";
  // Per round: a small message, one of 300 kB (5 fragments), another small one, on three channels (three ports
  // on mpudpm).
  constexpr int kRounds = 30;
  struct Sent {
    std::string channel;
    std::vector<uint8_t> data;
  };
  std::vector<Sent> sent;
  std::vector<Got> got;
  const auto sink = [&](const logger::WireMessage& m) {
    got.push_back({*m.channel, std::vector<uint8_t>(m.data, m.data + m.size), m.recv_utime});
  };
  const int64_t t0 = bus::wallTimeUs();
  for (int r = 0; r < kRounds; ++r) {
    for (const auto& [ch, n] :
         {std::pair<std::string, size_t>{"STATE", 433}, {"GMM_MODEL", 300000}, {"COMMAND", 200}}) {
      sent.push_back({ch, pattern(n, static_cast<uint8_t>(r))});
      ASSERT_EQ(lcm.publish(ch, sent.back().data.data(), static_cast<unsigned>(n)), 0);
    }
    src.drain(bus::wallTimeUs(), false, sink);  // a round is ~300 kB of the 8 MiB buffer: read as it goes
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(3);
  while (got.size() < sent.size() && std::chrono::steady_clock::now() < deadline) {
    src.waitReadable(10000);
    src.drain(bus::wallTimeUs(), false, sink);
  }
  src.drain(bus::wallTimeUs(), true, sink);
  const int64_t t1 = bus::wallTimeUs();
  ASSERT_EQ(got.size(), sent.size()) << "datagrams not LCM's " << src.counts().bad << ", incomplete "
                                     << src.counts().incomplete_dropped;
  for (size_t i = 0; i < sent.size(); ++i) {
    EXPECT_EQ(got[i].channel, sent[i].channel) << "message " << i << " out of publication order";
    EXPECT_TRUE(got[i].data == sent[i].data) << "message " << i << " (" << sent[i].channel << ") differs";
    EXPECT_GE(got[i].stamp, t0);
    EXPECT_LE(got[i].stamp, t1);
    if (i > 0) {
      EXPECT_GE(got[i].stamp, got[i - 1].stamp);
    }
  }
  EXPECT_EQ(src.counts().bad, 0);
  EXPECT_EQ(src.counts().incomplete_dropped, 0);
}

TEST_P(LcmWireNetns, HoldsTheLastReorderWindowUnlessTheWallClockWasSteppedBack) {
  const std::string url = GetParam();
  logger::MulticastSourceOptions opt;
  opt.reorder_us = 20000;
  logger::MulticastSource src(*logger::multicastEndpoint(url), opt);
  lcm::LCM lcm(url);
  ASSERT_TRUE(lcm.good()) << "no multicast route: run inside cocarry-netns";
  size_t n = 0;
  const auto sink = [&](const logger::WireMessage&) { ++n; };
  const uint8_t one[4] = {1, 2, 3, 4};
  ASSERT_EQ(lcm.publish("STATE", one, sizeof one), 0);
  const int64_t t_pub = bus::wallTimeUs();
  ASSERT_TRUE(src.waitReadable(1000000));
  EXPECT_EQ(src.drain(t_pub, false, sink), 0u) << "stamped within the last reorder_us: held";
  EXPECT_EQ(src.held(), 1u);
  EXPECT_EQ(src.drain(t_pub + 25000, false, sink), 1u);
  ASSERT_EQ(lcm.publish("STATE", one, sizeof one), 0);
  ASSERT_TRUE(src.waitReadable(1000000));
  EXPECT_EQ(src.drain(bus::wallTimeUs() - int64_t{3600} * 1000000, false, sink), 1u)
      << "a stamp an hour ahead of the clock: the clock was stepped back, nothing waits for it";
  EXPECT_EQ(n, 2u);
}

TEST_P(LcmWireNetns, StopDrainsWhatIsQueuedAndWhatArrivesUntilQuietThenFlushes) {
  const std::string url = GetParam();
  logger::MulticastSource src(*logger::multicastEndpoint(url));
  lcm::LCM lcm(url);
  ASSERT_TRUE(lcm.good()) << "no multicast route: run inside cocarry-netns";
  bus::Bus mon_bus(bus::BusOptions{"memq://", false, ""});  // the logger's HEALTH, kept off the wire
  bus::ProcessMonitor monitor(mon_bus, "cocarry-logger");
  const std::string path =
      (std::filesystem::temp_directory_path() / ("cocarry-test-batched-" + std::to_string(::getpid()) + ".lcmlog"))
          .string();
  logger::RecorderOptions opt;
  opt.channels = "STATE";
  int64_t total = 0;
  int64_t elapsed_us = 0;
  int64_t last_pub_us = 0, end_us = 0;
  constexpr int kQueued = 50, kLater = 100;
  {
    logger::Recorder rec(mon_bus, monitor, path, opt, logger::Recorder::Source::kExternal);
    logger::RecordTiming timing;
    timing.drain_s = 0.1;
    timing.max_drain_s = 3.0;
    logger::RecordNode node(monitor, rec, timing);
    const uint8_t m[8] = {0, 1, 2, 3, 4, 5, 6, 7};
    for (int k = 0; k < kQueued; ++k) ASSERT_EQ(lcm.publish("STATE", m, sizeof m), 0);  // queued before the start
    // Published during the drain, every 2 ms for 0.2 s: the drain goes on while they come.
    std::thread pub([&] {
      for (int k = 0; k < kLater; ++k) {
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
        lcm.publish("STATE", m, sizeof m);
      }
      last_pub_us = bus::monotonicUs();
    });
    // The stop is requested at once: everything above is recorded by the drain.
    logger::runBatched(
        node, rec, src, bus::systemClock(), [] { return true; }, timing);
    end_us = bus::monotonicUs();
    pub.join();
    total = rec.totalEvents();
    elapsed_us = node.elapsedUs();
  }
  int64_t in_file = 0;
  {
    lcm::LogFile log(path, "r");
    while (log.readNextEvent()) ++in_file;
  }
  std::filesystem::remove(path);
  EXPECT_EQ(total, kQueued + kLater);
  EXPECT_EQ(in_file, kQueued + kLater) << "flushed at the end";
  // It ends drain_s after the last message was recorded: the last publication + up to a batch and the reorder window.
  EXPECT_GE(end_us - last_pub_us, 100000 - 2000);
  EXPECT_LE(end_us - last_pub_us, 100000 + 5000 + 20000 + 50000) << "50 ms for this machine's scheduling";
  EXPECT_LT(elapsed_us, 3000000) << "never the max drain: the traffic stopped";
}

INSTANTIATE_TEST_SUITE_P(Urls, LcmWireNetns,
                         ::testing::Values("udpm://239.255.76.67:7667?ttl=0", "mpudpm://239.255.76.67:7668?ttl=0"),
                         [](const auto& p) { return p.index == 0 ? "udpm" : "mpudpm"; });
