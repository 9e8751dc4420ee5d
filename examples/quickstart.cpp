// SPDX-License-Identifier: MIT
#include <iostream>

#include <ipend/ipend.hpp>

int main() {
  ipend::Description d;  // Bogdanov's double pendulum on a cart, top/cw frame
  d.cart.mass = 1.5;
  d.links = {ipend::rod(0.5, 0.5), ipend::rod(0.75, 0.75)};  // mass [kg], length [m]
  const ipend::Model<double> model(d);   // validates; throws ipend::InvalidArgument
  ipend::Data<double> data(model);       // workspace: no allocation after this line

  const Eigen::Vector3d q(0.0, 0.1, -0.05);  // x [m], θ1, θ2 [rad]; 0 = upright
  const Eigen::Vector3d v = Eigen::Vector3d::Zero();
  const Eigen::MatrixXd& M = ipend::mass_matrix(model, data, q);
  std::cout << "M =\n" << M << "\n";
  const Eigen::VectorXd& h = ipend::bias_forces(model, data, q, v);
  std::cout << "h = " << h.transpose() << "\n";
  const Eigen::VectorXd& qdd = ipend::forward_dynamics(model, data, q, v, 1.0);  // F = 1 N
  std::cout << "qdd = " << qdd.transpose() << "\n";
}
