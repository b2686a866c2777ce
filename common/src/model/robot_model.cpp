#include "teleop/model/robot_model.hpp"

namespace teleop::model {

Vector RobotModel::gravity_at(const Vector& q) {
  Vector g(dof());
  update(q, Vector::Zero(dof()));
  gravity(g);
  return g;
}

Vector3 RobotModel::forward_kinematics(const Vector& q) {
  update(q, Vector::Zero(dof()));
  return ee_position();
}

Jacobian RobotModel::jacobian(const Vector& q) {
  update(q, Vector::Zero(dof()));
  Jacobian j(3, dof());
  Vector col(dof());
  for (int r = 0; r < 3; ++r) {
    jacobian_transpose_times(Vector3::Unit(r), col);
    j.row(r) = col.transpose();
  }
  return j;
}

Vector RobotModel::forward_dynamics_at(const Vector& q, const Vector& qd, const Vector& tau) {
  Vector qdd(dof());
  update(q, qd);
  forward_dynamics(tau, qdd);
  return qdd;
}

double RobotModel::kinetic_energy(const Vector& q, const Vector& qd) const {
  return 0.5 * qd.dot(mass_matrix(q) * qd);
}

}  // namespace teleop::model
