#include "cocarry/processes/viewer/foxglove.hpp"

namespace cocarry::viewer {

using nlohmann::json;

std::string serverInfoJson(const std::string& name, const std::string& session_id) {
  return json{{"op", "serverInfo"},
              {"name", name},
              {"capabilities", json::array()},
              {"supportedEncodings", json::array({"json"})},
              {"metadata", json::object()},
              {"sessionId", session_id}}
      .dump();
}

std::string advertiseJson(const std::vector<ChannelInfo>& channels) {
  json ch = json::array();
  for (const auto& c : channels)
    ch.push_back({{"id", c.id},
                  {"topic", c.topic},
                  {"encoding", "json"},
                  {"schemaName", c.schema_name},
                  {"schema", c.schema},
                  {"schemaEncoding", "jsonschema"}});
  return json{{"op", "advertise"}, {"channels", ch}}.dump();
}

std::string statusJson(int level, const std::string& message) {
  return json{{"op", "status"}, {"level", level}, {"message", message}}.dump();
}

std::string messageDataFrame(uint32_t sub, uint64_t t_ns, const std::string& payload) {
  std::string f(13 + payload.size(), '\0');
  f[0] = 0x01;
  for (int i = 0; i < 4; ++i) f[1 + i] = static_cast<char>((sub >> (8 * i)) & 0xff);
  for (int i = 0; i < 8; ++i) f[5 + i] = static_cast<char>((t_ns >> (8 * i)) & 0xff);
  f.replace(13, payload.size(), payload);
  return f;
}

namespace {
bool isId(const json& v) {
  return v.is_number_unsigned() && v.get<uint64_t>() <= 0xffffffffULL;
}
}  // namespace

ClientRequest parseClientMessage(const std::string& text) {
  ClientRequest r;
  const json j = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) {
    r.error = "not JSON";
    return r;
  }
  if (!j.is_object() || !j.contains("op") || !j["op"].is_string()) {
    r.error = "no string field 'op'";
    return r;
  }
  const std::string op = j["op"];
  if (op == "subscribe") {
    if (!j.contains("subscriptions") || !j["subscriptions"].is_array()) {
      r.error = "subscribe: 'subscriptions' is not an array";
      return r;
    }
    for (const auto& s : j["subscriptions"]) {
      if (!s.is_object() || !s.contains("id") || !s.contains("channelId") || !isId(s["id"]) || !isId(s["channelId"])) {
        r.error = "subscribe: each subscription needs unsigned 32-bit 'id' and 'channelId'";
        r.subscribe.clear();
        return r;
      }
      r.subscribe.emplace_back(s["id"].get<uint32_t>(), s["channelId"].get<uint32_t>());
    }
    r.kind = ClientRequest::Subscribe;
    return r;
  }
  if (op == "unsubscribe") {
    if (!j.contains("subscriptionIds") || !j["subscriptionIds"].is_array()) {
      r.error = "unsubscribe: 'subscriptionIds' is not an array";
      return r;
    }
    for (const auto& s : j["subscriptionIds"]) {
      if (!isId(s)) {
        r.error = "unsubscribe: subscription ids are unsigned 32-bit integers";
        r.unsubscribe.clear();
        return r;
      }
      r.unsubscribe.push_back(s.get<uint32_t>());
    }
    r.kind = ClientRequest::Unsubscribe;
    return r;
  }
  // Ops of capabilities this server does not advertise (publishing, parameters, services, time): refused.
  r.error = "unsupported op '" + op + "'";
  return r;
}

