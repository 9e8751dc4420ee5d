// SPDX-License-Identifier: MIT
// The compile-time probe: the core header and one forward-dynamics call (bench/run.sh times it).
#include <ipend/ipend.hpp>

Eigen::VectorXd probe(const ipend::Description& d, const Eigen::VectorXd& q,
                      const Eigen::VectorXd& v, double force) {
  const ipend::Model<double> model(d);
  ipend::Data<double> data(model);
  return ipend::forward_dynamics(model, data, q, v, force);
}
