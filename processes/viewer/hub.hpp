#pragma once
// The Foxglove server's state, without a transport: advertised channels, clients, their subscriptions, and one
// bounded drop-oldest queue and sender thread per client. publish() is called by the bus thread and never blocks
// on a client: a slow client loses its oldest frames, a client whose writer blocks or fails stalls only its own
// sender thread (and is dropped when its writer fails), so no client can slow the bus thread or another client.
#include <atomic>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "cocarry/processes/viewer/client_queue.hpp"
#include "cocarry/processes/viewer/foxglove.hpp"

namespace cocarry::viewer {

struct HubOptions {
  size_t queue_frames = 256;  // per-client queue [frames]; the oldest is dropped when it is full
  int max_clients = 64;       // connections beyond this are refused with a status message and closed
  std::string server_name = "cocarry-viewer";
};

struct Frame {
  bool binary = false;
  std::string data;
};

class Hub {
 public:
  /// Writes one frame to the client's transport; false when the client is gone (the client is then dropped).
  using Writer = std::function<bool(const Frame&)>;
  /// Closes the client's transport (called once, from the sender thread, after a failed write or a refusal).
  using Closer = std::function<void()>;

  explicit Hub(HubOptions opt = {});
  ~Hub();
  Hub(const Hub&) = delete;
  Hub& operator=(const Hub&) = delete;

  /// Adds a channel (before or after clients connect; connected clients get an advertise). Returns its id.
  uint32_t addChannel(const std::string& topic, const std::string& schema_name, const std::string& schema);
  std::vector<ChannelInfo> channels() const;
  int64_t channelId(const std::string& topic) const;

  /// A new client: sends serverInfo and advertise. Returns its id, or -1 when refused (too many clients).
  int64_t connect(Writer w, Closer c = {});
  /// A text message from a client: subscribe / unsubscribe, or a status with the reason it was refused.
  void onText(int64_t client, const std::string& text);
  /// A binary message from a client: this server advertises no client publishing, so it is refused (status).
  void onBinary(int64_t client, size_t size);
  void disconnect(int64_t client);

  /// True if some client subscribes to channel `ch` (so the caller encodes a message only when someone wants it).
  bool wanted(uint32_t ch) const { return ch < wanted_count_.size() && wanted_count_[ch].load() > 0; }
  /// Queues the message for every subscriber of `ch`; never blocks.
  void publish(uint32_t ch, uint64_t timestamp_ns, const std::string& payload);

  struct Stats {
    int clients = 0;
    int64_t refused_clients = 0, frames_sent = 0, frames_dropped = 0, bad_requests = 0, dropped_clients = 0;
  };
  Stats stats() const;

 private:
  struct Client {
    int64_t id = 0;
    Writer writer;
    Closer closer;
    Subscriptions subs;
    DropOldestQueue<Frame> queue;
    std::atomic<bool> dead{false};
    explicit Client(size_t cap) : queue(cap) {}
  };
  static void sendLoop(Hub* hub, std::shared_ptr<Client> c);
  void sendNow(Client& c, Frame f);
  void recountWanted();

  HubOptions opt_;
  mutable std::mutex m_;
  std::map<uint32_t, ChannelInfo> channels_;
  std::vector<std::atomic<int>> wanted_count_;  // per channel id; sized at the first addChannel calls
  std::map<int64_t, std::shared_ptr<Client>> clients_;
  std::atomic<int> active_senders_{0};  // detached sender threads still running (the destructor waits for them)
  int64_t next_client_ = 1;
  uint32_t next_channel_ = 1;
  std::atomic<int64_t> frames_sent_{0}, refused_{0}, bad_requests_{0}, dropped_clients_{0}, retired_dropped_{0};
};

}  // namespace cocarry::viewer
