// SPDX-License-Identifier: MIT
#pragma once
// Shared test support: scalar types, a tolerance comparator, reference models, random states.

#include <doctest/doctest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <ipend/ipend.hpp>
#include <random>
#include <sstream>
#include <string>
#include <type_traits>

#include <unsupported/Eigen/AutoDiff>

namespace ipend::test {

/// Ends the current test case as skipped (tests/main.cpp): CTest reports it as not run. For a
/// dependency that was not found at configure time; IPEND_REQUIRE_ALL_TESTS makes that an error.
void skip_test(const std::string& why);

/// A fresh path in the temporary folder, unique to this process and call: concurrent test runs
/// (ctest -j, two builds) never share a file.
inline std::string temp_path(const std::string& name) {
  static int counter = 0;
  return (std::filesystem::temp_directory_path() /
          ("ipend_test_" + std::to_string(getpid()) + "_" + std::to_string(++counter) + "_" + name))
      .string();
}

using AD = Eigen::AutoDiffScalar<Eigen::VectorXd>;

/// 1 in a build under AddressSanitizer (GCC's __SANITIZE_ADDRESS__, Clang's __has_feature).
#if !defined(__SANITIZE_ADDRESS__) && !defined(__has_feature)
#define IPEND_UNDER_ASAN 0
#elif defined(__SANITIZE_ADDRESS__)
#define IPEND_UNDER_ASAN 1
#elif __has_feature(address_sanitizer)
#define IPEND_UNDER_ASAN 1
#else
#define IPEND_UNDER_ASAN 0
#endif

/// The scalar types every algorithm must work with.
#define IPEND_SCALARS double, float, long double, ::ipend::test::AD

/// Per-type tolerance: a few hundred ulps of the type, but autodiff computes in double.
template <typename Scalar>
double tolerance() {
  if constexpr (std::is_same_v<Scalar, float>)
    return 2e-4;
  else
    return 1e-10;
}

/// |a − b| ≤ atol + rtol·max(|a|, |b|).
inline bool close(double a, double b, double atol, double rtol) {
  return std::abs(a - b) <= atol + rtol * std::max(std::abs(a), std::abs(b));
}

/// Largest |a − b| / (atol/rtol + max(|a|,|b|)) over all entries, to report and compare with 1.
template <typename A, typename B>
double worst(const Eigen::MatrixBase<A>& a, const Eigen::MatrixBase<B>& b, double atol,
             double rtol) {
  REQUIRE(a.rows() == b.rows());
  REQUIRE(a.cols() == b.cols());
  double w = 0;
  for (Eigen::Index i = 0; i < a.rows(); ++i)
    for (Eigen::Index j = 0; j < a.cols(); ++j) {
      const double x = value_of(a(i, j)), y = value_of(b(i, j));
      const double err = std::abs(x - y) / (atol + rtol * std::max(std::abs(x), std::abs(y)));
      w = std::max(w, std::isnan(err) ? 1e300 : err);
    }
  return w;
}

/// Checks every entry of a against b with an absolute + relative tolerance.
#define IPEND_CHECK_CLOSE(a, b, atol, rtol)                                 \
  do {                                                                      \
    const double ipend_w_ = ::ipend::test::worst((a), (b), (atol), (rtol)); \
    INFO("worst scaled error " << ipend_w_ << " of " #a " vs " #b);         \
    CHECK(ipend_w_ <= 1.0);                                                 \
  } while (0)

using ipend::rod;

/// Bogdanov's double pendulum on a cart (docs/MODEL.md §8): m0 1.5, m1 0.5, m2 0.75, L1 0.5, L2 0.75.
inline Description bogdanov() {
  Description d;
  d.cart.mass = 1.5;
  d.links = {rod(0.5, 0.5), rod(0.75, 0.75)};
  return d;
}

/// A varied n-link chain: non-uniform masses, lengths, CoGs, inertias and damping.
inline Description chain(int n, unsigned seed = 1) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.5, 1.5);
  Description d;
  d.cart.mass = 2.0 * u(rng);
  d.cart.damping = 0.3 * u(rng);
  for (int i = 0; i < n; ++i) {
    LinkSpec l = rod(0.3 * u(rng), 0.4 * u(rng), 0.02 * u(rng));
    l.com = l.length * 0.5 * u(rng);
    l.inertia = l.mass * l.length * l.length / 12.0 * u(rng);
    d.links.push_back(l);
  }
  return d;
}

