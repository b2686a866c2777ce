#include "sweep_verdict.hpp"

#include <cmath>
#include <cstdio>
#include <limits>

namespace teleop::tools::sweep {

VerdictMonitor::VerdictMonitor(const VerdictParams& p, long ticks, double period)
    : p_(p), K_(ticks), window_(std::max(1L, std::lround(p.window / period))), h_(period) {}

bool VerdictMonitor::observe(long k, double t, const sim::Endpoint& leader,
                             const sim::Endpoint& follower) noexcept {
  const double e = (leader.q() - follower.q()).norm();
  const double v = std::max(leader.qd().cwiseAbs().maxCoeff(), follower.qd().cwiseAbs().maxCoeff());
  const double q = std::max(leader.q().cwiseAbs().maxCoeff(), follower.q().cwiseAbs().maxCoeff());
  if (!std::isfinite(e) || !std::isfinite(v) || !std::isfinite(q)) {
    stop_what_ = "a state is not finite";
  } else if (e > p_.error_limit) {
    stop_what_ = "tracking error";
    stop_value_ = e;
  } else if (v > p_.velocity_limit) {
    stop_what_ = "joint velocity";
    stop_value_ = v;
  }
  if (stop_what_) {
    stop_t_ = t;
    return false;
  }
  if (k >= K_ - window_)
    peak_last_ = std::max(peak_last_, e);
  else if (k >= K_ - 2 * window_)
    peak_prev_ = std::max(peak_prev_, e);
  return true;
}

Verdict VerdictMonitor::verdict(const sim::SimulationResult& r) const {
  Verdict out;
  char buf[200];
  out.growth = std::numeric_limits<double>::quiet_NaN();
  if (stop_what_ || r.diverged) {
    out.verdict = "diverged";
    if (!stop_what_)
      std::snprintf(buf, sizeof buf,
                    "the simulator stopped it at t = %.3f s (velocity above %g rad/s)",
                    static_cast<double>(r.ticks) * h_, sim::Simulation::kDivergedVelocity);
    else if (stop_value_ == 0.0)
      std::snprintf(buf, sizeof buf, "%s at t = %.3f s", stop_what_, stop_t_);
    else
      std::snprintf(buf, sizeof buf, "%s %.4g above its limit %g at t = %.3f s", stop_what_,
                    stop_value_, stop_what_[0] == 't' ? p_.error_limit : p_.velocity_limit,
                    stop_t_);
    out.reason = buf;
    return out;
  }
  if (peak_last_ < p_.floor) {
    out.verdict = "stable";
    std::snprintf(buf, sizeof buf, "tracking error below %g rad in the last %g s", p_.floor,
                  p_.window);
    out.reason = buf;
    return out;
  }
  out.growth = peak_prev_ > 0 ? peak_last_ / peak_prev_ : std::numeric_limits<double>::infinity();
  const bool grows = out.growth > p_.growth;
  out.verdict = grows ? "growing" : "stable";
  std::snprintf(buf, sizeof buf,
                "peak tracking error %.4g rad in the last %g s; %.4g times the %g s before (%s %g)",
                peak_last_, p_.window, out.growth, p_.window, grows ? ">" : "<=", p_.growth);
  out.reason = buf;
  return out;
}

}  // namespace teleop::tools::sweep
