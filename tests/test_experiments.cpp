// SPDX-License-Identifier: MIT
// The paper's open-loop experiments (docs/MODEL.md §9) checked against the physics the paper reports,
// not against numbers of our own: settling at the downward equilibrium, the simplified model's
// cart ignoring the links, weights changing the motion slightly, frames changing only numbers.
#include <doctest/doctest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <ipend/integration/simulate.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "../examples/paper_experiments.hpp"
#include "support.hpp"

using namespace ipend;

namespace {

const double pi = EIGEN_PI;

/// x wrapped into [−π, π].
double wrap(double x) { return std::remainder(x, 2 * pi); }

/// Energy above the downward equilibrium, E − V_down, V_down = −g Σ_i (first moments + masses
/// of the links below), computed from the model's parameters by hand: for each link, the CoG
/// (and weight) hangs at −(Σ_{k<i} L_k + c_i).
double energy_above_down(const Description& d, double E) {
  double V = 0, depth = 0;
  for (const LinkSpec& l : d.links) {
    const double c = l.com.value_or(0.5 * l.length);
    V -= l.mass * (depth + c);
    if (l.weight.shape != Shape::none)
      V -= l.weight.mass * (depth + l.weight.position.value_or(l.length));
    depth += l.length;
  }
  return E - d.gravity * V;
}

/// Checks that after the push E never grows (dE/dt = −2D ≤ 0, docs/MODEL.md §4) and that by t_end the
/// energy above the downward equilibrium is below `fraction` of its value at t = 0, every angle
/// within `angle_tol` of straight down (mod 2π) over the last 2 s.
void check_settles_down(const Description& d, const RecordedRun& tr, double fraction,
                        double angle_tol) {
  const std::size_t n = d.links.size();
  for (std::size_t k = 1; k < tr.size(); ++k)
    if (tr.t[k - 1] >= 0.1) REQUIRE(tr.energy(k) <= tr.energy(k - 1) + 1e-10);
  const double e0 = energy_above_down(d, tr.energy(0)),
               e1 = energy_above_down(d, tr.energy(tr.size() - 1));
  MESSAGE("energy above the downward equilibrium: " << e0 << " J at t = 0, " << e1
                                                    << " J at t = " << tr.t.back());
  CHECK(e1 >= -1e-12);
  CHECK(e1 <= fraction * e0);
  double worst = 0;
  for (std::size_t k = 0; k < tr.size(); ++k)
    if (tr.t[k] >= tr.t.back() - 2.0)
      for (std::size_t i = 1; i <= n; ++i)
        worst = std::max(worst, std::abs(wrap(tr.z[k](static_cast<Eigen::Index>(i)) - pi)));
  MESSAGE("largest |angle - down| over the last 2 s: " << worst << " rad");
  CHECK(worst <= angle_tol);
}

/// RMS over the samples of the cart and wrapped angle differences between two runs.
double distance(const RecordedRun& a, const RecordedRun& b) {
  REQUIRE(a.size() == b.size());
  double s = 0;
  const Eigen::Index nq = a.z[0].size() / 2;
  for (std::size_t k = 0; k < a.size(); ++k)
    for (Eigen::Index i = 0; i < nq; ++i) {
      const double d = i == 0 ? a.z[k](0) - b.z[k](0) : wrap(a.z[k](i) - b.z[k](i));
      s += d * d;
    }
  return std::sqrt(s / static_cast<double>(a.size()));
}

}  // namespace

TEST_CASE("figure 5: the complete single pendulum falls and settles at the downward equilibrium") {
  const paper::Figure f = paper::figure5();
  const RecordedRun tr = paper::run(f, f.variants[0]);
  REQUIRE(tr.t.back() == 20.0);
  // Criterion: energy above "down" under 0.1 % of its start value after 20 s, angle within
  // 0.05 rad of down over the last 2 s, the cart at rest to 1 cm/s.
  check_settles_down(f.variants[0].model, tr, 1e-3, 0.05);
  CHECK(std::abs(tr.z.back()(2)) < 0.01);
}

