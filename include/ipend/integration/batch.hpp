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
/// With RowModels, each row has a model of its own (domain randomization: masses, lengths,
/// inertias, friction coefficients drawn per copy), the lanes then read per-lane constants
/// (closed_form.hpp's LaneConstants) and each row gets the bits rk4_step gives it on its own
/// model.

#include <algorithm>
#include <cstddef>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include "ipend/algorithm/closed_form.hpp"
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

}  // namespace detail

/// One model per row for step_rows: models that differ in their numbers (masses, lengths,
/// inertias, friction coefficients, g) but share every flag the closed form's code paths depend
/// on (links, the frame's quarter turn, absolute angles, absolute friction, Coulomb friction on
/// or off, simplified, the input type), which set() checks against the base model. Holds a copy
/// of each row's model and, for n ≤ 2, its closed-form constants by constant and row (structure
/// of arrays in blocks of four rows: constant k of row r at (r / 4) · 4K + 4k + r mod 4, K
/// constants), so the constants of W ≤ 4 rows of one block load as W consecutive doubles and one
/// row's constants sit in one 4K-double block. Allocates at construction and in set() (a
/// model's description holds its links in a std::vector); step_rows on it allocates nothing.
template <int N>
class RowModels {
 public:
  /// `rows` rows, each with the model `base`.
  RowModels(const Model<double, N>& base, std::ptrdiff_t rows)
      : base_(base),
        rows_(rows < 0 ? 0 : rows),
        models_(static_cast<std::size_t>(rows_), base),
        soa_(base.links() <= closed_form_max_links
                 ? static_cast<std::size_t>(detail::kClosedFormCount * kBlock *
                                            ((rows_ + kBlock - 1) / kBlock))
                 : 0) {
    for (std::ptrdiff_t r = 0; r < rows_; ++r) store(r);
  }

  /// Row `row` takes `model`. Throws InvalidArgument for a row out of range or a model whose
  /// flags differ from the base model's (it could not share SIMD lanes with the other rows).
  void set(std::ptrdiff_t row, const Model<double, N>& model) {
    check(row, model);
    models_[static_cast<std::size_t>(row)] = model;
    store(row);
  }

  /// set, moving the model in (no copy of its description).
  void set(std::ptrdiff_t row, Model<double, N>&& model) {
    check(row, model);
    models_[static_cast<std::size_t>(row)] = std::move(model);
    store(row);
  }

  const Model<double, N>& operator[](std::ptrdiff_t row) const {
    return models_[static_cast<std::size_t>(row)];
  }
  const Model<double, N>& base() const { return base_; }
  std::ptrdiff_t rows() const { return rows_; }
  /// Rows per block of the constants.
  static constexpr int kBlock = 4;
  /// Where constant k (detail::ClosedFormConstant) of row r is (n ≤ 2 only); rows r … r + j
  /// of one block (r mod 4 + j < 4) follow it.
  const double* constant(int k, std::ptrdiff_t r) const { return soa_.data() + index(k, r); }

 private:
  void check(std::ptrdiff_t row, const Model<double, N>& model) const {
    if (row < 0 || row >= rows_)
      detail::fail("row",
                   "must be in [0, " + std::to_string(rows_) + "), got " + std::to_string(row));
    const char* differs = flag_difference(model);
    if (differs)
      detail::fail("model", std::string("row ") + std::to_string(row) + ": its " + differs +
                                " differs from the base model's (rows share the code path)");
  }

  /// The first flag in which m differs from the base model, or null.
  const char* flag_difference(const Model<double, N>& m) const {
    if (m.links() != base_.links()) return "number of links";
    if (m.closed_form_constants().quarter != base_.closed_form_constants().quarter)
      return "frame (quarter turn)";
    if (m.sign() != base_.sign()) return "frame direction";
    if (m.uses_absolute_angles() != base_.uses_absolute_angles()) return "angle convention";
    if (m.absolute_friction() != base_.absolute_friction()) return "friction convention";
    if (m.has_coulomb() != base_.has_coulomb()) return "Coulomb friction (on or off)";
    if (m.simplified() != base_.simplified()) return "simplified flag";
    if (m.input() != base_.input()) return "input type";
    return nullptr;
  }

  void store(std::ptrdiff_t row) {
    if (soa_.empty()) return;
    double c[detail::kClosedFormCount];
    detail::closed_form_constant_values(models_[static_cast<std::size_t>(row)], c);
    for (int k = 0; k < detail::kClosedFormCount; ++k) soa_[index(k, row)] = c[k];
  }

  static std::size_t index(int k, std::ptrdiff_t r) {
    return static_cast<std::size_t>((r / kBlock) * (kBlock * detail::kClosedFormCount) +
                                    k * kBlock + r % kBlock);
  }

  Model<double, N> base_;
  std::ptrdiff_t rows_;
  std::vector<Model<double, N>> models_;
  std::vector<double> soa_;
};

