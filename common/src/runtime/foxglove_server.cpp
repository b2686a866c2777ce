#include "teleop/runtime/foxglove_server.hpp"

// websocketpp (Debian's libwebsocketpp-dev) over standalone asio (libasio-dev), no TLS.
#define ASIO_STANDALONE
#include <algorithm>
#include <atomic>
#include <chrono>
#include <deque>
#include <map>
#include <mutex>
#include <optional>
#include <thread>
#include <websocketpp/config/asio_no_tls.hpp>
#include <websocketpp/server.hpp>

namespace teleop::runtime {

namespace {

using WsServer = websocketpp::server<websocketpp::config::asio>;
using Hdl = websocketpp::connection_hdl;

constexpr auto kPollPeriod = std::chrono::milliseconds(1);  // the feed drained this often
constexpr std::size_t kKernelSendBuffer = 64 * 1024;        // SO_SNDBUF of each client's socket
constexpr std::size_t kMaxClientMessage = 64 * 1024;        // a subscribe list, not more
constexpr std::size_t kClosedKept = 32;                     // gone clients kept for stats()

struct Subscription {
  std::uint32_t id;
  Decimator decimator;
};

struct Client {
  ViewClientStats stats;
  std::map<std::uint32_t, std::uint32_t> channel_of;    // subscription id → channel
  std::vector<std::optional<Subscription>> by_channel;  // index channel - 1
};

}  // namespace

struct ViewServer::Impl {
  Impl(LiveFeed& f, const ViewServerOptions& o) : feed(f), options(o), timer(io) {}

  void listen();
  bool validate(Hdl h);
  void on_open(Hdl h);
  void on_close(Hdl h);
  void on_message(Hdl h, WsServer::message_ptr m);
  void subscribe(Hdl h, Client& c, std::uint32_t sub, std::uint32_t channel);
  void unsubscribe(Hdl h, Client& c, std::uint32_t sub);
  void send_text(Hdl h, const std::string& text);
  void status(Hdl h, int level, const std::string& message);
  void count_subscribers();
  void poll();
  void dispatch(const FeedSample& s);
  void deliver(Hdl h, Client& c, Subscription& sub, const FeedSample& s);
  void shut_down();

  LiveFeed& feed;
  const ViewServerOptions options;
  asio::io_context io;
  WsServer server;
  asio::steady_timer timer;
  std::thread thread;
  std::atomic<bool> running{false};
  std::uint16_t port = 0;
  std::string frame;  // the messageData frame being built (server thread)