TEST_CASE(
    "figure 5: in the simplified model the cart ignores the link and the link keeps its energy") {
  const paper::Figure f = paper::figure5();
  const Description& d = f.variants[1].model;
  REQUIRE(d.simplified);
  const RecordedRun tr = paper::run(f, f.variants[1]);
  // x = ∬ F / (m0 + m1): ½ a t² during the push, then uniform motion at a·0.1 s.
  const double a = 0.2 / (0.5 + 0.2);
  for (std::size_t k = 0; k < tr.size(); ++k) {
    const double t = tr.t[k], tau = std::min(t, 0.1);
    CHECK(std::abs(tr.z[k](0) - (0.5 * a * tau * tau + a * 0.1 * (t - tau))) < 1e-10);
  }
  // After the push the cart is an inertial frame; there the frictionless link's mechanical
  // energy T(θ, θ̇ with ẋ = 0) + V is constant.
  const Model<double> model(d);
  Data<double> data(model);
  std::vector<double> E;
  for (std::size_t k = 0; k < tr.size(); ++k) {
    if (tr.t[k] < 0.1) continue;
    Eigen::VectorXd q = tr.z[k].head(2), v = tr.z[k].tail(2);
    v(0) = 0.0;
    E.push_back(kinetic_energy(model, data, q, v) + potential_energy(model, data, q));
  }
  const auto [lo, hi] = std::minmax_element(E.begin(), E.end());
  MESSAGE("link energy in the cart frame after the push: " << *lo << " .. " << *hi << " J");
  CHECK(*hi - *lo < 1e-8 * std::abs(E.front()));
  // The push did work on the link (in the cart frame): it now exceeds the upright potential
  // m1 g L1/2 and the link turns over and over, as no friction stops it.
  CHECK(E.front() > 0.2 * 9.81 * 0.25);
}

TEST_CASE(
    "figure 6: every weight variant settles down - weights differ from each other less than from none") {
  const paper::Figure f = paper::figure6();
  std::vector<RecordedRun> runs;
  for (const paper::Variant& v : f.variants) {
    CAPTURE(v.name);
    runs.push_back(paper::run(f, v));
    // Criterion after 30 s: energy above down under 1 %, angles within 0.15 rad of down.
    check_settles_down(v.model, runs.back(), 1e-2, 0.15);
  }
  REQUIRE(f.variants[0].name == "none");
  double between_weights = 0, to_none = 1e300;
  for (std::size_t i = 1; i < runs.size(); ++i) {
    to_none = std::min(to_none, distance(runs[i], runs[0]));
    for (std::size_t j = i + 1; j < runs.size(); ++j)
      between_weights = std::max(between_weights, distance(runs[i], runs[j]));
  }
  MESSAGE("RMS distance: largest between two weights " << between_weights
                                                       << ", smallest weight to none " << to_none);
  CHECK(between_weights < to_none);
}

TEST_CASE("figure 7: the reference position changes the angles by phi_ref only - never x") {
  const paper::Figure f = paper::figure7();
  // φ_ref per reference, docs/MODEL.md §2 table; direction cw (s = +1): φ = φ_ref + θ.
  const std::vector<std::pair<std::string, double>> phi_ref = {
      {"top", 0.0}, {"left", -pi / 2}, {"bottom", pi}, {"right", pi / 2}};
  REQUIRE(f.variants.size() == phi_ref.size());
  const RecordedRun top = paper::run(f, f.variants[0]);
  for (std::size_t r = 0; r < f.variants.size(); ++r) {
    CAPTURE(f.variants[r].name);
    REQUIRE(f.variants[r].name == phi_ref[r].first);
    const RecordedRun tr = r == 0 ? top : paper::run(f, f.variants[r]);
    REQUIRE(tr.size() == top.size());
    double dx = 0, dphi = 0, drate = 0;
    for (std::size_t k = 0; k < tr.size(); ++k) {
      dx = std::max(dx, std::abs(tr.z[k](0) - top.z[k](0)));
      dphi = std::max(dphi, std::abs(wrap(phi_ref[r].second + tr.z[k](1) - top.z[k](1))));
      drate = std::max(drate, std::abs(tr.z[k](3) - top.z[k](3)));
    }
    MESSAGE("largest differences: x " << dx << " m, phi " << dphi << " rad, theta_dot " << drate);
    CHECK(dx < 1e-8);
    CHECK(dphi < 1e-8);
    CHECK(drate < 1e-8);
  }
}

