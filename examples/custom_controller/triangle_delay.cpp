#include <cmath>
#include <memory>
#include <sstream>
#include <teleop/config/limits.hpp>

#include "custom_types.hpp"

namespace custom {
namespace {

class TriangleDelay final : public teleop::delay::DelayProfile {
 public:
  TriangleDelay(double low, double high, double period) : low_(low), high_(high), period_(period) {}
  double delay(double t) const noexcept override {
    const double x = std::fmod(std::fabs(t), period_) / period_;  // [0, 1)
    return low_ + (high_ - low_) * (x < 0.5 ? 2.0 * x : 2.0 - 2.0 * x);
  }
  double rate(double t) const noexcept override {
    const double x = std::fmod(std::fabs(t), period_) / period_;
    const double slope = 2.0 * (high_ - low_) / period_;
    return x < 0.5 ? slope : -slope;
  }
  double upper_bound() const noexcept override { return high_; }
  std::string describe() const override {
    std::ostringstream s;
    s << "triangle " << low_ << " .. " << high_ << " s, period " << period_ << " s";
    return s.str();
  }
  std::unique_ptr<DelayProfile> clone() const override {
    return std::make_unique<TriangleDelay>(low_, high_, period_);
  }

 private:
  double low_, high_, period_;
};

}  // namespace

teleop::config::DelayEntry triangle_delay() {
  teleop::config::DelayEntry e;
  e.name = "triangle";
  // The type's keys sit in the profile object itself, beside type, loss, duplicate, seed.
  e.configure = [](const teleop::config::JsonObject& o, const teleop::config::DelayContext&) {
    namespace cfg = teleop::config;
    using teleop::config::ConfigError;
    // Every number with a range (docs/config.md, "Ranges"): the package's delay bound.
    const double low = o.number("low", cfg::in(0.0, cfg::limits::kMaxDelay));
    const double high = o.number("high", cfg::in(0.0, cfg::limits::kMaxDelay));
    const double period = o.number("period", cfg::above(0.0, 1e6));
    if (high < low) throw ConfigError(o.path("high"), "expected high >= low");
    if (2.0 * (high - low) / period >= 1.0)
      throw ConfigError(o.path("period"), "expected 2 (high - low) / period < 1 (|d'| < 1)");
    return teleop::config::DelayMaker(
        [low, high, period]() -> std::unique_ptr<teleop::delay::DelayProfile> {
          return std::make_unique<TriangleDelay>(low, high, period);
        });
  };
  return e;
}

}  // namespace custom
