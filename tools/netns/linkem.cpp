// cocarry-linkem: a user-space link emulator between two interfaces (the stand-in for `tc netem`, which this
// kernel lacks: no sch_netem). Every Ethernet frame arriving on one interface leaves on the other after the link
// model (link_model.hpp) has delayed or dropped it. SIGUSR1 takes the link down (every frame dropped, both ways),
// SIGUSR2 brings it up again; SIGINT/SIGTERM end it and print the counts. Used by cocarry-twohost inside the
// namespace "link" between the robot's and the workstation's veth pairs; needs CAP_NET_RAW there.
#include <arpa/inet.h>
#include <linux/if_packet.h>
#include <net/ethernet.h>
#include <net/if.h>
#include <netinet/ip.h>
#include <netinet/udp.h>
#include <poll.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <deque>
#include <iostream>
#include <string>
#include <vector>

#include "cocarry/tools/netns/link_model.hpp"

namespace {

std::atomic<bool> g_stop{false};
std::atomic<bool> g_down{false};

int64_t nowUs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1000000 + ts.tv_nsec / 1000;
}

int openRaw(const std::string& ifname) {
  const unsigned idx = if_nametoindex(ifname.c_str());
  if (idx == 0) throw std::runtime_error("no interface '" + ifname + "'");
  const int fd = socket(AF_PACKET, SOCK_RAW | SOCK_NONBLOCK, htons(ETH_P_ALL));
  if (fd < 0)
    throw std::runtime_error(std::string("AF_PACKET socket: ") + std::strerror(errno) + " (needs CAP_NET_RAW)");
  sockaddr_ll sll{};
  sll.sll_family = AF_PACKET;
  sll.sll_protocol = htons(ETH_P_ALL);
  sll.sll_ifindex = static_cast<int>(idx);
  if (bind(fd, reinterpret_cast<sockaddr*>(&sll), sizeof sll) != 0)
    throw std::runtime_error("bind to '" + ifname + "': " + std::strerror(errno));
  const int one = 1;
  // Our own transmissions on this interface must not come back as input.
  if (setsockopt(fd, SOL_PACKET, PACKET_IGNORE_OUTGOING, &one, sizeof one) != 0)
    throw std::runtime_error(std::string("PACKET_IGNORE_OUTGOING: ") + std::strerror(errno));
  packet_mreq mr{};
  mr.mr_ifindex = static_cast<int>(idx);
  mr.mr_type = PACKET_MR_PROMISC;  // frames for the far end's MAC are ours to forward
  setsockopt(fd, SOL_PACKET, PACKET_ADD_MEMBERSHIP, &mr, sizeof mr);
  const int buf = 8 << 20;
  setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &buf, sizeof buf);
  setsockopt(fd, SOL_SOCKET, SO_SNDBUF, &buf, sizeof buf);
  return fd;
}

/// One's-complement sum of 16-bit big-endian words (RFC 1071), folded later.
uint32_t sum16(const uint8_t* p, size_t n, uint32_t acc) {
  for (; n > 1; p += 2, n -= 2) acc += static_cast<uint32_t>(p[0] << 8 | p[1]);
  if (n) acc += static_cast<uint32_t>(p[0] << 8);
  return acc;
}

/// A veth sender leaves the transport checksum to "hardware" (CHECKSUM_PARTIAL): read from a packet socket, the field
/// holds only the pseudo-header sum. UDP over IPv4 allows 0 (no checksum), which the receiver accepts; TCP (tcpq://)
/// gets its checksum computed here (RFC 793: over the pseudo-header and the segment).
void fixChecksum(std::vector<uint8_t>& f) {
  if (f.size() < sizeof(ether_header) + sizeof(iphdr)) return;
  const auto* eh = reinterpret_cast<const ether_header*>(f.data());
  if (ntohs(eh->ether_type) != ETHERTYPE_IP) return;
  const auto* ip = reinterpret_cast<const iphdr*>(f.data() + sizeof(ether_header));
  if ((ntohs(ip->frag_off) & IP_OFFMASK) != 0 || (ntohs(ip->frag_off) & IP_MF) != 0) {
    if (ip->protocol != IPPROTO_UDP || (ntohs(ip->frag_off) & IP_OFFMASK) != 0) return;
  }
  const size_t off = sizeof(ether_header) + static_cast<size_t>(ip->ihl) * 4;
  const size_t end = std::min(f.size(), sizeof(ether_header) + ntohs(ip->tot_len));
  if (ip->protocol == IPPROTO_UDP && end >= off + sizeof(udphdr)) {
    reinterpret_cast<udphdr*>(f.data() + off)->check = 0;
  } else if (ip->protocol == IPPROTO_TCP && end >= off + 20) {
    uint8_t* seg = f.data() + off;
    const size_t len = end - off;
    seg[16] = seg[17] = 0;
    uint32_t acc = sum16(reinterpret_cast<const uint8_t*>(&ip->saddr), 8, 0);  // source and destination address
    acc += IPPROTO_TCP;
    acc += static_cast<uint32_t>(len);
    acc = sum16(seg, len, acc);
    while (acc >> 16) acc = (acc & 0xffff) + (acc >> 16);
    const uint16_t c = static_cast<uint16_t>(~acc);
    seg[16] = static_cast<uint8_t>(c >> 8);
    seg[17] = static_cast<uint8_t>(c & 0xff);
  }
}