TEST_CASE("figure 8: counting angles ccw mirrors them - x stays the same") {
  const paper::Figure f = paper::figure8();
  REQUIRE(f.variants.size() == 2);
  const RecordedRun cw = paper::run(f, f.variants[0]), ccw = paper::run(f, f.variants[1]);
  REQUIRE(cw.size() == ccw.size());
  double dx = 0, dtheta = 0;
  for (std::size_t k = 0; k < cw.size(); ++k) {
    dx = std::max(dx, std::abs(cw.z[k](0) - ccw.z[k](0)));
    // φ = s θ with φ_ref = 0: θ_ccw = −θ_cw for both links, and so for the rates.
    for (int i : {1, 2, 4, 5}) dtheta = std::max(dtheta, std::abs(ccw.z[k](i) + cw.z[k](i)));
  }
  MESSAGE("largest differences: x " << dx << " m, mirrored angles and rates " << dtheta);
  CHECK(dx < 1e-8);
  CHECK(dtheta < 1e-8);
}

TEST_CASE(
    "experiments: the figure programs' CSV files - one per variant - with header and every sample") {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                    ("ipend_test_experiments_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const paper::Figure f = paper::figure5();
  std::ostringstream log;
  paper::write_figure(f, dir.string(), log);
  for (const paper::Variant& v : f.variants) {
    std::ifstream in(dir / (f.id + "_" + v.name + ".csv"));
    REQUIRE(in.good());
    std::string line;
    std::getline(in, line);
    CHECK(line == "t,x,theta1,x_dot,theta1_dot,force,kinetic,potential");
    std::size_t rows = 0;
    while (std::getline(in, line)) ++rows;
    CHECK(rows == 2001);
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("experiments: the model files the figures read hold docs/MODEL.md section 9's parameters") {
  const std::vector<std::pair<std::string, Description>> sets = {
      {"single", paper::single_pendulum()},
      {"double", paper::double_pendulum()},
      {"double_sphere", paper::double_pendulum(Shape::sphere)},
      {"double_cylinder", paper::double_pendulum(Shape::cylinder)},
      {"double_ring", paper::double_pendulum(Shape::ring)}};
  for (const std::pair<std::string, Description>& set : sets) {
    const std::string& name = set.first;  // CAPTURE cannot capture a structured binding in C++17
    CAPTURE(name);
    const Model<double> file(paper::model_file(name)), spec(set.second);
    REQUIRE(file.nv() == spec.nv());
    IPEND_CHECK_CLOSE(file.mass(), spec.mass(), 1e-15, 1e-15);
    IPEND_CHECK_CLOSE(file.first_moment(), spec.first_moment(), 1e-15, 1e-15);
    IPEND_CHECK_CLOSE(file.pivot_inertia(), spec.pivot_inertia(), 1e-15, 1e-15);
    IPEND_CHECK_CLOSE(file.length(), spec.length(), 1e-15, 1e-15);
    IPEND_CHECK_CLOSE(file.damping(), spec.damping(), 1e-15, 1e-15);
    CHECK(file.gravity() == 9.81);
    CHECK(file.quarter() == 0);
    CHECK(file.sign() == 1.0);
    CHECK_FALSE(file.simplified());
  }
}
