// SPDX-License-Identifier: MIT
// Exits 0 when the installed headers give the single cart-pole's M(0) = [[m0 + m, m L/2], [m L/2, m L²/3]].
#include <cmath>

#include <ipend/ipend.hpp>

int main() {
  ipend::Description d;
  d.cart.mass = 1.0;
  d.links = {ipend::rod(0.1, 1.0)};
  const ipend::Model<double, 1> model(d);
  ipend::Data<double, 1> data(model);
  const Eigen::Matrix2d& M = ipend::crba(model, data, Eigen::Vector2d::Zero());
  const bool ok = std::abs(M(0, 0) - 1.1) < 1e-15 && std::abs(M(0, 1) - 0.05) < 1e-15 &&
                  std::abs(M(1, 1) - 0.1 / 3) < 1e-15;
  return ok ? 0 : 1;
}