std::vector<std::string> Subscriptions::apply(const ClientRequest& r, const std::map<uint32_t, ChannelInfo>& channels) {
  std::vector<std::string> refused;
  if (r.kind == ClientRequest::Subscribe) {
    for (const auto& [sub, ch] : r.subscribe) {
      if (!channels.count(ch))
        refused.push_back("subscribe: unknown channel " + std::to_string(ch));
      else if (by_sub_.count(sub))
        refused.push_back("subscribe: subscription id " + std::to_string(sub) + " is in use");
      else if (by_channel_.count(ch))
        refused.push_back("subscribe: channel " + std::to_string(ch) + " is already subscribed");
      else {
        by_sub_[sub] = ch;
        by_channel_[ch] = sub;
      }
    }
  } else if (r.kind == ClientRequest::Unsubscribe) {
    for (uint32_t sub : r.unsubscribe) {
      auto it = by_sub_.find(sub);
      if (it == by_sub_.end()) {
        refused.push_back("unsubscribe: no subscription " + std::to_string(sub));
        continue;
      }
      by_channel_.erase(it->second);
      by_sub_.erase(it);
    }
  }
  return refused;
}

int64_t Subscriptions::subscriptionFor(uint32_t ch) const {
  auto it = by_channel_.find(ch);
  return it == by_channel_.end() ? -1 : static_cast<int64_t>(it->second);
}

namespace {
json vec3Schema() {
  return {{"type", "object"},
          {"properties", {{"x", {{"type", "number"}}}, {"y", {{"type", "number"}}}, {"z", {{"type", "number"}}}}}};
}
json quatSchema() {
  json q = vec3Schema();
  q["properties"]["w"] = {{"type", "number"}};
  return q;
}
json timeSchema() {
  return {{"type", "object"}, {"properties", {{"sec", {{"type", "integer"}}}, {"nsec", {{"type", "integer"}}}}}};
}
json poseSchema() {
  return {{"type", "object"}, {"properties", {{"position", vec3Schema()}, {"orientation", quatSchema()}}}};
}
json colorSchema() {
  return {{"type", "object"},
          {"properties",
           {{"r", {{"type", "number"}}},
            {"g", {{"type", "number"}}},
            {"b", {{"type", "number"}}},
            {"a", {{"type", "number"}}}}}};
}
json arrayOf(json items) {
  return {{"type", "array"}, {"items", std::move(items)}};
}
}  // namespace

const std::string& frameTransformSchema() {
  static const std::string s = json{
      {"title", "foxglove.FrameTransform"},
      {"type", "object"},
      {"properties",
       {{"timestamp", timeSchema()},
        {"parent_frame_id", {{"type", "string"}}},
        {"child_frame_id", {{"type", "string"}}},
        {"translation", vec3Schema()},
        {"rotation",
         quatSchema()}}}}.dump();
  return s;
}

const std::string& sceneUpdateSchema() {
  static const std::string s = [] {
    const json prim = {{"type", "object"},
                       {"properties",
                        {{"pose", poseSchema()},
                         {"size", vec3Schema()},
                         {"color", colorSchema()},
                         {"shaft_length", {{"type", "number"}}},
                         {"shaft_diameter", {{"type", "number"}}},
                         {"head_length", {{"type", "number"}}},
                         {"head_diameter", {{"type", "number"}}},
                         {"thickness", {{"type", "number"}}},
                         {"type", {{"type", "integer"}}},
                         {"points", arrayOf(vec3Schema())},
                         {"text", {{"type", "string"}}}}}};
    const json entity = {{"type", "object"},
                         {"properties",
                          {{"timestamp", timeSchema()},
                           {"frame_id", {{"type", "string"}}},
                           {"id", {{"type", "string"}}},
                           {"lifetime", timeSchema()},
                           {"frame_locked", {{"type", "boolean"}}},
                           {"arrows", arrayOf(prim)},
                           {"cubes", arrayOf(prim)},
                           {"spheres", arrayOf(prim)},
                           {"cylinders", arrayOf(prim)},
                           {"lines", arrayOf(prim)},
                           {"texts", arrayOf(prim)}}}};
    return json{{"title", "foxglove.SceneUpdate"},
                {"type", "object"},
                {"properties", {{"deletions", arrayOf({{"type", "object"}})}, {"entities", arrayOf(entity)}}}}
        .dump();
  }();
  return s;
}

}  // namespace cocarry::viewer
