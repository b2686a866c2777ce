#pragma once

// The two types this example adds to teleop, and the function that registers them.

#include <teleop/config/registry.hpp>

namespace custom {

/// Registers the controller type "spring" and the delay type "triangle" into r.
void register_types(teleop::config::Registry& r);

/// "spring": a plain spring coupling, no velocity coupling, no force terms, no FLS,
///   τ = k (q_j^d − q) − b q̇ + G(q)
/// with k = controller.spring.stiffness (N·m/rad, default controller.kb) and
/// b = controller.spring.damping (N·m·s/rad, default controller.B).
teleop::config::ControllerEntry spring_controller();

/// "triangle": d(t) rising linearly from `low` to `high` (s) over half a `period` (s) and
/// back, |ḋ| = 2 (high − low) / period < 1 (the channel's release rule).
teleop::config::DelayEntry triangle_delay();

}  // namespace custom
