// SPDX-License-Identifier: MIT
// LQR balancing on the full nonlinear model (docs/CONTROL.md): the single, double and triple
// pendulum start at rest tilted from the upright and are caught by u = −K (z − z*), K from the
// exact linearization at the upright. The same code for every n.
//
//   control_balance [OUTDIR]   (default results/control)
// writes OUTDIR/balance_single.csv, balance_double.csv, balance_triple.csv (t, x, theta…,
// x_dot, theta…_dot, force, kinetic, potential) and OUTDIR/balance_summary.csv; prints a table.
#include <cstdio>

#include "control_common.hpp"

using namespace control_example;

namespace {

struct Case {
  std::string name;
  ipend::Description description;
  double tilt;     // initial angle of every link [rad] (all links leaning the same way)
  double horizon;  // [s]
};

}  // namespace

int main(int argc, char** argv) {
  try {
    const std::string dir = output_dir(argc, argv);
    // docs/MODEL.md §9 stand-in sets; the triple adds a third rod (0.25 kg, 0.5 m, δ 0.05) to double.
    ipend::Description triple = ipend::load_model(model_file("double.json"));
    ipend::LinkSpec third;
    third.mass = 0.25;
    third.length = 0.5;
    third.damping = 0.05;
    triple.links.push_back(third);
    const std::vector<Case> cases = {
        {"single", ipend::load_model(model_file("single.json")), 0.2, 8.0},
        {"double", ipend::load_model(model_file("double.json")), 0.1, 10.0},
        {"triple", triple, 0.05, 12.0},
    };
    std::ofstream summary(dir + "/balance_summary.csv");
    summary << "system,links,tilt,settling_time,max_abs_force,slowest_pole_re,fastest_pole_re\n";
    std::printf("%-7s %5s %6s %14s %12s %14s\n", "system", "links", "tilt", "settling [s]",
                "max|F| [N]", "slowest pole");
    for (const Case& c : cases) {
      const ipend::Model<double> model(c.description);
      const int n = model.links(), nv = n + 1;
      // Weights: cart 10, angles 100, rates 1; r = 0.1 (the same rule for every n).
      Eigen::VectorXd qd = Eigen::VectorXd::Ones(2 * nv);
      qd(0) = 10;
      qd.segment(1, n).setConstant(100);
      const Balancer b(model, qd, 0.1);
      Eigen::VectorXd z0 = b.z_star;
      z0.segment(1, n).array() += c.tilt;
      ipend::SimulationOptions opt;
      opt.t_end = c.horizon;
      opt.dt = 0.005;
      const ipend::RecordedRun tr = ipend::simulate(model, z0, b.input(), opt);
      write_csv(dir + "/balance_" + c.name + ".csv", tr, n);
      double fmax = 0;
      for (double f : tr.force) fmax = std::max(fmax, std::abs(f));
      const double ts = settling_time(tr, b, 0.01, 0.01);
      const double slow = b.closed_loop(0).real(),
                   fast = b.closed_loop(b.closed_loop.size() - 1).real();
      summary << c.name << ',' << n << ',' << c.tilt << ',' << ipend::format_number(ts) << ','
              << ipend::format_number(fmax) << ',' << ipend::format_number(slow) << ','
              << ipend::format_number(fast) << '\n';
      std::printf("%-7s %5d %6.3f %14.3f %12.3f %14.4f\n", c.name.c_str(), n, c.tilt, ts, fmax,
                  slow);
    }
    std::printf("settling: every angle within 0.01 rad and the cart within 0.01 m from then on\n");
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "control_balance: %s\n", e.what());
    return 1;
  }
}
