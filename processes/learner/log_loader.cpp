#include "cocarry/processes/learner/log_loader.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cocarry/ft_sensor_t.hpp>
#include <cocarry/robot_state_t.hpp>
#include <cocarry/wrench_estimate_t.hpp>
#include <cstdio>
#include <filesystem>

#include "cocarry/bus/bus.hpp"
#include "cocarry/bus/convert.hpp"
#include "cocarry/bus/inbox.hpp"

namespace cocarry::learner {

lfd::StateRecord stateRecord(const robot_state_t& m, lfd::FlangeKinematics* kin) {
  lfd::StateRecord s;
  s.utime = m.utime;
  s.seq = m.seq;
  s.x = Eigen::Vector3d(m.ee_pose_task[0], m.ee_pose_task[1], m.ee_pose_task[2]);
  if (kin) {
    const RobotStateData d = bus::fromMessage(m);
    s.xdot = kin->velocity(d.pose, d.q, d.qd);
    s.has_xdot = true;
  }
  return s;
}

namespace {

constexpr std::uint32_t kSync = 0xEDA1DA01u;
constexpr std::int64_t kHeaderBytes = 4 + 8 + 8 + 4 + 4;
constexpr std::int32_t kMaxChannelLen = 1000;

std::uint32_t be32(const std::uint8_t* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) | std::uint32_t{p[3]};
}

enum class Header { Ok, End, Truncated, Bad };

struct HeaderInfo {
  Header kind = Header::End;
  std::int64_t size = 0;  // whole event [bytes]
  std::string why;
};

// The log file mapped read-only: headers are checked and events read in memory, without LCM's reader (its fread and
// lseek per event, and an allocation per event, were most of the learner's loading time).
class MappedLog {
 public:
  MappedLog(const std::string& path, std::int64_t size) : size_(static_cast<size_t>(size)) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) throw InputError(path + ": cannot open the log");
    void* p = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE, fd, 0);
    ::close(fd);
    if (p == MAP_FAILED) throw InputError(path + ": cannot map the log");
    p_ = static_cast<const std::uint8_t*>(p);
  }
  ~MappedLog() { ::munmap(const_cast<std::uint8_t*>(p_), size_); }
  MappedLog(const MappedLog&) = delete;
  MappedLog& operator=(const MappedLog&) = delete;
  const std::uint8_t* data() const { return p_; }

 private:
  const std::uint8_t* p_ = nullptr;
  size_t size_;
};

// Checks the event header at byte `pos` of the mapped file.
HeaderInfo peekHeader(const MappedLog& map, std::int64_t pos, std::int64_t file_size) {
  HeaderInfo h;
  if (pos >= file_size) return h;
  const std::uint8_t* b = map.data() + pos;
  const size_t got = static_cast<size_t>(std::min<std::int64_t>(kHeaderBytes, file_size - pos));
  if (got >= 4 && be32(b) != kSync) {
    h.kind = Header::Bad;
    h.why = "no sync word";
    return h;
  }
  if (got < static_cast<size_t>(kHeaderBytes)) {
    h.kind = got >= 4 || file_size - pos < 4 ? Header::Truncated : Header::Bad;
    h.why = "event header cut off by the end of the file";
    return h;
  }
  const auto cl = static_cast<std::int32_t>(be32(b + 20)), dl = static_cast<std::int32_t>(be32(b + 24));
  if (cl <= 0 || cl >= kMaxChannelLen || dl < 0) {
    h.kind = Header::Bad;
    h.why = "implausible channel length " + std::to_string(cl) + " / data length " + std::to_string(dl);
    return h;
  }
  h.size = kHeaderBytes + cl + dl;
  if (pos + h.size > file_size) {
    h.kind = Header::Truncated;
    h.why = "event of " + std::to_string(h.size) + " bytes cut off by the end of the file";
    return h;
  }
  h.kind = Header::Ok;
  return h;
}

// Next offset after `from` holding a valid event header followed by another one (or the end of the file); -1 if none.
std::int64_t resync(const MappedLog& map, std::int64_t from, std::int64_t file_size) {
  const std::uint8_t* buf = map.data() + from;
  const size_t n = static_cast<size_t>(std::max<std::int64_t>(0, file_size - from));
  for (size_t i = 0; i + 4 <= n; ++i) {
    if (be32(&buf[i]) != kSync) continue;
    const std::int64_t pos = from + static_cast<std::int64_t>(i);
    const HeaderInfo h = peekHeader(map, pos, file_size);
    if (h.kind != Header::Ok) continue;
    const std::int64_t next = pos + h.size;
    if (next == file_size) return pos;
    const HeaderInfo h2 = peekHeader(map, next, file_size);
    if (h2.kind == Header::Ok || h2.kind == Header::Truncated) return pos;
  }
  return -1;
}

std::string basename(const std::string& path) {
  return std::filesystem::path(path).filename().string();
}

}  // namespace

LogLoader::LogLoader(const RobotModel& model, LoadOptions options) : kin_(model), opt_(std::move(options)) {}

