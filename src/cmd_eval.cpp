// SPDX-License-Identifier: MIT
// `ipend eval`: M(q), h(q, v), q̈ = M⁻¹(Q − h), T and V of a model file at one state or many.
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <ipend/ipend.hpp>
#include <ipend/json.hpp>
#include <iterator>
#include <memory>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#include "commands.hpp"

namespace {

using ipend::cli::UsageError;
using Json = nlohmann::ordered_json;

/// Option values; an option was given iff its CLI::Option counts it.
struct Options {
  std::string model, q, v, force, states;
  CLI::Option *q_opt = nullptr, *v_opt = nullptr, *force_opt = nullptr, *states_opt = nullptr;
  bool derivatives = false;
  bool has_q() const { return q_opt->count() > 0; }
  bool has_v() const { return v_opt->count() > 0; }
  bool has_force() const { return force_opt->count() > 0; }
  bool has_states() const { return states_opt->count() > 0; }
};

struct State {
  Eigen::VectorXd q, v;
  double force = 0.0;
};

/// "x and 2 angles" / "the rates of x and 1 angle": what a vector of n + 1 entries holds.
std::string contents(int links, bool rates) {
  return std::string(rates ? "the rates of x and " : "x and ") + std::to_string(links) +
         (links == 1 ? " angle" : " angles");
}

[[noreturn]] void wrong_length(const std::string& name, int links, bool rates, std::size_t got) {
  throw UsageError(name + ": expected " + std::to_string(links + 1) + " numbers (" +
                   contents(links, rates) + "), got " + std::to_string(got));
}

/// One command-line number, all of the text, finite.
double parse_number(const std::string& name, std::string text) {
  const std::size_t b = text.find_first_not_of(" \t"), e = text.find_last_not_of(" \t");
  text = b == std::string::npos ? std::string() : text.substr(b, e - b + 1);
  const std::string shown = ipend::detail::json_io::printable(text);
  std::string digits = text;
  if (!digits.empty() && digits[0] == '+') digits.erase(0, 1);
  double x = 0.0;
  const char* end = digits.data() + digits.size();
  const std::from_chars_result r = std::from_chars(digits.data(), end, x);
  if (r.ec == std::errc::result_out_of_range)
    throw UsageError(name + ": '" + shown + "' is beyond the range of a double");
  if (r.ec != std::errc() || r.ptr != end || digits.empty())
    throw UsageError(name + ": '" + shown + "' is not a number");
  if (!std::isfinite(x)) throw UsageError(name + ": '" + shown + "' is not a finite number");
  return x;
}

/// A comma-separated list "0,0.1,-0.2" of n + 1 numbers.
Eigen::VectorXd parse_list(const std::string& name, const std::string& text, int links,
                           bool rates) {
  std::vector<double> values;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = text.find(',', start);
    values.push_back(parse_number(name, text.substr(start, comma - start)));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  if (values.size() != static_cast<std::size_t>(links + 1))
    wrong_length(name, links, rates, values.size());
  return Eigen::Map<const Eigen::VectorXd>(values.data(), static_cast<Eigen::Index>(values.size()));
}

/// A JSON array of n + 1 numbers.
Eigen::VectorXd json_vector(const nlohmann::json& j, const std::string& path, int links,
                            bool rates) {
  if (!j.is_array())
    ipend::detail::fail(path, "expected an array of numbers, got " + std::string(j.type_name()));
  if (j.size() != static_cast<std::size_t>(links + 1)) wrong_length(path, links, rates, j.size());
  Eigen::VectorXd v(links + 1);
  for (int i = 0; i <= links; ++i)
    v(i) = ipend::detail::json_io::number(j[static_cast<std::size_t>(i)],
                                          path + "[" + std::to_string(i) + "]");
  return v;
}

/// The states file: [{"q": [...], "v": [...], "force": F}, ...]; v and force default to 0.
std::vector<State> read_states(const std::string& path, int links) {
  std::string text;
  if (path == "-") {
    text.assign(std::istreambuf_iterator<char>(std::cin), std::istreambuf_iterator<char>());
  } else {
    std::ifstream in(path, std::ios::binary);
    std::error_code ec;
    if (!in || std::filesystem::is_directory(path, ec)) throw UsageError(path + ": cannot open");
    text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  using namespace ipend::detail::json_io;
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
        ipend::detail::fail(at + ".force", "must be finite, got " + ipend::format_number(st.force));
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

/// Throws naming the quantity if x is not finite (an overflow from huge inputs).
void require_finite(const Eigen::MatrixXd& x, const char* name) {
  if (!x.allFinite())
    throw UsageError(std::string("the result ") + name +
                     " is not finite: the state or force is too large for double precision");
}

/// The rows of a derivative matrix as JSON.
template <typename Matrix>
Json matrix_json(const Matrix& m) {
  Json rows = Json::array();
  for (Eigen::Index i = 0; i < m.rows(); ++i) rows.push_back(to_json(m.row(i).transpose()));
  return rows;
}

Json evaluate(const ipend::Model<double>& model, ipend::Data<double>& data, const State& s,
              bool derivatives) {
  Json out;
  const Eigen::MatrixXd M = ipend::mass_matrix(model, data, s.q);
  const Eigen::VectorXd h = ipend::bias_forces(model, data, s.q, s.v);
  const Eigen::VectorXd qdd = ipend::forward_dynamics(model, data, s.q, s.v, s.force);
  const double T = ipend::kinetic_energy(model, data, s.q, s.v);
  const double V = ipend::potential_energy(model, data, s.q);
  require_finite(M, "M");
  require_finite(h, "h");
  require_finite(qdd, "qdd");
  require_finite(Eigen::Vector2d(T, V), "energy");
  out["M"] = matrix_json(M);
  out["h"] = to_json(h);
  out["qdd"] = to_json(qdd);
  out["kinetic"] = T;
  out["potential"] = V;
  if (derivatives) {
    ipend::forward_dynamics_derivatives(model, data, s.q, s.v, s.force);
    require_finite(data.dqdd_dq, "dqdd_dq");
    require_finite(data.dqdd_dv, "dqdd_dv");
    require_finite(data.dqdd_du, "dqdd_du");
    out["dqdd_dq"] = matrix_json(data.dqdd_dq);
    out["dqdd_dv"] = matrix_json(data.dqdd_dv);
    out["dqdd_du"] = to_json(data.dqdd_du);
  }
  return out;
}

void run(const Options& o) {
  if (o.has_states() && (o.has_q() || o.has_v() || o.has_force()))
    throw UsageError(std::string(o.has_q()   ? "--q"
                                 : o.has_v() ? "--v"
                                             : "--force") +
                     ": cannot be combined with --states (put it in the states file)");
  if (!o.has_states() && !o.has_q())
    throw UsageError("eval: give the state with --q (and --v) or --states");
  const ipend::Model<double> model(ipend::load_model(o.model));
  ipend::Data<double> data(model);
  const int n = model.links();
  if (o.has_states()) {
    const std::vector<State> states = read_states(o.states, n);
    Json all = Json::array();
    for (std::size_t k = 0; k < states.size(); ++k) {
      try {
        all.push_back(evaluate(model, data, states[k], o.derivatives));
      } catch (const std::exception& e) {
        throw UsageError(o.states + ": states[" + std::to_string(k) + "]: " + e.what());
      }
    }
    std::cout << all.dump() << "\n";
    return;
  }
  State s;
  s.q = parse_list("--q", o.q, n, false);
  s.v = o.has_v() ? parse_list("--v", o.v, n, true) : Eigen::VectorXd::Zero(n + 1);
  if (o.has_force()) s.force = parse_number("--force", o.force);
  std::cout << evaluate(model, data, s, o.derivatives).dump() << "\n";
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
           "of each qdd entry) and \"dqdd_du\", analytic (docs/DERIVATIVES.md).\n"
           "Errors: one line on stderr, exit code 2.\n"
           "Example: ipend eval examples/models/double.json --q 0,0.1,-0.2 --v 0,0,0.5");
       app.add_option("model", o->model, "model file (JSON, see docs/MODEL_FILES.md)")->required();
       o->q_opt = app.add_option(
           "--q", o->q, "positions x,theta_1,...,theta_n: n + 1 comma-separated numbers [m, rad]");
       o->v_opt = app.add_option(
           "--v", o->v, "velocities xdot,thetadot_1,...,thetadot_n [m/s, rad/s]; default all 0");
       o->force_opt =
           app.add_option("--force", o->force,
                          "the input u, default 0: the cart force F [N], or for models with "
                          "\"input\": \"acceleration\" the cart acceleration [m/s^2]");
       o->states_opt =
           app.add_option("--states", o->states,
                          "JSON file (or - for stdin) holding an array of states "
                          "[{\"q\": [...], \"v\": [...], \"force\": u}, ...]; v and force default "
                          "to 0; not with --q, --v, --force");
       app.add_flag("--derivatives", o->derivatives,
                    "add the derivatives of qdd with respect to q, v and u");
       return [o]() { run(*o); };
     }}};

}  // namespace
