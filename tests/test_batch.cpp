// SPDX-License-Identifier: MIT
// step_rows (ipend/integration/batch.hpp) against rk4_step and semi_implicit_euler_step row by row:
// the same bits for every model option (Coulomb friction included), lane width (SSE2 and AVX2
// kernels called directly), row count, substep count and model size, including rows that leave the
// SIMD path; its errors.
#include <cstring>
#include <ipend/core/trig.hpp>
#include <ipend/integration/batch.hpp>

#include "support.hpp"

using namespace ipend;
using namespace ipend::test;

namespace {

/// B random rows of (q, v), angles in ±3 rad and rates in ±6 rad/s, and inputs in ±8.
struct Rows {
  std::vector<double> z, u;
};

Rows random_rows(int nv, int rows, std::mt19937& rng) {
  std::uniform_real_distribution<double> angle(-3.0, 3.0), rate(-6.0, 6.0), input(-8.0, 8.0);
  Rows r;
  for (int i = 0; i < rows; ++i) {
    for (int j = 0; j < nv; ++j) r.z.push_back(angle(rng));
    for (int j = 0; j < nv; ++j) r.z.push_back(rate(rng));
    r.u.push_back(input(rng));
  }
  return r;
}

/// The rows stepped one at a time by rk4_step / semi_implicit_euler_step.
std::vector<double> reference(const Model<double>& model, const Rows& r, double dt, int substeps,
                              StepMethod method) {
  const int nz = 2 * model.nv();
  StepData<double> sd(model);
  std::vector<double> out = r.z;
  for (std::size_t i = 0; i < r.u.size(); ++i) {
    Eigen::Map<Eigen::VectorXd> row(out.data() + i * static_cast<std::size_t>(nz), nz);
    for (int s = 0; s < substeps; ++s)
      row = method == StepMethod::rk4 ? rk4_step(model, sd, row, r.u[i], dt)
                                      : semi_implicit_euler_step(model, sd, row, r.u[i], dt);
  }
  return out;
}

/// Entries whose bits differ. Compiled with FMA (-march=native) the compiler fuses products and
/// sums in the one-row code and in the lanes at different places, so there "differ" means more
/// than rounding apart (docs/DERIVATIVES.md).
int differing(const std::vector<double>& a, const std::vector<double>& b) {
  REQUIRE(a.size() == b.size());
  int count = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
#ifdef __FMA__
    count += !close(a[i], b[i], 1e-13, 1e-12);
#else
    count += std::memcmp(&a[i], &b[i], sizeof(double)) != 0;
#endif
  }
  return count;
}

/// step_rows on a copy of r through `kernel`: "public" (step_rows), "sse2" (Lanes<2>) or "avx2".
template <int L, int N>
std::vector<double> batched(const Model<double, N>& model, const Rows& r, double dt, int substeps,
                            StepMethod method, const std::string& kernel) {
  StepData<double, N> sd(model);
  std::vector<double> out = r.z;
  const auto rows = static_cast<std::ptrdiff_t>(r.u.size());
  if (kernel == "public") {
    step_rows(model, sd, out.data(), r.u.data(), 0, rows, dt, substeps, method);
#ifdef IPEND_HAVE_VECTOR_EXTENSIONS
  } else if (kernel == "sse2") {
    detail::step_rows_lanes<L, 2>(model, sd, out.data(), r.u.data(), 0, rows, dt, substeps, method);
#endif
  } else {
#ifdef IPEND_HAVE_AVX2_DISPATCH
    REQUIRE(detail::have_avx2());
    detail::step_rows_avx2<L>(model, sd, out.data(), r.u.data(), 0, rows, dt, substeps, method);
#endif
  }
  return out;
}

std::vector<std::string> kernels() {
  std::vector<std::string> k = {"public"};
#ifdef IPEND_HAVE_VECTOR_EXTENSIONS
  k.push_back("sse2");
#endif
#ifdef IPEND_HAVE_AVX2_DISPATCH
  if (detail::have_avx2()) k.push_back("avx2");
#endif
  return k;
}

}  // namespace

