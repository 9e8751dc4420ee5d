// SPDX-License-Identifier: MIT
// The C++ side of the Python tests: the library called directly, no bindings. Reads a model file
// (argv[1]) and a JSON list of cases from stdin ({"q", "v", "u", "qdd", "dt"}), writes one JSON
// object per case with every result the bindings return, at full precision (17 digits).
#include <iostream>
#include <ipend/control/lqr.hpp>
#include <ipend/control/equilibria.hpp>
#include <ipend/ipend.hpp>
#include <ipend/io/json.hpp>
#include <ipend/control/linearize.hpp>
#include <ipend/integration/simulate.hpp>
#include <ipend/integration/step.hpp>
#include <iterator>
#include <string>

#include <nlohmann/json.hpp>

namespace {

using nlohmann::json;

template <typename Derived>
json matrix(const Eigen::MatrixBase<Derived>& m) {
  json rows = json::array();
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    json r = json::array();
    for (Eigen::Index j = 0; j < m.cols(); ++j) r.push_back(m(i, j));
    rows.push_back(r);
  }
  return rows;
}

template <typename Derived>
json vector(const Eigen::MatrixBase<Derived>& v) {
  json r = json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) r.push_back(v(i));
  return r;
}

Eigen::VectorXd read(const json& j) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(j.size()));
  for (std::size_t i = 0; i < j.size(); ++i) v(static_cast<Eigen::Index>(i)) = j[i].get<double>();
  return v;
}

