#pragma once

// The endpoint's status reporter (docs/runtime.md, "One tick", step 6): a thread that puts
// the loop's live values on teleop/status at 10 Hz and, unless quiet, a progress line on
// stderr once a second. It reads the loop's relaxed atomics only (LiveStatus).

#include <atomic>
#include <cstdint>
#include <thread>

#include "teleop/runtime/endpoint_loop.hpp"

namespace teleop::runtime {

class StatusReporter {
 public:
  /// Starts the thread; `parts` and `live` must outlive the reporter.
  StatusReporter(EndpointParts& parts, const EndpointRunOptions& o, const LiveStatus& live);
  ~StatusReporter();
  StatusReporter(const StatusReporter&) = delete;
  StatusReporter& operator=(const StatusReporter&) = delete;

  /// Stops the thread (after its current report), then sends the last report: mode
  /// "stopped" with the run's final counts from `loop`.
  void finish(const EndpointLoop& loop);

  /// Reports the middleware refused (<role>.json "report_failures").
  std::uint64_t failures() const noexcept { return failures_.load(); }

 private:
  void run();
  void send(transport::StatusReport& r) noexcept;
  void print_progress(const transport::StatusReport& r) const;
  void stop();

  EndpointParts& parts_;
  const EndpointRunOptions& o_;
  const LiveStatus& live_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> failures_{0};
  std::thread thread_;
};

}  // namespace teleop::runtime