TEST_CASE(
    "step_rows: every row has the bits of rk4_step and semi_implicit_euler_step for every option") {
  std::mt19937 rng(71);
  int compared = 0;
  for (int n = 1; n <= 2; ++n)
    for (int combo = 0; combo < kOptionCombos; ++combo) {
      Description d =
          option_combination(n, combo, 500u + static_cast<unsigned>(combo), WeightPlacement{});
      if (combo % 4 == 3) {  // Coulomb friction: tanh on every lane (core/trig.hpp)
        d.coulomb_velocity = 0.5;
        d.cart.coulomb = 0.7;
        d.links.back().coulomb = 0.02;
      }
      const Model<double> model(d);
      const Model<double, 1> fixed1(n == 1 ? d : option_combination(1, 0, 1, WeightPlacement{}));
      const Model<double, 2> fixed2(n == 2 ? d : option_combination(2, 0, 1, WeightPlacement{}));
      // 1 to 9 rows: every remainder of 4 and 2, and a single row.
      const int rows = 1 + combo % 9;
      const Rows r = random_rows(n + 1, rows, rng);
      const StepMethod method = combo % 3 == 2 ? StepMethod::semi_implicit_euler : StepMethod::rk4;
      const int substeps = 1 + combo % 2;
      const double dt = 0.004 + 0.001 * (combo % 5);
      const std::vector<double> expected = reference(model, r, dt, substeps, method);
      INFO(describe_options(d) << ", " << rows << " rows, substeps " << substeps);
      for (const std::string& kernel : kernels()) {
        INFO("kernel " << kernel);
        if (n == 1) {
          CHECK(differing(batched<1>(model, r, dt, substeps, method, kernel), expected) == 0);
          CHECK(differing(batched<1>(fixed1, r, dt, substeps, method, kernel), expected) == 0);
        } else {
          CHECK(differing(batched<2>(model, r, dt, substeps, method, kernel), expected) == 0);
          CHECK(differing(batched<2>(fixed2, r, dt, substeps, method, kernel), expected) == 0);
        }
        compared += 2 * rows;
      }
    }
  INFO(compared << " rows compared");
  CHECK(compared > 1000);
}

TEST_CASE("step_rows: rows past the sin/cos kernel's range and n > 2 take the one-row path") {
  std::mt19937 rng(72);
  // An angle of 1e6 rad (a pendulum spun for days) leaves the kernel's |a| < 8e5: that row's
  // group is stepped by rk4_step (std::sin there), its neighbours still agree bit for bit.
  const Model<double> two(option_combination(2, 9, 3, WeightPlacement{}));
  Rows r = random_rows(3, 7, rng);
  r.z[2 * 6 + 1] = 1.0e6;   // row 2, θ_1
  r.z[5 * 6 + 2] = -9.0e5;  // row 5, θ_2
  for (const std::string& kernel : kernels()) {
    INFO("kernel " << kernel);
    CHECK(differing(batched<2>(two, r, 0.01, 2, StepMethod::rk4, kernel),
                    reference(two, r, 0.01, 2, StepMethod::rk4)) == 0);
  }
  // Three and five links: rk4_step row by row (aba there).
  for (int n : {3, 5}) {
    const Model<double> model(option_combination(n, 13, 4, WeightPlacement{}));
    const Rows rn = random_rows(n + 1, 5, rng);
    StepData<double> sd(model);
    std::vector<double> out = rn.z;
    step_rows(model, sd, out.data(), rn.u.data(), 0, 5, 0.01, 1, StepMethod::rk4);
    CHECK(differing(out, reference(model, rn, 0.01, 1, StepMethod::rk4)) == 0);
  }
}

TEST_CASE("step_rows: a row range steps only those rows") {
  std::mt19937 rng(73);
  const Model<double, 2> model(option_combination(2, 40, 5, WeightPlacement{}));
  const Model<double> dynamic(model.description());
  const Rows r = random_rows(3, 10, rng);
  StepData<double, 2> sd(model);
  std::vector<double> out = r.z;
  step_rows(model, sd, out.data(), r.u.data(), 3, 8, 0.01);
  const std::vector<double> all = reference(dynamic, r, 0.01, 1, StepMethod::rk4);
  for (std::size_t i = 0; i < out.size(); ++i) {
    const std::size_t row = i / 6;
    const double expected = row >= 3 && row < 8 ? all[i] : r.z[i];
    CHECK(differing({out[i]}, {expected}) == 0);
  }
}

