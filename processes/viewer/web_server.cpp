#include "cocarry/processes/viewer/web_server.hpp"

#include <civetweb.h>

#include <cstring>
#include <list>
#include <map>
#include <mutex>

#include "cocarry/util/error.hpp"

namespace cocarry::viewer {

namespace {
/// One WebSocket connection. The hub's sender thread writes through it; civetweb's close handler marks it closed
/// under the same mutex, so no write ever touches a connection civetweb has freed.
struct Conn {
  std::mutex m;
  mg_connection* conn = nullptr;
  bool open = true;
  int64_t id = -1;
};
}  // namespace

struct WebServer::Impl {
  Hub& hub;
  WebServerOptions opt;
  mg_context* ctx = nullptr;
  std::string last_log;
  std::mutex log_m;
  std::list<std::pair<std::string, HttpHandler>> handlers;  // stable addresses for civetweb's cbdata
  std::mutex conns_m;
  std::map<const mg_connection*, std::shared_ptr<Conn>> conns;
  Impl(Hub& h, WebServerOptions o) : hub(h), opt(std::move(o)) {}
};

namespace {
int logMessage(const mg_connection* conn, const char* msg) {
  (void)conn;
  (void)msg;
  return 1;  // quiet: errors reach the user through WebServer's exception or the hub's status messages
}

int wsConnect(const mg_connection*, void*) {
  return 0;
}  // 0: accept

void wsReady(mg_connection* conn, void* cb) {
  auto* impl = static_cast<WebServer::Impl*>(cb);
  auto c = std::make_shared<Conn>();
  c->conn = conn;
  {
    std::lock_guard<std::mutex> lk(impl->conns_m);
    impl->conns[conn] = c;
  }
  auto writer = [c](const Frame& f) {
    std::lock_guard<std::mutex> lk(c->m);
    if (!c->open) return false;
    const int op = f.binary ? MG_WEBSOCKET_OPCODE_BINARY : MG_WEBSOCKET_OPCODE_TEXT;
    const int n = mg_websocket_write(c->conn, op, f.data.data(), f.data.size());
    if (n <= 0) c->open = false;
    return n > 0;
  };
  c->id = impl->hub.connect(writer);
}

int wsData(mg_connection* conn, int flags, char* data, size_t len, void* cb) {
  auto* impl = static_cast<WebServer::Impl*>(cb);
  std::shared_ptr<Conn> c;
  {
    std::lock_guard<std::mutex> lk(impl->conns_m);
    auto it = impl->conns.find(conn);
    if (it != impl->conns.end()) c = it->second;
  }
  const int op = flags & 0x0f;
  if (op == MG_WEBSOCKET_OPCODE_CONNECTION_CLOSE) return 0;
  if (!c || c->id < 0) return 0;  // refused by the hub (too many clients): close
  if (op == MG_WEBSOCKET_OPCODE_TEXT)
    impl->hub.onText(c->id, std::string(data, len));
  else if (op == MG_WEBSOCKET_OPCODE_BINARY)
    impl->hub.onBinary(c->id, len);
  return 1;
}

void wsClose(const mg_connection* conn, void* cb) {
  auto* impl = static_cast<WebServer::Impl*>(cb);
  std::shared_ptr<Conn> c;
  {
    std::lock_guard<std::mutex> lk(impl->conns_m);
    auto it = impl->conns.find(conn);
    if (it == impl->conns.end()) return;
    c = it->second;
    impl->conns.erase(it);
  }
  {
    std::lock_guard<std::mutex> lk(c->m);
    c->open = false;
  }
  if (c->id >= 0) impl->hub.disconnect(c->id);
}

int httpHandler(mg_connection* conn, void* cb) {
  auto* h = static_cast<HttpHandler*>(cb);
  const mg_request_info* ri = mg_get_request_info(conn);
  std::string body;
  char buf[4096];
  for (int n; body.size() < (1u << 20) && (n = mg_read(conn, buf, sizeof buf)) > 0;) body.append(buf, n);
  HttpReply r;
  try {
    r = (*h)(ri->request_method ? ri->request_method : "", ri->query_string ? ri->query_string : "", body);
  } catch (const std::exception& e) {
    r = HttpReply{400, "text/plain", e.what()};
  }
  mg_printf(conn,
            "HTTP/1.1 %d %s\r\nContent-Type: %s\r\nContent-Length: %zu\r\nCache-Control: no-store\r\n"
            "Connection: close\r\n\r\n",
            r.status, r.status == 200 ? "OK" : "Error", r.content_type.c_str(), r.body.size());
  mg_write(conn, r.body.data(), r.body.size());
  return r.status;
}
}  // namespace

WebServer::WebServer(Hub& hub, WebServerOptions opt) : impl_(std::make_unique<Impl>(hub, std::move(opt))) {
  static std::once_flag once;
  std::call_once(once, [] { mg_init_library(0); });
  const auto& o = impl_->opt;
  if (o.port < 1 || o.port > 65535)
    throw InputError("cocarry-viewer: --port " + std::to_string(o.port) + " is not 1..65535");
  const std::string ports = o.host + ":" + std::to_string(o.port);
  const std::string threads = std::to_string(o.threads);
  const std::string timeout = std::to_string(o.write_timeout_ms);
  const char* options[] = {"listening_ports",
                           ports.c_str(),
                           "document_root",
                           o.web_root.c_str(),
                           "num_threads",
                           threads.c_str(),
                           "request_timeout_ms",
                           timeout.c_str(),
                           "enable_directory_listing",
                           "no",
                           "enable_keep_alive",
                           "no",
                           nullptr};
  mg_callbacks cb;
  std::memset(&cb, 0, sizeof cb);
  cb.log_message = logMessage;
  mg_init_data init;
  std::memset(&init, 0, sizeof init);
  init.callbacks = &cb;
  init.user_data = impl_.get();
  init.configuration_options = options;
  char err[256] = {0};
  mg_error_data ed;
  std::memset(&ed, 0, sizeof ed);
  unsigned code = 0;
  ed.code = &code;
  ed.text = err;
  ed.text_buffer_size = sizeof err;
  impl_->ctx = mg_start2(&init, &ed);
  if (!impl_->ctx)
    throw InputError("cocarry-viewer: cannot serve on http://" + ports + ": " +
                     (err[0] ? std::string(err) : std::string("civetweb failed to start")) +
                     " (is another viewer running on this port? choose another with --port)");
  static const char* protocols[] = {kFoxgloveSubprotocol};
  static mg_websocket_subprotocols subs = {1, protocols};
  mg_set_websocket_handler_with_subprotocols(impl_->ctx, "/", &subs, wsConnect, wsReady, wsData, wsClose, impl_.get());
}

WebServer::~WebServer() {
  if (impl_->ctx) {
    // Close every connection first, so the hub's senders stop writing, then stop civetweb.
    {
      std::lock_guard<std::mutex> lk(impl_->conns_m);
      for (auto& [k, c] : impl_->conns) {
        std::lock_guard<std::mutex> lk2(c->m);
        c->open = false;
      }
    }
    mg_stop(impl_->ctx);
  }
}

void WebServer::handle(const std::string& uri, HttpHandler h) {
  impl_->handlers.emplace_back(uri, std::move(h));
  mg_set_request_handler(impl_->ctx, impl_->handlers.back().first.c_str(), httpHandler, &impl_->handlers.back().second);
}

std::string WebServer::url() const {
  return "http://" + impl_->opt.host + ":" + std::to_string(impl_->opt.port) + "/";
}

}  // namespace cocarry::viewer
