// ti-serve's web side (ti-serve.h): libsoup serves the viewer page (web/, docs/viewer.md) at
// http://ADDRESS:PORT/ and the stream at ws://ADDRESS:PORT/stream, one binary message per coded
// frame (docs/bitstream.md), so that a page downloads the skeleton stream's own bytes. The page
// acknowledges what it has taken ("ack N", N the binary messages so far); a page more than
// kMaxUnacked frames behind is sent nothing until it catches up and a key frame comes.
#include <gio/gio.h>
#include <libsoup/soup.h>

#include <atomic>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>

#include "ti-serve.h"

namespace ti::serve {

namespace {

constexpr std::uint64_t kMaxUnacked = 45;  // 3 s at 15 frames/s

class WebViewer final : public Viewer, public std::enable_shared_from_this<WebViewer> {
 public:
  explicit WebViewer(SoupWebsocketConnection* conn)
      : conn_(SOUP_WEBSOCKET_CONNECTION(g_object_ref(conn))) {}
  ~WebViewer() override { g_object_unref(conn_); }

  bool deliver(const codec::SharedFrame& frame, codec::SkelFrameType) override {
    if (closed_.load() || queued_.load() - acked_.load() > kMaxUnacked)
      return false;
    queued_++;
    // libsoup is used from the main context only, and the frames go in their order: always
    // queued there (g_main_context_invoke would run a call from the main thread at once, ahead
    // of the frames queued before it).
    auto* job = new Job{shared_from_this(), frame};
    g_idle_add_full(
        G_PRIORITY_DEFAULT,
        [](gpointer p) -> gboolean {
          auto* j = static_cast<Job*>(p);
          j->viewer->send(*j->frame);
          return G_SOURCE_REMOVE;
        },
        job, [](gpointer p) { delete static_cast<Job*>(p); });
    return true;
  }
  void end() override {
    auto* job = new Job{shared_from_this(), nullptr};
    g_idle_add_full(
        G_PRIORITY_DEFAULT,
        [](gpointer p) -> gboolean {
          static_cast<Job*>(p)->viewer->close();
          return G_SOURCE_REMOVE;
        },
        job, [](gpointer p) { delete static_cast<Job*>(p); });
  }
  const char* kind() const override { return "web"; }

  // Main context only.
  void send(const std::vector<std::uint8_t>& bytes) {
    if (soup_websocket_connection_get_state(conn_) == SOUP_WEBSOCKET_STATE_OPEN)
      soup_websocket_connection_send_binary(conn_, bytes.data(), bytes.size());
  }
  void close() {
    if (soup_websocket_connection_get_state(conn_) == SOUP_WEBSOCKET_STATE_OPEN)
      soup_websocket_connection_close(conn_, SOUP_WEBSOCKET_CLOSE_NORMAL, "the stream ended");
  }
  void acked(std::uint64_t n) {
    if (n <= queued_.load() && n > acked_.load())
      acked_ = n;
  }
  void mark_closed() { closed_ = true; }

