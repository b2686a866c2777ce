#include "teleop/control/stability.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "teleop/delay/piecewise_linear_delay.hpp"

namespace teleop::control {

double theorem1_bound(ControllerType type, const ControllerParams& p, double mu) {
  const double kb = p.kb, B = p.B;
  double kd = p.kd, eta2 = 1.0;
  switch (type) {
    case ControllerType::kPD:
      kd = 0.0;
      break;
    case ControllerType::kPdD:
      eta2 = 1.0;
      break;
    case ControllerType::kPdDGamma:
      // eq. (19): η = γ exactly, the (1 − μ) of eq. (18) cancels.
      return 0.8 * ((kd + B - kb) / kb - kd * kd / (4.0 * kb * kb));
    case ControllerType::kPdDE:
    case ControllerType::kAfpdD:
      eta2 = p.eta_mode == EtaMode::kConstant ? p.eta_value * p.eta_value : 1.0 + p.eta_mu;
      break;
  }
  return 0.8 * ((kd + B - kb) / kb - kd * kd * eta2 / (4.0 * kb * kb * (1.0 - mu)));
}

ChannelStability check_channel(const delay::DelayProfile& d, double bound, double mu, long ticks,
                               double period) {
  ChannelStability c;
  c.bound = bound;
  for (long k = 0; k <= ticks; ++k) {
    const double t = static_cast<double>(k) * period;
    c.d_max = std::max(c.d_max, d.delay(t));
    c.ddot_max = std::max(c.ddot_max, std::fabs(d.rate(t)));
  }
  c.ddot_sup = c.ddot_max;
  if (const auto* pl = dynamic_cast<const delay::PiecewiseLinearDelay*>(&d))
    c.ddot_sup = std::max(c.ddot_max, pl->max_abs_rate(0.0, static_cast<double>(ticks) * period));
  c.rate_below_one = c.ddot_sup < 1.0;
  std::ostringstream why;
  if (std::isnan(bound))
    why << "Theorem 1 gives no bound for this controller type; ";
  else if (!(bound > 0.0))
    why << "the bound " << bound << " s is not positive (gains too weak); ";
  if (!std::isnan(bound) && !(c.d_max < bound))
    why << "d_max " << c.d_max << " s >= bound " << bound << " s; ";
  if (!(c.ddot_max <= mu)) {
    why << "max |d'| " << c.ddot_max << " > mu " << mu << "; ";
  } else if (std::isinf(c.ddot_sup)) {
    why << "d jumps (|d'| unbounded; a looped trace whose last delay is not its first) > mu " << mu
        << "; ";
  } else if (!(c.ddot_sup <= mu)) {
    why << "max |d'| " << c.ddot_sup << " (between ticks) > mu " << mu << "; ";
  }
  c.reason = why.str();
  if (!c.reason.empty()) c.reason.resize(c.reason.size() - 2);
  c.satisfied = c.reason.empty();
  return c;
}

}  // namespace teleop::control
