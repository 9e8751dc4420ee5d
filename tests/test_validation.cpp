// SPDX-License-Identifier: MIT
// Bad input throws ipend::InvalidArgument naming the field and the value (docs/MODEL.md §7).
#include <limits>

#include "support.hpp"

using namespace ipend;
using namespace ipend::test;

namespace {

std::string error_of(const Description& d) {
  try {
    const Model<double> model(d);
  } catch (const InvalidArgument& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace

TEST_CASE("each non-physical field gives its own message") {
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  struct Case {
    std::function<void(Description&)> spoil;
    std::string message;
  };
  const std::vector<Case> cases = {
      {[](Description& d) { d.cart.mass = 0; }, "cart.mass: must be > 0, got 0"},
      {[](Description& d) { d.cart.mass = -1.5; }, "cart.mass: must be > 0, got -1.5"},
      {[&](Description& d) { d.cart.mass = nan; }, "cart.mass: must be > 0, got nan"},
      {[](Description& d) { d.cart.damping = -0.1; }, "cart.damping: must be >= 0, got -0.1"},
      {[&](Description& d) { d.gravity = inf; }, "gravity: must be >= 0, got inf"},
      {[](Description& d) { d.gravity = -9.81; }, "gravity: must be >= 0, got -9.81"},
      {[](Description& d) { d.links.clear(); }, "links: must hold at least 1 link, got 0"},
      {[](Description& d) { d.links[1].mass = -0.2; }, "links[1].mass: must be > 0, got -0.2"},
      {[](Description& d) { d.links[0].length = 0; }, "links[0].length: must be > 0, got 0"},
      {[](Description& d) { d.links[1].com = -0.1; }, "links[1].com: must be >= 0, got -0.1"},
      {[&](Description& d) { d.links[0].inertia = -inf; }, "links[0].inertia: must be >= 0, got -inf"},
      {[](Description& d) { d.links[1].damping = -0.01; }, "links[1].damping: must be >= 0, got -0.01"},
      {[](Description& d) {
         d.links[1].weight.shape = Shape::point;
         d.links[1].weight.mass = -0.25;
       },
       "links[1].weight.mass: must be >= 0, got -0.25"},
      {[](Description& d) {
         d.links[1].weight.shape = Shape::point;
         d.links[1].weight.mass = 0.25;
         d.links[1].weight.position = -0.5;
       },
       "links[1].weight.position: must be >= 0, got -0.5"},
      {[](Description& d) {
         d.links[0].weight.shape = Shape::sphere;
         d.links[0].weight.mass = 0.25;
         d.links[0].weight.radius = -0.05;
       },
       "links[0].weight.radius: must be >= 0, got -0.05"},
      {[&](Description& d) {
         d.links[0].weight.shape = Shape::cylinder;
         d.links[0].weight.mass = 0.25;
         d.links[0].weight.radius = 0.05;
         d.links[0].weight.height = nan;
       },
       "links[0].weight.height: must be >= 0, got nan"},
      {[](Description& d) {
         d.links[1].weight.shape = Shape::ring;
         d.links[1].weight.mass = 0.25;
         d.links[1].weight.inner_radius = 0.07;
         d.links[1].weight.outer_radius = 0.06;
       },
       "links[1].weight.inner_radius: must be <= outer_radius (0.06), got 0.07"},
      {[](Description& d) {
         d.links[1].weight.shape = Shape::custom;
         d.links[1].weight.mass = 0.25;
         d.links[1].weight.inertia = -1e-3;
       },
       "links[1].weight.inertia: must be >= 0, got -0.001"},
      {[](Description& d) {
         d.links[1].weight.shape = Shape::custom;
         d.links[1].weight.mass = 0.0;
         d.links[1].weight.inertia = 1e-3;
       },
       "links[1].weight.inertia: must be 0 for a weight of mass 0, got 0.001"},
      {[](Description& d) {
         d.links[0].com = 0.0;
         d.links[0].inertia = 0.0;
       },
       "links[0]: has no moment of inertia about its pivot (com 0 and inertia 0): its angle has no dynamics"},
  };
  for (const Case& c : cases) {
    Description d = bogdanov();
    c.spoil(d);
    CHECK(error_of(d) == c.message);
  }
  CHECK(error_of(bogdanov()) == "no error");
}

TEST_CASE("a compile-time link count rejects another number of links") {
  using Model3 = Model<double, 3>;
  CHECK_THROWS_WITH_AS(Model3{bogdanov()}, "links: this Model is built for 3 links, got 2", InvalidArgument);
}

TEST_CASE("algorithms reject wrong sizes and non-finite numbers by name") {
  const Model<double> model(bogdanov());
  Data<double> data(model);
  const Eigen::Vector3d q(0, 0.1, 0.2), v(0, 0, 0);
  CHECK_THROWS_WITH_AS(crba(model, data, Eigen::Vector2d(0, 0)), "q: expected 3 entries, got 2", InvalidArgument);
  CHECK_THROWS_WITH_AS(bias_forces(model, data, q, Eigen::Vector4d::Zero()), "v: expected 3 entries, got 4",
                       InvalidArgument);
  CHECK_THROWS_WITH_AS(crba(model, data, Eigen::Vector3d(0, std::nan(""), 0)), "q[1]: must be finite, got nan",
                       InvalidArgument);
  CHECK_THROWS_WITH_AS(rnea(model, data, q, v, Eigen::Vector3d(0, 0, HUGE_VAL)), "qdd[2]: must be finite, got inf",
                       InvalidArgument);
  CHECK_THROWS_WITH_AS(forward_dynamics(model, data, q, v, std::nan("")), "u: must be finite, got nan",
                       InvalidArgument);
  CHECK_THROWS_WITH_AS(parse_reference("up", "frame.reference"),
                       "frame.reference: unknown value 'up' (expected one of top, right, bottom, left)",
                       InvalidArgument);
  CHECK_THROWS_WITH_AS(parse_shape("cube", "links[0].weight.shape"),
                       "links[0].weight.shape: unknown value 'cube' (expected one of none, point, sphere, "
                       "cylinder, ring, custom)",
                       InvalidArgument);
}
