#pragma once

// `teleop view`'s server (docs/view.md): a Foxglove WebSocket server (`foxglove.websocket.v1`)
// on one thread of its own. It takes the samples of a LiveFeed, decimates them per client,
// channel and source, and sends each subscribed one as a messageData frame. Every client's
// outgoing queue is bounded: a frame that would take it past client_buffer_bytes is dropped
// and counted, so a client that stalls costs a bounded amount of memory, and one that vanishes
// is forgotten. The protocol has no authentication: bind to loopback (the default) and reach
// it through an SSH tunnel.

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "teleop/runtime/foxglove_feed.hpp"

namespace teleop::runtime {

struct ViewServerOptions {
  std::string bind = "127.0.0.1";  // the address to listen on
  std::uint16_t port = 8765;       // 0: any free port (ViewServer::port() says which)
  double rate_hz = 100.0;          // per client, channel and source; ≤ 0: no decimation
  std::size_t client_buffer_bytes = 1 << 20;  // each client's outgoing queue (bytes)
  int max_clients = 16;                       // more are refused with HTTP 503
  std::string name = "teleop view";           // serverInfo's name
};

/// One client, open or gone.
struct ViewClientStats {
  std::string remote;  // "127.0.0.1:41234"
  bool open = true;
  int subscriptions = 0;          // now
  std::uint64_t sent = 0;         // messageData frames handed to the socket
  std::uint64_t bytes = 0;        // ... their bytes
  std::uint64_t decimated = 0;    // subscribed samples skipped by the rate limit
  std::uint64_t dropped = 0;      // frames dropped: the client's queue was at its bound
  std::size_t peak_buffered = 0;  // the most bytes its queue held (≤ client_buffer_bytes)
};

struct ViewServerStats {
  std::vector<ViewClientStats> clients;  // the open ones, then the last closed ones
  std::uint64_t connections = 0;         // accepted so far
  std::uint64_t refused = 0;             // over max_clients or without the subprotocol
  std::uint64_t sent = 0, dropped = 0;   // over all clients, gone ones included
};

/// The address could not be bound (in use, not local, ...): what() names address and port.
class ViewBindError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class ViewServer {
 public:
  /// Listens on bind:port now (throws ViewBindError); serves once start() is called.
  ViewServer(LiveFeed& feed, const ViewServerOptions& options);
  ~ViewServer();
  ViewServer(const ViewServer&) = delete;
  ViewServer& operator=(const ViewServer&) = delete;

  std::uint16_t port() const;
  /// Starts the server thread.
  void start();
  /// Closes every client (going away) and ends the server thread. Idempotent.
  void stop() noexcept;
  /// A snapshot; any thread.
  ViewServerStats stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace teleop::runtime