LogLoadResult LogLoader::load(const std::string& path) {
  const auto t0 = std::chrono::steady_clock::now();
  LogLoadResult r;
  r.path = path;
  r.source = basename(path);
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) throw InputError(path + ": cannot open the log (no such file)");
  if (!S_ISREG(st.st_mode)) throw InputError(path + ": not a regular file");
  r.file_size = static_cast<std::int64_t>(st.st_size);
  if (r.file_size == 0) throw InputError(path + ": empty file (0 bytes), not a demonstration log");
  const MappedLog map(path, r.file_size);

  const bus::Channels ch(opt_.channel_prefix);
  std::vector<lfd::StateRecord> states;
  SeqGaps state_gaps;
  std::vector<lfd::ForceRecord> demo_f, wrench_f;
  states.reserve(static_cast<size_t>(r.file_size / 400));
  const bool want_jacobian = opt_.assemble.velocity == lfd::VelocitySource::Jacobian;
  robot_state_t sm;
  ft_sensor_t fm;
  wrench_estimate_t wm;
  std::string why, channel;
  bool decode_error = false;
  const auto reject = [&](const std::string& name) {
    ++r.rejected;
    r.last_reject = name + ": " + why;
  };

  std::int64_t pos = 0;
  while (true) {
    const HeaderInfo h = peekHeader(map, pos, r.file_size);
    if (h.kind == Header::End) break;
    if (h.kind == Header::Truncated) {
      r.damage.push_back(path + ": truncated after " + std::to_string(r.events) + " events (byte offset " +
                         std::to_string(pos) + " of " + std::to_string(r.file_size) + ": " + h.why + "); using the " +
                         std::to_string(r.events) + " intact events");
      break;
    }
    if (h.kind != Header::Ok) {
      // A bad header: skip to the next valid event header.
      const std::int64_t next = resync(map, pos + 1, r.file_size);
      std::string msg = path + ": corrupted after " + std::to_string(r.events) + " events (byte offset " +
                        std::to_string(pos) + ": " + h.why + ")";
      if (next < 0) {
        r.damage.push_back(msg + "; no intact event after it; using the " + std::to_string(r.events) +
                           " intact events");
        break;
      }
      r.damage.push_back(msg + "; skipped " + std::to_string(next - pos) + " bytes, resynchronised at byte " +
                         std::to_string(next));
      pos = next;
      continue;
    }
    ++r.events;
    // The header was checked: the channel name and the message follow it inside the file.
    const std::uint8_t* b = map.data() + pos;
    const auto cl = static_cast<size_t>(be32(b + 20)), dl = static_cast<size_t>(be32(b + 24));
    const std::uint8_t* data = b + kHeaderBytes + cl;
    const int datalen = static_cast<int>(dl);
    pos += h.size;
    channel.assign(reinterpret_cast<const char*>(b + kHeaderBytes), cl);
    const std::string& c = channel;
    if (c == ch.state) {
      ++r.used_channels[c];
      if (!bus::guardedDecode(data, static_cast<size_t>(datalen), sm, why, decode_error)) {
        reject(c);
        continue;
      }
      states.push_back(stateRecord(sm, want_jacobian ? &kin_ : nullptr));
      state_gaps.add(sm.seq);
    } else if (c == ch.demo_handle_ft) {
      ++r.used_channels[c];
      if (!bus::guardedDecode(data, static_cast<size_t>(datalen), fm, why, decode_error)) {
        reject(c);
        continue;
      }
      demo_f.push_back({fm.utime, fm.seq, Eigen::Vector3d(fm.force[0], fm.force[1], fm.force[2])});
    } else if (c == ch.wrench_estimate) {
      ++r.used_channels[c];
      if (!bus::guardedDecode(data, static_cast<size_t>(datalen), wm, why, decode_error)) {
        reject(c);
        continue;
      }
      if (!wm.valid) {
        ++r.wrench_invalid;
        continue;
      }
      wrench_f.push_back({wm.utime, wm.state_seq, Eigen::Vector3d(wm.force[0], wm.force[1], wm.force[2])});
    } else {
      ++r.other_channels[c];
    }
  }
  r.read_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (r.events == 0)
    throw InputError(path + ": not an LCM log: no intact event in its " + std::to_string(r.file_size) + " bytes");
  if (demo_f.empty()) {
    std::string seen;
    for (const auto& [name, n] : r.used_channels)
      seen += (seen.empty() ? "" : ", ") + name + " (" + std::to_string(n) + ")";
    for (const auto& [name, n] : r.other_channels)
      seen += (seen.empty() ? "" : ", ") + name + " (" + std::to_string(n) + ")";
    throw InputError(path + ": no demonstration in it: no " + ch.demo_handle_ft + " message among its " +
                     std::to_string(r.events) + " events (channels: " + seen + ")");
  }
  if (states.empty())
    throw InputError(path + ": no demonstration in it: no robot state (" + ch.state + ") among its " +
                     std::to_string(r.events) + " events");
  r.states_missing = state_gaps.missing();
  r.demo = lfd::assembleDemonstration(r.source, std::move(states), std::move(demo_f), std::move(wrench_f),
                                      opt_.assemble, &r.assemble);
  return r;
}

std::vector<std::string> expandLogPaths(const std::vector<std::string>& paths) {
  namespace fs = std::filesystem;
  std::vector<std::string> out;
  for (const std::string& p : paths) {
    std::error_code ec;
    if (fs::is_directory(p, ec)) {
      std::vector<std::string> in_dir;
      for (const auto& e : fs::directory_iterator(p, ec))
        if (e.is_regular_file() && e.path().extension() == ".lcmlog") in_dir.push_back(e.path().string());
      if (ec) throw InputError(p + ": cannot list the folder: " + ec.message());
      if (in_dir.empty()) throw InputError(p + ": no *.lcmlog file in this folder");
      std::sort(in_dir.begin(), in_dir.end());
      out.insert(out.end(), in_dir.begin(), in_dir.end());
    } else if (fs::exists(p, ec)) {
      out.push_back(p);
    } else {
      throw InputError(p + ": no such file or folder");
    }
  }
  return out;
}

}  // namespace cocarry::learner
