#pragma once

// The bounds a scenario is held to when it is read (docs/config.md, "Ranges"). They keep
// everything a configuration makes a program allocate or loop over finite and small enough
// to check at parse time: the number of ticks, the delay lines and channel queues sized by
// the largest delay, the FLS rule base, the OU path. Each is far beyond any real setup.

namespace teleop::config::limits {

/// The longest run (s): one day.
inline constexpr double kMaxDuration = 86400.0;
/// Control periods (s): 10 µs (100 kHz) to 1 s.
inline constexpr double kMinPeriod = 1e-5;
inline constexpr double kMaxPeriod = 1.0;
/// Ticks per run, K = round(duration / control_period): `teleop sim` keeps one log row per
/// tick in memory (27 doubles with two joints), so 10⁷ ticks (2.8 h at 1 kHz) is 2.2 GB.
inline constexpr long kMaxTicks = 10'000'000;
/// RK4 sub-steps per tick.
inline constexpr long kMaxSubsteps = 1000;
/// Joints per arm: the wire's sequence bound (idl/teleop.idl, sequence<double, 32>).
inline constexpr int kMaxJoints = 32;
/// Bytes of a URDF arm's joint names and base_link: the device boundary carries them in fixed
/// arrays (transport::kMaxNameBytes, docs/devices.md "Types").
inline constexpr unsigned kMaxNameBytes = 63;
/// The largest one-way delay any profile may produce (s). Delay lines and the channel's
/// queues hold max_delay / control_period samples. The Moon is 1.3 s away.
inline constexpr double kMaxDelay = 10.0;
/// Sine terms of a `sines` delay profile.
inline constexpr long kMaxSineTerms = 64;
/// Angular rates (rad/s) of references and delay sines: 10 kHz.
inline constexpr double kMaxOmega = 2.0 * 3.141592653589793 * 1e4;
/// The OU profile's grid step (s): its path is a Brownian bridge of log2(horizon / dt)
/// levels, so dt is bounded below for accuracy, not for memory.
inline constexpr double kMinOuDt = 1e-6;
/// Fuzzy sets per FLS input: sets² rules per joint.
inline constexpr long kMaxFlsSets = 50;
/// Masses (kg), inertias (kg·m²), link lengths (m), joint angles (rad).
inline constexpr double kMaxMass = 1e4;
inline constexpr double kMaxInertia = 1e4;
inline constexpr double kMaxLength = 100.0;
inline constexpr double kMaxAngle = 100.0;
/// Gains: stiffness-like (N·m/rad, N/m) and damping-like (N·m·s/rad, N·s/m).
inline constexpr double kMaxGain = 1e9;
/// Actuator limits: joint torques (N·m, robot.max_torque) and the leader's rendered force
/// (N, robot.max_force).
inline constexpr double kMaxActuatorLimit = 1e6;
/// Times of the runtime's watchdog, re-arm and clock-offset bounds (s).
inline constexpr double kMaxRuntimeTime = 60.0;

}  // namespace teleop::config::limits