TEST_CASE(
    "step_rows: a non-finite row or input and a bad dt or substeps or row range are refused") {
  std::mt19937 rng(74);
  const Model<double, 2> model(option_combination(2, 0, 6, WeightPlacement{}));
  const Model<double> dynamic(model.description());
  StepData<double, 2> sd(model);
  Rows r = random_rows(3, 9, rng);
  r.z[5 * 6 + 4] = std::nan("");  // row 5, θ̇_1
  std::vector<double> out = r.z;
  CHECK_THROWS_WITH_AS(step_rows(model, sd, out.data(), r.u.data(), 0, 9, 0.01),
                       "row 5: z[4]: must be finite, got nan", InvalidArgument);
  // Rows before the bad one are stepped, the bad one and those after are not.
  const std::vector<double> stepped =
      reference(dynamic,
                Rows{std::vector<double>(r.z.begin(), r.z.begin() + 30),
                     std::vector<double>(r.u.begin(), r.u.begin() + 5)},
                0.01, 1, StepMethod::rk4);
  CHECK(differing(std::vector<double>(out.begin(), out.begin() + 30), stepped) == 0);
  CHECK(std::memcmp(out.data() + 36, r.z.data() + 36, 18 * sizeof(double)) == 0);
  r.z[5 * 6 + 4] = 0.0;
  r.u[7] = std::numeric_limits<double>::infinity();
  out = r.z;
  CHECK_THROWS_WITH_AS(step_rows(model, sd, out.data(), r.u.data(), 0, 9, 0.01),
                       "row 7: u: must be finite, got inf", InvalidArgument);
  r.u[7] = 1.0;
  CHECK_THROWS_WITH_AS(step_rows(model, sd, out.data(), r.u.data(), 0, 9, 0.0),
                       "dt: must be > 0 and finite, got 0", InvalidArgument);
  CHECK_THROWS_WITH_AS(step_rows(model, sd, out.data(), r.u.data(), 0, 9, 0.01, 0),
                       "substeps: must be >= 1, got 0", InvalidArgument);
  CHECK_THROWS_WITH_AS(step_rows(model, sd, out.data(), r.u.data(), 4, 2, 0.01),
                       "rows: expected 0 <= begin <= end, got [4, 2)", InvalidArgument);
}

namespace {

/// d with its masses, lengths, CoGs, inertias, g and friction coefficients scaled by factors in
/// [0.7, 1.3] (a randomized copy of a vector environment): the flags stay, the numbers change.
Description scaled(Description d, std::mt19937& rng) {
  std::uniform_real_distribution<double> f(0.7, 1.3);
  d.gravity *= f(rng);
  d.coulomb_velocity *= f(rng);
  d.cart.mass *= f(rng);
  d.cart.damping *= f(rng);
  d.cart.coulomb *= f(rng);
  for (LinkSpec& l : d.links) {
    const double com = l.com_or_default(), inertia = l.inertia_or_default();
    l.mass *= f(rng);
    l.length *= f(rng);
    l.com = std::min(com * f(rng), l.length);
    l.inertia = inertia * f(rng);
    l.damping *= f(rng);
    l.coulomb *= f(rng);
    if (l.weight.shape != Shape::none) l.weight.mass *= f(rng);
  }
  return d;
}

/// Each row of r stepped by rk4_step / semi_implicit_euler_step on its own model models[i].
std::vector<double> reference_per_row(const std::vector<Model<double>>& models, const Rows& r,
                                      double dt, int substeps, StepMethod method) {
  std::vector<double> out = r.z;
  for (std::size_t i = 0; i < r.u.size(); ++i) {
    const Model<double>& model = models[i];
    const int nz = 2 * model.nv();
    StepData<double> sd(model);
    Eigen::Map<Eigen::VectorXd> row(out.data() + i * static_cast<std::size_t>(nz), nz);
    for (int s = 0; s < substeps; ++s)
      row = method == StepMethod::rk4 ? rk4_step(model, sd, row, r.u[i], dt)
                                      : semi_implicit_euler_step(model, sd, row, r.u[i], dt);
  }
  return out;
}

/// step_rows on RowModels (models[i] for row i) through `kernel`, as `batched`.
template <int L, int N>
std::vector<double> batched_per_row(const std::vector<Model<double>>& models, const Rows& r,
                                    double dt, int substeps, StepMethod method,
                                    const std::string& kernel) {
  const auto rows = static_cast<std::ptrdiff_t>(r.u.size());
  RowModels<N> per_row(Model<double, N>(models[0].description()), rows);
  for (std::ptrdiff_t i = 0; i < rows; ++i)
    per_row.set(i, Model<double, N>(models[static_cast<std::size_t>(i)].description()));
  StepData<double, N> sd(per_row.base());
  std::vector<double> out = r.z;
  if (kernel == "public") {
    step_rows(per_row, sd, out.data(), r.u.data(), 0, rows, dt, substeps, method);
#ifdef IPEND_HAVE_VECTOR_EXTENSIONS
  } else if (kernel == "sse2") {
    detail::step_rows_lanes<L, 2>(per_row, sd, out.data(), r.u.data(), 0, rows, dt, substeps,
                                  method);
#endif
  } else {
#ifdef IPEND_HAVE_AVX2_DISPATCH
    REQUIRE(detail::have_avx2());
    detail::step_rows_avx2<L>(per_row, sd, out.data(), r.u.data(), 0, rows, dt, substeps, method);
#endif
  }
  return out;
}

}  // namespace

