#pragma once

// The exit codes of every program of the project (teleop-leader, teleop-follower,
// teleop-channel and the `teleop` command), defined once (docs/usage.md, "Exit codes"). The
// errors that map to them: teleop::Error (util/error.hpp).

namespace teleop {

inline constexpr int kExitOk = 0;
/// A check failed or the run failed (an I/O error, a diverged plant, a peer never heard).
inline constexpr int kExitFailure = 1;
/// Bad command line or configuration: the message names the field and the expected form.
inline constexpr int kExitUsage = 2;
/// DDS set-up failure (including security) or no DDS peer within the timeout.
inline constexpr int kExitDds = 3;
/// Stopped by SIGINT/SIGTERM before the end (`teleop sim`, `teleop run`), 128 + SIGINT.
inline constexpr int kExitInterrupted = 130;

}  // namespace teleop