  mutable std::mutex mu;  // clients, closed and the totals: the server thread and stats()
  std::map<Hdl, Client, std::owner_less<Hdl>> clients;
  std::deque<ViewClientStats> closed;
  std::uint64_t connections = 0, refused = 0, sent = 0, dropped = 0;
};

void ViewServer::Impl::listen() {
  server.clear_access_channels(websocketpp::log::alevel::all);
  server.clear_error_channels(websocketpp::log::elevel::all);
  server.init_asio(&io);
  server.set_reuse_addr(true);
  server.set_max_message_size(kMaxClientMessage);
  server.set_validate_handler([this](Hdl h) { return validate(h); });
  server.set_open_handler([this](Hdl h) { on_open(h); });
  server.set_close_handler([this](Hdl h) { on_close(h); });
  server.set_fail_handler([this](Hdl h) { on_close(h); });
  server.set_message_handler([this](Hdl h, WsServer::message_ptr m) { on_message(h, m); });
  // After the accept (before it the socket is not open): the kernel's part of each client's
  // queue bounded too, and no Nagle delay on the small frames.
  server.set_tcp_post_init_handler([this](Hdl h) {
    websocketpp::lib::error_code ec;
    WsServer::connection_ptr con = server.get_con_from_hdl(h, ec);
    if (ec) return;
    asio::error_code ignored;  // a socket that refuses keeps the kernel's default
    asio::ip::tcp::socket& s = con->get_socket();
    s.set_option(asio::socket_base::send_buffer_size(static_cast<int>(kKernelSendBuffer)), ignored);
    s.set_option(asio::ip::tcp::no_delay(true), ignored);
  });
  const std::string where = options.bind + ":" + std::to_string(options.port);
  asio::error_code aec;
  const asio::ip::address address = asio::ip::make_address(options.bind, aec);
  if (aec) throw ViewBindError(where + ": " + options.bind + " is not an IP address");
  websocketpp::lib::error_code ec;
  server.listen(asio::ip::tcp::endpoint(address, options.port), ec);
  if (ec) throw ViewBindError(where + ": " + ec.message());
  port = server.get_local_endpoint(aec).port();
  server.start_accept(ec);
  if (ec) throw ViewBindError(where + ": " + ec.message());
}

bool ViewServer::Impl::validate(Hdl h) {
  WsServer::connection_ptr con = server.get_con_from_hdl(h);
  const std::vector<std::string>& wanted = con->get_requested_subprotocols();
  std::lock_guard<std::mutex> lock(mu);
  if (std::find(wanted.begin(), wanted.end(), kFoxgloveSubprotocol) == wanted.end()) {
    ++refused;
    con->set_status(websocketpp::http::status_code::bad_request,
                    std::string("expected the subprotocol ") + kFoxgloveSubprotocol);
    return false;
  }
  if (clients.size() >= static_cast<std::size_t>(options.max_clients)) {
    ++refused;
    con->set_status(websocketpp::http::status_code::service_unavailable, "too many clients");
    return false;
  }
  con->select_subprotocol(kFoxgloveSubprotocol);
  return true;
}

void ViewServer::Impl::on_open(Hdl h) {
  {
    std::lock_guard<std::mutex> lock(mu);
    Client& c = clients[h];
    c.stats.remote = server.get_con_from_hdl(h)->get_remote_endpoint();
    c.by_channel.resize(feed.channels().size());
    ++connections;
  }
  std::vector<FoxgloveChannel> list;
  for (const FeedChannel& c : feed.channels()) list.push_back(c.foxglove);
  const auto session = std::chrono::system_clock::now().time_since_epoch().count();
  send_text(h, server_info_json(options.name, std::to_string(session)));
  send_text(h, advertise_json(list));
}

void ViewServer::Impl::on_close(Hdl h) {
  {
    std::lock_guard<std::mutex> lock(mu);
    const auto it = clients.find(h);
    if (it == clients.end()) return;
    it->second.stats.open = false;
    it->second.stats.subscriptions = 0;
    closed.push_back(it->second.stats);
    if (closed.size() > kClosedKept) closed.pop_front();
    clients.erase(it);
  }
  count_subscribers();
}

void ViewServer::Impl::on_message(Hdl h, WsServer::message_ptr m) {
  if (m->get_opcode() != websocketpp::frame::opcode::text) {
    status(h, 2, "binary client messages are not supported (no clientPublish, no services)");
    return;
  }
  const ClientRequest r = parse_client_request(m->get_payload());
  if (r.kind == ClientRequest::Kind::kInvalid) {
    status(h, 1, r.error);
    return;
  }
  {
    std::unique_lock<std::mutex> lock(mu);
    const auto it = clients.find(h);
    if (it == clients.end()) return;
    for (const auto& [sub, channel] : r.subscribe) subscribe(h, it->second, sub, channel);
    for (const std::uint32_t sub : r.unsubscribe) unsubscribe(h, it->second, sub);
  }
  count_subscribers();
}

// Under mu. A bad request is answered with a warning and changes nothing.
void ViewServer::Impl::subscribe(Hdl h, Client& c, std::uint32_t sub, std::uint32_t channel) {
  if (channel == 0 || channel > c.by_channel.size())
    return status(h, 1, "subscribe: no channel " + std::to_string(channel));
  if (c.channel_of.count(sub) != 0)
    return status(h, 1, "subscribe: subscription id " + std::to_string(sub) + " is in use");
  if (c.by_channel[channel - 1])
    return status(h, 1, "subscribe: channel " + std::to_string(channel) + " already subscribed");
  c.channel_of[sub] = channel;
  c.by_channel[channel - 1] = Subscription{sub, Decimator(options.rate_hz)};
  c.stats.subscriptions = static_cast<int>(c.channel_of.size());
}

void ViewServer::Impl::unsubscribe(Hdl h, Client& c, std::uint32_t sub) {
  const auto it = c.channel_of.find(sub);
  if (it == c.channel_of.end())
    return status(h, 1, "unsubscribe: no subscription " + std::to_string(sub));
  c.by_channel[it->second - 1].reset();
  c.channel_of.erase(it);
  c.stats.subscriptions = static_cast<int>(c.channel_of.size());
}

void ViewServer::Impl::send_text(Hdl h, const std::string& text) {
  websocketpp::lib::error_code ec;  // a connection closing meanwhile: its close handler runs
  server.send(h, text, websocketpp::frame::opcode::text, ec);
}

void ViewServer::Impl::status(Hdl h, int level, const std::string& message) {
  send_text(h, status_json(level, message));
}

void ViewServer::Impl::count_subscribers() {
  std::vector<int> n(feed.channels().size(), 0);
  {
    std::lock_guard<std::mutex> lock(mu);
    for (const auto& [h, c] : clients)
      for (std::size_t i = 0; i < n.size(); ++i) n[i] += c.by_channel[i] ? 1 : 0;
  }
  for (std::size_t i = 0; i < n.size(); ++i)
    feed.set_subscribers(static_cast<std::uint32_t>(i + 1), n[i]);
}

void ViewServer::Impl::poll() {
  {
    std::lock_guard<std::mutex> lock(mu);
    for (const FeedSample* s = feed.front(); s != nullptr; s = feed.front()) {
      dispatch(*s);
      feed.pop();
    }
  }
  if (!running.load(std::memory_order_relaxed)) return;
  timer.expires_after(kPollPeriod);
  timer.async_wait([this](const asio::error_code& ec) {
    if (!ec) poll();
  });
}

// Under mu.
void ViewServer::Impl::dispatch(const FeedSample& s) {
  for (auto& [h, c] : clients) {
    std::optional<Subscription>& sub = c.by_channel[s.channel - 1];
    if (!sub) continue;
    if (!sub->decimator.admit(s.source, static_cast<std::int64_t>(s.log_time))) {
      ++c.stats.decimated;
      continue;
    }
    deliver(h, c, *sub, s);
  }
}

// Under mu. websocketpp's buffered amount counts the frames queued and not yet taken by a
// socket write; the one write in flight holds at most what was queued before it.
void ViewServer::Impl::deliver(Hdl h, Client& c, Subscription& sub, const FeedSample& s) {
  websocketpp::lib::error_code ec;
  WsServer::connection_ptr con = server.get_con_from_hdl(h, ec);
  if (ec || con->get_state() != websocketpp::session::state::open) return;
  message_data_frame(sub.id, s.log_time, s.data, s.size, frame);
  const std::size_t queued = con->get_buffered_amount();
  if (queued + frame.size() > options.client_buffer_bytes) {
    ++c.stats.dropped;
    ++dropped;
    return;
  }
  con->send(frame.data(), frame.size(), websocketpp::frame::opcode::binary);
  ++c.stats.sent;
  ++sent;
  c.stats.bytes += frame.size();
  c.stats.peak_buffered = std::max(c.stats.peak_buffered, queued + frame.size());
}

void ViewServer::Impl::shut_down() {
  running.store(false);
  timer.cancel();
  websocketpp::lib::error_code ec;
  server.stop_listening(ec);
  std::vector<Hdl> open;
  {
    std::lock_guard<std::mutex> lock(mu);
    for (const auto& [h, c] : clients) open.push_back(h);
  }
  for (const Hdl& h : open) server.close(h, websocketpp::close::status::going_away, "stopping", ec);
}

ViewServer::ViewServer(LiveFeed& feed, const ViewServerOptions& options)
    : impl_(std::make_unique<Impl>(feed, options)) {
  impl_->listen();
}

ViewServer::~ViewServer() { stop(); }

std::uint16_t ViewServer::port() const { return impl_->port; }

void ViewServer::start() {
  Impl& s = *impl_;
  s.running.store(true);
  s.poll();
  s.thread = std::thread([&s] { s.io.run(); });
}

void ViewServer::stop() noexcept {
  Impl& s = *impl_;
  if (!s.thread.joinable()) return;
  asio::post(s.io, [&s] { s.shut_down(); });
  // The close handshakes get a moment; a client that does not answer is cut.
  asio::steady_timer grace(s.io, std::chrono::milliseconds(500));
  grace.async_wait([&s](const asio::error_code&) { s.io.stop(); });
  s.thread.join();
}

ViewServerStats ViewServer::stats() const {
  const Impl& s = *impl_;
  ViewServerStats r;
  std::lock_guard<std::mutex> lock(s.mu);
  for (const auto& [h, c] : s.clients) r.clients.push_back(c.stats);
  r.clients.insert(r.clients.end(), s.closed.begin(), s.closed.end());
  r.connections = s.connections;
  r.refused = s.refused;
  r.sent = s.sent;
  r.dropped = s.dropped;
  return r;
}

}  // namespace teleop::runtime
