#pragma once

#include <string>

namespace teleop::util {

/// `v` in the fewest digits that read back as exactly `v` (std::to_chars' shortest form):
/// 100.0000001 stays 100.0000001 (a stream's default 6 digits print it as 100), 1e300 is
/// "1e+300", 0.1 is "0.1"; NaN is "nan", infinities "inf" and "-inf". For error messages
/// that show the offending value.
std::string number_text(double v);

}  // namespace teleop::util
