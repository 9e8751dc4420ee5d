// SPDX-License-Identifier: MIT
#pragma once

/// Many states of one model stepped at once: step_rows advances the rows of a row-major
/// (B, 2n+2) array by RK4 or semi-implicit Euler (reinforcement learning's vector environments,
/// parameter sweeps, Monte Carlo). For n ≤ 2 it steps W = 4 states at a time in SIMD lanes
/// (AVX2 when the processor has it, else W = 2 in SSE2/NEON registers), structure of arrays
/// through closed_form_values; every lane does the operations rk4_step or
/// semi_implicit_euler_step does on one state, so each row gets the same bits as those functions
/// give it (tests/test_batch.cpp), whatever B, the lane width or the rows around it. Rows that
/// leave the fast path (a non-finite state or input, an angle beyond the sin/cos kernel's range)
/// are stepped one at a time by those functions, errors included. n > 2: one row at a time.

#include <algorithm>
#include <cstddef>
#include <string>

#include "ipend/core/trig.hpp"
#include "ipend/integration/step.hpp"

namespace ipend {

/// The one-step integrators of step_rows: rk4_step and semi_implicit_euler_step.
enum class StepMethod { rk4, semi_implicit_euler };

namespace detail {

/// An array of values seen as a vector: x(i) is p[i] (closed_form_values' q, v and q̈).
template <typename T>
struct ValueSpan {
  T* p;
  IPEND_ALWAYS_INLINE T& operator()(int i) const { return p[i]; }
};

/// rows [begin, end) one at a time by rk4_step / semi_implicit_euler_step; an error names the
/// row.
template <int N>
void step_rows_one_by_one(const Model<double, N>& model, StepData<double, N>& sd, double* z,
                          const double* u, std::ptrdiff_t begin, std::ptrdiff_t end, double dt,
                          int substeps, StepMethod method) {
  using VectorZ = typename StepData<double, N>::VectorZ;
  const int nz = 2 * model.nv();
  for (std::ptrdiff_t r = begin; r < end; ++r) {
    Eigen::Map<VectorZ> row(z + r * nz, nz);
    try {
      for (int s = 0; s < substeps; ++s)
        row = method == StepMethod::rk4 ? rk4_step(model, sd, row, u[r], dt)
                                        : semi_implicit_euler_step(model, sd, row, u[r], dt);
    } catch (const InvalidArgument& e) {
      throw InvalidArgument("row " + std::to_string(r) + ": " + e.what());
    }
  }
}

#ifdef IPEND_HAVE_VECTOR_EXTENSIONS
/// One step of W states in lanes, z (2L + 2 values) in place: rk4_step's or
/// semi_implicit_euler_step's operations in their order. Returns the lanes whose every stage
/// stayed in the sin/cos kernel's range (the others' z is meaningless).
template <int L, int W, int N>
IPEND_ALWAYS_INLINE typename Lanes<W>::Mask step_lanes(const Model<double, N>& model, Lanes<W>* z,
                                                       const Lanes<W>& u, double dt,
                                                       StepMethod method) {
  using Lane = Lanes<W>;
  using Span = ValueSpan<const Lane>;
  constexpr int nv = L + 1, nz = 2 * nv;
  Lane force;
  if (method == StepMethod::semi_implicit_euler) {
    Lane qdd[nv];
    ValueSpan<Lane> out{qdd};
    const typename Lane::Mask ok =
        closed_form_values<L>(model, Span{z}, Span{z + nv}, u, out, force);
    IPEND_UNROLL
    for (int j = 0; j < nv; ++j) z[nv + j] = z[nv + j] + dt * qdd[j];
    IPEND_UNROLL
    for (int j = 0; j < nv; ++j) z[j] = z[j] + dt * z[nv + j];
    return ok;
  }
  const double half = 0.5 * dt;
  const double c[4] = {0.0, half, half, dt};
  const double w[4] = {1.0, 2.0, 2.0, 1.0};
  Lane stage[nz], slope[nz], slope_sum[nz];
  typename Lane::Mask ok = finite_lanes(u);
  IPEND_UNROLL
  for (int i = 0; i < 4; ++i) {
    IPEND_UNROLL
    for (int j = 0; j < nz; ++j) stage[j] = i > 0 ? z[j] + c[i] * slope[j] : z[j];
    ValueSpan<Lane> out{slope + nv};
    ok &= closed_form_values<L>(model, Span{stage}, Span{stage + nv}, u, out, force);
    IPEND_UNROLL
    for (int j = 0; j < nv; ++j) slope[j] = stage[nv + j];
    IPEND_UNROLL
    for (int j = 0; j < nz; ++j)
      slope_sum[j] = (i > 0 ? slope_sum[j] : Lane(0.0)) + w[i] * slope[j];
  }
  const double h6 = dt / 6.0;
  IPEND_UNROLL
  for (int j = 0; j < nz; ++j) z[j] = z[j] + h6 * slope_sum[j];
  return ok;
}

/// step_rows for n = L ≤ 2 links, W rows at a time in Lanes<W> (the last group padded with
/// copies of its last row).
template <int L, int W, int N>
IPEND_ALWAYS_INLINE void step_rows_lanes(const Model<double, N>& model, StepData<double, N>& sd,
                                         double* z, const double* u, std::ptrdiff_t begin,
                                         std::ptrdiff_t end, double dt, int substeps,
                                         StepMethod method) {
  using Lane = Lanes<W>;
  constexpr int nz = 2 * (L + 1);
  for (std::ptrdiff_t i = begin; i < end; i += W) {
    const int count = static_cast<int>(std::min<std::ptrdiff_t>(W, end - i));
    Lane zl[nz], ul;
    IPEND_UNROLL
    for (int l = 0; l < W; ++l) {
      const std::ptrdiff_t r = i + std::min(l, count - 1);
      IPEND_UNROLL
      for (int j = 0; j < nz; ++j) zl[j].x[l] = z[r * nz + j];
      ul.x[l] = u[r];
    }
    // rk4_step checks z and u at every step: a group with a lane that is not finite, or out of
    // the kernel's range, goes one row at a time.
    typename Lane::Mask ok = finite_lanes(ul);
    for (int s = 0; s < substeps; ++s) {
      IPEND_UNROLL
      for (int j = 0; j < nz; ++j) ok &= finite_lanes(zl[j]);
      ok &= step_lanes<L>(model, zl, ul, dt, method);
    }
    const bool fast = ok.all();
    if (!fast) {
      step_rows_one_by_one(model, sd, z, u, i, i + count, dt, substeps, method);
      continue;
    }
    for (int l = 0; l < count; ++l) {
      IPEND_UNROLL
      for (int j = 0; j < nz; ++j) z[(i + l) * nz + j] = zl[j].x[l];
    }
  }
}

#if defined(__x86_64__) || defined(__i386__)
#define IPEND_HAVE_AVX2_DISPATCH 1
/// step_rows_lanes with W = 4 compiled for AVX2 (called only when the processor has it), with
/// FMA only when the rest of the program is compiled with it (-march=native): a fused
/// multiply-add rounds differently from a separate product and sum, and the lanes must round as
/// the one-row step does.
#ifdef __FMA__
#define IPEND_AVX2_TARGET "avx2,fma"
#else
#define IPEND_AVX2_TARGET "avx2"
#endif
template <int L, int N>
__attribute__((target(IPEND_AVX2_TARGET))) void step_rows_avx2(
    const Model<double, N>& model, StepData<double, N>& sd, double* z, const double* u,
    std::ptrdiff_t begin, std::ptrdiff_t end, double dt, int substeps, StepMethod method) {
  step_rows_lanes<L, 4>(model, sd, z, u, begin, end, dt, substeps, method);
}

/// True when the processor (and the operating system) run AVX2 code.
inline bool have_avx2() {
  static const bool yes = [] {
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx2") != 0;
  }();
  return yes;
}
#endif

/// step_rows for n = L ≤ 2: Lanes<4> under AVX2 where the processor has it, else Lanes<2>.
template <int L, int N>
void step_rows_in_lanes(const Model<double, N>& model, StepData<double, N>& sd, double* z,
                        const double* u, std::ptrdiff_t begin, std::ptrdiff_t end, double dt,
                        int substeps, StepMethod method) {
#ifdef IPEND_HAVE_AVX2_DISPATCH
  if (have_avx2()) return step_rows_avx2<L>(model, sd, z, u, begin, end, dt, substeps, method);
#endif
  step_rows_lanes<L, 2>(model, sd, z, u, begin, end, dt, substeps, method);
}
#endif

}  // namespace detail

/// z_r ← Φ(z_r, u_r; dt), `substeps` times, for the rows r in [begin, end) of z (row-major,
/// 2n + 2 values per row: q then v) under the inputs u_r: rk4_step or semi_implicit_euler_step
/// on each row, with the same bits, W rows at a time in SIMD lanes for n ≤ 2 (see above). sd is
/// the workspace of the rows that go one at a time. No allocation. Throws InvalidArgument for
/// dt ≤ 0, substeps < 1, or, naming the row, a non-finite z_r or u_r (rows before it are
/// stepped, it and the rows after are not).
template <int N>
void step_rows(const Model<double, N>& model, StepData<double, N>& sd, double* z, const double* u,
               std::ptrdiff_t begin, std::ptrdiff_t end, double dt, int substeps = 1,
               StepMethod method = StepMethod::rk4) {
  if (!(dt > 0 && std::isfinite(dt)))
    detail::fail("dt", "must be > 0 and finite, got " + format_number(dt));
  if (substeps < 1) detail::fail("substeps", "must be >= 1, got " + std::to_string(substeps));
  if (begin < 0 || end < begin)
    detail::fail("rows", "expected 0 <= begin <= end, got [" + std::to_string(begin) + ", " +
                             std::to_string(end) + ")");
#ifdef IPEND_HAVE_VECTOR_EXTENSIONS
  if constexpr (N == Eigen::Dynamic) {
    if (model.links() == 1)
      return detail::step_rows_in_lanes<1>(model, sd, z, u, begin, end, dt, substeps, method);
    if (model.links() == 2)
      return detail::step_rows_in_lanes<2>(model, sd, z, u, begin, end, dt, substeps, method);
  } else if constexpr (N <= closed_form_max_links) {
    return detail::step_rows_in_lanes<N>(model, sd, z, u, begin, end, dt, substeps, method);
  }
#endif
  detail::step_rows_one_by_one(model, sd, z, u, begin, end, dt, substeps, method);
}

}  // namespace ipend
