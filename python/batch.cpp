// SPDX-License-Identifier: MIT
// Batched evaluation without the GIL (forward_dynamics_batch, step_batch), the step of the
// environments (CartPendulum, CartPendulumVector) and Gymnasium's CartPole equations
// (docs/PYTHON.md). Rows are split into `threads` contiguous chunks, one std::thread and one
// workspace each; every row is computed by the same code whatever the split, so any thread count
// gives the same bits. One- and two-link models run as Model<double, 1> and Model<double, 2>.
#include <cmath>
#include <exception>
#include <limits>
#include <string>
#include <thread>
#include <vector>

#include "common.hpp"

namespace ipend::python {
namespace {

/// Runs body(begin, end) over [0, rows) in `threads` contiguous chunks. An error is raised
/// after every thread has finished, the one of the lowest chunk first: the error threads = 1
/// would give.
template <typename Body>
void run_rows(py::ssize_t rows, int threads, const Body& body) {
  if (threads <= 1 || rows < 2) {
    body(py::ssize_t(0), rows);
    return;
  }
  const py::ssize_t chunk = (rows + threads - 1) / threads;
  std::vector<std::exception_ptr> errors(static_cast<std::size_t>(threads));
  std::vector<std::thread> pool;
  pool.reserve(static_cast<std::size_t>(threads));
  for (int t = 0; t < threads; ++t) {
    const py::ssize_t b = std::min(rows, t * chunk), e = std::min(rows, (t + 1) * chunk);
    pool.emplace_back([&body, &errors, t, b, e] {
      try {
        body(b, e);
      } catch (...) {
        errors[static_cast<std::size_t>(t)] = std::current_exception();
      }
    });
  }
  for (std::thread& th : pool) th.join();
  for (const std::exception_ptr& e : errors)
    if (e) std::rethrow_exception(e);
}

/// f(model) with the fixed-size twin for one or two links.
template <typename F>
void dispatch(const PyModel& p, const F& f) {
  if (p.fixed1)
    f(*p.fixed1);
  else if (p.fixed2)
    f(*p.fixed2);
  else
    f(p.model);
}

[[noreturn]] void fail_row(py::ssize_t row, const InvalidArgument& e) {
  throw InvalidArgument("row " + std::to_string(row) + ": " + e.what());
}

enum class Method { rk4, euler };

constexpr double kInf = std::numeric_limits<double>::infinity();

Method parse_method(const std::string& s) {
  if (s == "rk4") return Method::rk4;
  if (s == "euler") return Method::euler;
  fail("method", "unknown value '" + s + "' (expected one of rk4, euler)");
}

/// z ← Φ(z, u; dt) `substeps` times with dt/substeps (RK4 or semi-implicit Euler).
template <int N, typename Z>
void advance(const Model<double, N>& m, StepData<double, N>& sd, Z& z, double u, double h,
             int substeps, Method method) {
  for (int s = 0; s < substeps; ++s)
    z = method == Method::rk4 ? rk4_step(m, sd, z, u, h) : semi_implicit_euler_step(m, sd, z, u, h);
}

/// The environments' step parameters.
struct EnvParams {
  double dt = 0.02;
  int substeps = 1;
  Method method = Method::rk4;
  double x_threshold = 2.4;
  double theta_threshold = 0.2;
  std::vector<double> q_up;  ///< the upright state's angles q_1..q_n (index 0 unused)
};

/// One environment step of rows [b, e) of Z (in place) under inputs U; terminated[i] when the
/// cart leaves |x| ≤ x_threshold, an angle leaves |wrap(θ_i − θ_i^up)| ≤ theta_threshold, or the
/// state is no longer finite.
template <int N>
void env_rows(const Model<double, N>& m, const EnvParams& ep, double* Z, const double* U,
              bool* terminated, py::ssize_t b, py::ssize_t e) {
  using VectorZ = typename StepData<double, N>::VectorZ;
  StepData<double, N> sd(m);
  const int nv = m.nv(), nz = 2 * nv;
  const double h = ep.dt / ep.substeps;
  VectorZ z(nz);
  for (py::ssize_t i = b; i < e; ++i) {
    Eigen::Map<VectorZ> row(Z + i * nz, nz);
    z = row;
    try {
      advance(m, sd, z, U[i], h, ep.substeps, ep.method);
    } catch (const InvalidArgument& err) {
      fail_row(i, err);
    }
    row = z;
    bool out = !(std::abs(z(0)) <= ep.x_threshold);
    for (int k = 1; k < nv && !out && ep.theta_threshold < kInf; ++k) {
      const double d = z(k) - ep.q_up[static_cast<std::size_t>(k)];
      // Wrapping into [−π, π] (std::remainder, ~20 ns) only matters beyond the threshold.
      out = !(std::abs(d) <= ep.theta_threshold) &&
            !(std::abs(std::remainder(d, 2 * EIGEN_PI)) <= ep.theta_threshold);
    }
    terminated[i] = out || !detail::all_finite(z);
  }
}

/// A writable float64 C-contiguous array of the given shape (the environments' own state).
double* writable(const char* name, py::array& a, std::initializer_list<py::ssize_t> shape) {
  if (!py::isinstance<py::array_t<double>>(a) || !(a.flags() & py::array::c_style) ||
      !a.writeable())
    fail(name, "expected a writable C-contiguous float64 array");
  ArrayArg check(name, a, shape);
  return static_cast<double*>(a.mutable_data());
}

}  // namespace

void bind_batch(py::module_& m, py::class_<PyModel>& model) {
  model.def(
      "forward_dynamics_batch",
      [](const PyModel& p, py::handle q, py::handle v, py::handle u, int threads) {
        const int nv = p.model.nv();
        const ArrayArg qa("q", q, {-1, nv});
        const py::ssize_t rows = qa.rows();
        const ArrayArg va("v", v, {rows, nv}), ua("u", u, {rows});
        py::array_t<double> out({rows, static_cast<py::ssize_t>(nv)});
        double* o = out.mutable_data();
        const double *Q = qa.data(), *V = va.data(), *U = ua.data();
        const int workers = worker_count(threads, rows);
        py::gil_scoped_release release;
        dispatch(p, [&](const auto& mod) {
          using M = std::decay_t<decltype(mod)>;
          using Vec = typename Data<double, M::Links>::VectorV;
          run_rows(rows, workers, [&](py::ssize_t b, py::ssize_t e) {
            Data<double, M::Links> data(mod);
            for (py::ssize_t i = b; i < e; ++i) {
              try {
                const Vec& qdd = forward_dynamics(mod, data, Eigen::Map<const Vec>(Q + i * nv, nv),
                                                  Eigen::Map<const Vec>(V + i * nv, nv), U[i]);
                Eigen::Map<Vec>(o + i * nv, nv) = qdd;
              } catch (const InvalidArgument& err) {
                fail_row(i, err);
              }
            }
          });
        });
        return out;
      },
      py::arg("q"), py::arg("v"), py::arg("u"), py::arg("threads") = 0,
      "q̈ for every row of q, v (B, n+1) and u (B,), in C++ without the GIL.");

  model.def(
      "step_batch",
      [](const PyModel& p, py::handle z, py::handle u, py::handle dt, const std::string& method,
         int threads) {
        const int nz = 2 * p.model.nv();
        const double h = scalar_arg("dt", dt);
        const Method me = parse_method(method);
        const ArrayArg za("z", z, {-1, nz});
        const py::ssize_t rows = za.rows();
        const ArrayArg ua("u", u, {rows});
        py::array_t<double> out({rows, static_cast<py::ssize_t>(nz)});
        double* o = out.mutable_data();
        std::memcpy(o, za.data(), static_cast<std::size_t>(rows * nz) * sizeof(double));
        const double* U = ua.data();
        const int workers = worker_count(threads, rows);
        py::gil_scoped_release release;
        dispatch(p, [&](const auto& mod) {
          using M = std::decay_t<decltype(mod)>;
          using VectorZ = typename StepData<double, M::Links>::VectorZ;
          run_rows(rows, workers, [&](py::ssize_t b, py::ssize_t e) {
            StepData<double, M::Links> sd(mod);
            VectorZ zz(nz);
            for (py::ssize_t i = b; i < e; ++i) {
              Eigen::Map<VectorZ> row(o + i * nz, nz);
              zz = row;
              try {
                advance(mod, sd, zz, U[i], h, 1, me);
              } catch (const InvalidArgument& err) {
                fail_row(i, err);
              }
              row = zz;
            }
          });
        });
        return out;
      },
      py::arg("z"), py::arg("u"), py::arg("dt"), py::arg("method") = "rk4", py::arg("threads") = 0,
      "One RK4 or semi-implicit Euler step of every row of z (B, 2n+2) under u (B,).");

  m.def(
      "_env_step",
      [](const PyModel& p, py::array z, py::handle u, py::array terminated, double dt, int substeps,
         const std::string& method, double x_threshold, double theta_threshold, py::handle q_up,
         int threads) {
        const int nv = p.model.nv(), nz = 2 * nv;
        double* Z = writable("z", z, {-1, nz});
        const py::ssize_t rows = z.shape(0);
        const ArrayArg ua("u", u, {rows}), up("q_up", q_up, {nv});
        if (!py::isinstance<py::array_t<bool>>(terminated) || terminated.ndim() != 1 ||
            terminated.shape(0) != rows || !terminated.writeable() ||
            !(terminated.flags() & py::array::c_style))
          fail("terminated", "expected a writable bool array of shape (B,)");
        bool* T = static_cast<bool*>(terminated.mutable_data());
        EnvParams ep;
        ep.dt = dt;
        ep.substeps = substeps;
        ep.method = parse_method(method);
        ep.x_threshold = x_threshold;
        ep.theta_threshold = theta_threshold;
        ep.q_up.assign(up.data(), up.data() + nv);
        if (!(dt > 0 && std::isfinite(dt))) fail("dt", "must be > 0, got " + format_number(dt));
        if (substeps < 1) fail("substeps", "must be >= 1, got " + std::to_string(substeps));
        const double* U = ua.data();
        const int workers = worker_count(threads, rows);
        py::gil_scoped_release release;
        dispatch(p, [&](const auto& mod) {
          run_rows(rows, workers,
                   [&](py::ssize_t b, py::ssize_t e) { env_rows(mod, ep, Z, U, T, b, e); });
        });
      },
      py::arg("model"), py::arg("z"), py::arg("u"), py::arg("terminated"), py::arg("dt"),
      py::arg("substeps"), py::arg("method"), py::arg("x_threshold"), py::arg("theta_threshold"),
      py::arg("q_up"), py::arg("threads"));

  m.def(
      "_cartpole_step",
      [](py::handle state, double force, bool euler) {
        // Gymnasium's CartPole-v1 (gymnasium/envs/classic_control/cartpole.py), the same
        // operations in the same order: state (x, ẋ, θ, θ̇), θ clockwise from up.
        const ArrayArg s("state", state, {4});
        const double gravity = 9.8, masscart = 1.0, masspole = 0.1;
        const double total_mass = masspole + masscart;
        const double length = 0.5;
        const double polemass_length = masspole * length;
        const double tau = 0.02;
        double x = s.data()[0], x_dot = s.data()[1], theta = s.data()[2], theta_dot = s.data()[3];
        const double costheta = std::cos(theta), sintheta = std::sin(theta);
        const double temp =
            (force + polemass_length * (theta_dot * theta_dot) * sintheta) / total_mass;
        const double thetaacc =
            (gravity * sintheta - costheta * temp) /
            (length * (4.0 / 3.0 - masspole * (costheta * costheta) / total_mass));
        const double xacc = temp - polemass_length * thetaacc * costheta / total_mass;
        if (euler) {
          x = x + tau * x_dot;
          x_dot = x_dot + tau * xacc;
          theta = theta + tau * theta_dot;
          theta_dot = theta_dot + tau * thetaacc;
        } else {
          x_dot = x_dot + tau * xacc;
          x = x + tau * x_dot;
          theta_dot = theta_dot + tau * thetaacc;
          theta = theta + tau * theta_dot;
        }
        const double next[4] = {x, x_dot, theta, theta_dot};
        const double theta_threshold = 12 * 2 * EIGEN_PI / 360, x_threshold = 2.4;
        const bool terminated = x < -x_threshold || x > x_threshold || theta < -theta_threshold ||
                                theta > theta_threshold;
        return py::make_tuple(vector_out(next, 4), terminated);
      },
      py::arg("state"), py::arg("force"), py::arg("euler") = true);
}

}  // namespace ipend::python
