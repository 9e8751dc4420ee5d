// SPDX-License-Identifier: MIT
#pragma once

/// The sampled closed loop as a rig runs it (docs/ESTIMATION.md): at t_k = t0 + k·T the sensor
/// reads y_k from the plant's state z(t_k); the estimator takes y_k (ẑ_k); the controller
/// computes u_k = controller(t_k, ẑ_k); the actuator applies the input of K samples before,
/// ū_k = u_{k−K} (0 while k < K), held over [t_k, t_k+1); the estimator predicts with ū_k.
/// Without an estimator the sensor must measure every state and ẑ_k = y_k (noisy, quantized
/// full-state feedback). LQG is this loop with dlqr's gain and dlqe's filter (control/lqg.hpp).

#include <cmath>
#include <functional>
#include <ostream>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "ipend/core/check.hpp"
#include "ipend/estimation/kalman_filter.hpp"
#include "ipend/estimation/sensor.hpp"
#include "ipend/integration/simulate.hpp"
#include "ipend/model/coordinates.hpp"
#include "ipend/model/model.hpp"

namespace ipend {

/// What the loop feeds back and how late: the sensor (required), the estimator (nullptr: none)
/// and the input delay K ≥ 0 in samples.
struct OutputFeedback {
  Sensor* sensor = nullptr;
  StateEstimator* estimator = nullptr;
  int delay = 0;
};

/// An observer of the loop: the plant's sample and the last measurement y and estimate ẑ (both
/// held between sample instants; ẑ is the updated estimate ẑ_k, the one the controller used).
using FeedbackObserver =
    std::function<void(const Sample& s, const Eigen::VectorXd& y, const Eigen::VectorXd& z_hat)>;

/// Runs the loop of the header from z0 with simulate_sampled (period T, `options`). Throws
/// InvalidArgument for a missing sensor, a delay < 0, an estimator whose outputs are not the
/// sensor's, no estimator with a sensor that leaves a state unmeasured; SimulationError as
/// simulate_sampled, and when the controller's u is not finite.
template <int N>
SimulationResult simulate_output_feedback(
    const Model<double, N>& model, const Eigen::VectorXd& z0,
    const std::function<double(double t, const StateRef& z_hat)>& controller, double period,
    const OutputFeedback& loop, const SimulationOptions& options, const FeedbackObserver& observer) {
  const int nz = 2 * model.nv();
  if (!loop.sensor) throw InvalidArgument("sensor: the output-feedback loop needs one");
  if (loop.delay < 0) detail::fail("delay", "must be >= 0 samples, got " + std::to_string(loop.delay));
  if (!controller) throw InvalidArgument("controller: the function is empty");
  Sensor& sensor = *loop.sensor;
  const std::vector<int>& measured = sensor.spec().measured;
  const Eigen::Index m = static_cast<Eigen::Index>(measured.size());
  if (loop.estimator && loop.estimator->estimate().size() != nz)
    detail::fail("estimator", "estimates " + std::to_string(loop.estimator->estimate().size()) +
                                  " states, the model has " + std::to_string(nz));
  if (loop.estimator && loop.estimator->outputs() != m)
    detail::fail("estimator", "expects " + std::to_string(loop.estimator->outputs()) +
                                  " measured outputs, the sensor gives " + std::to_string(m));
  if (!loop.estimator) {
    std::vector<bool> seen(static_cast<std::size_t>(nz), false);
    for (int i : measured)
      if (i >= 0 && i < nz) seen[static_cast<std::size_t>(i)] = true;
    const std::vector<std::string> names = state_names(model.links());
    for (int i = 0; i < nz; ++i)
      if (!seen[static_cast<std::size_t>(i)])
        detail::fail("estimator", names[static_cast<std::size_t>(i)] +
                                      " is not measured: without an estimator the controller needs "
                                      "every state measured");
  }
  Eigen::VectorXd y = Eigen::VectorXd::Zero(m), z_hat = z0;
  std::vector<double> pending(static_cast<std::size_t>(loop.delay), 0.0);
  std::size_t head = 0;
  const auto sampled = [&](double t, const StateRef& z) {
    y = sensor.measure(z);
    if (loop.estimator) {
      z_hat = loop.estimator->update(y);
    } else {
      for (Eigen::Index k = 0; k < m; ++k) z_hat(measured[static_cast<std::size_t>(k)]) = y(k);
    }
    const double u = controller(t, z_hat);
    if (!std::isfinite(u))
      throw SimulationError("simulate: the controller's input is not finite at t = " + format_number(t) +
                            ": u = " + format_number(u));
    double applied = u;
    if (!pending.empty()) {
      applied = pending[head];
      pending[head] = u;
      head = (head + 1) % pending.size();
    }
    if (loop.estimator) loop.estimator->predict(applied);
    return applied;
  };
  return simulate_sampled(model, z0, sampled, period, options, [&](const Sample& s) {
    if (observer) observer(s, y, z_hat);
  });
}

/// The CSV columns of the loop: csv_columns, then y_<name> for each measured state, then
/// <name>_hat for every state when `estimated`.
inline std::vector<std::string> feedback_csv_columns(int links, const std::vector<int>& measured,
                                                     bool estimated) {
  std::vector<std::string> c = csv_columns(links);
  const std::vector<std::string> names = state_names(links);
  for (int i : measured) c.push_back("y_" + names.at(static_cast<std::size_t>(i)));
  if (estimated)
    for (const std::string& s : names) c.push_back(s + "_hat");
  return c;
}

/// FeedbackObserver writing one CSV row per sample (shortest round-trip numbers), header first.
class FeedbackCsvWriter {
 public:
  FeedbackCsvWriter(std::ostream& out, int links, const std::vector<int>& measured, bool estimated)
      : out_(&out), estimated_(estimated) {
    write_csv_header(out, feedback_csv_columns(links, measured, estimated));
  }
  void operator()(const Sample& s, const Eigen::VectorXd& y, const Eigen::VectorXd& z_hat) const {
    std::string line = csv_fields(s);
    for (Eigen::Index i = 0; i < y.size(); ++i) (line += ',') += format_number(y(i));
    if (estimated_)
      for (Eigen::Index i = 0; i < z_hat.size(); ++i) (line += ',') += format_number(z_hat(i));
    line += '\n';
    *out_ << line;
  }

 private:
  std::ostream* out_;
  bool estimated_;
};

}  // namespace ipend