TEST_CASE("step_rows with a model per row: each row has the bits of rk4_step on its own model") {
  std::mt19937 rng(75);
  int compared = 0;
  for (int n = 1; n <= 2; ++n)
    for (int combo = 0; combo < kOptionCombos; combo += 3) {
      Description d =
          option_combination(n, combo, 600u + static_cast<unsigned>(combo), WeightPlacement{});
      if (combo % 4 == 3) {  // Coulomb friction: per-lane c_j and v_c inside tanh
        d.coulomb_velocity = 0.5;
        d.cart.coulomb = 0.7;
        d.links.back().coulomb = 0.02;
      }
      // 1 to 11 rows: every remainder of 4 and 2, a single row, more than two groups.
      const int rows = 1 + combo % 11;
      std::vector<Model<double>> models;
      for (int i = 0; i < rows; ++i) models.emplace_back(scaled(d, rng));
      Rows r = random_rows(n + 1, rows, rng);
      if (rows > 5) r.z[static_cast<std::size_t>(5 * 2 * (n + 1) + 1)] = 1.0e6;  // row 5 falls back
      const StepMethod method = combo % 3 == 2 ? StepMethod::semi_implicit_euler : StepMethod::rk4;
      const int substeps = 1 + combo % 2;
      const double dt = 0.004 + 0.001 * (combo % 5);
      const std::vector<double> expected = reference_per_row(models, r, dt, substeps, method);
      // The same rows on the base model for every row differ: the test sees the per-row models.
      const std::vector<double> on_base = reference(Model<double>(d), r, dt, substeps, method);
      CHECK(differing(on_base, expected) > 0);
      INFO(describe_options(d) << ", " << rows << " rows, substeps " << substeps);
      for (const std::string& kernel : kernels()) {
        INFO("kernel " << kernel);
        if (n == 1) {
          CHECK(
              differing(batched_per_row<1, Eigen::Dynamic>(models, r, dt, substeps, method, kernel),
                        expected) == 0);
          CHECK(differing(batched_per_row<1, 1>(models, r, dt, substeps, method, kernel),
                          expected) == 0);
        } else {
          CHECK(
              differing(batched_per_row<2, Eigen::Dynamic>(models, r, dt, substeps, method, kernel),
                        expected) == 0);
          CHECK(differing(batched_per_row<2, 2>(models, r, dt, substeps, method, kernel),
                          expected) == 0);
        }
        compared += 2 * rows;
      }
    }
  INFO(compared << " rows compared");
  CHECK(compared > 500);
  // A row range that starts inside a block of four rows' constants (as a thread's part may):
  // rows 3 to 9 on their models, the others untouched.
  {
    const Description d2 = option_combination(2, 21, 8, WeightPlacement{});
    std::vector<Model<double>> models;
    for (int i = 0; i < 11; ++i) models.emplace_back(scaled(d2, rng));
    const Rows r = random_rows(3, 11, rng);
    RowModels<2> per_row(Model<double, 2>(d2), 11);
    for (int i = 0; i < 11; ++i)
      per_row.set(i, Model<double, 2>(models[static_cast<std::size_t>(i)].description()));
    StepData<double, 2> sd2(per_row.base());
    const std::vector<double> all = reference_per_row(models, r, 0.01, 1, StepMethod::rk4);
    for (const std::string& kernel : kernels()) {
      INFO("kernel " << kernel);
      std::vector<double> out = r.z;
      if (kernel == "public") step_rows(per_row, sd2, out.data(), r.u.data(), 3, 10, 0.01);
#ifdef IPEND_HAVE_VECTOR_EXTENSIONS
      if (kernel == "sse2")
        detail::step_rows_lanes<2, 2>(per_row, sd2, out.data(), r.u.data(), 3, 10, 0.01, 1,
                                      StepMethod::rk4);
#endif
#ifdef IPEND_HAVE_AVX2_DISPATCH
      if (kernel == "avx2")
        detail::step_rows_avx2<2>(per_row, sd2, out.data(), r.u.data(), 3, 10, 0.01, 1,
                                  StepMethod::rk4);
#endif
      std::vector<double> expected = r.z;
      std::copy(all.begin() + 3 * 6, all.begin() + 10 * 6, expected.begin() + 3 * 6);
      CHECK(differing(out, expected) == 0);
    }
  }
  // Three links: one row at a time, each on its own model.
  std::vector<Model<double>> three;
  const Description d3 = option_combination(3, 13, 4, WeightPlacement{});
  for (int i = 0; i < 5; ++i) three.emplace_back(scaled(d3, rng));
  const Rows r3 = random_rows(4, 5, rng);
  RowModels<Eigen::Dynamic> per_row(three[0], 5);
  for (int i = 0; i < 5; ++i) per_row.set(i, three[static_cast<std::size_t>(i)]);
  StepData<double> sd(three[0]);
  std::vector<double> out = r3.z;
  step_rows(per_row, sd, out.data(), r3.u.data(), 0, 5, 0.01);
  CHECK(differing(out, reference_per_row(three, r3, 0.01, 1, StepMethod::rk4)) == 0);
}