/// Random vector with entries in [−a, a].
template <typename Scalar = double>
Eigen::Matrix<Scalar, Eigen::Dynamic, 1> random_vector(int size, double a, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-a, a);
  Eigen::Matrix<Scalar, Eigen::Dynamic, 1> v(size);
  for (int i = 0; i < size; ++i) v(i) = Scalar(u(rng));
  return v;
}

/// Casts a double vector to another scalar type.
template <typename Scalar>
Eigen::Matrix<Scalar, Eigen::Dynamic, 1> as(const Eigen::VectorXd& v) {
  Eigen::Matrix<Scalar, Eigen::Dynamic, 1> r(v.size());
  for (Eigen::Index i = 0; i < v.size(); ++i) r(i) = Scalar(v(i));
  return r;
}

/// Every frame of docs/MODEL.md §2.
inline std::vector<Frame> all_frames() {
  std::vector<Frame> frames;
  for (Reference r : {Reference::top, Reference::right, Reference::bottom, Reference::left})
    for (Direction d : {Direction::cw, Direction::ccw}) frames.push_back({r, d});
  return frames;
}

inline std::string name(const Frame& f) {
  return std::string(to_string(f.reference)) + "/" + to_string(f.direction);
}

/// max |m_ij| in double, for any scalar type.
template <typename D>
double max_abs(const Eigen::MatrixBase<D>& m) {
  double r = 0;
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index j = 0; j < m.cols(); ++j) r = std::max(r, std::abs(value_of(m(i, j))));
  return r;
}

/// The model options' 128 combinations: 8 frames × angles × friction × simplified × input.
constexpr int kOptionCombos = 128;

/// Where option_combination puts its weight: mass and position (a fraction of the link's
/// length, used on odd combinations) and the link, combo / link_divisor modulo n.
struct WeightPlacement {
  double mass = 0.15, position_fraction = 0.6;
  int link_divisor = 1;
};

/// Option combination `combo` (0 … 127) on a varied n-link chain (test::chain(n, seed)), with a
/// weight whose shape cycles through none, point, sphere, cylinder (normal, along), ring,
/// custom.
inline Description option_combination(int n, int combo, unsigned seed, const WeightPlacement& at) {
  Description d = chain(n, seed);
  d.frame = all_frames()[static_cast<std::size_t>(combo % 8)];
  d.angles = (combo / 8) % 2 ? Angles::relative : Angles::absolute;
  d.friction = (combo / 16) % 2 ? Friction::absolute : Friction::relative;
  d.simplified = (combo / 32) % 2 == 1;
  d.input = (combo / 64) % 2 ? Input::acceleration : Input::force;
  LinkSpec& link = d.links[static_cast<std::size_t>((combo / at.link_divisor) % n)];
  WeightSpec& w = link.weight;
  switch (combo % 7) {
    case 0:
      break;
    case 1:
      w.shape = Shape::point;
      break;
    case 2:
      w.shape = Shape::sphere;
      w.radius = 0.04;
      break;
    case 3:
      w.shape = Shape::cylinder;
      w.axis = Axis::normal;
      w.radius = 0.05;
      w.height = 0.02;
      break;
    case 4:
      w.shape = Shape::cylinder;
      w.axis = Axis::along;
      w.radius = 0.02;
      w.height = 0.08;
      break;
    case 5:
      w.shape = Shape::ring;
      w.inner_radius = 0.02;
      w.outer_radius = 0.05;
      break;
    default:
      w.shape = Shape::custom;
      w.inertia = 3e-4;
      break;
  }
  if (w.shape != Shape::none) {
    w.mass = at.mass;
    if (combo % 2) w.position = at.position_fraction * link.length;
  }
  return d;
}

/// The options and weights of d in words, for INFO.
inline std::string describe_options(const Description& d) {
  std::ostringstream s;
  s << "n " << d.links.size() << " frame " << name(d.frame) << " angles " << to_string(d.angles)
    << " friction " << to_string(d.friction) << " simplified " << d.simplified << " input "
    << to_string(d.input);
  if (has_coulomb_friction(d)) s << " Coulomb friction (v_c " << d.coulomb_velocity << ")";
  for (std::size_t i = 0; i < d.links.size(); ++i)
    if (d.links[i].weight.shape != Shape::none)
      s << " weight " << to_string(d.links[i].weight.shape) << " ("
        << to_string(d.links[i].weight.axis) << ") on link " << i;
  return s.str();
}

}  // namespace ipend::test

// Template test case names end in <type>: the autodiff type's full name has commas, which
// tests/main.cpp refuses in names (CTest and doctest's filters split on them).
DOCTEST_TYPE_TO_STRING_AS("autodiff", ::ipend::test::AD);