 private:
  struct Job {
    std::shared_ptr<WebViewer> viewer;
    codec::SharedFrame frame;
  };
  SoupWebsocketConnection* conn_;
  std::atomic<std::uint64_t> queued_{0}, acked_{0};
  std::atomic<bool> closed_{false};
};

struct WebContext {
  std::shared_ptr<FrameHub> hub;
  std::filesystem::path root;
};

struct Connection {
  std::shared_ptr<FrameHub> hub;
  std::shared_ptr<WebViewer> viewer;
};

const char* mime_type(const std::filesystem::path& p) {
  const std::string ext = p.extension().string();
  if (ext == ".html")
    return "text/html; charset=utf-8";
  if (ext == ".js" || ext == ".mjs")
    return "text/javascript; charset=utf-8";
  if (ext == ".css")
    return "text/css; charset=utf-8";
  if (ext == ".json" || ext == ".map")
    return "application/json";
  if (ext == ".png")
    return "image/png";
  if (ext == ".svg")
    return "image/svg+xml";
  return "application/octet-stream";
}

// Static files under the web root: GET and HEAD, no path out of the root.
void on_http(SoupServer*, SoupServerMessage* msg, const char* path, GHashTable*, gpointer data) {
  const auto* ctx = static_cast<const WebContext*>(data);
  const char* method = soup_server_message_get_method(msg);
  if (std::strcmp(method, "GET") != 0 && std::strcmp(method, "HEAD") != 0) {
    soup_server_message_set_status(msg, SOUP_STATUS_METHOD_NOT_ALLOWED, nullptr);
    return;
  }
  std::string rel = path ? path : "/";
  if (rel.empty() || rel[0] != '/' || rel.find("/..") != std::string::npos ||
      rel.find('\\') != std::string::npos) {
    soup_server_message_set_status(msg, SOUP_STATUS_FORBIDDEN, nullptr);
    return;
  }
  if (rel.back() == '/')
    rel += "index.html";
  std::error_code ec;
  // Nothing outside the root, through a symbolic link either.
  const std::filesystem::path file =
      std::filesystem::weakly_canonical(ctx->root / rel.substr(1), ec);
  const std::string under = file.string(), root = ctx->root.string() + "/";
  if (ec || under.compare(0, root.size(), root) != 0 ||
      !std::filesystem::is_regular_file(file, ec)) {
    soup_server_message_set_status(msg, SOUP_STATUS_NOT_FOUND, nullptr);
    return;
  }
  gchar* contents = nullptr;
  gsize size = 0;
  if (!g_file_get_contents(file.c_str(), &contents, &size, nullptr)) {
    soup_server_message_set_status(msg, SOUP_STATUS_INTERNAL_SERVER_ERROR, nullptr);
    return;
  }
  soup_message_headers_replace(soup_server_message_get_response_headers(msg), "Cache-Control",
                               "no-cache");
  soup_server_message_set_response(msg, mime_type(file), SOUP_MEMORY_TAKE, contents, size);
  soup_server_message_set_status(msg, SOUP_STATUS_OK, nullptr);
}

void on_ws_message(SoupWebsocketConnection*, gint type, GBytes* message, gpointer data) {
  auto* c = static_cast<Connection*>(data);
  if (type != SOUP_WEBSOCKET_DATA_TEXT)
    return;
  gsize size = 0;
  const auto* text = static_cast<const char*>(g_bytes_get_data(message, &size));
  const std::string s(text, size);
  unsigned long long n = 0;
  if (std::sscanf(s.c_str(), "ack %llu", &n) == 1)
    c->viewer->acked(n);
  else if (s == "key")  // the page's decoder lost the chain
    c->hub->key_request(c->viewer.get());
}

void on_ws_closed(SoupWebsocketConnection* conn, gpointer data) {
  auto* c = static_cast<Connection*>(data);
  c->viewer->mark_closed();
  c->hub->remove(c->viewer.get());
  // Frees the Connection (the viewer lives on while frames queued for it still hold it, and
  // holds the connection until then).
  g_signal_handlers_disconnect_by_data(conn, c);
  g_object_set_data(G_OBJECT(conn), "ti-serve-viewer", nullptr);
}

// Whether a WebSocket's page comes from this server (or from no page: a program): a page of
// another site open in the viewer's browser must not read the stream.
bool same_origin(SoupServerMessage* msg) {
  SoupMessageHeaders* h = soup_server_message_get_request_headers(msg);
  const char* origin = soup_message_headers_get_one(h, "Origin");
  const char* host = soup_message_headers_get_one(h, "Host");
  return !origin || (host && std::string(origin) == std::string("http://") + host);
}

// Before the WebSocket handshake: a page of another origin is refused (403), so that its
// socket never opens.
void on_stream_request(SoupServer*, SoupServerMessage* msg, const char*, GHashTable*, gpointer) {
  if (!same_origin(msg))
    soup_server_message_set_status(msg, SOUP_STATUS_FORBIDDEN, nullptr);
}

void on_websocket(SoupServer*, SoupServerMessage*, const char*, SoupWebsocketConnection* conn,
                  gpointer data) {
  const auto* ctx = static_cast<const WebContext*>(data);
  auto* c = new Connection{ctx->hub, std::make_shared<WebViewer>(conn)};
  g_object_set_data_full(G_OBJECT(conn), "ti-serve-viewer", c,
                         [](gpointer p) { delete static_cast<Connection*>(p); });
  g_signal_connect(conn, "message", G_CALLBACK(on_ws_message), c);
  g_signal_connect(conn, "closed", G_CALLBACK(on_ws_closed), c);
  soup_websocket_connection_send_text(
      conn, "{\"type\":\"hello\",\"stream\":\"application/x-ti-skel\",\"version\":3}");
  c->hub->add(c->viewer);
}

}  // namespace

bool start_web(const Options& o, const std::shared_ptr<FrameHub>& hub, std::string& error) {
  SoupServer* server = soup_server_new("server-header", "ti-serve", nullptr);
  // The frames are JPEG, PNG and deflate already: compressing them again costs CPU for nothing.
  soup_server_remove_websocket_extension(server, SOUP_TYPE_WEBSOCKET_EXTENSION_DEFLATE);
  std::error_code ec;
  auto* ctx = new WebContext{hub, std::filesystem::weakly_canonical(o.web_root, ec)};
  // ctx lives as long as the program.
  soup_server_add_early_handler(server, "/stream", on_stream_request, nullptr, nullptr);
  soup_server_add_websocket_handler(server, "/stream", nullptr, nullptr, on_websocket, ctx,
                                    nullptr);
  soup_server_add_handler(server, nullptr, on_http, ctx, nullptr);
  GInetAddress* address = g_inet_address_new_from_string(o.address.c_str());
  if (!address) {
    error = "not an IP address: " + o.address;
    return false;
  }
  GSocketAddress* sa = g_inet_socket_address_new(address, guint16(o.http_port));
  g_object_unref(address);
  GError* err = nullptr;
  const bool ok = soup_server_listen(server, sa, SoupServerListenOptions(0), &err);
  g_object_unref(sa);
  if (!ok) {
    error = "cannot serve HTTP on " + o.address + ":" + std::to_string(o.http_port) + ": " +
            (err ? err->message : "unknown error");
    g_clear_error(&err);
    return false;
  }
  return true;
}

}  // namespace ti::serve
