// SPDX-License-Identifier: MIT
// Power balance d(T + V)/dt = F ẋ − 2D (docs/MODEL.md §4) at random states, with T, V and D from the
// independent Lagrangian and q̈ from the library's forward dynamics (the closed form for n ≤ 2,
// aba), for n = 1, 2, 3, 8, every frame, weight shape, friction and angle option, both inputs.
#include "lagrangian.hpp"
#include "support.hpp"

using namespace ipend;
using namespace ipend::test;

namespace {

std::vector<WeightSpec> all_weights() {
  std::vector<WeightSpec> ws(7);
  ws[0].shape = Shape::none;
  ws[1].shape = Shape::point;
  ws[1].mass = 0.3;
  ws[1].position = 0.2;
  ws[2].shape = Shape::sphere;
  ws[2].mass = 0.25;
  ws[2].radius = 0.05;
  ws[3].shape = Shape::cylinder;
  ws[3].mass = 0.25;
  ws[3].radius = 0.05;
  ws[3].height = 0.1;
  ws[4] = ws[3];
  ws[4].axis = Axis::along;
  ws[5].shape = Shape::ring;
  ws[5].mass = 0.25;
  ws[5].inner_radius = 0.04;
  ws[5].outer_radius = 0.06;
  ws[6].shape = Shape::custom;
  ws[6].mass = 0.4;
  ws[6].inertia = 0.002;
  ws[6].position = 0.7;
  return ws;
}

}  // namespace

TEST_CASE(
    "power balance d(T+V)/dt = F xdot - 2D for every n frame weight friction angles and input") {
  // n = 1 and 2 run the closed form (forward_dynamics' default there, and called directly) and
  // aba; n = 3 and 8 run forward_dynamics (aba).
  std::mt19937 rng(41);
  double worst_seen = 0;
  int models = 0;
  for (int n : {1, 2, 3, 8})
    for (const Frame& frame : all_frames())
      for (Angles angles : {Angles::absolute, Angles::relative})
        for (Friction friction : {Friction::relative, Friction::absolute})
          for (const WeightSpec& w : all_weights())
            for (Input input : {Input::force, Input::acceleration}) {
              Description d = chain(n, 7);
              d.frame = frame;
              d.angles = angles;
              d.friction = friction;
              d.input = input;
              d.links[std::min(1, n - 1)].weight = w;
              const Model<double> model(d);
              Data<double> data(model);
              const Lagrangian<AD> lag{d};
              const int nv = model.nv();
              ++models;
              for (int k = 0; k < 2; ++k) {
                const Eigen::VectorXd q = random_vector(nv, 3.0, rng),
                                      v = random_vector(nv, 2.0, rng);
                const double u = 2.0 * (k - 0.5);
                Eigen::Matrix<AD, Eigen::Dynamic, 1> qs(nv), vs(nv);
                for (int i = 0; i < nv; ++i) {
                  qs(i) = AD(q(i), 2 * nv, i);
                  vs(i) = AD(v(i), 2 * nv, nv + i);
                }
                AD T, V;
                lag.energies(qs, vs, T, V);
                const Eigen::VectorXd grad = (T + V).derivatives();
                const double D = Lagrangian<double>{d}.dissipation(q, v);
                const auto check = [&](const char* algorithm, const Eigen::VectorXd& qdd) {
                  const double dEdt = grad.head(nv).dot(v) + grad.tail(nv).dot(qdd);
                  const double expected = data.force * v(0) - 2 * D;
                  const double scale = grad.cwiseAbs().dot(
                      (Eigen::VectorXd(2 * nv) << v, qdd).finished().cwiseAbs());
                  worst_seen = std::max(worst_seen, std::abs(dEdt - expected) / scale);
                  const std::string where =
                      std::string(algorithm) + ", n = " + std::to_string(n) + ", frame " +
                      name(frame) + ", " + to_string(angles) + " angles, " + to_string(friction) +
                      " friction, weight " + to_string(w.shape) + ", input " + to_string(input);
                  INFO(where);
                  CHECK(std::abs(dEdt - expected) <= 1e-12 * scale);
                };
                check("forward_dynamics", forward_dynamics(model, data, q, v, u));
                if (n <= closed_form_max_links) {
                  check("closed_form_dynamics", closed_form_dynamics(model, data, q, v, u));
                  check("aba", aba(model, data, q, v, u));
                }
              }
            }
  CHECK(models == 4 * 8 * 2 * 2 * 7 * 2);
  MESSAGE(models << " models; largest |dE/dt − (F ẋ − 2D)| / Σ|terms|: " << worst_seen);
}

TEST_CASE("the simplified model is not energy-consistent - the complete one is") {
  // A guard that the power-balance test can fail: with the cart row decoupled (docs/MODEL.md §5) the
  // balance breaks at a generic state.
  Description d = chain(2, 3);
  d.simplified = true;
  const Model<double> model(d);
  Data<double> data(model);
  const Eigen::Vector3d q(0.1, 0.4, -0.3), v(0.5, 1.0, -0.7);
  const Eigen::VectorXd qdd = forward_dynamics(model, data, q, v, 1.0);
  const Lagrangian<AD> lag{d};
  Eigen::Matrix<AD, Eigen::Dynamic, 1> qs(3), vs(3);
  for (int i = 0; i < 3; ++i) {
    qs(i) = AD(q(i), 6, i);
    vs(i) = AD(v(i), 6, 3 + i);
  }
  AD T, V;
  lag.energies(qs, vs, T, V);
  const Eigen::VectorXd grad = (T + V).derivatives();
  const double dEdt = grad.head(3).dot(v) + grad.tail(3).dot(qdd);
  CHECK(std::abs(dEdt - 1.0 * v(0)) > 1e-3);
}