struct Frame {
  int64_t release_us;
  std::vector<uint8_t> bytes;
};

struct Direction {
  std::string name;
  int in = -1, out = -1;
  cocarry::netns::LinkModel model;
  std::deque<Frame> queue;
  uint64_t received = 0, lost = 0, down_dropped = 0, sent = 0, send_errors = 0;
};

void receive(Direction& d) {
  std::vector<uint8_t> buf(65536 + 64);
  for (;;) {
    sockaddr_ll from{};
    socklen_t len = sizeof from;
    const ssize_t n = recvfrom(d.in, buf.data(), buf.size(), 0, reinterpret_cast<sockaddr*>(&from), &len);
    if (n < 0) return;  // EAGAIN: drained
    if (from.sll_pkttype == PACKET_OUTGOING) continue;
    ++d.received;
    if (g_down.load()) {
      ++d.down_dropped;
      continue;
    }
    if (d.model.lose()) {
      ++d.lost;
      continue;
    }
    Frame f{d.model.releaseUs(nowUs()), std::vector<uint8_t>(buf.begin(), buf.begin() + n)};
    fixChecksum(f.bytes);
    d.queue.push_back(std::move(f));
  }
}

void release(Direction& d, int64_t now) {
  while (!d.queue.empty() && d.queue.front().release_us <= now) {
    const auto& b = d.queue.front().bytes;
    if (g_down.load()) {
      ++d.down_dropped;  // queued when the link went down: lost with it
    } else if (send(d.out, b.data(), b.size(), 0) == static_cast<ssize_t>(b.size())) {
      ++d.sent;
    } else {
      ++d.send_errors;
    }
    d.queue.pop_front();
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"cocarry-linkem: forwards frames between two interfaces with delay, jitter, loss and bursts"};
  std::string a, b;
  double delay_ms = 2, jitter_ms = 1, loss_pct = 0, burst = 0;
  uint64_t seed = 1;
  app.add_option("--a", a, "first interface (the robot's side)")->required();
  app.add_option("--b", b, "second interface (the workstation's side)")->required();
  app.add_option("--delay-ms", delay_ms, "mean one-way delay [ms]");
  app.add_option("--jitter-ms", jitter_ms, "delay uniform in delay +- jitter [ms]");
  app.add_option("--loss-pct", loss_pct, "long-run loss, each direction [%]");
  app.add_option("--burst", burst, "mean run of lost frames (0: independent losses; Gilbert model otherwise)");
  app.add_option("--seed", seed, "random seed (the b->a direction uses seed + 1)");
  CLI11_PARSE(app, argc, argv);
  try {
    cocarry::netns::LinkParams p;
    p.delay_us = delay_ms * 1e3;
    p.jitter_us = jitter_ms * 1e3;
    p.loss = loss_pct / 100.0;
    p.burst = burst;
    p.seed = seed;
    cocarry::netns::checkLinkParams(p);
    cocarry::netns::LinkParams p2 = p;
    p2.seed = seed + 1;
    const int fa = openRaw(a), fb = openRaw(b);
    Direction ab{a + "->" + b, fa, fb, cocarry::netns::LinkModel(p), {}};
    Direction ba{b + "->" + a, fb, fa, cocarry::netns::LinkModel(p2), {}};
    struct sigaction sa {};
    sigemptyset(&sa.sa_mask);
    sa.sa_handler = [](int) { g_stop.store(true); };
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);
    sa.sa_handler = [](int) { g_down.store(true); };
    sigaction(SIGUSR1, &sa, nullptr);
    sa.sa_handler = [](int) { g_down.store(false); };
    sigaction(SIGUSR2, &sa, nullptr);
    std::cerr << "cocarry-linkem: " << a << " <-> " << b << ": delay " << delay_ms << " +- " << jitter_ms
              << " ms, loss " << loss_pct << " %, burst " << burst << std::endl;
    bool was_down = false;
    while (!g_stop.load()) {
      if (g_down.load() != was_down) {
        was_down = g_down.load();
        std::cerr << "cocarry-linkem: link " << (was_down ? "down" : "up") << std::endl;
      }
      const int64_t now = nowUs();
      release(ab, now);
      release(ba, now);
      int64_t next = now + 100000;  // wake at least every 100 ms to see a signal's flag
      for (const Direction* d : {&ab, &ba})
        if (!d->queue.empty()) next = std::min(next, d->queue.front().release_us);
      pollfd fds[2] = {{fa, POLLIN, 0}, {fb, POLLIN, 0}};
      const int64_t wait = std::max<int64_t>(0, next - nowUs());
      timespec ts{static_cast<time_t>(wait / 1000000), static_cast<long>((wait % 1000000) * 1000)};
      if (ppoll(fds, 2, &ts, nullptr) > 0) {
        if (fds[0].revents & POLLIN) receive(ab);
        if (fds[1].revents & POLLIN) receive(ba);
      }
    }
    for (const Direction* d : {&ab, &ba})
      std::cerr << "cocarry-linkem: " << d->name << ": received " << d->received << ", lost " << d->lost << " ("
                << (d->received ? 100.0 * static_cast<double>(d->lost) / static_cast<double>(d->received) : 0.0)
                << " %), dropped while down " << d->down_dropped << ", sent " << d->sent << ", send errors "
                << d->send_errors << std::endl;
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "cocarry-linkem: " << e.what() << std::endl;
    return 2;
  }
}