TEST_CASE("RowModels: a row model with other flags and rows past the models are refused") {
  Description d = option_combination(2, 0, 7, WeightPlacement{});
  RowModels<2> models(Model<double, 2>(d), 3);
  Description other = d;
  other.angles = d.angles == Angles::absolute ? Angles::relative : Angles::absolute;
  CHECK_THROWS_WITH_AS(models.set(1, Model<double, 2>(other)),
                       "model: row 1: its angle convention differs from the base model's (rows "
                       "share the code path)",
                       InvalidArgument);
  other = d;
  other.cart.coulomb = 0.5;  // Coulomb friction switched on
  CHECK_THROWS_WITH_AS(models.set(2, Model<double, 2>(other)),
                       "model: row 2: its Coulomb friction (on or off) differs from the base "
                       "model's (rows share the code path)",
                       InvalidArgument);
  CHECK_THROWS_WITH_AS(models.set(3, Model<double, 2>(d)), "row: must be in [0, 3), got 3",
                       InvalidArgument);
  StepData<double, 2> sd(models.base());
  std::vector<double> z(4 * 6, 0.0), u(4, 0.0);
  CHECK_THROWS_WITH_AS(step_rows(models, sd, z.data(), u.data(), 0, 4, 0.01),
                       "rows: end 4 is past the 3 rows of the models", InvalidArgument);
  // A non-finite row is named as step_rows on one model names it.
  z[6 * 2 + 3] = std::nan("");
  CHECK_THROWS_WITH_AS(step_rows(models, sd, z.data(), u.data(), 0, 3, 0.01),
                       "row 2: z[3]: must be finite, got nan", InvalidArgument);
}