/// The steps of a fixed-size model (what the batched kernels run for n ≤ 2).
template <int N>
void fixed(const ipend::Description& d, const Eigen::VectorXd& q, const Eigen::VectorXd& v,
           double u, double dt, json& out) {
  const ipend::Model<double, N> m(d);
  ipend::Data<double, N> data(m);
  ipend::StepData<double, N> sd(m);
  using V = typename ipend::Data<double, N>::VectorV;
  using Z = typename ipend::StepData<double, N>::VectorZ;
  const V qq = q, vv = v;
  Z z;
  z << qq, vv;
  out["fixed_qdd"] = vector(ipend::forward_dynamics(m, data, qq, vv, u));
  out["fixed_rk4"] = vector(ipend::rk4_step(m, sd, z, u, dt));
  out["fixed_euler"] = vector(ipend::semi_implicit_euler_step(m, sd, z, u, dt));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: ipend_py_reference MODEL.json < cases.json\n";
    return 2;
  }
  try {
    const ipend::Description d = ipend::load_model(argv[1]);
    const ipend::Model<double> model(d);
    ipend::Data<double> data(model);
    ipend::StepData<double> sd(model);
    const std::string text((std::istreambuf_iterator<char>(std::cin)),
                           std::istreambuf_iterator<char>());
    const json cases = json::parse(text);
    json all = json::array();
    for (const json& c : cases) {
      const Eigen::VectorXd q = read(c["q"]), v = read(c["v"]), qdd_in = read(c["qdd"]);
      const double u = c["u"].get<double>(), dt = c["dt"].get<double>();
      Eigen::VectorXd z(2 * model.nv());
      z << q, v;
      json out;
      out["M"] = matrix(ipend::mass_matrix(model, data, q));
      out["h"] = vector(ipend::bias_forces(model, data, q, v));
      out["g"] = vector(ipend::gravity_forces(model, data, q));
      out["qdd"] = vector(ipend::forward_dynamics(model, data, q, v, u));
      out["Q"] = vector(ipend::rnea(model, data, q, v, qdd_in));
      out["kinetic"] = ipend::kinetic_energy(model, data, q, v);
      out["potential"] = ipend::potential_energy(model, data, q);
      ipend::positions(model, data, q);
      out["pivots"] = matrix(data.pivots.transpose());
      out["cogs"] = matrix(data.cogs.transpose());
      out["weights"] = matrix(data.weights.transpose());  // NaN (no weight) is written as null
      ipend::forward_dynamics_derivatives(model, data, q, v, u);
      out["dqdd_dq"] = matrix(data.dqdd_dq);
      out["dqdd_dv"] = matrix(data.dqdd_dv);
      out["dqdd_du"] = vector(data.dqdd_du);
      ipend::rnea_derivatives(model, data, q, v, qdd_in);
      out["dtau_dq"] = matrix(data.dtau_dq);
      out["dtau_dv"] = matrix(data.dtau_dv);
      out["rk4"] = vector(ipend::rk4_step(model, sd, z, u, dt));
      out["euler"] = vector(ipend::semi_implicit_euler_step(model, sd, z, u, dt));
      ipend::rk4_step_derivatives(model, sd, z, u, dt);
      out["rk4_A"] = matrix(sd.A);
      out["rk4_B"] = vector(sd.B);
      ipend::semi_implicit_euler_step_derivatives(model, sd, z, u, dt);
      out["euler_A"] = matrix(sd.A);
      out["euler_B"] = vector(sd.B);
      const ipend::Linearization<double> lin = ipend::linearize(model, q, v, u);
      out["lin_A"] = matrix(lin.A);
      out["lin_B"] = matrix(lin.B);
      out["lin_f"] = vector(lin.f);
      if (model.links() == 1) fixed<1>(d, q, v, u, dt, out);
      if (model.links() == 2) fixed<2>(d, q, v, u, dt, out);
      all.push_back(out);
    }
    // Model-wide results: the equilibria, an LQR design at the upright one (Q = I, R = 1) and
    // its discretization at 0.01 s, a pulse simulation (the paper's push, dopri5).
    json model_wide;
    json eqs = json::array();
    for (const ipend::Equilibrium<double>& e : ipend::equilibria(model)) {
      json je = {{"name", e.name},
                 {"q", vector(e.q)},
                 {"unstable_modes", e.unstable_modes},
                 {"marginal_modes", e.marginal_modes},
                 {"stable", e.stable}};
      je["eig_re"] = vector(e.eigenvalues.real());
      je["eig_im"] = vector(e.eigenvalues.imag());
      eqs.push_back(je);
    }
    model_wide["equilibria"] = eqs;
    const ipend::Linearization<double> up = ipend::linearize(
        model, ipend::equilibrium_state(model, std::vector<bool>(model.links(), true)));
    const int nz = 2 * model.nv();
    try {  // some models have no stabilizing solution with Q = I (chain10): record the error
      const ipend::Lqr<double> l = ipend::lqr(up.A, up.B, Eigen::MatrixXd::Identity(nz, nz),
                                              Eigen::MatrixXd::Identity(1, 1));
      model_wide["lqr_K"] = matrix(l.K);
      model_wide["lqr_X"] = matrix(l.X);
    } catch (const ipend::InvalidArgument& e) {
      model_wide["lqr_error"] = e.what();
    }
    const ipend::DiscreteSystem<double> ds = ipend::c2d(up, 0.01);
    model_wide["c2d_A"] = matrix(ds.A);
    model_wide["c2d_B"] = matrix(ds.B);
    try {
      const ipend::Lqr<double> dl = ipend::dlqr(ds.A, ds.B, Eigen::MatrixXd::Identity(nz, nz),
                                                Eigen::MatrixXd::Identity(1, 1));
      model_wide["dlqr_K"] = matrix(dl.K);
    } catch (const ipend::InvalidArgument& e) {
      model_wide["dlqr_error"] = e.what();
    }
    ipend::SimulationOptions o;
    o.t_end = 1.0;
    o.dt = 0.05;
    const ipend::RecordedRun tr = ipend::simulate(model, Eigen::VectorXd::Zero(nz),
                                                  ipend::InputSignal::pulse(0.2, 0.0, 0.1), o);
    json zs = json::array();
    for (const Eigen::VectorXd& zk : tr.z) zs.push_back(vector(zk));
    model_wide["sim_t"] = tr.t;
    model_wide["sim_z"] = zs;
    model_wide["sim_force"] = tr.force;
    model_wide["sim_kinetic"] = tr.kinetic;
    std::cout << json{{"cases", all}, {"model", model_wide}}.dump() << "\n";
  } catch (const std::exception& e) {
    std::cerr << "ipend_py_reference: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
