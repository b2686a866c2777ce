#include "endpoint_status.hpp"

#include <chrono>
#include <cstdio>

namespace teleop::runtime {

StatusReporter::StatusReporter(EndpointParts& parts, const EndpointRunOptions& o,
                               const LiveStatus& live)
    : parts_(parts), o_(o), live_(live), thread_([this] { run(); }) {}

StatusReporter::~StatusReporter() { stop(); }

void StatusReporter::stop() {
  stop_.store(true);
  if (thread_.joinable()) thread_.join();
}

void StatusReporter::run() {
  transport::StatusReport r;
  for (int tick = 1; !stop_.load(); ++tick) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    live_.fill(r);
    send(r);
    if (!o_.quiet && tick % 10 == 0) print_progress(r);
  }
}

void StatusReporter::send(transport::StatusReport& r) noexcept {
  r.role = parts_.role_name;
  r.pair = o_.pair;
  r.samples_received = parts_.link->received();
  if (!parts_.status_out->publish(r)) failures_.fetch_add(1, std::memory_order_relaxed);
}

void StatusReporter::print_progress(const transport::StatusReport& r) const {
  std::fprintf(stderr,
               "%s [%s]: t=%.1f s %s coupling=%.2f delay=%.1f ms error=%.4f rad "
               "rejected=%llu lost=%llu overruns=%llu%s%s\n",
               parts_.program.c_str(), o_.transport.c_str(), r.run_time_s,
               transport::wire_mode_name(r.mode), r.coupling, r.measured_delay_s * 1e3,
               r.tracking_error, static_cast<unsigned long long>(r.rejected),
               static_cast<unsigned long long>(r.lost), static_cast<unsigned long long>(r.overruns),
               r.fault ? " fault=" : "", r.fault ? fault_name(r.fault) : "");
}

void StatusReporter::finish(const EndpointLoop& loop) {
  stop();
  const PeerProtocol& protocol = parts_.protocol;
  transport::StatusReport r;
  r.mode = transport::kWireStopped;
  r.fault = loop.fault();
  r.run_time_s = loop.run_time();
  r.ticks = static_cast<std::uint64_t>(loop.ticks_run());
  r.overruns = loop.overruns();
  r.rejected = protocol.rejected();
  r.safe_hold_entries = protocol.safe_hold_entries();
  r.lost = protocol.lost();
  send(r);
}

}  // namespace teleop::runtime
