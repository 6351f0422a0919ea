#pragma once
// The Foxglove WebSocket protocol (subprotocol foxglove.websocket.v1, JSON message encoding), server side, without
// any transport: the JSON of serverInfo / advertise / status, the parsing of a client's text messages, and the
// binary messageData frame. The transport (web_server.hpp) calls these; tests call them directly.
#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace cocarry::viewer {

constexpr const char* kFoxgloveSubprotocol = "foxglove.websocket.v1";

struct ChannelInfo {
  uint32_t id = 0;
  std::string topic;        // e.g. "STATE", "/tf/platform_link"
  std::string schema_name;  // e.g. "cocarry.robot_state_t", "foxglove.FrameTransform"
  std::string schema;       // JSON Schema text
};

std::string serverInfoJson(const std::string& name, const std::string& session_id);
std::string advertiseJson(const std::vector<ChannelInfo>& channels);
/// level: 0 info, 1 warning, 2 error.
std::string statusJson(int level, const std::string& message);

/// messageData: opcode 0x01, uint32 subscription id, uint64 receive timestamp [ns], payload (all little-endian).
std::string messageDataFrame(uint32_t subscription_id, uint64_t timestamp_ns, const std::string& payload);

/// What a client asked for in one text message. A message that is not valid JSON, has no string `op`, an unknown
/// op, or malformed fields gives kind Error with the reason (answered with a status message; the client stays).
struct ClientRequest {
  enum Kind { Subscribe, Unsubscribe, Ignored, Error } kind = Error;
  std::vector<std::pair<uint32_t, uint32_t>> subscribe;  // (subscription id, channel id)
  std::vector<uint32_t> unsubscribe;                     // subscription ids
  std::string error;
};
ClientRequest parseClientMessage(const std::string& text);

/// One client's subscriptions: subscription id -> channel id, validated against the advertised channels
/// (unknown channel, a second subscription to one channel, a reused id: refused with a reason, as the spec asks).
class Subscriptions {
 public:
  /// Applies a request; returns the reasons of refused parts (empty: all applied).
  std::vector<std::string> apply(const ClientRequest& r, const std::map<uint32_t, ChannelInfo>& channels);
  /// The subscription id for channel `ch`, or -1.
  int64_t subscriptionFor(uint32_t ch) const;
  size_t size() const { return by_sub_.size(); }

 private:
  std::map<uint32_t, uint32_t> by_sub_;      // subscription -> channel
  std::map<uint32_t, uint32_t> by_channel_;  // channel -> subscription
};

/// JSON Schemas of the Foxglove well-known types the viewer publishes (enough of them for a JSON-encoded channel).
const std::string& frameTransformSchema();
const std::string& sceneUpdateSchema();

}  // namespace cocarry::viewer
