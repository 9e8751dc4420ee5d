// SPDX-License-Identifier: MIT
// After Data is built, the algorithms must not touch the heap. Two independent counters see every
// allocation inside a guarded region, in every build (the optimized one included):
//  1. the C allocator: malloc, calloc, realloc, free, aligned_alloc, posix_memalign, memalign,
//     valloc, pvalloc are interposed here (glibc), forwarding to __libc_*; every operator new
//     reaches them. Under AddressSanitizer, which owns malloc, its allocation hooks count instead.
//     (Eigen allocates with std::malloc, which a replaced operator new alone never sees.)
//  2. Eigen's own EIGEN_RUNTIME_NO_MALLOC check: it is an eigen_assert, which NDEBUG compiles out,
//     so eigen_assert is defined here to count that check's failures in every build (any other
//     failed Eigen assertion still aborts).
// The last test case allocates on purpose inside a region and requires each counter to see it.
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace no_malloc {
inline std::atomic<long> heap_calls{0};      // allocations and non-null frees
inline std::atomic<long> eigen_refusals{0};  // EIGEN_RUNTIME_NO_MALLOC checks that failed
inline void eigen_assertion_failed(const char* what, const char* file, int line) {
  if (std::strstr(what, "heap allocation is forbidden")) {
    ++eigen_refusals;
    return;
  }
  std::fprintf(stderr, "%s:%d: Eigen assertion failed: %s\n", file, line, what);
  std::abort();
}
}  // namespace no_malloc
#define eigen_assert(x) \
  ((x) ? static_cast<void>(0) : ::no_malloc::eigen_assertion_failed(#x, __FILE__, __LINE__))
#define EIGEN_RUNTIME_NO_MALLOC
#include <algorithm>
#include <new>
#include <vector>

// With Eigen's assertions on in the optimized build, GCC 12 inlines differently and warns that
// Model's closed-form constants (sb[3], filled for j <= n only when n <= 2) may be written at
// j = 3: a false positive (-Warray-bounds), silenced for these headers in this file only.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Warray-bounds"
#endif
#include <doctest/doctest.h>

#include <ipend/integration/batch.hpp>
#include <ipend/ipend.hpp>
#include <ipend/integration/simulate.hpp>
#include <ipend/integration/step.hpp>
#include <ipend/estimation/kalman_filter.hpp>
#include <ipend/estimation/sensor.hpp>

#include <Eigen/Core>

#include "support.hpp"
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

#if defined(__SANITIZE_ADDRESS__)
#define IPEND_NO_MALLOC_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define IPEND_NO_MALLOC_ASAN 1
#endif
#endif

#if defined(IPEND_NO_MALLOC_ASAN)
#include <sanitizer/allocator_interface.h>
namespace {
void count_malloc(const volatile void*, std::size_t) { ++no_malloc::heap_calls; }
void count_free(const volatile void* p) {
  if (p) ++no_malloc::heap_calls;
}
[[maybe_unused]] const int hooks_installed =
    __sanitizer_install_malloc_and_free_hooks(count_malloc, count_free);
}  // namespace
#elif defined(__GLIBC__)
#include <cerrno>
// glibc's documented way to replace malloc: define the whole family; glibc's own calls come here
// too. Forwarding to __libc_* keeps glibc's allocator underneath.
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void __libc_free(void*);
void* __libc_memalign(std::size_t, std::size_t);
void* __libc_valloc(std::size_t);
void* __libc_pvalloc(std::size_t);

void* malloc(std::size_t size) noexcept {
  ++no_malloc::heap_calls;
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) noexcept {
  ++no_malloc::heap_calls;
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) noexcept {
  ++no_malloc::heap_calls;
  return __libc_realloc(p, size);
}
void free(void* p) noexcept {
  if (p) ++no_malloc::heap_calls;
  __libc_free(p);
}
void* aligned_alloc(std::size_t alignment, std::size_t size) noexcept {
  ++no_malloc::heap_calls;
  return __libc_memalign(alignment, size);
}
void* memalign(std::size_t alignment, std::size_t size) noexcept {
  ++no_malloc::heap_calls;
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t size) noexcept {
  ++no_malloc::heap_calls;
  if (alignment % sizeof(void*) != 0 || (alignment & (alignment - 1)) != 0) return EINVAL;
  void* p = __libc_memalign(alignment, size);
  if (!p) return ENOMEM;
  *out = p;
  return 0;
}
void* valloc(std::size_t size) noexcept {
  ++no_malloc::heap_calls;
  return __libc_valloc(size);
}
void* pvalloc(std::size_t size) noexcept {
  ++no_malloc::heap_calls;
  return __libc_pvalloc(size);
}
}
#else
// Elsewhere only operator new is seen, besides Eigen's own check.
void* operator new(std::size_t size) {
  ++no_malloc::heap_calls;
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
#endif

using namespace ipend;

namespace {
/// Heap calls and refused Eigen allocations while f runs with Eigen's allocations forbidden.
struct Counts {
  long heap = 0, eigen = 0;
};
template <typename F>
Counts during(F&& f) {
  const long heap = no_malloc::heap_calls.load(), eigen = no_malloc::eigen_refusals.load();
  Eigen::internal::set_is_malloc_allowed(false);
  f();
  Eigen::internal::set_is_malloc_allowed(true);
  return {no_malloc::heap_calls.load() - heap, no_malloc::eigen_refusals.load() - eigen};
}
}  // namespace

template <typename Scalar, int N>
void run_without_malloc(const Description& d) {
  const Model<Scalar, N> model(d);
  Data<Scalar, N> data(model);
  using V = typename Data<Scalar, N>::VectorV;
  V q = V::Constant(model.nv(), Scalar(0.3)), v = V::Constant(model.nv(), Scalar(-0.2));
  V qdd = V::Constant(model.nv(), Scalar(0.1));
  StepData<Scalar, N> step(model);
  typename StepData<Scalar, N>::VectorZ z(2 * model.nv());
  z << q, v;
  // Five rows for step_rows: one lane group and a partial one (W = 4), or one by one (n > 2).
  std::vector<double> rows;
  for (int r = 0; r < 5; ++r)
    for (Eigen::Index k = 0; k < z.size(); ++k) rows.push_back(value_of(z(k)) + 0.01 * r);
  const double inputs[5] = {0.5, -0.5, 1.0, 0.0, 2.0};
  const Counts c = during([&] {
    crba(model, data, q);
    mass_matrix(model, data, q);
    bias_forces(model, data, q, v);
    bias_forces_rnea(model, data, q, v);
    rnea_derivatives(model, data, q, v, qdd);
    forward_dynamics_derivatives(model, data, q, v, Scalar(0.5));
    rk4_step(model, step, z, Scalar(0.5), Scalar(0.01));
    rk4_step_derivatives(model, step, z, Scalar(0.5), Scalar(0.01));
    semi_implicit_euler_step(model, step, z, Scalar(0.5), Scalar(0.01));
    semi_implicit_euler_step_derivatives(model, step, z, Scalar(0.5), Scalar(0.01));
    gravity_forces(model, data, q);
    rnea(model, data, q, v, qdd);
    forward_dynamics(model, data, q, v, Scalar(0.5));
    aba(model, data, q, v, Scalar(0.5));
    if (model.links() <= closed_form_max_links)
      closed_form_dynamics(model, data, q, v, Scalar(0.5));
    forward_dynamics_crba(model, data, q, v, Scalar(0.5));
    kinetic_energy(model, data, q, v);
    potential_energy(model, data, q);
    positions(model, data, q);
    mass_matrix_condition_estimate(model, q);
    if constexpr (std::is_same_v<Scalar, double>)
      step_rows(model, step, rows.data(), inputs, 0, 5, 0.01, 2, StepMethod::rk4);
  });
  CHECK(c.heap == 0);
  CHECK(c.eigen == 0);
  CHECK(data.qdd.allFinite());
  CHECK(data.dqdd_dq.allFinite());
  CHECK(step.A.allFinite());
}

// Four instantiations: N = 1 and 2 (within closed_form_max_links, so the closed form runs too),
// N = 3 in float (beyond it, another scalar) and Eigen::Dynamic. Each instantiation costs ~20 s
// of compile time (every entry point, the derivatives included); larger fixed N add no new code
// path (heap or stack is decided by the sizes, and every fixed size takes the stack).
TEST_CASE("no heap allocation per call: compile-time link count") {
  run_without_malloc<double, 1>(test::chain(1));
  run_without_malloc<double, 2>(test::chain(2));
  run_without_malloc<float, 3>(test::chain(3));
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
  run_without_malloc<double, Eigen::Dynamic>(d);
  Description fixed = test::chain(3);
  fixed.angles = Angles::relative;
  fixed.friction = Friction::absolute;
  run_without_malloc<float, 3>(fixed);
  fixed.simplified = true;
  run_without_malloc<float, 3>(fixed);
}

template <int N>
void rhs_without_malloc(const Description& d) {
  const Model<double, N> model(d);
  const InputSignal input([](double t, const StateRef& z) { return -2.0 * z(0) + std::sin(t); });
  OdeSystem<N> sys(model, input);
  typename OdeSystem<N>::State z = detail::make_state<N>(2 * model.nv()), dz = z;
  std::fill(z.begin(), z.end(), 0.1);
  const Counts c = during([&] {
    for (double t : {0.0, 0.3}) sys(z, dz, t);
  });
  CHECK(c.heap == 0);
  CHECK(c.eigen == 0);
  CHECK(std::isfinite(dz.back()));
}

TEST_CASE("no heap allocation per call: the simulation right-hand side") {
  rhs_without_malloc<2>(test::chain(2));
  for (int n : {1, 2, 10, 100}) rhs_without_malloc<Eigen::Dynamic>(test::chain(n));
}

TEST_CASE("no heap allocation per call: the sensor and the Kalman filters") {
  // 70 links: 142 states, above the size where Eigen's blocked products take a heap buffer.
  for (int n : {1, 3, 70}) {
    const Model<double> model(test::chain(n));
    const int nz = 2 * model.nv();
    SensorSpec spec;
    spec.measured = {0, 1};
    spec.noise = Eigen::Vector2d(1e-4, 1e-3);
    spec.counts_per_meter = 5e4;
    spec.counts_per_revolution = 4096;
    Sensor sensor(spec, n);
    Eigen::MatrixXd C = Eigen::MatrixXd::Zero(2, nz);
    C(0, 0) = C(1, 1) = 1.0;
    const Eigen::MatrixXd Q = 1e-4 * Eigen::MatrixXd::Identity(nz, nz), R = 1e-6 * Eigen::MatrixXd::Identity(2, 2);
    const Eigen::MatrixXd A = Eigen::MatrixXd::Identity(nz, nz) + 0.01 * Eigen::MatrixXd::Ones(nz, nz);
    const Eigen::MatrixXd B = Eigen::MatrixXd::Constant(nz, 1, 0.01);
    const Eigen::VectorXd z = Eigen::VectorXd::Constant(nz, 0.1);
    KalmanFilter kf(A, B, C, Q, R, Eigen::VectorXd::Zero(nz), 0.0);
    KalmanFilter fixed = kf;
    fixed.fix_gain(Eigen::MatrixXd::Constant(nz, 2, 0.1));
    ExtendedKalmanFilter<> ekf(model, 0.01, C, Q, R, z, Q);
    const Counts c = during([&] {
      for (int k = 0; k < 3; ++k) {
        const Eigen::VectorXd& y = sensor.measure(z);
        kf.update(y);
        kf.predict(0.5);
        fixed.update(y);
        fixed.predict(0.5);
        ekf.update(y);
        ekf.predict(0.5);
      }
    });
    CHECK(c.heap == 0);
    CHECK(c.eigen == 0);
    CHECK(ekf.estimate().allFinite());
    CHECK(kf.covariance().allFinite());
  }
}

TEST_CASE("no heap allocation per call: the guard sees an allocation made on purpose") {
  // Each counter on its own must catch it: the C allocator (an Eigen temporary, a std::vector,
  // an over-aligned new) and Eigen's own check (the Eigen temporary only).
  const Model<double> model(test::chain(3));
  Data<double> data(model);
  const Eigen::VectorXd q = Eigen::VectorXd::Constant(model.nv(), 0.3);
  volatile double sink = 0;
  const Counts eigen_temporary = during([&] {
    const Eigen::MatrixXd& M = crba(model, data, q);
    const Eigen::VectorXd tmp = M * q;  // a heap temporary: the planted fault
    sink = tmp.sum();
  });
  CHECK(eigen_temporary.heap > 0);
  CHECK(eigen_temporary.eigen > 0);
  const Counts vector = during([&] {
    std::vector<double> v(static_cast<std::size_t>(model.nv()), 1.0);
    sink = v.back();
  });
  CHECK(vector.heap > 0);
  CHECK(vector.eigen == 0);
  const Counts aligned = during([&] {
    double* p = new (std::align_val_t(64)) double[4];
    p[0] = 1.0;
    sink = p[0];
    ::operator delete[](p, std::align_val_t(64));
  });
  CHECK(aligned.heap > 0);
  CHECK(sink == 1.0);
}
