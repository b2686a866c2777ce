// `teleop run`'s status board and progress lines (run_status.hpp).
#include "run_status.hpp"

#include <cstdio>
#include <iostream>

#include "teleop/runtime/program.hpp"
#include "teleop/runtime/program_bus.hpp"
#include "teleop/security/pki.hpp"

namespace teleop::tools {

using runtime::realtime_ns;

namespace {

constexpr const char* kCmd = "teleop run";

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

}  // namespace

void StatusBoard::update(const transport::StatusReport& r) {
  std::lock_guard<std::mutex> lock(mu_);
  Entry& e = latest_[{r.role, r.pair}];
  e.report = r;
  e.received_ns = realtime_ns();
}

bool StatusBoard::get(const std::string& role, std::uint32_t pair, transport::StatusReport& out,
                      double& age_s) const {
  std::lock_guard<std::mutex> lock(mu_);
  const auto it = latest_.find({role, pair});
  if (it == latest_.end()) return false;
  out = it->second.report;
  age_s = static_cast<double>(realtime_ns() - it->second.received_ns) * 1e-9;
  return true;
}

bool StatusBoard::any(const std::string& role) const {
  std::lock_guard<std::mutex> lock(mu_);
  for (const auto& [key, e] : latest_)
    if (key.first == role) return true;
  return false;
}

StatusWatch::StatusWatch(const std::string& transport, const std::string& security_dir, int domain,
                         int history_depth) {
  try {
    bus_ = runtime::make_program_bus(kCmd, transport, security_dir, domain, history_depth,
                                     security::kMonitorIdentity, security::monitor_access());
    if (bus_)
      sub_ = bus_->status_reader([this](const transport::StatusReport& r) { board_.update(r); });
  } catch (const std::exception& e) {
    std::cerr << kCmd << ": warning: no progress lines, the status reader failed: " << e.what()
              << "\n";
    close();
  }
  if (!bus_) std::cerr << kCmd << ": warning: no progress lines (no status reader)\n";
}

StatusWatch::~StatusWatch() { close(); }

void StatusWatch::close() {
  sub_.reset();
  bus_.reset();
}

ProgressLines::ProgressLines(const StatusWatch& watch, int pairs, std::int64_t start_at_ns,
                             double duration, std::int64_t first_line_ns)
    : watch_(watch),
      pairs_(pairs),
      start_at_ns_(start_at_ns),
      duration_(duration),
      next_ns_(first_line_ns) {}

void ProgressLines::tick(std::int64_t now_ns, bool stopping, bool endpoints_running) {
  if (now_ns < next_ns_ || stopping) return;
  if (endpoints_running) {
    print(static_cast<double>(now_ns - start_at_ns_) * 1e-9);
  } else if (!said_waiting_) {
    std::fprintf(stderr, "%s: the endpoints are done; waiting for teleop-channel\n", kCmd);
    said_waiting_ = true;
  }
  next_ns_ += 1'000'000'000;
}

void ProgressLines::print(double run_time) const {
  if (run_time < 0) {
    std::fprintf(stderr, "%s: starting in %.1f s (DDS discovery)\n", kCmd, -run_time);
    return;
  }
  if (!watch_.reading()) {
    std::fprintf(stderr, "%s: t = %5.1f / %.1f s (no status: the DDS participant failed)\n", kCmd,
                 run_time, duration_);
    return;
  }
  const StatusBoard& board = watch_.board();
  for (int p = 0; p < pairs_; ++p) {
    std::string line = fmt("t = %5.1f", run_time) + fmt(" / %.1f s", duration_);
    if (pairs_ > 1) line = "pair " + std::to_string(p) + ": " + line;
    double err = -1.0;
    for (const char* role : {"leader", "follower"}) {
      transport::StatusReport r;
      double age = 0.0;
      line += std::string("  ") + role + " ";
      if (!board.get(role, static_cast<std::uint32_t>(p), r, age)) {
        line += "(no status yet)";
        continue;
      }
      line += transport::wire_mode_name(r.mode);
      if (age > 1.0) line += fmt(" (silent %.1f s)", age);
      line += fmt(" d=%.1f ms", r.measured_delay_s * 1e3) + fmt(" c=%.2f", r.coupling);
      if (std::string(role) == "follower") err = r.tracking_error;
    }
    if (err >= 0) line += fmt("  error %.4f rad", err);
    if (!board.any("channel")) line += "  channel (no status yet)";
    std::fprintf(stderr, "%s: %s\n", kCmd, line.c_str());
  }
}

}  // namespace teleop::tools