namespace detail {

/// Every row has the one model (step_rows on a Model): its constants broadcast to every lane.
template <int N>
struct SameModel {
  const Model<double, N>& model;
  IPEND_ALWAYS_INLINE const Model<double, N>& row(std::ptrdiff_t) const { return model; }
  template <int W>
  IPEND_ALWAYS_INLINE ModelConstants<double, N> lanes(std::ptrdiff_t, int) const {
    return {model};
  }
};

/// Each row its own model (step_rows on RowModels): lane l of the group at row i holds row
/// i + min(l, count − 1)'s constants.
template <int N>
struct ModelPerRow {
  const RowModels<N>& models;
  IPEND_ALWAYS_INLINE const Model<double, N>& row(std::ptrdiff_t r) const { return models[r]; }
#ifdef IPEND_HAVE_VECTOR_EXTENSIONS
  template <int W>
  IPEND_ALWAYS_INLINE LaneConstants<W> lanes(std::ptrdiff_t i, int count) const {
    LaneConstants<W> k;
    const Model<double, N>& b = models.base();
    k.quarter_ = b.closed_form_constants().quarter;
    k.absolute_ = b.uses_absolute_angles();
    k.absolute_friction_ = b.absolute_friction();
    k.coulomb_ = b.has_coulomb();
    k.simplified_ = b.simplified();
    k.input_ = b.input();
    // W whole lanes within one block of four rows: one load per constant.
    constexpr int B = RowModels<N>::kBlock;
    static_assert(W <= B, "a group of lanes spans at most one block");
    if (count == W && i % B + W <= B) {
      const double* p = models.constant(0, i);
      IPEND_UNROLL
      for (int c = 0; c < kClosedFormCount; ++c)
        std::memcpy(&k.c[c].x, p + c * B, sizeof(k.c[c].x));
      return k;
    }
    IPEND_UNROLL
    for (int l = 0; l < W; ++l) {
      const double* p = models.constant(0, i + std::min(l, count - 1));
      IPEND_UNROLL
      for (int c = 0; c < kClosedFormCount; ++c) k.c[c].x[l] = p[c * B];
    }
    return k;
  }
#endif
};

/// rows [begin, end) one at a time by rk4_step / semi_implicit_euler_step, row r on
/// source.row(r); an error names the row.
template <int N, typename Source>
void step_rows_one_by_one(const Source& source, StepData<double, N>& sd, double* z, const double* u,
                          std::ptrdiff_t begin, std::ptrdiff_t end, double dt, int substeps,
                          StepMethod method) {
  using VectorZ = typename StepData<double, N>::VectorZ;
  if (begin >= end) return;
  const int nz = 2 * source.row(begin).nv();
  for (std::ptrdiff_t r = begin; r < end; ++r) {
    const Model<double, N>& model = source.row(r);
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
/// semi_implicit_euler_step's operations in their order, on the constants K (ModelConstants or
/// LaneConstants). Returns the lanes whose every stage stayed in the sin/cos kernel's range (the
/// others' z is meaningless).
template <int L, int W, typename P>
IPEND_ALWAYS_INLINE typename Lanes<W>::Mask step_lanes(const P& K, Lanes<W>* z, const Lanes<W>& u,
                                                       double dt, StepMethod method) {
  using Lane = Lanes<W>;
  using Span = ValueSpan<const Lane>;
  constexpr int nv = L + 1, nz = 2 * nv;
  Lane force;
  if (method == StepMethod::semi_implicit_euler) {
    Lane qdd[nv];
    ValueSpan<Lane> out{qdd};
    const typename Lane::Mask ok = closed_form_with<L>(K, Span{z}, Span{z + nv}, u, out, force);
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
    ok &= closed_form_with<L>(K, Span{stage}, Span{stage + nv}, u, out, force);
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
/// copies of its last row), the models from source (SameModel or ModelPerRow).
template <int L, int W, int N, typename Source>
IPEND_ALWAYS_INLINE void step_rows_lanes_from(const Source& source, StepData<double, N>& sd,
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
    const auto K = source.template lanes<W>(i, count);
    for (int s = 0; s < substeps; ++s) {
      IPEND_UNROLL
      for (int j = 0; j < nz; ++j) ok &= finite_lanes(zl[j]);
      ok &= step_lanes<L, W>(K, zl, ul, dt, method);
    }
    const bool fast = ok.all();
    if (!fast) {
      step_rows_one_by_one(source, sd, z, u, i, i + count, dt, substeps, method);
      continue;
    }
    for (int l = 0; l < count; ++l) {
      IPEND_UNROLL
      for (int j = 0; j < nz; ++j) z[(i + l) * nz + j] = zl[j].x[l];
    }
  }
}

/// step_rows_lanes_from with one model for every row.
template <int L, int W, int N>
IPEND_ALWAYS_INLINE void step_rows_lanes(const Model<double, N>& model, StepData<double, N>& sd,
                                         double* z, const double* u, std::ptrdiff_t begin,
                                         std::ptrdiff_t end, double dt, int substeps,
                                         StepMethod method) {
  step_rows_lanes_from<L, W>(SameModel<N>{model}, sd, z, u, begin, end, dt, substeps, method);
}

/// step_rows_lanes_from with each row's own model.
template <int L, int W, int N>
IPEND_ALWAYS_INLINE void step_rows_lanes(const RowModels<N>& models, StepData<double, N>& sd,
                                         double* z, const double* u, std::ptrdiff_t begin,
                                         std::ptrdiff_t end, double dt, int substeps,
                                         StepMethod method) {
  step_rows_lanes_from<L, W>(ModelPerRow<N>{models}, sd, z, u, begin, end, dt, substeps, method);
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

/// step_rows_avx2 with each row's own model.
template <int L, int N>
__attribute__((target(IPEND_AVX2_TARGET))) void step_rows_avx2(
    const RowModels<N>& models, StepData<double, N>& sd, double* z, const double* u,
    std::ptrdiff_t begin, std::ptrdiff_t end, double dt, int substeps, StepMethod method) {
  step_rows_lanes<L, 4>(models, sd, z, u, begin, end, dt, substeps, method);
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

/// step_rows for n = L ≤ 2: Lanes<4> under AVX2 where the processor has it, else Lanes<2>;
/// `model` a Model or RowModels.
template <int L, typename Models, int N>
void step_rows_in_lanes(const Models& model, StepData<double, N>& sd, double* z, const double* u,
                        std::ptrdiff_t begin, std::ptrdiff_t end, double dt, int substeps,
                        StepMethod method) {
#ifdef IPEND_HAVE_AVX2_DISPATCH
  if (have_avx2()) return step_rows_avx2<L>(model, sd, z, u, begin, end, dt, substeps, method);
#endif
  step_rows_lanes<L, 2>(model, sd, z, u, begin, end, dt, substeps, method);
}
#endif

}  // namespace detail

namespace detail {

/// step_rows' argument checks.
inline void check_step_rows(std::ptrdiff_t begin, std::ptrdiff_t end, double dt, int substeps) {
  if (!(dt > 0 && std::isfinite(dt)))
    detail::fail("dt", "must be > 0 and finite, got " + format_number(dt));
  if (substeps < 1) detail::fail("substeps", "must be >= 1, got " + std::to_string(substeps));
  if (begin < 0 || end < begin)
    detail::fail("rows", "expected 0 <= begin <= end, got [" + std::to_string(begin) + ", " +
                             std::to_string(end) + ")");
}

/// step_rows on a Model (every row) or RowModels (each row its own), links = model.links().
template <int N, typename Models, typename Source>
void step_rows_dispatch(const Models& model, const Source& source, int links,
                        StepData<double, N>& sd, double* z, const double* u, std::ptrdiff_t begin,
                        std::ptrdiff_t end, double dt, int substeps, StepMethod method) {
#ifdef IPEND_HAVE_VECTOR_EXTENSIONS
  if constexpr (N == Eigen::Dynamic) {
    if (links == 1)
      return detail::step_rows_in_lanes<1>(model, sd, z, u, begin, end, dt, substeps, method);
    if (links == 2)
      return detail::step_rows_in_lanes<2>(model, sd, z, u, begin, end, dt, substeps, method);
  } else if constexpr (N <= closed_form_max_links) {
    return detail::step_rows_in_lanes<N>(model, sd, z, u, begin, end, dt, substeps, method);
  }
#else
  (void)model;
  (void)links;
#endif
  detail::step_rows_one_by_one(source, sd, z, u, begin, end, dt, substeps, method);
}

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
  detail::check_step_rows(begin, end, dt, substeps);
  detail::step_rows_dispatch(model, detail::SameModel<N>{model}, model.links(), sd, z, u, begin,
                             end, dt, substeps, method);
}

/// step_rows with row r on its own model models[r] (each row gets the bits rk4_step or
/// semi_implicit_euler_step give it on models[r]); the lanes read per-lane constants. Also
/// throws for end > models.rows().
template <int N>
void step_rows(const RowModels<N>& models, StepData<double, N>& sd, double* z, const double* u,
               std::ptrdiff_t begin, std::ptrdiff_t end, double dt, int substeps = 1,
               StepMethod method = StepMethod::rk4) {
  detail::check_step_rows(begin, end, dt, substeps);
  if (end > models.rows())
    detail::fail("rows", "end " + std::to_string(end) + " is past the " +
                             std::to_string(models.rows()) + " rows of the models");
  detail::step_rows_dispatch(models, detail::ModelPerRow<N>{models}, models.base().links(), sd, z,
                             u, begin, end, dt, substeps, method);
}

}  // namespace ipend
