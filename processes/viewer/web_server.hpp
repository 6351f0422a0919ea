#pragma once
// HTTP (the page and its assets, from one folder) and the Foxglove WebSocket on one port, with civetweb.
// The listening socket is opened in the constructor, in the calling thread's network namespace: a caller that then
// joins another namespace (setns, see netns.hpp) keeps serving on the namespace where it started (the host's).
#include <functional>
#include <memory>
#include <string>

#include "cocarry/processes/viewer/hub.hpp"

struct mg_context;

namespace cocarry::viewer {

struct WebServerOptions {
  std::string host = "127.0.0.1";  // listen address (loopback only by default)
  int port = 8765;
  std::string web_root;         // folder with index.html and vendor/
  int threads = 80;             // civetweb workers: each open WebSocket holds one, plus HTTP requests
  int write_timeout_ms = 3000;  // a client that takes no data for this long is dropped
};

/// An HTTP GET/POST handler: (method, body) -> (status, content type, body).
struct HttpReply {
  int status = 200;
  std::string content_type = "application/json";
  std::string body;
};
using HttpHandler =
    std::function<HttpReply(const std::string& method, const std::string& query, const std::string& body)>;

class WebServer {
 public:
  /// Starts listening; throws cocarry::InputError naming the address and the reason (e.g. the port is in use).
  WebServer(Hub& hub, WebServerOptions opt);
  ~WebServer();
  WebServer(const WebServer&) = delete;
  WebServer& operator=(const WebServer&) = delete;
  /// Serves `uri` (exact) with `h`; call before clients need it.
  void handle(const std::string& uri, HttpHandler h);
  std::string url() const;
  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace cocarry::viewer
