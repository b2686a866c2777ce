#pragma once

#include <string>

#include "sweep_spec.hpp"
#include "teleop/sim/simulation.hpp"

// The stability verdict of one sweep point (docs/sweep.md, "The verdict"): a TickMonitor
// that stops a diverging run, and the verdict from what it saw.
namespace teleop::tools::sweep {

struct Verdict {
  std::string verdict;  // "stable" | "growing" | "diverged"
  std::string reason;   // one phrase, no commas (a results.csv cell)
  double growth = 0.0;  // peak ratio of the last two windows (NaN when not measured)
};

class VerdictMonitor final : public sim::TickMonitor {
 public:
  /// ticks = K of the run; window in ticks from the period.
  VerdictMonitor(const VerdictParams& p, long ticks, double period);
  bool observe(long k, double t, const sim::Endpoint& leader,
               const sim::Endpoint& follower) noexcept override;
  /// After the run (r: its result, for the simulator's own divergence stop).
  Verdict verdict(const sim::SimulationResult& r) const;

 private:
  VerdictParams p_;
  long K_, window_;
  double h_;
  double peak_prev_ = 0.0, peak_last_ = 0.0;  // ‖q_l − q_f‖ over [K−2W, K−W), [K−W, K]
  const char* stop_what_ = nullptr;           // why observe() stopped the run
  double stop_value_ = 0.0, stop_t_ = 0.0;
};

}  // namespace teleop::tools::sweep
