#pragma once

#include <cstddef>
#include <string>

namespace teleop::util {

/// The largest configuration input (a scenario, an `@file` override, a delay trace, a
/// replay reference): 64 MiB, a trace of about two million rows.
inline constexpr std::size_t kMaxConfigFileBytes = std::size_t{64} << 20;
/// The largest run log read back (CSV and JSON the programs wrote): 4 GiB, about 12 hours
/// of one role's log at 1 kHz.
inline constexpr std::size_t kMaxLogFileBytes = std::size_t{4} << 30;

/// The whole content of a regular file of at most max_bytes. Anything else — a missing
/// path, a directory, a device such as /dev/zero, a FIFO, a file larger than the limit or
/// one that grows past it while being read — throws InputError (exit 2) whose what() is
/// "<path>: <reason in plain words>"; `what` names the file's role ("scenario file").
std::string read_regular_file(const std::string& path, const std::string& what,
                              std::size_t max_bytes);

}  // namespace teleop::util
