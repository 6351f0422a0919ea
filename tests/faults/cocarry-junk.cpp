// cocarry-junk: floods every channel of the cocarry bus with bad input while a task runs, for the fault tests.
//
// Kinds of junk (each message picks a channel round robin and a kind at random among those that apply):
//   random      random bytes of random length (0 .. 2000, now and then up to 30 000: fragmented datagrams)
//   hash_tail   the channel type's valid 8-byte hash followed by random bytes
//   truncated   a valid message of the channel's type, cut short at a random byte
//   extended    a valid message with 1..64 random bytes appended (wrong size)
//   wrong_type  a valid message of another type on this channel
//   absurd      a valid message whose count / string-length field is 0x7fffffff, -1, 0x80000000, 2^30 or 2^20
//               (gmm_model_t, fault_t, health_t: the types with variable-size fields)
//   nonfinite   a valid message with one double field set to NaN, +inf or -inf
//   invalid     a valid message with a semantically invalid value (negative utime, unknown mode, tau_limit <= 0,
//               negative max_speed, payload 99 kg, non-positive-definite or non-symmetric covariance, priors not
//               summing to 1, index out of range, negative version...)
//   old_seq     a real message seen on the bus, re-published with an older sequence number (seq, or state_seq for
//               WRENCH_ESTIMATE / GROUND_TRUTH; version for GMM_MODEL), or replayed as captured >= 20 messages later
//
// Every non-old_seq junk message is also run through the guarded decode (bus::guardedDecode) before it is sent:
// if one of them passes, the injector or the guard is wrong, and the injector exits 3. old_seq messages are valid by
// construction: only the receiving Inbox's sequence check (or the controller's model version rule) stops them.
//
// Exit status: 0 ok, 1 bad usage / bus error, 3 a junk message passed the guarded decode.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <deque>
#include <iostream>
#include <limits>
#include <map>
#include <random>
#include <thread>

#include "cocarry/bus/cli.hpp"
#include "cocarry/bus/health.hpp"
#include "cocarry/bus/inbox.hpp"
#include "cocarry/util/parse.hpp"
#include "fault_messages.hpp"

using namespace cocarry;
using namespace cocarry::faults;

