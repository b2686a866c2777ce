#pragma once
// `teleop run`'s status board: its own participant on the run's domain reading teleop/status
// only (with DDS Security as the identity "monitor", which may read nothing else), the newest
// report of each program, and the progress lines printed once a second from them.
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <utility>

#include "teleop/transport/transport.hpp"

namespace teleop::tools {

/// The newest teleop/status report of each (role, pair), as received.
class StatusBoard {
 public:
  void update(const transport::StatusReport& r);
  /// The newest report of (role, pair) and its age in s; false if none came yet.
  bool get(const std::string& role, std::uint32_t pair, transport::StatusReport& out,
           double& age_s) const;
  bool any(const std::string& role) const;

 private:
  struct Entry {
    transport::StatusReport report;
    std::int64_t received_ns = 0;
  };
  mutable std::mutex mu_;
  std::map<std::pair<std::string, std::uint32_t>, Entry> latest_;
};

/// The participant that fills a StatusBoard. A failure to join is a warning (no progress
/// lines), never the run's failure.
class StatusWatch {
 public:
  /// `transport`: the channel's (every program talks to it, whatever the mix).
  StatusWatch(const std::string& transport, const std::string& security_dir, int domain,
              int history_depth);
  ~StatusWatch();
  StatusWatch(const StatusWatch&) = delete;
  StatusWatch& operator=(const StatusWatch&) = delete;
  bool reading() const { return sub_ != nullptr; }
  const StatusBoard& board() const { return board_; }
  /// Leaves the domain (before the results are read: the programs have ended).
  void close();

 private:
  StatusBoard board_;
  std::unique_ptr<transport::Bus> bus_;
  std::unique_ptr<transport::Subscription> sub_;
};

/// The progress lines, one per pair a second: run time, each side's mode, measured delay and
/// coupling, the follower's tracking error ‖q_l^d − q_f‖; "starting in" before t = 0, and once
/// "the endpoints are done" while the channel still releases what it holds.
class ProgressLines {
 public:
  ProgressLines(const StatusWatch& watch, int pairs, std::int64_t start_at_ns, double duration,
                std::int64_t first_line_ns);
  /// Called by ProcessGroup::wait; prints when a second has passed.
  void tick(std::int64_t now_ns, bool stopping, bool endpoints_running);

 private:
  void print(double run_time) const;
  const StatusWatch& watch_;
  int pairs_;
  std::int64_t start_at_ns_;
  double duration_;
  std::int64_t next_ns_;
  bool said_waiting_ = false;
};

}  // namespace teleop::tools
