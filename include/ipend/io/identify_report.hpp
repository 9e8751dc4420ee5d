// SPDX-License-Identifier: MIT
#pragma once

/// The identification report as JSON (`ipend identify --report`, Python's `model.identify`;
/// docs/IDENTIFY.md "The report"): the fitted fields with their standard errors (null when not
/// identifiable), the held directions, the base parameters, the rate estimate and the residuals
/// of every fitted and validation run, per coordinate by name.

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "ipend/estimation/identify.hpp"

namespace ipend {

namespace detail {

inline nlohmann::ordered_json coordinate_values(const std::vector<double>& values, int links,
                                                bool with_cart) {
  nlohmann::ordered_json j = nlohmann::ordered_json::object();
  std::size_t k = 0;
  if (with_cart) j["x"] = values.at(k++);
  for (int i = 1; i <= links; ++i) j["theta" + std::to_string(i)] = values.at(k++);
  return j;
}

inline nlohmann::ordered_json residuals_json(const std::vector<RunResidual>& runs, int links,
                                             bool force_input) {
  nlohmann::ordered_json a = nlohmann::ordered_json::array();
  for (const RunResidual& r : runs)
    a.push_back({{"run", r.name},
                 {"samples", r.samples},
                 {"equation_rms", coordinate_values(r.equation_rms, links, force_input)},
                 {"output_rms", coordinate_values(r.output_rms, links, true)}});
  return a;
}

}  // namespace detail

/// The report of `result` (fitted from `start` with `options`), with the residuals of the
/// validation runs and the wall time `seconds`.
inline nlohmann::ordered_json identify_report(const Description& start, const IdentifyResult& result,
                                              const std::vector<RunResidual>& validation,
                                              const IdentifyOptions& options, double seconds) {
  using Json = nlohmann::ordered_json;
  const int links = static_cast<int>(start.links.size());
  const bool force = start.input == Input::force;
  Json fitted = Json::array();
  for (const FieldEstimate& f : result.fields)
    fitted.push_back({{"field", f.path},
                      {"start", f.start},
                      {"value", f.value},
                      {"standard_error", f.identifiable ? Json(f.standard_error) : Json()},
                      {"equation_error_value", f.equation_error},
                      {"identifiable", f.identifiable}});
  const std::vector<std::string> names = base_parameter_names(links);
  Json base = Json::array();
  for (std::size_t k = 0; k < names.size(); ++k)
    base.push_back({{"name", names[k]},
                    {"value", result.base.p(static_cast<Eigen::Index>(k))},
                    {"standard_error", result.base.standard_error(static_cast<Eigen::Index>(k))}});
  Json base_held = Json::array();
  for (const Eigen::VectorXd& d : result.base.unidentifiable) base_held.push_back(describe_direction(d, links));
  return {{"fields", fitted},
          {"unidentifiable", result.unidentifiable},
          {"base_parameters", {{"rank", result.base.rank}, {"values", base}, {"unidentifiable", base_held}}},
          {"rates",
           {{"estimated", result.estimated_rates},
            {"half_width", options.rate_half_width},
            {"rate_bandwidth_hz", result.rate_bandwidth},
            {"acceleration_bandwidth_hz", result.acceleration_bandwidth}}},
          {"fitted_runs", detail::residuals_json(result.runs, links, force)},
          {"validation_runs", detail::residuals_json(validation, links, force)},
          {"method", options.output_error ? "equation error, then output error" : "equation error"},
          {"input_between_samples", options.input_held ? "held" : "linear"},
          {"iterations", result.iterations},
          {"output_error_iterations", result.output_iterations},
          {"seconds", seconds}};
}

}  // namespace ipend
