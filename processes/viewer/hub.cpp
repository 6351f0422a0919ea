#include "cocarry/processes/viewer/hub.hpp"

#include <chrono>
#include <random>

namespace cocarry::viewer {

namespace {
// Channel ids are small integers; this bounds the lock-free wanted() table.
constexpr size_t kMaxChannels = 4096;
}  // namespace

Hub::Hub(HubOptions opt) : opt_(std::move(opt)), wanted_count_(kMaxChannels) {}

Hub::~Hub() {
  std::vector<std::shared_ptr<Client>> all;
  {
    std::lock_guard<std::mutex> lk(m_);
    for (auto& [id, c] : clients_) all.push_back(c);
    clients_.clear();
  }
  for (auto& c : all) {
    c->dead = true;
    c->queue.close();
  }
  // A sender blocked in a write to a client that never reads returns when the transport's write times out.
  for (int i = 0; i < 500 && active_senders_.load() > 0; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
}
uint32_t Hub::addChannel(const std::string& topic, const std::string& schema_name, const std::string& schema) {
  std::vector<std::shared_ptr<Client>> to_tell;
  ChannelInfo info;
  {
    std::lock_guard<std::mutex> lk(m_);
    if (next_channel_ >= kMaxChannels) throw std::runtime_error("cocarry-viewer: too many channels");
    info = ChannelInfo{next_channel_++, topic, schema_name, schema};
    channels_[info.id] = info;
    for (auto& [id, c] : clients_) to_tell.push_back(c);
  }
  for (auto& c : to_tell) c->queue.push(Frame{false, advertiseJson({info})});
  return info.id;
}

std::vector<ChannelInfo> Hub::channels() const {
  std::lock_guard<std::mutex> lk(m_);
  std::vector<ChannelInfo> v;
  for (const auto& [id, c] : channels_) v.push_back(c);
  return v;
}

int64_t Hub::channelId(const std::string& topic) const {
  std::lock_guard<std::mutex> lk(m_);
  for (const auto& [id, c] : channels_)
    if (c.topic == topic) return id;
  return -1;
}

int64_t Hub::connect(Writer w, Closer closer) {
  std::shared_ptr<Client> c;
  {
    std::lock_guard<std::mutex> lk(m_);
    if (static_cast<int>(clients_.size()) >= opt_.max_clients) {
      ++refused_;
      // Told why, from this (the transport's) thread, then closed; it never gets a queue or a thread.
      w(Frame{false, statusJson(2, "cocarry-viewer: too many clients (" + std::to_string(opt_.max_clients) +
                                       "); connection refused")});
      if (closer) closer();
      return -1;
    }
    c = std::make_shared<Client>(opt_.queue_frames);
    c->id = next_client_++;
    c->writer = std::move(w);
    c->closer = std::move(closer);
    clients_[c->id] = c;
    std::vector<ChannelInfo> ch;
    for (const auto& [id, info] : channels_) ch.push_back(info);
    static std::atomic<uint64_t> session{std::random_device{}()};
    c->queue.push(Frame{false, serverInfoJson(opt_.server_name, std::to_string(session.load()))});
    c->queue.push(Frame{false, advertiseJson(ch)});
    ++active_senders_;
    // Detached, owning its client: a sender blocked in a write never holds up disconnect() or another client.
    std::thread(&Hub::sendLoop, this, c).detach();
  }
  return c->id;
}

void Hub::sendLoop(Hub* hub, std::shared_ptr<Client> c) {
  while (!c->dead.load()) {
    auto f = c->queue.pop(std::chrono::milliseconds(200));
    if (!f) {
      if (c->queue.closed()) break;
      continue;
    }
    if (!c->writer(*f)) {
      c->dead = true;
      ++hub->dropped_clients_;
      if (c->closer) c->closer();
      break;
    }
    ++hub->frames_sent_;
  }
  hub->retired_dropped_ += c->queue.dropped();
  --hub->active_senders_;
}

void Hub::sendNow(Client& c, Frame f) {
  c.queue.push(std::move(f));
}

void Hub::onText(int64_t client, const std::string& text) {
  std::lock_guard<std::mutex> lk(m_);
  auto it = clients_.find(client);
  if (it == clients_.end()) return;
  Client& c = *it->second;
  const ClientRequest r = parseClientMessage(text);
  if (r.kind == ClientRequest::Error) {
    ++bad_requests_;
    sendNow(c, Frame{false, statusJson(2, "cocarry-viewer: refused message: " + r.error)});
    return;
  }
  const auto refused = c.subs.apply(r, channels_);
  for (const auto& why : refused) {
    ++bad_requests_;
    sendNow(c, Frame{false, statusJson(1, "cocarry-viewer: " + why)});
  }
  recountWanted();
}

void Hub::onBinary(int64_t client, size_t size) {
  std::lock_guard<std::mutex> lk(m_);
  auto it = clients_.find(client);
  if (it == clients_.end()) return;
  ++bad_requests_;
  sendNow(*it->second,
          Frame{false, statusJson(2, "cocarry-viewer: refused a binary message of " + std::to_string(size) +
                                         " bytes: this server accepts no client publishing")});
}

void Hub::disconnect(int64_t client) {
  std::shared_ptr<Client> c;
  {
    std::lock_guard<std::mutex> lk(m_);
    auto it = clients_.find(client);
    if (it == clients_.end()) return;
    c = it->second;
    clients_.erase(it);
    recountWanted();
  }
  c->dead = true;
  c->queue.close();
}
void Hub::recountWanted() {
  for (auto& w : wanted_count_) w.store(0);
  for (const auto& [id, c] : clients_)
    for (const auto& [ch, info] : channels_)
      if (c->subs.subscriptionFor(ch) >= 0) wanted_count_[ch].fetch_add(1);
}

void Hub::publish(uint32_t ch, uint64_t t_ns, const std::string& payload) {
  if (!wanted(ch)) return;
  std::lock_guard<std::mutex> lk(m_);
  for (auto& [id, c] : clients_) {
    const int64_t sub = c->subs.subscriptionFor(ch);
    if (sub < 0 || c->dead) continue;
    c->queue.push(Frame{true, messageDataFrame(static_cast<uint32_t>(sub), t_ns, payload)});
  }
}

Hub::Stats Hub::stats() const {
  std::lock_guard<std::mutex> lk(m_);
  Stats s;
  s.clients = static_cast<int>(clients_.size());
  s.refused_clients = refused_;
  s.frames_sent = frames_sent_;
  s.bad_requests = bad_requests_;
  s.dropped_clients = dropped_clients_;
  s.frames_dropped = retired_dropped_;  // of finished clients; plus the live ones' below
  for (const auto& [id, c] : clients_) s.frames_dropped += c->queue.dropped();
  return s;
}

}  // namespace cocarry::viewer
