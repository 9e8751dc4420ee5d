// SPDX-License-Identifier: MIT
// Swing-up and hold of the single, double and triple pendulum (docs/SWINGUP.md): each is planned
// by trajectory optimization under its force (or acceleration) and track limits, then the plan is
// replayed on the full nonlinear model (dopri5 between samples, zero-order hold), from the exact
// hanging state and from one 0.02 rad off.
//
//   swingup [OUTDIR]   (default results/control)
// writes OUTDIR/plan_{single,double,triple}.csv (the controllers, `ipend swingup`'s format),
// swingup_{single,double,triple}.csv (the replays: t, x, theta…, x_dot, theta…_dot, force,
// kinetic, potential) and swingup_summary.csv; prints a table.
#include <chrono>
#include <cstdio>
#include <fstream>
#include <ipend/control/trajectory_optimization.hpp>
#include <ipend/io/plan_csv.hpp>

#include "control_common.hpp"
#include "swingup_examples.hpp"

using namespace control_example;

int main(int argc, char** argv) {
  try {
    const std::string dir = output_dir(argc, argv);
    std::ofstream summary(dir + "/swingup_summary.csv");
    summary << "system,links,t_final,dt,u_max,x_max,iterations,solve_s,cost,peak_u,peak_x,"
               "final_angle_error,final_rate_error,perturbed_final_angle_error\n";
    std::printf("%-7s %5s %6s %9s %10s %8s %8s %12s %12s\n", "system", "links", "iters",
                "solve [s]", "peak |u|", "peak|x|", "x_max", "end angle", "end (+0.02)");
    for (const ipend::examples::SwingupExample& ex : ipend::examples::swingup_examples()) {
      const ipend::Model<double> model(ipend::load_model(model_file(ex.model)));
      const int n = model.links();
      const ipend::TrajectoryProblem p = ipend::examples::swingup_problem(model, ex);
      const auto start = std::chrono::steady_clock::now();
      const ipend::Plan plan = ipend::plan_trajectory(model, p, {}, 5.0);
      const double solve =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      {
        std::ofstream out(dir + "/plan_" + ex.name + ".csv");
        ipend::write_plan(out, plan);
      }
      ipend::SimulationOptions so;
      so.t_end = plan.time(plan.rows() - 1) + plan.dt;
      so.dt = plan.dt;
      const auto controller = [&](double t, const ipend::StateRef& z) {
        return plan.control(t, z);
      };
      const auto end_errors = [&](const Eigen::VectorXd& z, double& angle, double& rate) {
        angle = rate = 0;
        for (int i = 1; i <= n; ++i)
          angle = std::max(angle, std::abs(ipend::wrap_angle(z(i) - p.z_target(i))));
        rate = z.tail(n + 1).cwiseAbs().maxCoeff();
      };
      ipend::RecordedRun tr;
      double peak_u = 0, peak_x = 0;
      tr.result = ipend::simulate_sampled(
          model, p.z_initial, controller, plan.dt, so, [&](const ipend::Sample& s) {
            tr.t.push_back(s.t);
            tr.z.push_back(s.z);
            tr.force.push_back(s.force);
            tr.kinetic.push_back(s.kinetic);
            tr.potential.push_back(s.potential);
            peak_u = std::max(peak_u, std::abs(plan.control(s.t, s.z)));
            peak_x = std::max(peak_x, std::abs(s.z(0)));
          });
      write_csv(dir + "/swingup_" + ex.name + ".csv", tr, n);
      double angle = 0, rate = 0, angle_off = 0, rate_off = 0;
      end_errors(tr.result.z_final, angle, rate);
      Eigen::VectorXd z_off = p.z_initial;
      z_off.segment(1, n).array() += 0.02;
      const ipend::SimulationResult off =
          ipend::simulate_sampled(model, z_off, controller, plan.dt, so, nullptr);
      end_errors(off.z_final, angle_off, rate_off);
      const ipend::TrajectoryResult& r = plan.optimization;
      summary << ex.name << ',' << n << ',' << ex.t_final << ',' << ex.dt << ',' << ex.u_max << ','
              << ex.x_max << ',' << r.iterations << ',' << solve << ',' << r.cost << ',' << peak_u
              << ',' << peak_x << ',' << angle << ',' << rate << ',' << angle_off << '\n';
      std::printf("%-7s %5d %6d %9.3f %10.4g %8.4g %8.4g %12.2e %12.2e\n", ex.name, n, r.iterations,
                  solve, peak_u, peak_x, ex.x_max, angle, angle_off);
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "swingup: %s\n", e.what());
    return 1;
  }
}
