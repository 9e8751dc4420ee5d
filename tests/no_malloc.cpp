// SPDX-License-Identifier: MIT
// After Data is built, the algorithms must not touch the heap: Eigen aborts on any allocation
// while set_is_malloc_allowed(false) is in force.
#define EIGEN_RUNTIME_NO_MALLOC
#include <Eigen/Core>
#include <doctest/doctest.h>
#include <ipend/ipend.hpp>
#include <ipend/simulate.hpp>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <new>

#include "support.hpp"

using namespace ipend;

// Every heap allocation of this executable is counted, not only Eigen's.
namespace {
std::atomic<long> allocations{0};
}
void* operator new(std::size_t size) {
  ++allocations;
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

template <typename Scalar, int N>
void run_without_malloc(const Description& d) {
  const Model<Scalar, N> model(d);
  Data<Scalar, N> data(model);
  using V = typename Data<Scalar, N>::VectorV;
  V q = V::Constant(model.nv(), Scalar(0.3)), v = V::Constant(model.nv(), Scalar(-0.2));
  V qdd = V::Constant(model.nv(), Scalar(0.1));
  const long before = allocations.load();
  Eigen::internal::set_is_malloc_allowed(false);
  crba(model, data, q);
  bias_forces(model, data, q, v);
  gravity_forces(model, data, q);
  rnea(model, data, q, v, qdd);
  forward_dynamics(model, data, q, v, Scalar(0.5));
  aba(model, data, q, v, Scalar(0.5));
  if (model.links() <= closed_form_max_links) closed_form_dynamics(model, data, q, v, Scalar(0.5));
  forward_dynamics_crba(model, data, q, v, Scalar(0.5));
  kinetic_energy(model, data, q, v);
  potential_energy(model, data, q);
  positions(model, data, q);
  Eigen::internal::set_is_malloc_allowed(true);
  CHECK(allocations.load() == before);
  CHECK(data.qdd.allFinite());
}

TEST_CASE("no heap allocation per call: compile-time link count") {
  run_without_malloc<double, 1>(test::chain(1));
  run_without_malloc<double, 2>(test::chain(2));
  run_without_malloc<float, 3>(test::chain(3));
  run_without_malloc<double, 5>(test::chain(5));
}

TEST_CASE("no heap allocation per call: run-time link count") {
  for (int n : {1, 2, 10, 100}) run_without_malloc<double, Eigen::Dynamic>(test::chain(n));
}

TEST_CASE("no heap allocation per call: every model option") {
  Description d = test::chain(4);
  d.angles = Angles::relative;
  d.friction = Friction::absolute;
  run_without_malloc<double, Eigen::Dynamic>(d);
  d.input = Input::acceleration;
  run_without_malloc<double, Eigen::Dynamic>(d);
  d.input = Input::force;
  d.simplified = true;
  run_without_malloc<double, 4>(d);
}

template <int N>
void rhs_without_malloc(const Description& d) {
  const Model<double, N> model(d);
  const InputSignal input([](double t, const StateRef& z) { return -2.0 * z(0) + std::sin(t); });
  OdeSystem<N> sys(model, input);
  typename OdeSystem<N>::State z = detail::make_state<N>(2 * model.nv()), dz = z;
  std::fill(z.begin(), z.end(), 0.1);
  const long before = allocations.load();
  Eigen::internal::set_is_malloc_allowed(false);
  for (double t : {0.0, 0.3}) sys(z, dz, t);
  Eigen::internal::set_is_malloc_allowed(true);
  CHECK(allocations.load() == before);
  CHECK(std::isfinite(dz.back()));
}

TEST_CASE("no heap allocation per call: the simulation right-hand side") {
  rhs_without_malloc<2>(test::chain(2));
  for (int n : {1, 2, 10, 100}) rhs_without_malloc<Eigen::Dynamic>(test::chain(n));
}
