// cocarry-test-publisher: publishes N valid robot_state_t (seq 0..N-1) and M junk buffers on a channel, for the
// multi-process tests. Junk kinds, in turn: random bytes, a truncated state, a valid-hash state with NaN, a state
// with a trailing extra byte, an empty message.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cocarry/robot_state_t.hpp>
#include <iostream>
#include <random>
#include <thread>
#include <vector>

#include "cocarry/bus/bus.hpp"
#include "cocarry/bus/health.hpp"

using namespace cocarry;

namespace {
robot_state_t makeState(int64_t seq) {
  robot_state_t s{};
  s.utime = 1000 * seq;
  s.seq = seq;
  s.last_command_seq = -1;
  for (int i = 0; i < 11; ++i) {
    s.q[i] = 0.01 * i + 1e-3 * seq;
    s.qd[i] = -0.02 * i;
  }
  for (int i = 0; i < 7; ++i) {
    s.tau_measured[i] = 0.5 * i;
    s.tau_limit[i] = 39.0;
  }
  s.plant_mode = robot_state_t::PLANT_LOCKSTEP;
  s.ee_pose_task[3] = 1.0;
  return s;
}

std::vector<uint8_t> encode(const robot_state_t& s) {
  return bus::encode(s);
}

std::vector<uint8_t> junk(int kind, std::mt19937& rng) {
  switch (kind % 5) {
    case 0: {
      std::vector<uint8_t> b(333);
      for (auto& x : b) x = static_cast<uint8_t>(rng());
      return b;
    }
    case 1: {
      auto b = encode(makeState(7));
      b.resize(b.size() / 2);
      return b;
    }
    case 2: {
      auto s = makeState(8);
      s.q[4] = std::nan("");
      return encode(s);
    }
    case 3: {
      auto b = encode(makeState(9));
      b.push_back(0);
      return b;
    }
    default:
      return {};
  }
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"cocarry-test-publisher: N valid robot_state_t + M junk messages"};
  std::string channel = "STATE", name = "cocarry-test-publisher";
  int count = 100, junk_count = 5;
  double rate_hz = 1000, start_delay_s = 0, linger_s = 0.2;
  unsigned seed = 1;
  app.add_option("--channel", channel)->capture_default_str();
  app.add_option("--count", count, "Valid messages")->capture_default_str();
  app.add_option("--junk", junk_count, "Junk messages, spread evenly among the valid ones")->capture_default_str();
  app.add_option("--rate", rate_hz, "Messages per second (0: as fast as possible)")->capture_default_str();
  app.add_option("--start-delay", start_delay_s, "Wait before publishing [s]")->capture_default_str();
  app.add_option("--linger", linger_s, "Wait after publishing before exiting [s]")->capture_default_str();
  app.add_option("--seed", seed)->capture_default_str();
  app.add_option("--name", name, "Process name on HEALTH")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  try {
    bus::Bus bus(bus::BusOptions{});
    bus::ProcessMonitor monitor(bus, name);
    monitor.publishHealth();
    std::this_thread::sleep_for(std::chrono::duration<double>(start_delay_s));
    std::mt19937 rng(seed);
    const auto period = std::chrono::duration<double>(rate_hz > 0 ? 1.0 / rate_hz : 0.0);
    auto next = std::chrono::steady_clock::now();
    const int total = count + junk_count;
    int sent_valid = 0, sent_junk = 0;
    for (int i = 0; i < total; ++i) {
      // Junk at evenly spread positions.
      const bool is_junk =
          junk_count > 0 && sent_junk < junk_count && (static_cast<int64_t>(i + 1) * junk_count) / total > sent_junk;
      const std::vector<uint8_t> b = is_junk ? junk(sent_junk, rng) : encode(makeState(sent_valid));
      bus.lcm().publish(channel, b.data(), static_cast<unsigned>(b.size()));
      (is_junk ? sent_junk : sent_valid)++;
      monitor.tick();
      if (rate_hz > 0) {
        next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
        std::this_thread::sleep_until(next);
      }
    }
    std::this_thread::sleep_for(std::chrono::duration<double>(linger_s));
    std::cerr << "cocarry-test-publisher: sent " << sent_valid << " valid + " << sent_junk << " junk on " << channel
              << std::endl;
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "cocarry-test-publisher: " << e.what() << std::endl;
    return 1;
  }
}
