#pragma once

// The two environment energies of docs/simulation.md §4, as the follower sees them: E_follower
// from its own end effector against the wall, E_leader from the leader's state as
// received at the follower, put through the leader's kinematics against the same wall.
// The batch simulator and teleop-follower share this code so both compute the same
// numbers.

#include <memory>

#include "teleop/env/environment.hpp"
#include "teleop/model/robot_model.hpp"
#include "teleop/sim/metrics.hpp"

namespace teleop::sim {

class EnergyMonitor {
 public:
  EnergyMonitor(std::unique_ptr<model::RobotModel> leader_kinematics, const env::Environment& wall)
      : leader_kin_(std::move(leader_kinematics)), wall_(wall) {}

  /// Tick k: the follower's robot (its state at the tick), its true contact force (N),
  /// and the leader's q, q̇ as received. Afterwards e_follower()/e_leader() still hold
  /// E(t_k) = h Σ_{j<k} P(t_j); advance() adds this tick's power.
  void observe(model::RobotModel& follower, const Eigen::VectorXd& qf, const Eigen::VectorXd& dqf,
               double follower_true_force, const Eigen::VectorXd& ql_rx,
               const Eigen::VectorXd& dql_rx) noexcept {
    follower.update(qf, dqf);
    double p, pd;
    wall_.penetration(follower.ee_position(), follower.ee_velocity(), p, pd);
    power_f_ = pd * follower_true_force;
    leader_kin_->update(ql_rx, dql_rx);
    const model::Vector3 xl = leader_kin_->ee_position(), vl = leader_kin_->ee_velocity();
    wall_.penetration(xl, vl, p, pd);
    power_l_ = pd * wall_.force(xl, vl);
  }
  void advance(double h) noexcept {
    e_follower_.add(power_f_, h);
    e_leader_.add(power_l_, h);
  }
  double e_follower() const noexcept { return e_follower_.value(); }
  double e_leader() const noexcept { return e_leader_.value(); }

 private:
  std::unique_ptr<model::RobotModel> leader_kin_;
  const env::Environment& wall_;
  EnergyIntegrator e_follower_, e_leader_;
  double power_f_ = 0.0, power_l_ = 0.0;
};

}  // namespace teleop::sim
