#include "teleop/util/number_text.hpp"

#include <charconv>
#include <cmath>

namespace teleop::util {

std::string number_text(double v) {
  if (std::isnan(v)) return "nan";
  char buf[32];  // the shortest form of a double needs at most 24 characters
  const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);
  return ec == std::errc() ? std::string(buf, end) : std::string("?");
}

}  // namespace teleop::util
