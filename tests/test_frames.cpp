// SPDX-License-Identifier: MIT
// The eight frames (and relative angles) describe one physics (docs/MODEL.md §2): a state mapped
// from top/cw to any frame by φ = φ_ref + s θ gives accelerations that map by the same rule.
#include "support.hpp"

using namespace ipend;
using namespace ipend::test;

namespace {

double phi_ref(Reference r) { return quarter_turns(r) * M_PI / 2; }
double sgn(Direction d) { return d == Direction::cw ? 1.0 : -1.0; }

/// Absolute clockwise angles φ (with x first) of user coordinates in frame f.
Eigen::VectorXd to_phi(const Eigen::VectorXd& q, const Frame& f, Angles a, bool offset) {
  Eigen::VectorXd p = q;
  for (Eigen::Index i = 1; i < q.size(); ++i) {
    const double base = (a == Angles::absolute || i == 1) ? (offset ? phi_ref(f.reference) : 0.0) : p(i - 1);
    p(i) = base + sgn(f.direction) * q(i);
  }
  return p;
}

/// Inverse of to_phi.
Eigen::VectorXd from_phi(const Eigen::VectorXd& p, const Frame& f, Angles a, bool offset) {
  Eigen::VectorXd q = p;
  for (Eigen::Index i = 1; i < p.size(); ++i) {
    const double base = (a == Angles::absolute || i == 1) ? (offset ? phi_ref(f.reference) : 0.0) : p(i - 1);
    q(i) = sgn(f.direction) * (p(i) - base);
  }
  return q;
}

}  // namespace

TEST_CASE_TEMPLATE("eight frames and both angle conventions: accelerations map by docs/MODEL.md §2", Scalar, double,
                   long double) {
  std::mt19937 rng(51);
  Description base = chain(4, 51);
  base.links[3].weight.shape = Shape::ring;
  base.links[3].weight.mass = 0.2;
  base.links[3].weight.inner_radius = 0.03;
  base.links[3].weight.outer_radius = 0.05;
  const Model<Scalar> reference(base);
  Data<Scalar> rdata(reference);
  double worst_seen = 0;
  for (int k = 0; k < 10; ++k) {
    const Eigen::VectorXd q0 = random_vector(5, 3.0, rng), v0 = random_vector(5, 2.0, rng);
    const double F = 1.5 * k - 5;
    const Eigen::VectorXd qdd0 = forward_dynamics(reference, rdata, as<Scalar>(q0), as<Scalar>(v0), Scalar(F)).template cast<double>();
    const Frame top_cw{};
    const Eigen::VectorXd phi = to_phi(q0, top_cw, Angles::absolute, true);
    const Eigen::VectorXd dphi = to_phi(v0, top_cw, Angles::absolute, false);
    const Eigen::VectorXd ddphi = to_phi(qdd0, top_cw, Angles::absolute, false);
    for (const Frame& f : all_frames())
      for (Angles a : {Angles::absolute, Angles::relative}) {
        Description d = base;
        d.frame = f;
        d.angles = a;
        const Model<Scalar> model(d);
        Data<Scalar> data(model);
        const Eigen::VectorXd q = from_phi(phi, f, a, true), v = from_phi(dphi, f, a, false);
        const Eigen::VectorXd qdd = forward_dynamics(model, data, as<Scalar>(q), as<Scalar>(v), Scalar(F)).template cast<double>();
        const Eigen::VectorXd expected = from_phi(ddphi, f, a, false);
        INFO("frame " << name(f) << ", angles " << to_string(a));
        worst_seen = std::max(worst_seen, (qdd - expected).cwiseAbs().maxCoeff());
        IPEND_CHECK_CLOSE(qdd, expected, 1e-11, 1e-11);
        CHECK(close(value_of(kinetic_energy(model, data, as<Scalar>(q), as<Scalar>(v))),
                    value_of(kinetic_energy(reference, rdata, as<Scalar>(q0), as<Scalar>(v0))), 1e-12, 1e-12));
        CHECK(close(value_of(potential_energy(model, data, as<Scalar>(q))),
                    value_of(potential_energy(reference, rdata, as<Scalar>(q0))), 1e-12, 1e-12));
      }
  }
  MESSAGE("largest |q̈ − mapped q̈| over 16 frame/angle variants: " << worst_seen);
}

TEST_CASE("upright and downward in each frame are equilibria at the angles docs/MODEL.md §2 gives") {
  // bottom/cw: upright θ = π, downward 0; right/ccw: upright θ = π/2 (docs/MODEL.md §2 and §6).
  struct Case {
    Frame f;
    double upright, downward;
  };
  for (const Case& c : {Case{{Reference::top, Direction::cw}, 0.0, M_PI},
                        Case{{Reference::bottom, Direction::cw}, M_PI, 0.0},
                        Case{{Reference::right, Direction::ccw}, M_PI / 2, -M_PI / 2},
                        Case{{Reference::left, Direction::cw}, M_PI / 2, -M_PI / 2}}) {
    Description d = chain(3, 9);
    d.frame = c.f;
    const Model<double> model(d);
    Data<double> data(model);
    for (double angle : {c.upright, c.downward}) {
      const Eigen::Vector4d q(0.3, angle, angle, angle);
      CHECK(gravity_forces(model, data, q).cwiseAbs().maxCoeff() < 1e-14);
      positions(model, data, q);
      const double tip_y = data.pivots(1, 3);
      CHECK(close(tip_y, angle == c.upright ? d.links[0].length + d.links[1].length + d.links[2].length
                                            : -(d.links[0].length + d.links[1].length + d.links[2].length),
                  1e-14, 1e-14));
    }
  }
}
