// SPDX-License-Identifier: MIT
#pragma once

/// Identification of model-file fields from recorded runs (`ipend identify`, docs/IDENTIFY.md).
/// Every used sample (q, q̇, q̈, u) gives the equation error of the inverse dynamics
///   r(θ) = W (Y(q, q̇, q̈; g) p(θ) − Q),   Q = (u, 0, …, 0)
/// (the link rows only for the acceleration input, whose cart force is not measured), with p(θ)
/// the base parameters (algorithm/regressor.hpp) of the start model with the fields θ replaced.
/// p is at most quadratic in each field (β = J + m c², …) and Y affine in g, so the three-point
/// differences of p and the g-column of Y are exact: the Jacobian is exact up to rounding.
/// Gauss–Newton on |r|²: columns scaled to unit norm (D), (JD)ᵀ(JD) = V Λ Vᵀ, the step
///   Δθ = −D V_r Λ_r⁻¹ V_rᵀ D Jᵀ r   over the directions with λ_k > rank_tolerance · λ_max,
/// halved until the model is valid (masses > 0, every field ≥ 0 but a CoG) and |r| decreases.
/// The other directions stay at the start values and are reported by name. W is one weight per
/// row channel: 1 in a first pass, then 1 / (that channel's residual RMS) in a second, so that
/// σ² = |r|² / (rows − rank) ≈ 1 and Cov(θ) = σ² D V_r Λ_r⁻¹ V_rᵀ D gives the standard errors.
/// Rates: recorded ones, else the cubic local-polynomial estimate (estimation/rates.hpp);
/// q̈ always estimated (from the recorded rates when there are any).

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Eigenvalues>

#include "ipend/algorithm/crba.hpp"
#include "ipend/algorithm/derivatives.hpp"
#include "ipend/algorithm/forward_dynamics.hpp"
#include "ipend/algorithm/regressor.hpp"
#include "ipend/algorithm/rnea.hpp"
#include "ipend/core/check.hpp"
#include "ipend/estimation/base_parameter_fit.hpp"
#include "ipend/estimation/rates.hpp"
#include "ipend/estimation/measured_run.hpp"
#include "ipend/integration/step.hpp"
#include "ipend/model/model.hpp"

// ipend's own programs (CMake target ipend_control_instances, which defines IPEND_EXTERN_IDENTIFY)
// compile the functions below that run the algorithms once, in src/identify_instances.cpp
// (IPEND_IDENTIFY_INSTANCES): elsewhere they are only declared, saving 30–45 s of compile time
// per including file. Users of the header need neither macro: everything is inline.
#if defined(IPEND_EXTERN_IDENTIFY) && !defined(IPEND_IDENTIFY_INSTANCES)
#define IPEND_IDENTIFY_DECLARATIONS_ONLY
#endif
#if defined(IPEND_EXTERN_IDENTIFY) || defined(IPEND_IDENTIFY_INSTANCES)
#define IPEND_IDENTIFY_API
#else
#define IPEND_IDENTIFY_API inline
#endif

