// SPDX-License-Identifier: MIT
// `ipend eval`: M(q), h(q, v), q̈ = M⁻¹(Q − h), T and V of a model file at one state or many.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <ipend/ipend.hpp>
#include <ipend/io/json.hpp>
#include <iterator>
#include <memory>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#include "commands.hpp"

// Named around the anonymous namespace: the CLI compiles as unity TUs (src/CMakeLists.txt).
namespace ipend_cmd_eval {
namespace {

using ipend::cli::UsageError;
using Json = nlohmann::ordered_json;

/// Option values; an option was given iff its CLI::Option counts it.
struct Options {
  std::string model, q, v, force, states, fields;
  CLI::Option *q_opt = nullptr, *v_opt = nullptr, *force_opt = nullptr, *states_opt = nullptr,
              *fields_opt = nullptr;
  bool derivatives = false, pretty = false;
  bool has_q() const { return q_opt->count() > 0; }
  bool has_v() const { return v_opt->count() > 0; }
  bool has_force() const { return force_opt->count() > 0; }
  bool has_states() const { return states_opt->count() > 0; }
};

struct State {
  Eigen::VectorXd q, v;
  double force = 0.0;
};

[[noreturn]] void wrong_length(const std::string& name, int links, bool rates, std::size_t got) {
  throw UsageError(name + ": expected " + std::to_string(links + 1) + " numbers (" +
                   ipend::cli::state_contents(links, rates) + "), got " + std::to_string(got));
}

/// A JSON array of n + 1 numbers.
Eigen::VectorXd json_vector(const nlohmann::json& j, const std::string& path, int links,
                            bool rates) {
  if (!j.is_array()) ipend::json_fields::wrong_type(path, "an array of numbers", j);
  if (j.size() != static_cast<std::size_t>(links + 1)) wrong_length(path, links, rates, j.size());
  Eigen::VectorXd v(links + 1);
  for (int i = 0; i <= links; ++i)
    v(i) = ipend::json_fields::number(j[static_cast<std::size_t>(i)],
                                      path + "[" + std::to_string(i) + "]");
  return v;
}

/// The states file: [{"q": [...], "v": [...], "force": F}, ...]; v and force default to 0.
std::vector<State> read_states(const std::string& path, int links) {
  const std::string text = ipend::cli::read_text(path, ipend::cli::FileKind::states);
  using namespace ipend::json_fields;
  std::vector<State> states;
  try {
    const nlohmann::json j = ipend::parse_json(text);
    if (!j.is_array()) wrong_type("states", "an array of states", j);
    for (std::size_t k = 0; k < j.size(); ++k) {
      const std::string at = "states[" + std::to_string(k) + "]";
      const nlohmann::json& s = object(j[k], at);
      only(s, at, {"q", "v", "force"});
      State st;
      st.q = json_vector(required(s, at, "q"), at + ".q", links, false);
      st.v = Eigen::VectorXd::Zero(links + 1);
      if (const nlohmann::json* v = find(s, "v")) st.v = json_vector(*v, at + ".v", links, true);
      if (const nlohmann::json* f = find(s, "force")) st.force = number(*f, at + ".force");
      if (!std::isfinite(st.force))
        throw ipend::InvalidArgument(at + ".force: must be finite, got " +
                                     ipend::format_number(st.force));
      states.push_back(std::move(st));
    }
  } catch (const std::exception& e) {
    throw UsageError(path + ": " + e.what());
  }
  return states;
}

Json to_json(const Eigen::VectorXd& v) {
  Json j = Json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) j.push_back(v(i));
  return j;
}


/// The rows of a derivative matrix as JSON.
template <typename Matrix>
Json matrix_json(const Matrix& m) {
  Json rows = Json::array();
  for (Eigen::Index i = 0; i < m.rows(); ++i) rows.push_back(to_json(m.row(i).transpose()));
  return rows;
}

/// The fields eval can print, in output order.
const std::vector<std::string>& all_fields() {
  static const std::vector<std::string> f{"M",         "h",       "qdd",     "kinetic",
                                          "potential", "dqdd_dq", "dqdd_dv", "dqdd_du"};
  return f;
}

/// Which fields to print: --fields, else M, h, qdd, kinetic, potential (and the derivatives with
/// --derivatives).
std::vector<bool> chosen_fields(const Options& o) {
  const std::vector<std::string>& all = all_fields();
  std::vector<bool> on(all.size(), false);
  if (!o.fields_opt->count()) {
    for (std::size_t i = 0; i < all.size(); ++i) on[i] = i < 5 || o.derivatives;
    return on;
  }
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = o.fields.find(',', start);
    std::string name = o.fields.substr(start, comma == std::string::npos ? comma : comma - start);
    const std::size_t b = name.find_first_not_of(" \t"), e = name.find_last_not_of(" \t");
    name = b == std::string::npos ? std::string() : name.substr(b, e - b + 1);
    const auto it = std::find(all.begin(), all.end(), name);
    if (it == all.end()) {
      std::string known;
      for (const std::string& f : all) known += (known.empty() ? "" : ",") + f;
      throw UsageError("--fields: '" + ipend::json_fields::printable(name) + "' is not a field (" +
                       known + ")");
    }
    on[static_cast<std::size_t>(it - all.begin())] = true;
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return on;
}

/// One state's JSON object; `condition` receives mass_matrix_condition_estimate at s.q (a qdd
/// that is not finite where it is above the threshold is reported as M's conditioning).
Json evaluate(const ipend::Model<double>& model, ipend::Data<double>& data, const State& s,
              const std::vector<bool>& on, double& condition) {
  Json out;
  const Eigen::MatrixXd M = on[0] ? ipend::mass_matrix(model, data, s.q) : Eigen::MatrixXd();
  const Eigen::VectorXd h = on[1] ? ipend::bias_forces(model, data, s.q, s.v) : Eigen::VectorXd();
  const Eigen::VectorXd qdd = ipend::forward_dynamics(model, data, s.q, s.v, s.force);
  const double T = ipend::kinetic_energy(model, data, s.q, s.v);
  const double V = ipend::potential_energy(model, data, s.q);
  condition = ipend::mass_matrix_condition_estimate(model, s.q);
  // Throws naming the quantity if x is not finite (an overflow from huge inputs or model).
  const auto require_finite = [&](const auto& x, const char* name) {
    ipend::cli::require_finite_result(model, s.q, x, name,
                                      "the state or force is too large for double precision");
  };
  require_finite(M, "M");
  require_finite(h, "h");
  if (!qdd.allFinite() && condition > ipend::mass_matrix_condition_threshold)
    throw UsageError("the result qdd is not finite: " +
                     ipend::ill_conditioned_message(condition, "", false));
  require_finite(qdd, "qdd");
  require_finite(Eigen::Vector2d(T, V), "energy");
  if (on[0]) out["M"] = matrix_json(M);
  if (on[1]) out["h"] = to_json(h);
  if (on[2]) out["qdd"] = to_json(qdd);
  if (on[3]) out["kinetic"] = T;
  if (on[4]) out["potential"] = V;
  if (on[5] || on[6] || on[7]) {
    ipend::forward_dynamics_derivatives(model, data, s.q, s.v, s.force);
    require_finite(data.dqdd_dq, "dqdd_dq");
    require_finite(data.dqdd_dv, "dqdd_dv");
    require_finite(data.dqdd_du, "dqdd_du");
    if (on[5]) out["dqdd_dq"] = matrix_json(data.dqdd_dq);
    if (on[6]) out["dqdd_dv"] = matrix_json(data.dqdd_dv);
    if (on[7]) out["dqdd_du"] = to_json(data.dqdd_du);
  }
  return out;
}

/// Prints the JSON text, warning first when it is large and stdout is a terminal.
void print(const Json& j, const Options& o) {
  const std::string text = ipend::cli::json_text(j, o.pretty);
  ipend::cli::warn_large_output(
      "eval", text.size(),
      "--fields qdd,kinetic,potential leaves out the dense matrices (or redirect to a file)");
  std::cout << text << "\n";
}

void run(const Options& o) {
  if (o.has_states() && (o.has_q() || o.has_v() || o.has_force()))
    throw UsageError(std::string(o.has_q()   ? "--q"
                                 : o.has_v() ? "--v"
                                             : "--u") +
                     ": cannot be combined with --states (put it in the states file)");
  if (!o.has_states() && !o.has_q())
    throw UsageError("eval: give the state with --q (and --v) or --states");
  if (o.has_states())
    ipend::cli::one_standard_input({{"the model", o.model}, {"--states", o.states}});
  const std::vector<bool> on = chosen_fields(o);
  const ipend::Model<double> model(ipend::cli::read_model(o.model));
  const int n = model.links();
  // Every argument is read and checked before the O(n^2) workspace is built.
  if (o.has_states()) {
    const std::vector<State> states = read_states(o.states, n);
    ipend::Data<double> data(model);
    Json all = Json::array();
    double worst = 0.0, condition = 0.0;
    std::size_t worst_at = 0, ill = 0;
    for (std::size_t k = 0; k < states.size(); ++k) {
      try {
        all.push_back(evaluate(model, data, states[k], on, condition));
      } catch (const std::exception& e) {
        throw UsageError(o.states + ": states[" + std::to_string(k) + "]: " + e.what());
      }
      if (condition > ipend::mass_matrix_condition_threshold) ++ill;
      if (condition > worst) {
        worst = condition;
        worst_at = k;
      }
    }
    // One line for the run: how many states, and the worst of them.
    ipend::cli::warn_ill_conditioned(
        "eval", worst,
        (ill > 1 ? "at " + std::to_string(ill) + " of " + std::to_string(states.size()) +
                       " states, worst "
                 : std::string("at ")) +
            "states[" + std::to_string(worst_at) + "]");
    print(all, o);
    return;
  }
  State s;
  s.q = ipend::cli::positions(model, "--q", o.q);
  s.v = o.has_v() ? ipend::cli::rates(n, "--v", o.v) : Eigen::VectorXd::Zero(n + 1);
  if (o.has_force()) s.force = ipend::cli::parse_number("--u", o.force);
  ipend::Data<double> data(model);
  double condition = 0.0;
  const Json out = evaluate(model, data, s, on, condition);
  ipend::cli::warn_ill_conditioned("eval", condition, "at --q");
  print(out, o);
}

const ipend::cli::Registration reg{
    {"eval",
     "Print M(q), h(q, v), qdd, kinetic and potential energy of a model at a state, as JSON",
     [](CLI::App& app) {
       auto o = std::make_shared<Options>();
       app.footer(
           "Prints one JSON object {\"M\": [[...], ...], \"h\": [...], \"qdd\": [...], "
           "\"kinetic\": T, \"potential\": V} on one line, every number printed so that it "
           "reads back as exactly the same double. M(q) qdd + h(q, v) = (F, 0, ..., 0): M is the "
           "inertia matrix (in simplified models row 0 is (total mass, 0, ..., 0)), h the "
           "Coriolis, centrifugal, gravity and friction forces, qdd the forward dynamics (with "
           "\"input\": \"acceleration\", qdd[0] = u). SI units, angles in radians in the "
           "model's frame.\n"
           "With --states, prints a JSON array with one such object per state. With "
           "--derivatives, each object also holds \"dqdd_dq\", \"dqdd_dv\" (rows: the gradient "
           "of each qdd entry) and \"dqdd_du\", analytic (docs/DERIVATIVES.md). --fields picks "
           "fields (M is (n+1)^2 numbers: 545 MB of text at 5000 links). Lists and names: "
           "docs/CLI.md.\n"
           "Errors: one line on stderr, exit code 2. Where M(q) is ill-conditioned (condition "
           "estimate above 1e12, docs/MODEL_FILES.md), one warning line on stderr; the output "
           "and exit code 0 stay.\n"
           "Example: ipend eval examples/models/double.json --q 0,0.1,-0.2 --v 0,0,0.5");
       app.add_option("model", o->model,
                      "model file (JSON, see docs/MODEL_FILES.md; - for standard input)")
           ->required();
       o->q_opt = app.add_option(
           "--q,--at", o->q,
           "positions (--at is an alias) x,theta_1,...,theta_n: n + 1 numbers [m, rad] (pi, "
           "pi/2 allowed), or an equilibrium: upright, downward, up-down, ...");
       o->v_opt = app.add_option(
           "--v", o->v, "velocities xdot,thetadot_1,...,thetadot_n [m/s, rad/s]; default all 0");
       o->force_opt =
           app.add_option("--u,--force", o->force,
                          "the input u, default 0: the cart force F [N], or for models with "
                          "\"input\": \"acceleration\" the cart acceleration [m/s^2]");
       o->states_opt =
           app.add_option("--states", o->states,
                          "JSON file (or - for stdin) holding an array of states "
                          "[{\"q\": [...], \"v\": [...], \"force\": u}, ...]; v and force default "
                          "to 0; not with --q, --v, --u");
       app.add_flag("--derivatives", o->derivatives,
                    "add the derivatives of qdd with respect to q, v and u");
       o->fields_opt = app.add_option(
           "--fields", o->fields,
           "print only these, comma-separated: M,h,qdd,kinetic,potential,dqdd_dq,dqdd_dv,dqdd_du");
       app.add_flag("--pretty", o->pretty, "indented JSON (default: one line)");
       return [o]() { run(*o); };
     }}};

}  // namespace
}  // namespace ipend_cmd_eval
