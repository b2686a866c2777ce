// `teleop view`: joins a running deployment on its DDS domain, as `teleop record` does, and
// serves it live to Foxglove over the Foxglove WebSocket protocol (docs/view.md).
#include <signal.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <thread>

#include "commands.hpp"
#include "teleop/runtime/foxglove_server.hpp"
#include "teleop/runtime/program_bus.hpp"

namespace teleop::tools {
namespace {

constexpr const char* kCmd = "teleop view";

struct ViewOptions : JoinOptions {
  runtime::ViewServerOptions server;
  std::size_t queue = 4096;
  double stats_every = 0.0;  // s; 0 = only at the end
};

std::atomic<bool> g_stop{false};
extern "C" void on_view_signal(int) { g_stop.store(true); }

/// What --security's identity must be allowed: the recorder's subscriptions (docs/security.md)
/// but the boundary's rt/ topics, which are served if the permissions allow them.
std::vector<security::TopicAccess> view_access(const std::vector<runtime::FeedChannel>& channels) {
  std::vector<security::TopicAccess> v;
  for (const runtime::FeedChannel& c : channels)
    if (!c.is_boundary) v.push_back({security::Access::kSubscribe, c.dds_topic, c.partition});
  return v;
}

void print_stats(const runtime::ViewServerStats& s) {
  std::fprintf(stderr, "%s: %llu connections (%llu refused), sent %llu, dropped %llu\n", kCmd,
               static_cast<unsigned long long>(s.connections),
               static_cast<unsigned long long>(s.refused), static_cast<unsigned long long>(s.sent),
               static_cast<unsigned long long>(s.dropped));
  for (const runtime::ViewClientStats& c : s.clients)
    std::fprintf(stderr,
                 "%s:   client %s %s: %d subscriptions, sent %llu (%llu bytes), decimated %llu, "
                 "dropped %llu, peak queue %zu bytes\n",
                 kCmd, c.remote.c_str(), c.open ? "open" : "gone", c.subscriptions,
                 static_cast<unsigned long long>(c.sent), static_cast<unsigned long long>(c.bytes),
                 static_cast<unsigned long long>(c.decimated),
                 static_cast<unsigned long long>(c.dropped), c.peak_buffered);
}

void print_feed(const runtime::LiveFeed& feed) {
  for (const runtime::FeedChannel& c : feed.channels()) {
    const runtime::FeedCounters n = feed.counters(c.foxglove.id);
    if (!c.unavailable.empty())
      std::fprintf(stderr, "%s: %s not served: %s\n", kCmd, c.foxglove.topic.c_str(),
                   c.unavailable.c_str());
    if (c.is_boundary && n.received == 0) continue;  // no device there (or no endpoint)
    std::fprintf(stderr, "%s: %-44s received %llu, queued %llu, dropped %llu (queue full)\n", kCmd,
                 c.foxglove.topic.c_str(), static_cast<unsigned long long>(n.received),
                 static_cast<unsigned long long>(n.queued),
                 static_cast<unsigned long long>(n.dropped));
  }
}

void serve_until_stopped(const runtime::ViewServer& server, const ViewOptions& o) {
  struct sigaction sa {};
  sa.sa_handler = on_view_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  signal(SIGPIPE, SIG_IGN);  // a client gone mid-write is the socket's error, not a signal
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  auto next_stats = start + std::chrono::duration<double>(o.stats_every);
  while (!g_stop.load() &&
         (o.duration <= 0 || Clock::now() - start < std::chrono::duration<double>(o.duration))) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    if (o.stats_every > 0 && Clock::now() >= next_stats) {
      next_stats += std::chrono::duration<double>(o.stats_every);
      print_stats(server.stats());
    }
  }
}

int run_view(ViewOptions o) {
  if (o.domain < 0) {
    std::cerr << kCmd << ": --domain N is required\n";
    return kExitUsage;
  }
  if (o.pairs.empty()) o.pairs.push_back(0);
  runtime::LiveFeed feed(runtime::feed_channels(o.pairs, o.ros_namespace), o.queue);
  // The port first: one in use is a usage error found before the domain is joined.
  std::unique_ptr<runtime::ViewServer> server;
  try {
    server = std::make_unique<runtime::ViewServer>(feed, o.server);
  } catch (const runtime::ViewBindError& e) {
    std::cerr << kCmd << ": --bind/--port " << e.what() << "\n";
    return kExitUsage;
  }
  std::unique_ptr<transport::Bus> bus = runtime::make_program_bus(
      kCmd, o.transport, o.security, o.domain, 64, o.identity, view_access(feed.channels()));
  try {
    feed.subscribe(*bus);
  } catch (const std::exception& e) {
    std::cerr << kCmd << ": " << e.what() << "\n";
    return kExitDds;
  }
  server->start();
  std::fprintf(stderr,
               "%s: serving DDS domain %d (%s) at ws://%s:%u (foxglove.websocket.v1, %g Hz per "
               "client and channel, no authentication: docs/view.md)\n",
               kCmd, o.domain, o.transport.c_str(), o.server.bind.c_str(), server->port(),
               o.server.rate_hz);
  serve_until_stopped(*server, o);
  feed.stop();
  server->stop();
  print_feed(feed);
  print_stats(server->stats());
  return kExitOk;
}

}  // namespace

Action add_view_command(CLI::App& app) {
  auto o = std::make_shared<ViewOptions>();
  add_join_options(app, *o, "serve");
  app.add_option("--bind", o->server.bind, "the address to listen on (default 127.0.0.1)");
  app.add_option("--port", o->server.port, "the TCP port (default 8765; 0: any free one)");
  app.add_option("--rate", o->server.rate_hz,
                 "messages per second per client, channel and sender (default 100; 0: all)")
      ->check(CLI::Range(0.0, 100000.0));
  app.add_option("--client-buffer", o->server.client_buffer_bytes,
                 "bytes queued per client before messages are dropped (default 1 MiB)")
      ->check(CLI::Range(std::size_t{4096}, std::size_t{1} << 30));
  app.add_option("--max-clients", o->server.max_clients, "clients at once (default 16)")
      ->check(CLI::Range(1, 1024));
  app.add_option("--queue", o->queue, "samples queued between the DDS threads and the server")
      ->check(CLI::Range(16, 1 << 20));
  app.add_option("--stats-every", o->stats_every, "print the clients' counters every S seconds")
      ->check(CLI::NonNegativeNumber);
  return [o] { return run_view(*o); };
}

}  // namespace teleop::tools
