#include "loop_start.hpp"

#include <cmath>
#include <iostream>
#include <sstream>

#include "teleop/runtime/clock.hpp"
#include "teleop/util/error.hpp"

namespace teleop::runtime {

void copy_loop_options(const ProgramOptions& po, LoopRunOptions& o) {
  o.pair = po.pairs.front();
  o.start_at_ns = po.start_at_ns;
  o.duration = po.duration;
  o.out_dir = po.out;
  o.match_timeout = po.match_timeout;
  o.quiet = po.quiet;
  o.rt_priority = po.rt_priority;
  o.rx_priority = receive_priority(po.rt_priority, po.rx_priority);
  o.spin_us = po.spin_us;
  o.transport = po.transport;
}

std::chrono::steady_clock::time_point match_deadline(double timeout_s) {
  return std::chrono::steady_clock::now() +
         std::chrono::milliseconds(std::llround(timeout_s * 1e3));
}

TimeOrigin start_origin(const std::string& program, std::int64_t start_at_ns, double h,
                        double duration, const std::string& matched) {
  TimeOrigin origin;
  if (start_at_ns > 0) {
    origin.real_t0 = start_at_ns;
    origin.mono_t0 = monotonic_from_realtime(start_at_ns);
  } else {
    origin.mono_t0 = (monotonic_ns() / 1'000'000 + 1) * 1'000'000;
    origin.real_t0 = realtime_ns() + (origin.mono_t0 - monotonic_ns());
  }
  const auto h_ns = static_cast<std::int64_t>(std::llround(h * 1e9));
  const std::int64_t late = monotonic_ns() - origin.mono_t0;
  if (late > 0) {
    origin.first_tick = static_cast<long>(late / h_ns) + 1;
    std::cerr << program << ": matched " << static_cast<double>(late) * 1e-9
              << " s after --start-at; starting at tick " << origin.first_tick << "\n";
  }
  if (origin.first_tick > std::lround(duration / h)) {
    std::ostringstream what;
    what << "the run (" << duration << " s from --start-at) was over before " << matched
         << " matched; no tick ran";
    throw RunError(what.str());
  }
  return origin;
}

RealtimeStatus enter_loop_realtime(const std::string& program, const LoopRunOptions& o) {
  // The receive threads name themselves only once running: after matching.
  const int rx_promoted = promote_dds_receive_threads(program.c_str(), o.rx_priority, o.quiet);
  RealtimeStatus rt = enter_realtime(program.c_str(), o.rt_priority, o.quiet);
  rt.receive_threads_promoted = o.rx_priority > 0 ? rx_promoted : -1;
  return rt;
}

}  // namespace teleop::runtime
