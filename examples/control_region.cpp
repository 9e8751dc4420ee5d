// SPDX-License-Identifier: MIT
// Region of attraction sketch (docs/CONTROL.md): for a grid of initial angles θ0 and angular
// rates θ̇0 of the single pendulum (single.json, cart at rest at x = 0), does the upright LQR
// design, with the actuator saturated at |F| ≤ F_max, catch it on the full nonlinear model?
// Two force limits, to show how the region grows with the actuator.
//
//   control_region [OUTDIR] [F_LOW] [F_HIGH]   (defaults results/control, 5 N, 20 N)
// writes OUTDIR/region.csv: theta0, omega0, caught_low, time_low, caught_high, time_high, region
// (caught 0/1; time to enter the catch box, NaN when not caught; region = caught_low +
// 2 caught_high: 0 lost, 1 low limit only, 2 high limit only, 3 both), theta0 outer, omega0 inner
// (a regular grid, for gnuplot's `with image`). Caught: within 10 s the state enters |θ| < 0.01
// rad, |θ̇| < 0.05 rad/s, |x| < 0.05 m, |ẋ| < 0.05 m/s (deep inside the linear region); lost: |x| >
// 3 m (the rail) or 10 s passed.
#include <cstdio>
#include <cstdlib>

#include "control_common.hpp"

using namespace control_example;

namespace {

/// Runs one initial state; returns the time it entered the catch box, or NaN.
double catch_time(const ipend::Model<double>& model, const Balancer& b, const Eigen::VectorXd& z0) {
  bool caught = false;
  ipend::SimulationOptions opt;
  opt.t_end = 10.0;
  opt.dt = 0.01;
  opt.rtol = 1e-7;
  opt.atol = 1e-9;
  opt.stop = [&](double, const ipend::StateRef& z) {
    const Eigen::VectorXd e = b.error(z);
    caught = std::abs(e(1)) < 0.01 && std::abs(e(3)) < 0.05 && std::abs(e(0)) < 0.05 &&
             std::abs(e(2)) < 0.05;
    return caught || std::abs(z(0)) > 3.0;
  };
  const ipend::SimulationResult r =
      ipend::simulate(model, z0, b.input(), opt, [](const ipend::Sample&) {});
  return caught ? r.t_final : std::nan("");
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const std::string dir = output_dir(argc, argv);
    const double low = argc > 2 ? std::atof(argv[2]) : 5.0;
    const double high = argc > 3 ? std::atof(argv[3]) : 20.0;
    if (!(low > 0 && high > 0)) throw std::runtime_error("force limits must be > 0");
    const ipend::Model<double> model(ipend::load_model(model_file("single.json")));
    Balancer b_low(model, (Eigen::VectorXd(4) << 10, 100, 1, 1).finished(), 0.1);
    Balancer b_high = b_low;
    b_low.force_limit = low;
    b_high.force_limit = high;
    const int nth = 61, nom = 61;
    const double th_max = 1.5, om_max = 8.0;
    std::ofstream out(dir + "/region.csv");
    out << "theta0,omega0,caught_low,time_low,caught_high,time_high,region\n";
    int n_low = 0, n_high = 0;
    for (int i = 0; i < nth; ++i) {
      const double th0 = -th_max + 2 * th_max * i / (nth - 1);
      for (int j = 0; j < nom; ++j) {
        const double om0 = -om_max + 2 * om_max * j / (nom - 1);
        Eigen::VectorXd z0(4);
        z0 << 0, th0, 0, om0;
        const double t_low = catch_time(model, b_low, z0), t_high = catch_time(model, b_high, z0);
        const int c_low = std::isnan(t_low) ? 0 : 1, c_high = std::isnan(t_high) ? 0 : 1;
        n_low += c_low;
        n_high += c_high;
        out << ipend::format_number(th0) << ',' << ipend::format_number(om0) << ',' << c_low << ','
            << ipend::format_number(t_low) << ',' << c_high << ',' << ipend::format_number(t_high)
            << ',' << c_low + 2 * c_high << '\n';
      }
    }
    std::printf("region: caught %d of %d initial states with |F| <= %g N, %d with |F| <= %g N\n",
                n_low, nth * nom, low, n_high, high);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "control_region: %s\n", e.what());
    return 1;
  }
}