namespace {

const std::vector<std::string> kAllKinds = {"random", "hash_tail", "truncated", "extended", "wrong_type",
                                            "absurd", "nonfinite", "invalid",   "old_seq"};

bool hasVariableFields(Type t) {
  return t == Type::Gmm || t == Type::Fault || t == Type::Health;
}

/// Calls f.template operator()<T>() for the message type of `t`.
template <class F>
auto withType(Type t, F&& f) {
  switch (t) {
    case Type::State:
      return f(robot_state_t{});
    case Type::Command:
      return f(robot_command_t{});
    case Type::Wrench:
      return f(wrench_estimate_t{});
    case Type::Ft:
      return f(ft_sensor_t{});
    case Type::GroundTruth:
      return f(ground_truth_t{});
    case Type::Gmm:
      return f(gmm_model_t{});
    case Type::TaskStatus:
      return f(task_status_t{});
    case Type::Fault:
      return f(fault_t{});
    case Type::Health:
      return f(health_t{});
    case Type::Mode:
      return f(controller_mode_t{});
    case Type::SimControl:
      return f(sim_control_t{});
  }
  return f(robot_state_t{});
}

std::vector<uint8_t> randomBytes(std::mt19937_64& rng, size_t n) {
  std::vector<uint8_t> b(n);
  for (auto& x : b) x = static_cast<uint8_t>(rng());
  return b;
}

// ---- semantically invalid values, per type -------------------------------------------------------------------
void makeInvalid(robot_state_t& m, std::mt19937_64& rng) {
  switch (rng() % 3) {
    case 0:
      m.utime = -1;
      break;
    case 1:
      m.tau_limit[rng() % 7] = (rng() % 2) ? 0.0 : -39.0;
      break;
    default:
      m.seq = -5;
      break;
  }
}
void makeInvalid(robot_command_t& m, std::mt19937_64& rng) {
  if (rng() % 2)
    m.mode = static_cast<int8_t>(6 + rng() % 100);
  else
    m.utime = -1000;
}
void makeInvalid(wrench_estimate_t& m, std::mt19937_64&) {
  m.utime = -1;
}
void makeInvalid(ft_sensor_t& m, std::mt19937_64&) {
  m.utime = -1;
}
void makeInvalid(ground_truth_t& m, std::mt19937_64&) {
  m.utime = -7;
}
void makeInvalid(task_status_t& m, std::mt19937_64&) {
  m.utime = -1;
}
void makeInvalid(fault_t& m, std::mt19937_64&) {
  m.utime = -1;
}
void makeInvalid(health_t& m, std::mt19937_64&) {
  m.utime = -1;
}
void makeInvalid(controller_mode_t& m, std::mt19937_64& rng) {
  switch (rng() % 3) {
    case 0:
      m.max_speed = -0.5;
      break;
    case 1:
      m.mode = 42;
      break;
    default:
      m.utime = -1;
      break;
  }
}
void makeInvalid(sim_control_t& m, std::mt19937_64& rng) {
  switch (rng() % 3) {
    case 0:
      m.payload_kg = 99;
      break;
    case 1:
      m.action = 0;
      break;
    default:
      m.payload_kg = -1;
      break;
  }
}
void makeInvalid(gmm_model_t& m, std::mt19937_64& rng) {
  switch (rng() % 8) {
    case 0:
      m.covariances[0][0] = -1.0;
      break;  // not positive definite
    case 1:
      m.covariances[1][1] = m.covariances[1][1] + 0.5;
      break;  // not symmetric (off-diagonal 0 -> 0.5)
    case 2:
      m.priors[0] = 0.2;
      break;  // priors do not sum to 1
    case 3:
      m.version = -3;
      break;
    case 4:
      m.stage = 7;
      break;
    case 5:
      m.inputs[0] = 17;
      break;  // index out of range
    case 6:
      m.norm_scale[0] = 0.0;
      break;
    default:
      m.duration_s = 0.0;
      break;
  }
}

template <class T>
void poison(T& m, std::mt19937_64& rng) {
  std::vector<double*> f = doubleFields(m);
  if (f.empty()) {  // no double fields (fault_t): a negative time instead
    makeInvalid(m, rng);
    return;
  }
  static const double values[] = {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                                  -std::numeric_limits<double>::infinity()};
  *f[rng() % f.size()] = values[rng() % 3];
}

// ---- old sequence numbers -----------------------------------------------------------------------------------
template <class T>
bool ageSequence(T& m, int64_t back) {
  if constexpr (std::is_same_v<T, wrench_estimate_t> || std::is_same_v<T, ground_truth_t>) {
    m.state_seq -= back;
    m.utime -= back * 1000;
    return m.utime >= 0 && m.state_seq >= 0;
  } else if constexpr (std::is_same_v<T, gmm_model_t>) {
    m.version -= back;
    return m.version >= 0;
  } else if constexpr (std::is_same_v<T, robot_state_t> || std::is_same_v<T, robot_command_t> ||
                       std::is_same_v<T, ft_sensor_t> || std::is_same_v<T, controller_mode_t> ||
                       std::is_same_v<T, sim_control_t>) {
    m.seq -= back;
    return m.seq >= 0;
  } else {
    (void)m;
    (void)back;
    return false;  // no sequence number: task status, fault, health
  }
}

struct Capture {
  std::deque<std::vector<uint8_t>> recent;  // valid messages seen on the channel, newest last
  int64_t seen = 0;
};

struct Counts {
  int64_t sent = 0;
  std::map<std::string, int64_t> by_kind;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"cocarry-junk: bad input on every channel of the cocarry bus, at a high rate"};
  bus::BusOptions bus_opt;
  double rate = 3000, duration_s = 10, start_delay_s = 0;
  uint64_t seed = 1;
  std::vector<std::string> only_channels, kinds = kAllKinds;
  std::vector<std::string> no_replay = {"HEALTH", "FAULT"};
  bus::addBusOptions(app, bus_opt);
  app.add_option("--rate", rate, "junk messages per second, all channels together")->capture_default_str();
  app.add_option("--duration-s", duration_s, "stop after this long [s]")->capture_default_str();
  app.add_option("--start-delay-s", start_delay_s, "wait this long before the first message [s]")
      ->capture_default_str();
  app.add_option("--seed", seed)->capture_default_str();
  app.add_option("--channels", only_channels, "channel names without prefix (default: every channel)")->delimiter(',');
  app.add_option("--kinds", kinds, "junk kinds (default: all)")->delimiter(',')->check(CLI::IsMember(kAllKinds));
  app.add_option("--no-replay", no_replay,
                 "channels (without prefix) never given old_seq replays (default HEALTH,FAULT: they carry no sequence "
                 "number; a replayed HEALTH would fake liveness)")
      ->delimiter(',');
  CLI11_PARSE(app, argc, argv);
  try {
    if (!(rate > 0) || !(duration_s >= 0)) throw InputError("--rate must be positive and --duration-s >= 0");
    bus::Bus bus(bus_opt);
    bus::ProcessMonitor monitor(bus, "cocarry-junk");
    bus::installStopSignals();
    std::vector<ChannelInfo> channels;
    for (const ChannelInfo& c : allChannels(bus_opt.channel_prefix)) {
      const std::string bare = c.name.substr(bus_opt.channel_prefix.size());
      if (only_channels.empty() || std::find(only_channels.begin(), only_channels.end(), bare) != only_channels.end())
        channels.push_back(c);
    }
    if (channels.empty()) throw InputError("--channels: none of the names is a cocarry channel");

    // Capture real traffic (through the guarded decode, so our own junk never gets in) for the old_seq kind.
    std::map<std::string, Capture> captures;
    struct Tap {
      std::string channel;
      Type type;
      Capture* cap;
      void onRaw(const lcm::ReceiveBuffer* rb, const std::string&) {
        const bool ok = withType(type, [&](auto msg) {
          std::string why;
          bool derr = false;
          return bus::guardedDecode(rb->data, rb->data_size, msg, why, derr);
        });
        if (!ok) return;
        const auto* p = static_cast<const uint8_t*>(rb->data);
        cap->recent.emplace_back(p, p + rb->data_size);
        if (cap->recent.size() > 256) cap->recent.pop_front();
        ++cap->seen;
      }
    };
    std::vector<std::unique_ptr<Tap>> taps;
    for (const auto& c : channels) {
      const std::string bare = c.name.substr(bus_opt.channel_prefix.size());
      if (std::find(no_replay.begin(), no_replay.end(), bare) != no_replay.end()) continue;
      taps.push_back(std::make_unique<Tap>(Tap{c.name, c.type, &captures[c.name]}));
      bus.lcm().subscribe(c.name, &Tap::onRaw, taps.back().get())->setQueueCapacity(512);
    }

    std::mt19937_64 rng(seed);
    std::map<std::string, Counts> counts;
    int64_t passed_guard = 0, replays = 0, valid_by_chance = 0;
    std::string passed_example;
    const auto sleep_s = [](double s) { std::this_thread::sleep_for(std::chrono::duration<double>(s)); };
    sleep_s(start_delay_s);
    const auto period =
        std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(1.0 / rate));
    const auto start = std::chrono::steady_clock::now();
    auto next = start;
    size_t rr = 0;
    std::cerr << "cocarry-junk: " << rate << " msg/s on " << channels.size() << " channels for " << duration_s << " s"
              << std::endl;
    while (!bus::stopFlag() && std::chrono::steady_clock::now() - start < std::chrono::duration<double>(duration_s)) {
      while (bus.handleOnce(0)) {
      }
      monitor.tick();
      const ChannelInfo& ch = channels[rr++ % channels.size()];
      std::vector<std::string> applicable;
      for (const auto& k : kinds) {
        if (k == "absurd" && !hasVariableFields(ch.type)) continue;
        if (k == "old_seq" && (captures.count(ch.name) == 0 || captures[ch.name].recent.empty())) continue;
        applicable.push_back(k);
      }
      if (applicable.empty()) continue;
      const std::string kind = applicable[rng() % applicable.size()];
      std::vector<uint8_t> buf;
      bool is_replay = false;
      withType(ch.type, [&](auto msg) {
        using T = decltype(msg);
        T m = plausible<T>(rng);
        if (kind == "random") {
          const size_t n = (rng() % 50 == 0) ? 2000 + rng() % 28000 : rng() % 2001;
          buf = randomBytes(rng, n);
        } else if (kind == "hash_tail") {
          buf = encode(m);
          const auto tail = randomBytes(rng, rng() % 600);
          buf.resize(8);
          buf.insert(buf.end(), tail.begin(), tail.end());
        } else if (kind == "truncated") {
          buf = encode(m);
          buf.resize(rng() % buf.size());
        } else if (kind == "extended") {
          buf = encode(m);
          const auto tail = randomBytes(rng, 1 + rng() % 64);
          buf.insert(buf.end(), tail.begin(), tail.end());
        } else if (kind == "wrong_type") {
          Type other = static_cast<Type>(rng() % kNumTypes);
          if (other == ch.type) other = static_cast<Type>((static_cast<int>(other) + 1) % kNumTypes);
          withType(other, [&](auto o) { buf = encode(plausible<decltype(o)>(rng)); });
        } else if (kind == "absurd") {
          buf = encode(m);
          std::vector<size_t> offs;
          if constexpr (std::is_same_v<T, gmm_model_t> || std::is_same_v<T, fault_t> || std::is_same_v<T, health_t>)
            offs = countOffsets(m);
          static const uint32_t absurd[] = {0x7fffffffu, 0xffffffffu, 0x80000000u, 1u << 30, 1u << 20};
          if (!offs.empty()) putI32(buf, offs[rng() % offs.size()], absurd[rng() % 5]);
        } else if (kind == "nonfinite") {
          poison(m, rng);
          buf = encode(m);
        } else if (kind == "invalid") {
          makeInvalid(m, rng);
          buf = encode(m);
        } else {  // old_seq
          Capture& cap = captures[ch.name];
          is_replay = true;
          if (cap.recent.size() > 20 && rng() % 2) {
            buf = cap.recent[rng() % (cap.recent.size() - 20)];  // captured >= 20 messages ago
          } else {
            T latest;
            const auto& b = cap.recent.back();
            latest.decode(b.data(), 0, static_cast<int>(b.size()));
            if (ageSequence(latest, 1 + static_cast<int64_t>(rng() % 2000)))
              buf = encode(latest);
            else
              buf = cap.recent.front();
          }
        }
        if (!is_replay) {
          T out;
          std::string why;
          bool derr = false;
          if (bus::guardedDecode(buf.data(), buf.size(), out, why, derr)) {
            // Random bytes can form a valid message by chance (about 1e-6 of hash_tail buffers): never send one.
            // Every other kind is invalid by construction: one that passes is a bug here or in the guard.
            if (kind == "random" || kind == "hash_tail")
              ++valid_by_chance;
            else {
              ++passed_guard;
              passed_example = ch.name + " " + kind;
            }
            buf.clear();
          }
        }
        return 0;
      });
      if (buf.empty() && kind != "random" && kind != "truncated") continue;
      bus.lcm().publish(ch.name, buf.data(), static_cast<unsigned>(buf.size()));
      Counts& c = counts[ch.name];
      ++c.sent;
      ++c.by_kind[kind];
      replays += is_replay;
      next += period;
      std::this_thread::sleep_until(next);
    }
    int64_t total = 0;
    for (const auto& [name, c] : counts) {
      total += c.sent;
      std::cout << "junk " << name << " sent=" << c.sent;
      for (const auto& [k, n] : c.by_kind) std::cout << " " << k << "=" << n;
      std::cout << "\n";
    }
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::cout << "junk total=" << total << " replays=" << replays << " seconds=" << secs
              << " rate=" << (secs > 0 ? static_cast<double>(total) / secs : 0.0) << " passed_guard=" << passed_guard
              << " valid_by_chance_not_sent=" << valid_by_chance << std::endl;
    if (passed_guard > 0) {
      std::cerr << "cocarry-junk: " << passed_guard << " junk messages passed the guarded decode (e.g. "
                << passed_example << ")" << std::endl;
      return 3;
    }
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "cocarry-junk: " << e.what() << std::endl;
    return 1;
  }
}