namespace ipend {

struct IdentifyOptions {
  /// Half-width h [s] of the local-polynomial rate estimate.
  double rate_half_width = 0.02;
  /// Relative eigenvalue of (JD)ᵀ(JD) below which a direction counts as not determined.
  double rank_tolerance = 1e-10;
  /// Gauss–Newton iterations per pass, at most.
  int max_iterations = 50;
  /// Length [s] of the simulated segments of the output-error step and report.
  double segment = 0.5;
  /// The recorded input between samples in the simulated segments: linear (a sampled continuous
  /// signal, as ipend simulate's force column) or held (a digital controller's zero-order hold).
  bool input_held = false;
  /// Refine the equation-error fit by minimizing the output error (Levenberg–Marquardt).
  bool output_error = true;
  /// Levenberg–Marquardt iterations of the output-error step, at most.
  int output_iterations = 20;
};

/// One fitted field: its path, start and fitted value and standard error. Not identifiable: a
/// held direction reaches the field, so its value rests on its start value (it may still have
/// moved along the determined directions) and its standard error is not given (0).
struct FieldEstimate {
  std::string path;
  double start = 0.0, value = 0.0, standard_error = 0.0;
  double equation_error = 0.0;  ///< the value after the equation-error step
  bool identifiable = true;
};

/// The fit of one run's data: the samples used, the equation-error RMS per coordinate row (N,
/// N·m; the cart row only for the force input) and the output-error RMS per coordinate (m, rad)
/// of segments simulated from measured states with the recorded input.
struct RunResidual {
  std::string name;
  int samples = 0;
  std::vector<double> equation_rms, output_rms;
};

struct IdentifyResult {
  Description model;  ///< the start model with the fitted fields replaced
  std::vector<FieldEstimate> fields;
  std::vector<std::string> unidentifiable;  ///< directions held at the start, in field names
  BaseParameterFit base;                    ///< the linear fit of p on the same weighted rows
  std::vector<RunResidual> runs;
  int iterations = 0;         ///< Gauss–Newton iterations of the equation-error step
  int output_iterations = 0;  ///< Levenberg–Marquardt iterations of the output-error step
  double rate_bandwidth = 0.0, acceleration_bandwidth = 0.0;  ///< [Hz], at the median dt
  bool estimated_rates = false;
  int error_lag = 0;  ///< samples over which rate-estimate errors correlate (2 h / dt)
};

namespace detail {

/// The fittable fields of a model, in the order `--fit` lists them.
inline std::vector<std::string> fit_field_kinds() {
  return {"gravity",         "cart.mass",         "cart.damping",         "cart.coulomb",
          "links.*.mass",    "links.*.com",       "links.*.inertia",      "links.*.damping",
          "links.*.coulomb", "links.*.weight.mass", "links.*.weight.position"};
}

/// The field at `path` of d (com and inertia made explicit from their defaults), or null: the
/// fields number_field reads but coulomb_velocity and the lengths, which are not fitted.
inline double* field_pointer(Description& d, const std::string& path) {
  if (path == "coulomb_velocity") return nullptr;
  if (path.size() > 7 && path.compare(path.size() - 7, 7, ".length") == 0) return nullptr;
  return number_field(d, path);
}

/// The lower bound of a field: the CoG is free (the model checks it), every other field ≥ 0.
inline double field_lower_bound(const std::string& path) {
  return path.size() > 4 && path.compare(path.size() - 4, 4, ".com") == 0 ? -1e300 : 0.0;
}

/// Whether a field scales with the masses when the whole model is scaled (all but the lengths
/// com and weight.position, and g).
inline bool mass_like(const std::string& path) {
  const auto ends = [&](const std::string& tail) {
    return path.size() >= tail.size() && path.compare(path.size() - tail.size(), tail.size(), tail) == 0;
  };
  return path != "gravity" && !ends(".com") && !ends(".weight.position");
}

/// d with the fields set to theta; false when the result is not a valid model.
inline bool set_fields(Description& d, const std::vector<std::string>& paths,
                       const Eigen::VectorXd& theta) {
  for (std::size_t f = 0; f < paths.size(); ++f)
    *field_pointer(d, paths[f]) = theta(static_cast<Eigen::Index>(f));
  try {
    const Model<double> check(d);
    (void)check;
    return true;
  } catch (const InvalidArgument&) {
    return false;
  }
}

/// P = ∂p/∂θ at θ (p0 = p(θ)): three-point forward differences, exact up to rounding because p
/// is at most quadratic in each field; forward so that a field at its bound 0 stays valid.
#ifndef IPEND_IDENTIFY_DECLARATIONS_ONLY
inline Eigen::MatrixXd base_parameter_jacobian(const Description& start,
                                               const std::vector<std::string>& paths,
                                               const Eigen::VectorXd& theta,
                                               const Eigen::VectorXd& p0) {
  Eigen::MatrixXd P(p0.size(), theta.size());
  for (Eigen::Index f = 0; f < theta.size(); ++f) {
    const double h = 1e-3 * std::max(std::abs(theta(f)), 1e-2);
    Eigen::VectorXd t1 = theta, t2 = theta;
    t1(f) += h;
    t2(f) += 2 * h;
    Description d1 = start, d2 = start;
    set_fields(d1, paths, t1);
    set_fields(d2, paths, t2);
    P.col(f) = (-3.0 * p0 + 4.0 * base_parameters(Model<double>(d1)) -
                base_parameters(Model<double>(d2))) / (2.0 * h);
  }
  return P;
}
#endif

}  // namespace detail

/// The field paths a `--fit` list names: each entry a path (`cart.mass`, `links.2.inertia`,
/// `links.1.weight.mass`, `gravity`; links count from 1 as θ_1 does) or a pattern with `*` for
/// every link. Throws InvalidArgument "fit: …" naming the entry for an unknown field, a link
/// that does not exist, a weight field of a link without a weight, a field named twice, or an
/// empty list.
inline std::vector<std::string> expand_fit_fields(const Description& d,
                                                  const std::vector<std::string>& entries) {
  std::vector<std::string> paths;
  if (entries.empty()) detail::fail("fit", "names no field");
  std::string kinds;
  for (const std::string& k : detail::fit_field_kinds()) kinds += (kinds.empty() ? "" : ", ") + k;
  for (const std::string& e : entries) {
    std::vector<std::string> expanded;
    if (e.rfind("links.*.", 0) == 0) {
      for (std::size_t i = 1; i <= d.links.size(); ++i) {
        Description probe = d;
        const std::string path = "links." + std::to_string(i) + e.substr(7);
        if (detail::field_pointer(probe, path)) expanded.push_back(path);
      }
      if (expanded.empty())
        detail::fail("fit", "'" + detail::shown(e) + "' is no field of any link (fittable: " + kinds + ")");
    } else {
      Description probe = d;
      if (!detail::field_pointer(probe, e)) {
        std::string why = "is not a fittable field (fittable: " + kinds + ")";
        if (e.rfind("links.", 0) == 0 && e.find(".weight.") != std::string::npos)
          why = "is not a field of this model: no such link, or the link has no weight";
        else if (e.rfind("links.", 0) == 0)
          why = "is not a field of this model (links count 1 … " + std::to_string(d.links.size()) +
                "; fittable: " + kinds + ")";
        detail::fail("fit", "'" + detail::shown(e) + "' " + why);
      }
      expanded.push_back(e);
    }
    for (const std::string& p : expanded) {
      if (std::find(paths.begin(), paths.end(), p) != paths.end())
        detail::fail("fit", "'" + p + "' is named twice");
      paths.push_back(p);
    }
  }
  return paths;
}

/// A direction of the fields in words, largest components first ("0.58 cart.mass + …").
inline std::string describe_field_direction(const Eigen::VectorXd& direction,
                                            const std::vector<std::string>& paths) {
  std::vector<int> order(static_cast<std::size_t>(direction.size()));
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  std::sort(order.begin(), order.end(),
            [&](int a, int b) { return std::abs(direction(a)) > std::abs(direction(b)); });
  const double sign = direction(order.front()) < 0 ? -1.0 : 1.0;
  std::string r;
  for (int i : order) {
    const double c = sign * direction(i);
    if (std::abs(c) < 1e-3) break;
    const std::string number = format_number(std::round(std::abs(c) * 1000) / 1000);
    r += (r.empty() ? (c < 0 ? "-" : "") : (c < 0 ? " - " : " + ")) + number + " " +
         paths[static_cast<std::size_t>(i)];
  }
  return r;
}

namespace detail {

/// The used samples of one run (those with a full rate window), from sample `first` on.
struct UsedSamples {
  std::vector<DynamicsSample> samples;
  int first = 0;
};

/// The samples of the runs as DynamicsSamples (rates estimated where not recorded), with the
/// bandwidths of the estimate at the first run's median sample interval.
#ifndef IPEND_IDENTIFY_DECLARATIONS_ONLY
inline std::vector<UsedSamples> run_samples(const Model<double>& model,
                                                            const std::vector<MeasuredRun>& runs,
                                                            const IdentifyOptions& o,
                                                            IdentifyResult& result) {
  const int nv = model.nv();
  if (runs.empty()) fail("runs", "must hold at least 1 run, got 0");
  std::vector<UsedSamples> all;
  for (const MeasuredRun& run : runs) {
    const std::string at = run.name.empty() ? "runs[" + std::to_string(all.size()) + "]" : run.name;
    const auto samples = static_cast<Eigen::Index>(run.t.size());
    if (run.q.rows() != samples || run.q.cols() != nv)
      fail(at + ".q", "must be " + std::to_string(samples) + " x " + std::to_string(nv) +
                          " (samples x coordinates), got " + std::to_string(run.q.rows()) + " x " +
                          std::to_string(run.q.cols()));
    if (run.v.cols() != 0 && (run.v.rows() != samples || run.v.cols() != nv))
      fail(at + ".v", "must be empty or " + std::to_string(samples) + " x " + std::to_string(nv));
    const bool force = model.input() == Input::force;
    if (run.u.size() != samples && !(run.u.size() == 0 && !force))
      fail(at + ".u", "must have one entry per sample (" + std::to_string(samples) + "), got " +
                          std::to_string(run.u.size()));
    if (samples < 2) fail(at, "has " + std::to_string(samples) + " sample; identification needs a record");
    for (Eigen::Index k = 1; k < samples; ++k)
      if (!(run.t[static_cast<std::size_t>(k)] > run.t[static_cast<std::size_t>(k - 1)]))
        fail(at + ".t", "must increase (sample " + std::to_string(k) + ")");
    if (!run.q.allFinite() || !run.v.allFinite() || !run.u.allFinite())
      fail(at, "holds a value that is not finite");
    RateEstimate positions, rates;
    positions = estimate_rates(run.t, run.q, o.rate_half_width);
    const bool recorded = run.v.cols() != 0;
    if (recorded) rates = estimate_rates(run.t, run.v, o.rate_half_width);
    if (!recorded) result.estimated_rates = true;
    UsedSamples used;
    used.first = positions.first;
    std::vector<DynamicsSample>& s = used.samples;
    for (int i = positions.first; i <= positions.last; ++i) {
      DynamicsSample x;
      x.q = run.q.row(i).transpose();
      x.v = recorded ? Eigen::VectorXd(run.v.row(i).transpose())
                     : Eigen::VectorXd(positions.rate.row(i).transpose());
      x.qdd = recorded ? Eigen::VectorXd(rates.rate.row(i).transpose())
                       : Eigen::VectorXd(positions.acceleration.row(i).transpose());
      if (run.u.size() > 0) x.u = run.u(i);
      if (!force && run.u.size() > 0) x.qdd(0) = run.u(i);
      s.push_back(x);
    }
    all.push_back(used);
    std::vector<double> dt(run.t.size() - 1);
    for (std::size_t k = 0; k + 1 < run.t.size(); ++k) dt[k] = run.t[k + 1] - run.t[k];
    std::nth_element(dt.begin(), dt.begin() + static_cast<long>(dt.size() / 2), dt.end());
    const double median = dt[dt.size() / 2];
    result.error_lag = std::max(result.error_lag,
                                2 * static_cast<int>(std::floor(o.rate_half_width / median + 1e-9)));
    if (all.size() == 1) {
      const RateBandwidth b = rate_filter_bandwidth(median, o.rate_half_width);
      result.rate_bandwidth = b.rate;
      result.acceleration_bandwidth = b.acceleration;
    }
  }
  return all;
}
#endif

}  // namespace detail

namespace detail {

/// One RK4 step of ż = (v, q̈(q, v, u(t))) over dt with u(t) linear from u0 to u1 (u0 held when
/// u1 = u0), in place.
#ifndef IPEND_IDENTIFY_DECLARATIONS_ONLY
inline void rk4_input_step(const Model<double>& model, Data<double>& data, Eigen::VectorXd& z,
                           double u0, double u1, double dt, Eigen::VectorXd& stage,
                           Eigen::VectorXd& slope, Eigen::VectorXd& sum) {
  const int nv = model.nv();
  const double c[4] = {0.0, 0.5, 0.5, 1.0}, w[4] = {1.0, 2.0, 2.0, 1.0};
  sum.setZero();
  for (int s = 0; s < 4; ++s) {
    stage = s == 0 ? z : Eigen::VectorXd(z + c[s] * dt * slope);
    const Eigen::VectorXd& qdd = forward_dynamics(model, data, stage.head(nv), stage.tail(nv),
                                                  u0 + c[s] * (u1 - u0));
    slope << stage.tail(nv), qdd;
    sum += w[s] * slope;
  }
  z += dt / 6.0 * sum;
}
#endif

}  // namespace detail

/// The output-error RMS per coordinate (m, rad) of `model` on one run: from the measured state at
/// the start of every segment of `segment` s, RK4 over each sample interval with the recorded
/// input linear between samples (or held: `input_held`), compared with the recorded positions at every sample of the segment. With
/// `predicted`, the simulated positions go there (one row per sample of the run; NaN where the
/// segments do not reach, the measured state at each segment's start).
IPEND_IDENTIFY_API std::vector<double> output_error_rms(const Model<double>& model,
                                                        const MeasuredRun& run,
                                                        const std::vector<DynamicsSample>& samples,
                                                        int first, double segment, bool input_held,
                                                        Eigen::MatrixXd* predicted = nullptr)
#ifdef IPEND_IDENTIFY_DECLARATIONS_ONLY
    ;
#else
{
  const int nv = model.nv();
  Data<double> data(model);
  Eigen::VectorXd stage(2 * nv), slope(2 * nv), sum_k(2 * nv);
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(nv), z(2 * nv);
  if (predicted)
    *predicted = Eigen::MatrixXd::Constant(static_cast<Eigen::Index>(run.t.size()), nv,
                                           std::numeric_limits<double>::quiet_NaN());
  long count = 0;
  const int used = static_cast<int>(samples.size());
  const auto time = [&](int k) { return run.t[static_cast<std::size_t>(k)]; };
  int i = 0;
  while (i + 1 < used) {
    const int k0 = first + i;
    z << samples[static_cast<std::size_t>(i)].q, samples[static_cast<std::size_t>(i)].v;
    if (predicted) predicted->row(k0) = z.head(nv).transpose();
    int j = i;
    while (j + 1 < used && time(first + j + 1) - time(k0) <= segment * (1.0 + 1e-9)) {
      const int k = first + j;
      const DynamicsSample& x = samples[static_cast<std::size_t>(j)];
      const DynamicsSample& next = samples[static_cast<std::size_t>(j + 1)];
      const bool force = model.input() == Input::force;
      const double u0 = force ? x.u : x.qdd(0), u1 = input_held ? u0 : force ? next.u : next.qdd(0);
      detail::rk4_input_step(model, data, z, u0, u1, time(k + 1) - time(k), stage, slope, sum_k);
      if (!z.allFinite()) break;
      sum += (z.head(nv) - run.q.row(k + 1).transpose()).cwiseAbs2();
      if (predicted) predicted->row(k + 1) = z.head(nv).transpose();
      ++count;
      ++j;
    }
    i = std::max(j, i + 1);
  }
  std::vector<double> r(static_cast<std::size_t>(nv), 0.0);
  for (int c = 0; c < nv; ++c) r[static_cast<std::size_t>(c)] = count ? std::sqrt(sum(c) / count) : 0.0;
  return r;
}
#endif

/// The positions `model` predicts for one run, segment by segment as output_error_rms simulates
/// them (for a plot of measured against simulated).
IPEND_IDENTIFY_API Eigen::MatrixXd segment_predictions(const Description& model_file,
                                                       const MeasuredRun& run,
                                                       const IdentifyOptions& o = {})
#ifdef IPEND_IDENTIFY_DECLARATIONS_ONLY
    ;
#else
{
  const Model<double> model(model_file);
  IdentifyResult scratch;
  const std::vector<detail::UsedSamples> used = detail::run_samples(model, {run}, o, scratch);
  Eigen::MatrixXd predicted;
  output_error_rms(model, run, used[0].samples, used[0].first, o.segment, o.input_held, &predicted);
  return predicted;
}
#endif

/// The residuals of `model` on each run: the equation error RMS per coordinate row and the
/// output error RMS per coordinate over segments of o.segment s (RunResidual). Throws as identify
/// does for bad runs.
IPEND_IDENTIFY_API std::vector<RunResidual> run_residuals(const Description& model_file,
                                                          const std::vector<MeasuredRun>& runs,
                                                          const IdentifyOptions& o = {})
#ifdef IPEND_IDENTIFY_DECLARATIONS_ONLY
    ;
#else
{
  const Model<double> model(model_file);
  if (model.simplified())
    detail::fail("model", "the simplified model has no regressor form (its cart row is m x'' = F)");
  IdentifyResult scratch;
  const std::vector<detail::UsedSamples> per_run = detail::run_samples(model, runs, o, scratch);
  const int nv = model.nv(), first = model.input() == Input::force ? 0 : 1;
  Data<double> data(model);
  std::vector<RunResidual> out;
  for (std::size_t k = 0; k < runs.size(); ++k) {
    RunResidual rr;
    rr.name = runs[k].name;
    rr.samples = static_cast<int>(per_run[k].samples.size());
    Eigen::VectorXd sum = Eigen::VectorXd::Zero(nv);
    for (const DynamicsSample& x : per_run[k].samples) {
      Eigen::VectorXd e = rnea(model, data, x.q, x.v, x.qdd);
      if (first == 0) e(0) -= x.u;
      sum += e.cwiseAbs2();
    }
    for (int c = first; c < nv; ++c) rr.equation_rms.push_back(std::sqrt(sum(c) / std::max(rr.samples, 1)));
    rr.output_rms = output_error_rms(model, runs[k], per_run[k].samples, per_run[k].first, o.segment, o.input_held);
    out.push_back(rr);
  }
  return out;
}
#endif

namespace detail {

/// The output error of fields θ on the runs' segments and, with `jacobian`, its exact
/// sensitivities: from the measured state (q, q̇) at each segment's start, RK4 over each sample
/// interval with the recorded input held, and along with it the forward sensitivity S = ∂z/∂θ
/// through RK4's stages, K_i = f_z(z_i) (S + c_i h K_{i−1}) + f_θ(z_i), with
/// f_θ = (0, ∂q̈/∂θ) and ∂q̈/∂θ = −M⁻¹ Y(q, q̇, q̈) ∂p/∂θ (M q̈ + h = Y p = Q: Q does not depend
/// on θ; the acceleration input solves the link rows only). Residual rows w_c (q_c − q_c,measured)
/// at every simulated sample; JᵀJ, Jᵀr and each segment's score Σ J_kᵀ r_k are accumulated.
struct OutputError {
  double cost = 0.0;
  long rows = 0;
  Eigen::MatrixXd JtJ;
  Eigen::VectorXd Jtr;
  std::vector<Eigen::VectorXd> segment_scores;
};

#ifndef IPEND_IDENTIFY_DECLARATIONS_ONLY
inline bool output_error(const Description& start, const std::vector<std::string>& paths,
                         const std::vector<MeasuredRun>& runs, const std::vector<UsedSamples>& per_run,
                         double segment, bool input_held, const Eigen::VectorXd& weights,
                         const Eigen::VectorXd& theta, bool jacobian, OutputError& out) {
  Description d = start;
  if (!set_fields(d, paths, theta)) return false;
  const Model<double> model(d);
  const int n = model.links(), nv = n + 1, np = base_parameter_count(n);
  const auto F = static_cast<Eigen::Index>(paths.size());
  const long gravity_at = std::find(paths.begin(), paths.end(), "gravity") - paths.begin();
  const bool fit_gravity = gravity_at < F, force = model.input() == Input::force;
  Description lifted = d;
  lifted.gravity += 1.0;
  const Model<double> model_g(lifted);
  const Eigen::VectorXd p = base_parameters(model);
  const Eigen::MatrixXd P = jacobian ? base_parameter_jacobian(start, paths, theta, p) : Eigen::MatrixXd(np, F);
  Data<double> data(model), data_y(model), data_m(model), data_g(model_g);
  Eigen::VectorXd stage_z(2 * nv), stage_slope(2 * nv), stage_sum(2 * nv);
  Eigen::LLT<Eigen::MatrixXd> llt(nv), llt_links(n);
  Eigen::MatrixXd Y(nv, np), Yg(nv, np), YP(nv, F), dqdd(nv, F), S(2 * nv, F), Z(2 * nv, F),
      K(2 * nv, F), sum_K(2 * nv, F), row(nv, F);
  Eigen::VectorXd z(2 * nv), zs(2 * nv), k(2 * nv), sum_k(2 * nv), e(nv);
  // k_i and K_i at the stage state zs with sensitivity Z.
  const auto stage = [&](double u) {
    const Eigen::VectorXd& qdd = forward_dynamics_derivatives(model, data, zs.head(nv), zs.tail(nv), u);
    k << zs.tail(nv), qdd;
    regressor(model, data_y, zs.head(nv), zs.tail(nv), qdd, Y);
    YP.noalias() = Y.lazyProduct(P);  // small: no GEMM dispatch
    if (fit_gravity) {
      regressor(model_g, data_g, zs.head(nv), zs.tail(nv), qdd, Yg);
      YP.col(gravity_at).noalias() = (Yg - Y).lazyProduct(p);
    }
    const Eigen::MatrixXd& M = crba(model, data_m, zs.head(nv));
    if (force) {
      llt.compute(M);
      dqdd = YP;
      llt.solveInPlace(dqdd);
    } else {
      dqdd.row(0).setZero();
      llt_links.compute(M.bottomRightCorner(n, n));
      dqdd.bottomRows(n) = YP.bottomRows(n);
      llt_links.solveInPlace(dqdd.bottomRows(n));
    }
    K.topRows(nv) = Z.bottomRows(nv);
    K.bottomRows(nv).noalias() = data.dqdd_dq.lazyProduct(Z.topRows(nv));
    K.bottomRows(nv).noalias() += data.dqdd_dv.lazyProduct(Z.bottomRows(nv));
    K.bottomRows(nv) -= dqdd;
  };
  out = OutputError();
  if (jacobian) {
    out.JtJ = Eigen::MatrixXd::Zero(F, F);
    out.Jtr = Eigen::VectorXd::Zero(F);
  }
  const double c[4] = {0.0, 0.5, 0.5, 1.0}, wt[4] = {1.0, 2.0, 2.0, 1.0};
  for (std::size_t r = 0; r < runs.size(); ++r) {
    const MeasuredRun& run = runs[r];
    const std::vector<DynamicsSample>& samples = per_run[r].samples;
    const int first = per_run[r].first, used = static_cast<int>(samples.size());
    const auto time = [&](int i) { return run.t[static_cast<std::size_t>(i)]; };
    int i = 0;
    while (i + 1 < used) {
      const int k0 = first + i;
      z << samples[static_cast<std::size_t>(i)].q, samples[static_cast<std::size_t>(i)].v;
      S.setZero();
      Eigen::VectorXd score = Eigen::VectorXd::Zero(jacobian ? F : 0);
      int j = i;
      while (j + 1 < used && time(first + j + 1) - time(k0) <= segment * (1.0 + 1e-9)) {
        const int kk = first + j;
        const DynamicsSample& x = samples[static_cast<std::size_t>(j)];
        const DynamicsSample& next = samples[static_cast<std::size_t>(j + 1)];
        const double u0 = force ? x.u : x.qdd(0), u1 = input_held ? u0 : force ? next.u : next.qdd(0);
        const double dt = time(kk + 1) - time(kk);
        if (!jacobian) {
          rk4_input_step(model, data, z, u0, u1, dt, stage_z, stage_slope, stage_sum);
        } else {
          sum_k.setZero();
          sum_K.setZero();
          for (int s = 0; s < 4; ++s) {
            if (s == 0) {
              zs = z;
              Z = S;
            } else {
              zs = z + c[s] * dt * k;
              Z = S + c[s] * dt * K;
            }
            stage(u0 + c[s] * (u1 - u0));
            sum_k += wt[s] * k;
            sum_K += wt[s] * K;
          }
          z += dt / 6.0 * sum_k;
          S += dt / 6.0 * sum_K;
        }
        if (!z.allFinite()) return false;
        e = weights.cwiseProduct(z.head(nv) - run.q.row(kk + 1).transpose());
        out.cost += e.squaredNorm();
        out.rows += nv;
        if (jacobian) {
          row = weights.asDiagonal() * S.topRows(nv);
          out.JtJ.noalias() += row.transpose().lazyProduct(row);
          const Eigen::VectorXd g = row.transpose().lazyProduct(e);
          out.Jtr += g;
          score += g;
        }
        ++j;
      }
      if (jacobian) out.segment_scores.push_back(score);
      i = std::max(j, i + 1);
    }
  }
  return std::isfinite(out.cost);
}
#endif

/// The output-error step (identify): Levenberg–Marquardt from the equation-error fit θ on the
/// output error of every segment, rows weighted by 1 / (each coordinate's output-error RMS at
/// the start of the step), in the directions the equation error determined (the held ones stay
/// held), bounds as in the equation-error step. Standard errors clustered by segment (each
/// starts afresh from a measured state; errors within one are correlated):
/// Cov = (JᵀJ)⁺ (Σ_s g_s g_sᵀ) (JᵀJ)⁺, g_s the segment's score.
#ifndef IPEND_IDENTIFY_DECLARATIONS_ONLY
inline void refine_output_error(const Description& start, const std::vector<std::string>& paths,
                                const std::vector<MeasuredRun>& runs,
                                const std::vector<UsedSamples>& per_run, const IdentifyOptions& o,
                                const std::vector<Eigen::VectorXd>& held, const Eigen::VectorXd& held_scale,
                                Eigen::VectorXd& theta, Eigen::MatrixXd& covariance,
                                IdentifyResult& result) {
  const auto F = static_cast<Eigen::Index>(paths.size());
  const int nv = static_cast<int>(start.links.size()) + 1;
  // Weights: 1 / RMS per coordinate of the equation-error fit's output error.
  Eigen::VectorXd weights = Eigen::VectorXd::Ones(nv);
  {
    Description d = start;
    set_fields(d, paths, theta);
    const Model<double> model(d);
    double largest = 0.0;
    Eigen::VectorXd rms = Eigen::VectorXd::Zero(nv), sum = Eigen::VectorXd::Zero(nv);
    long count = 0;
    for (std::size_t r = 0; r < runs.size(); ++r) {
      const std::vector<double> e = output_error_rms(model, runs[r], per_run[r].samples, per_run[r].first, o.segment, o.input_held);
      const long m = static_cast<long>(per_run[r].samples.size());
      for (int c = 0; c < nv; ++c) sum(c) += e[static_cast<std::size_t>(c)] * e[static_cast<std::size_t>(c)] * m;
      count += m;
    }
    for (int c = 0; c < nv; ++c) largest = std::max(largest, rms(c) = std::sqrt(sum(c) / std::max(count, 1L)));
    if (!(largest > 0.0)) return;  // the fit already reproduces the runs exactly
    for (int c = 0; c < nv; ++c) weights(c) = 1.0 / std::max(rms(c), 1e-9 * largest);
  }
  // The held directions as unit vectors in θ.
  std::vector<Eigen::VectorXd> fixed;
  for (const Eigen::VectorXd& h : held) {
    Eigen::VectorXd u = held_scale.asDiagonal() * h;
    for (const Eigen::VectorXd& f : fixed) u -= f.dot(u) * f;
    if (u.norm() > 1e-12) fixed.push_back(u / u.norm());
  }
  OutputError current, trial_error;
  if (!output_error(start, paths, runs, per_run, o.segment, o.input_held, weights, theta, true, current)) return;
  double lambda = 1e-3;
  Eigen::MatrixXd basis;  // the free directions, scaled coordinates
  Eigen::VectorXd D(F);
  const auto free_basis = [&]() {
    for (Eigen::Index f = 0; f < F; ++f)
      D(f) = current.JtJ(f, f) > 0.0 ? 1.0 / std::sqrt(current.JtJ(f, f)) : 1.0;
    Eigen::MatrixXd Q = Eigen::MatrixXd::Identity(F, F);
    for (const Eigen::VectorXd& f : fixed) {
      Eigen::VectorXd s = D.cwiseInverse().asDiagonal() * f;  // a held direction in scaled coordinates
      s /= s.norm();
      Q -= s * s.transpose();
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(Q);
    std::vector<Eigen::Index> keep;
    for (Eigen::Index k = 0; k < F; ++k)
      if (eig.eigenvalues()(k) > 0.5) keep.push_back(k);
    basis.resize(F, static_cast<Eigen::Index>(keep.size()));
    for (std::size_t k = 0; k < keep.size(); ++k) basis.col(static_cast<Eigen::Index>(k)) = eig.eigenvectors().col(keep[k]);
  };
  for (int it = 0; it < o.output_iterations; ++it) {
    free_basis();
    if (basis.cols() == 0) break;
    const Eigen::MatrixXd A = basis.transpose() * D.asDiagonal() * current.JtJ * D.asDiagonal() * basis;
    const Eigen::VectorXd g = basis.transpose() * D.asDiagonal() * current.Jtr;
    // Converged when even the full Gauss–Newton step would lower the cost by less than the
    // threshold below (the quadratic model's decrease gᵀ A⁻¹ g): no trial, no new Jacobian.
    if (g.dot(A.ldlt().solve(g)) <= 1e-6 * current.cost) break;
    bool accepted = false;
    while (lambda < 1e10) {
      Eigen::MatrixXd damped = A;
      damped.diagonal() += lambda * A.diagonal().cwiseMax(1e-12);
      const Eigen::VectorXd step = D.asDiagonal() * (basis * damped.ldlt().solve(-g));
      Eigen::VectorXd trial = theta + step;
      for (Eigen::Index f = 0; f < F; ++f)
        trial(f) = std::max(trial(f), field_lower_bound(paths[static_cast<std::size_t>(f)]));
      if (output_error(start, paths, runs, per_run, o.segment, o.input_held, weights, trial, false, trial_error) &&
          trial_error.cost < current.cost) {
        const double gain = current.cost - trial_error.cost;
        theta = trial;
        output_error(start, paths, runs, per_run, o.segment, o.input_held, weights, theta, true, current);
        lambda = std::max(lambda / 3.0, 1e-9);
        accepted = gain > 1e-6 * current.cost;  // below this the change is far inside the error bars
        break;
      }
      lambda *= 4.0;
    }
    ++result.output_iterations;
    if (!accepted) break;
  }
  free_basis();
  if (basis.cols() == 0) return;
  const Eigen::MatrixXd A = basis.transpose() * D.asDiagonal() * current.JtJ * D.asDiagonal() * basis;
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(A);
  Eigen::MatrixXd inverse = Eigen::MatrixXd::Zero(A.rows(), A.rows());
  for (Eigen::Index k = 0; k < A.rows(); ++k)
    if (eig.eigenvalues()(k) > 1e-12 * eig.eigenvalues().maxCoeff())
      inverse += eig.eigenvectors().col(k) * eig.eigenvectors().col(k).transpose() / eig.eigenvalues()(k);
  const Eigen::MatrixXd pinv = D.asDiagonal() * basis * inverse * basis.transpose() * D.asDiagonal();
  // Centred: the mean score is the gradient left where the iterations stopped, not noise.
  Eigen::VectorXd mean = Eigen::VectorXd::Zero(F);
  for (const Eigen::VectorXd& g : current.segment_scores) mean += g;
  if (!current.segment_scores.empty()) mean /= static_cast<double>(current.segment_scores.size());
  Eigen::MatrixXd S = Eigen::MatrixXd::Zero(F, F);
  for (const Eigen::VectorXd& g : current.segment_scores) S.noalias() += (g - mean) * (g - mean).transpose();
  covariance = pinv * S * pinv;
}
#endif

}  // namespace detail

/// Fits `fields` (expand_fit_fields' entries) of `start` to the runs (each of the model's number
/// of links, force or acceleration input as the model's). Throws InvalidArgument naming the
/// argument for bad input, a field with no effect on the used rows, or the simplified model.
IPEND_IDENTIFY_API IdentifyResult identify(const Description& start,
                                           const std::vector<MeasuredRun>& runs,
                                           const std::vector<std::string>& field_entries,
                                           const IdentifyOptions& o = {})
#ifdef IPEND_IDENTIFY_DECLARATIONS_ONLY
    ;
#else
{
  using detail::fail;
  const Model<double> model0(start);
  if (model0.simplified())
    fail("model", "the simplified model has no regressor form (its cart row is m x'' = F)");
  if (!(o.rank_tolerance > 0.0 && o.rank_tolerance < 1.0))
    fail("rank_tolerance", "must be in (0, 1), got " + format_number(o.rank_tolerance));
  if (o.max_iterations < 1) fail("max_iterations", "must be >= 1");
  if (!(o.segment > 0.0) || !std::isfinite(o.segment))
    fail("segment", "must be finite and > 0 s, got " + format_number(o.segment));
  const std::vector<std::string> paths = expand_fit_fields(start, field_entries);
  const int n = model0.links(), nv = n + 1, np = base_parameter_count(n);
  const auto F = static_cast<Eigen::Index>(paths.size());
  IdentifyResult result;
  const std::vector<detail::UsedSamples> per_run = detail::run_samples(model0, runs, o, result);

  // The rows, at the start model's g: A p = b, and G = ∂A/∂g when gravity is fitted.
  const int first = model0.input() == Input::force ? 0 : 1, per_sample = nv - first;
  long total = 0;
  for (const auto& s : per_run) total += static_cast<long>(s.samples.size());
  if (total * per_sample < F)
    fail("runs", std::to_string(total) + " usable samples for " + std::to_string(F) + " fields");
  const auto rows = static_cast<Eigen::Index>(total * per_sample);
  const long gravity_at = std::find(paths.begin(), paths.end(), "gravity") - paths.begin();
  const bool fit_gravity = gravity_at < F;
  Description lifted = start;
  lifted.gravity = start.gravity + 1.0;
  const Model<double> model_g(lifted);
  Data<double> data(model0), data_g(model_g);
  Eigen::MatrixXd A(rows, np), G(fit_gravity ? rows : 0, np), Y(nv, np), Yg(nv, np);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(rows);
  Eigen::VectorXi channel(rows);
  std::vector<DynamicsSample> flat;
  flat.reserve(static_cast<std::size_t>(total));
  Eigen::Index at = 0;
  for (const auto& s : per_run)
    for (const DynamicsSample& x : s.samples) {
      regressor(model0, data, x.q, x.v, x.qdd, Y);
      A.middleRows(at, per_sample) = Y.bottomRows(per_sample);
      if (fit_gravity) {
        regressor(model_g, data_g, x.q, x.v, x.qdd, Yg);
        G.middleRows(at, per_sample) = (Yg - Y).bottomRows(per_sample);
      }
      if (first == 0) b(at) = x.u;
      for (int c = 0; c < per_sample; ++c) channel(at + c) = first + c;
      at += per_sample;
      flat.push_back(x);
    }

  // p(θ) and P = ∂p/∂θ by three-point differences (exact: p is at most quadratic in a field).
  Eigen::VectorXd theta(F);
  {
    Description d = start;
    for (Eigen::Index f = 0; f < F; ++f) theta(f) = *detail::field_pointer(d, paths[static_cast<std::size_t>(f)]);
  }
  const Eigen::VectorXd theta0 = theta;
  const auto base_of = [&](const Eigen::VectorXd& th, Eigen::VectorXd& p) {
    Description d = start;
    if (!detail::set_fields(d, paths, th)) return false;
    p = base_parameters(Model<double>(d));
    return true;
  };
  const auto jacobian_p = [&](const Eigen::VectorXd& th, Eigen::MatrixXd& P) {
    Eigen::VectorXd p0;
    base_of(th, p0);
    P = detail::base_parameter_jacobian(start, paths, th, p0);
  };

  // The entries of p the used rows see (the acceleration input's link rows: no m, δ_0, c_0).
  Eigen::VectorXd seen = Eigen::VectorXd::Ones(np);
  if (first == 1) seen(0) = seen(2 * n + 1) = seen(3 * n + 2) = 0.0;
  {
    Eigen::MatrixXd P;
    jacobian_p(theta, P);
    // (Relative to the column: the differences carry rounding errors of ~1e-13.)
    for (Eigen::Index f = 0; f < F; ++f)
      if (f != gravity_at && (seen.asDiagonal() * P.col(f)).cwiseAbs().maxCoeff() <=
                                 1e-9 * P.col(f).cwiseAbs().maxCoeff())
        fail("fit", "'" + paths[static_cast<std::size_t>(f)] + "' has no effect on the " +
                        (first == 1 ? "links' rows (the acceleration input measures no cart force)"
                                    : "dynamics of this model"));
  }

  Eigen::VectorXd w = Eigen::VectorXd::Ones(nv);
  const auto residual = [&](const Eigen::VectorXd& th, Eigen::VectorXd& r) {
    Eigen::VectorXd p;
    if (!base_of(th, p)) return false;
    r.noalias() = A * p;
    r -= b;
    if (fit_gravity) r.noalias() += (th(gravity_at) - start.gravity) * (G * p);
    for (Eigen::Index k = 0; k < rows; ++k) r(k) *= w(channel(k));
    return r.allFinite();
  };
  // J = ∂r/∂θ (weighted rows), and the Gauss–Newton pseudo-inverse of JᵀJ over the determined
  // directions, with the held ones in the scaled coordinates D⁻¹θ.
  const auto jacobian = [&](const Eigen::VectorXd& th, Eigen::MatrixXd& J) {
    Eigen::MatrixXd P;
    jacobian_p(th, P);
    J.resize(rows, F);
    J.noalias() = A * P;
    if (fit_gravity) {
      Eigen::VectorXd p;
      base_of(th, p);
      J.noalias() += (th(gravity_at) - start.gravity) * (G * P);
      J.col(gravity_at).noalias() = G * p;
    }
    for (Eigen::Index k = 0; k < rows; ++k) J.row(k) *= w(channel(k));
  };
  std::vector<Eigen::VectorXd> held;
  Eigen::VectorXd scale = Eigen::VectorXd::Ones(F);
  int rank = 0;
  // Without a measured force in the rows (b = 0: the acceleration input, or a force that is
  // zero throughout) Y p = 0 holds for every multiple of p: scaling every mass-like field (all
  // but the CoGs, weight positions and g) together changes no motion. That direction is held by
  // construction (projected out), not left to the eigenvalues, which the rate estimate's errors
  // would lift above any tolerance.
  const bool homogeneous = b.cwiseAbs().maxCoeff() == 0.0;
  const auto pseudo_inverse = [&](const Eigen::MatrixXd& JtJ) {
    for (Eigen::Index f = 0; f < F; ++f) scale(f) = JtJ(f, f) > 0.0 ? 1.0 / std::sqrt(JtJ(f, f)) : 1.0;
    Eigen::MatrixXd scaled = scale.asDiagonal() * JtJ * scale.asDiagonal();
    if (homogeneous) {
      Eigen::VectorXd s = Eigen::VectorXd::Zero(F);
      for (Eigen::Index f = 0; f < F; ++f)
        if (detail::mass_like(paths[static_cast<std::size_t>(f)])) s(f) = theta(f) / scale(f);
      if (s.norm() > 0.0) {
        s /= s.norm();
        const Eigen::MatrixXd Q = Eigen::MatrixXd::Identity(F, F) - s * s.transpose();
        scaled = Q * scaled * Q;
      }
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(scaled);
    const double cutoff = o.rank_tolerance * std::max(eig.eigenvalues().maxCoeff(), 0.0);
    Eigen::MatrixXd pinv = Eigen::MatrixXd::Zero(F, F);
    held.clear();
    rank = 0;
    for (Eigen::Index k = 0; k < F; ++k) {
      const Eigen::VectorXd vk = eig.eigenvectors().col(k);
      if (eig.eigenvalues()(k) > cutoff && eig.eigenvalues()(k) > 0.0) {
        pinv += vk * vk.transpose() / eig.eigenvalues()(k);
        ++rank;
      } else {
        held.push_back(vk);
      }
    }
    return Eigen::MatrixXd(scale.asDiagonal() * pinv * scale.asDiagonal());
  };
  Eigen::VectorXd r;
  for (int pass = 0; pass < 2; ++pass) {
    residual(theta, r);
    double cost = r.squaredNorm();
    for (int it = 0; it < o.max_iterations; ++it) {
      ++result.iterations;
      Eigen::MatrixXd J;
      jacobian(theta, J);
      const Eigen::MatrixXd JtJ = J.transpose() * J;
      const Eigen::VectorXd Jtr = J.transpose() * r;
      // Active set: a field at its bound that the step would push beyond stays there; the step
      // is taken again in the other fields (without it Gauss–Newton zig-zags along the bound).
      std::vector<bool> active(static_cast<std::size_t>(F), false);
      Eigen::VectorXd step;
      for (Eigen::Index round = 0; round <= F; ++round) {
        Eigen::MatrixXd JtJa = JtJ;
        Eigen::VectorXd Jtra = Jtr;
        for (Eigen::Index f = 0; f < F; ++f)
          if (active[static_cast<std::size_t>(f)]) {
            JtJa.row(f).setZero();
            JtJa.col(f).setZero();
            Jtra(f) = 0.0;
          }
        step = -pseudo_inverse(JtJa) * Jtra;
        bool added = false;
        for (Eigen::Index f = 0; f < F; ++f) {
          const double bound = detail::field_lower_bound(paths[static_cast<std::size_t>(f)]);
          if (!active[static_cast<std::size_t>(f)] && theta(f) <= bound + 1e-12 * std::max(1.0, std::abs(theta(f))) &&
              step(f) < 0.0) {
            active[static_cast<std::size_t>(f)] = true;
            added = true;
          }
        }
        if (!added) break;
      }
      double alpha = 1.0;
      bool moved = false;
      for (int halving = 0; halving < 40; ++halving, alpha *= 0.5) {
        Eigen::VectorXd trial = theta + alpha * step;
        for (Eigen::Index f = 0; f < F; ++f)
          trial(f) = std::max(trial(f), detail::field_lower_bound(paths[static_cast<std::size_t>(f)]));
        Eigen::VectorXd rt;
        if (!residual(trial, rt)) continue;
        const double ct = rt.squaredNorm();
        if (ct <= cost) {
          moved = cost - ct > 1e-8 * std::max(cost, 1e-300);
          theta = trial;
          r = rt;
          cost = ct;
          break;
        }
      }
      if (!moved) break;
    }
    if (pass == 1) break;
    // The second pass weighs each channel by 1 / its residual RMS (floored at 1e-9 of the largest).
    Eigen::VectorXd sum = Eigen::VectorXd::Zero(nv);
    Eigen::VectorXi count = Eigen::VectorXi::Zero(nv);
    for (Eigen::Index k = 0; k < rows; ++k) {
      sum(channel(k)) += r(k) * r(k);
      ++count(channel(k));
    }
    Eigen::VectorXd rms = Eigen::VectorXd::Zero(nv);
    for (int c = first; c < nv; ++c) rms(c) = std::sqrt(sum(c) / std::max(count(c), 1));
    const double floor = std::max(1e-9 * rms.maxCoeff(), 1e-300);
    for (int c = first; c < nv; ++c) w(c) = 1.0 / std::max(rms(c), floor);
  }
  // Standard errors: the rate estimate makes neighbouring samples' errors correlated over its
  // window, so Cov = (JᵀJ)⁺ S (JᵀJ)⁺ with the Newey–West S of the per-sample scores
  // s_t = J_tᵀ r_t over lags up to the window's 2k samples (k = h / dt), each run on its own.
  Eigen::MatrixXd J;
  jacobian(theta, J);
  residual(theta, r);
  const Eigen::MatrixXd pinv = pseudo_inverse(Eigen::MatrixXd(J.transpose() * J));
  Eigen::MatrixXd scores = Eigen::MatrixXd::Zero(F, static_cast<Eigen::Index>(total));
  for (Eigen::Index k = 0; k < rows; ++k) scores.col(k / per_sample) += J.row(k).transpose() * r(k);
  Eigen::MatrixXd S = scores * scores.transpose();
  Eigen::Index run_start = 0;
  for (const auto& used : per_run) {
    const auto length = static_cast<Eigen::Index>(used.samples.size());
    for (Eigen::Index l = 1; l <= result.error_lag && l < length; ++l) {
      const double kappa = 1.0 - static_cast<double>(l) / static_cast<double>(result.error_lag + 1);
      const Eigen::MatrixXd C = scores.middleCols(run_start + l, length - l) *
                                scores.middleCols(run_start, length - l).transpose();
      S += kappa * (C + C.transpose());
    }
    run_start += length;
  }
  Eigen::MatrixXd covariance = pinv * S * pinv;
  const Eigen::VectorXd theta_equation = theta;
  if (o.output_error)
    detail::refine_output_error(start, paths, runs, per_run, o, held, scale, theta, covariance, result);

  // The fields, the held directions in words, the base parameters on the same weighted rows.
  Description fitted = start;
  detail::set_fields(fitted, paths, theta);
  result.model = fitted;
  // A held direction in relative changes δθ_f / |θ_f| (absolute for a field at 0), so that a
  // common scale reads as equal components whatever the fields' units.
  for (const Eigen::VectorXd& h : held) {
    Eigen::VectorXd direction = scale.asDiagonal() * h;
    for (Eigen::Index f = 0; f < F; ++f)
      if (theta(f) != 0.0) direction(f) /= std::abs(theta(f));
    result.unidentifiable.push_back(describe_field_direction(direction / direction.norm(), paths));
  }
  for (Eigen::Index f = 0; f < F; ++f) {
    FieldEstimate e;
    e.path = paths[static_cast<std::size_t>(f)];
    e.start = theta0(f);
    e.value = theta(f);
    e.equation_error = theta_equation(f);
    double reach = 0.0;  // how much of field f's unit vector lies in the held directions
    for (const Eigen::VectorXd& h : held) reach = std::max(reach, std::abs(h(f)));
    e.identifiable = reach < 0.1;
    e.standard_error = e.identifiable ? std::sqrt(std::max(covariance(f, f), 0.0)) : 0.0;
    result.fields.push_back(e);
  }
  BaseParameterFitOptions bo;
  bo.row_weights = w;
  bo.row_weights.head(first).setZero();
  result.base = fit_base_parameters(model0, flat, base_parameters(model0), bo);

  result.runs = run_residuals(fitted, runs, o);
  return result;
}
#endif

}  // namespace ipend
