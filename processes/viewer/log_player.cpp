#include "cocarry/processes/viewer/log_player.hpp"

#include <algorithm>
#include <chrono>
#include <iostream>
#include <thread>

#include "cocarry/bus/bus.hpp"
#include "cocarry/bus/inbox.hpp"

namespace cocarry::viewer {

LogPlayer::LogPlayer(const std::string& path, ViewerCore& core, PlaybackLimits lim)
    : path_(path), core_(core), lim_(lim) {
  log_ = std::make_unique<lcm::LogFile>(path, "r");
  if (!log_->good()) throw InputError("cocarry-viewer: cannot read log " + path);
  const lcm::LogEvent* e = log_->readNextEvent();
  if (!e) throw InputError("cocarry-viewer: log " + path + " holds no events (or is not an LCM log)");
  start_us_ = end_us_ = e->timestamp;
  int64_t n = 1;
  while ((e = log_->readNextEvent())) {
    end_us_ = std::max(end_us_, e->timestamp);
    ++n;
  }
  log_->seekToTimestamp(start_us_);
  anchor_log_us_ = start_us_;
  anchor_mono_us_ = bus::monotonicUs();
  std::cerr << "cocarry-viewer: log " << path << ": " << n << " events over " << (end_us_ - start_us_) / 1e6 << " s"
            << std::endl;
}

int64_t LogPlayer::positionUs(int64_t mono) const {
  if (!playing_) return anchor_log_us_;
  return anchor_log_us_ + static_cast<int64_t>(static_cast<double>(mono - anchor_mono_us_) * speed_);
}

void LogPlayer::play(bool on) {
  std::lock_guard<std::mutex> lk(m_);
  const int64_t now = bus::monotonicUs();
  int64_t pos = positionUs(now);
  if (on && pos >= end_us_) {
    seek_to_ = start_us_;  // play at the end: from the start again
    pos = start_us_;
  }
  anchor_log_us_ = std::clamp(pos, start_us_, end_us_);
  anchor_mono_us_ = now;
  playing_ = on;
}

void LogPlayer::setSpeed(double s) {
  if (!(s >= lim_.min_speed && s <= lim_.max_speed))
    throw InputError("speed " + std::to_string(s) + " is outside " + std::to_string(lim_.min_speed) + ".." +
                     std::to_string(lim_.max_speed));
  std::lock_guard<std::mutex> lk(m_);
  const int64_t now = bus::monotonicUs();
  anchor_log_us_ = positionUs(now);
  anchor_mono_us_ = now;
  speed_ = s;
}

void LogPlayer::seekUs(int64_t t) {
  std::lock_guard<std::mutex> lk(m_);
  t = std::clamp(t, start_us_, end_us_);
  seek_to_ = t;
  anchor_log_us_ = t;
  anchor_mono_us_ = bus::monotonicUs();
}

nlohmann::json LogPlayer::status() const {
  std::lock_guard<std::mutex> lk(m_);
  return {{"mode", "log"},
          {"file", path_},
          {"start_us", start_us_},
          {"end_us", end_us_},
          {"t_us", std::clamp(positionUs(bus::monotonicUs()), start_us_, end_us_)},
          {"playing", playing_},
          {"speed", speed_},
          {"min_speed", lim_.min_speed},
          {"max_speed", lim_.max_speed},
          {"events", events_.load()},
          {"rejected", rejected_.load()}};
}

nlohmann::json LogPlayer::control(const nlohmann::json& r) {
  if (!r.is_object()) throw InputError("playback control: expected a JSON object");
  if (r.contains("speed")) {
    if (!r["speed"].is_number()) throw InputError("playback control: speed is not a number");
    setSpeed(r["speed"].get<double>());
  }
  if (r.contains("seek_us")) {
    if (!r["seek_us"].is_number()) throw InputError("playback control: seek_us is not a number");
    seekUs(static_cast<int64_t>(r["seek_us"].get<double>()));
  }
  if (r.contains("play")) {
    if (!r["play"].is_boolean()) throw InputError("playback control: play is not a boolean");
    play(r["play"].get<bool>());
  }
  return status();
}

void LogPlayer::deliver(const lcm::LogEvent& e, int64_t mono) {
  const int i = core_.specOf(e.channel);
  if (i < 0) return;
  const uint64_t wall_ns = static_cast<uint64_t>(bus::wallTimeUs()) * 1000ULL;
  gen::visitType(core_.specs()[i].type, [&](auto* tag) {
    using T = std::remove_pointer_t<decltype(tag)>;
    T m;
    std::string why;
    bool decode_error = false;
    if (!bus::guardedDecode<T>(e.data, static_cast<size_t>(e.datalen), m, why, decode_error)) {
      ++rejected_;
      return;
    }
    ++events_;
    core_.onMessage(static_cast<size_t>(i), m, mono, wall_ns);
  });
}

void LogPlayer::run(const std::function<bool()>& stop) {
  const lcm::LogEvent* e = nullptr;
  bool eof = false;  // every event up to the end delivered
  while (!stop()) {
    const int64_t now = bus::monotonicUs();
    int64_t target;
    {
      std::lock_guard<std::mutex> lk(m_);
      if (seek_to_ >= 0) {
        log_->seekToTimestamp(seek_to_);
        seek_to_ = -1;
        e = nullptr;
        eof = false;
        core_.reset();
      }
      target = positionUs(now);
      if (playing_ && target >= end_us_ && eof) {
        if (lim_.loop) {
          seek_to_ = start_us_;
          anchor_log_us_ = start_us_;
        } else {
          anchor_log_us_ = end_us_;
          playing_ = false;
        }
        anchor_mono_us_ = now;
      }
    }
    // Deliver everything due by the playback position, in bounded batches so a seek or stop is seen soon.
    for (int n = 0; n < 20000; ++n) {
      if (!e) e = log_->readNextEvent();
      if (!e) {
        eof = true;
        break;
      }
      if (e->timestamp > target) break;
      deliver(*e, bus::monotonicUs());
      e = nullptr;
    }
    core_.tick(bus::monotonicUs(), static_cast<uint64_t>(bus::wallTimeUs()) * 1000ULL);
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
}

}  // namespace cocarry::viewer
