// SPDX-License-Identifier: MIT
#pragma once
// The paper's four open-loop experiments (docs/MODEL.md §9), shared by the fig*_ programs and the
// tests: models, variants, initial state, the push, the run and the CSV files.

#include <chrono>
#include <cmath>
#include <fstream>
#include <iostream>
#include <ipend/ipend.hpp>
#include <ipend/io/json.hpp>
#include <ipend/integration/simulate.hpp>
#include <string>
#include <vector>

namespace ipend::paper {

/// One curve of a figure: its name (the CSV file is <figure>_<name>.csv), the model, and where
/// the model comes from (a model file, plus what the variant changes).
struct Variant {
  std::string name;
  Description model;
  std::string source;
};

#ifndef IPEND_SOURCE_DIR
#define IPEND_SOURCE_DIR "."
#endif

/// Folder of the model files the figures read (examples/models of the source tree).
inline std::string& models_dir() {
  static std::string dir = IPEND_SOURCE_DIR "/examples/models";
  return dir;
}

/// A model file of examples/models by name ("single", "double_sphere", …).
inline Description model_file(const std::string& name) {
  return load_model(models_dir() + "/" + name + ".json");
}

struct Figure {
  std::string id;     ///< "fig5" …
  std::string title;  ///< what varies
  double t_end = 0.0;
  std::vector<Variant> variants;
};

/// docs/MODEL.md §9's parameter sets written out in C++; the tests check that the model files hold
/// the same. single: cart 0.5 kg, δ0 = 0.5 N·s/m; rod 0.2 kg, 0.5 m, δ1 = 0.005 N·m·s/rad.
inline Description single_pendulum() {
  Description d;
  d.cart = {0.5, 0.5};
  LinkSpec l;
  l.mass = 0.2;
  l.length = 0.5;
  l.damping = 0.005;
  d.links = {l};
  return d;
}

/// docs/MODEL.md §9 double (Bogdanov's masses and lengths): cart 1.5 kg, δ0 = 0.5; rods 0.5 kg,
/// 0.5 m and 0.75 kg, 0.75 m, δ1 = δ2 = 0.05; link 2 carries a 0.25 kg weight of `shape` at
/// its far end (sphere r 0.05; cylinder r 0.05, h 0.1, axis normal; ring r1 0.04, r2 0.06).
inline Description double_pendulum(Shape shape = Shape::none) {
  Description d;
  d.cart = {1.5, 0.5};
  LinkSpec l1, l2;
  l1.mass = 0.5;
  l1.length = 0.5;
  l1.damping = 0.05;
  l2.mass = 0.75;
  l2.length = 0.75;
  l2.damping = 0.05;
  WeightSpec& w = l2.weight;
  w.shape = shape;
  if (shape != Shape::none) w.mass = 0.25;
  w.radius = 0.05;
  if (shape == Shape::cylinder) w.height = 0.1;
  if (shape == Shape::ring) {
    w.radius = 0.0;
    w.inner_radius = 0.04;
    w.outer_radius = 0.06;
  }
  d.links = {l1, l2};
  return d;
}

/// The figure 5 to 8 variants, from examples/models/{single,double,double_<weight>}.json.
/// Figure 5 names the models complete/simplified, figure 6 the weights none/sphere/cylinder/ring,
/// figure 7 the references (cw), figure 8 the directions (reference top).
inline Figure figure5() {
  Description simplified = model_file("single");
  simplified.simplified = true;
  return {"fig5",
          "single pendulum: complete vs simplified model",
          20.0,
          {{"complete", model_file("single"), "single.json"},
           {"simplified", simplified, "single.json, simplified: true"}}};
}
inline Figure figure6() {
  Figure f{"fig6", "double pendulum: weight on link 2", 30.0, {}};
  f.variants.push_back({"none", model_file("double"), "double.json"});
  for (const char* w : {"sphere", "cylinder", "ring"})
    f.variants.push_back(
        {w, model_file(std::string("double_") + w), std::string("double_") + w + ".json"});
  return f;
}
inline Figure figure7() {
  Figure f{"fig7", "single pendulum: reference position (cw)", 20.0, {}};
  for (Reference r : {Reference::top, Reference::left, Reference::bottom, Reference::right}) {
    Description d = model_file("single");
    d.frame = {r, Direction::cw};
    f.variants.push_back(
        {to_string(r), d, std::string("single.json, frame ") + to_string(r) + "/cw"});
  }
  return f;
}
inline Figure figure8() {
  Figure f{"fig8", "double pendulum: direction (top)", 30.0, {}};
  for (Direction s : {Direction::cw, Direction::ccw}) {
    Description d = model_file("double");
    d.frame = {Reference::top, s};
    f.variants.push_back({to_string(s), d, std::string("double.json, frame top/") + to_string(s)});
  }
  return f;
}
inline std::vector<Figure> figures() { return {figure5(), figure6(), figure7(), figure8()}; }

/// The upright equilibrium at rest in the model's frame (docs/MODEL.md §2, §6): θ_1 = −φ_ref / s
/// taken in (−π, π] (top 0, right/cw −π/2, bottom π, left/cw π/2), further relative angles 0.
inline Eigen::VectorXd upright(const Description& d) {
  const int n = static_cast<int>(d.links.size());
  Eigen::VectorXd z = Eigen::VectorXd::Zero(2 * (n + 1));
  const double s = d.frame.direction == Direction::cw ? 1.0 : -1.0, pi = EIGEN_PI;
  double theta = -quarter_turns(d.frame.reference) * (pi / 2) / s;
  if (theta <= -pi) theta += 2 * pi;
  for (int i = 1; i <= n; ++i) z(i) = (d.angles == Angles::absolute || i == 1) ? theta : 0.0;
  return z;
}

/// The push: F = 0.2 N for 0 ≤ t < 0.1 s, then 0.
inline InputSignal push() { return InputSignal::pulse(0.2, 0.0, 0.1); }

/// Sampling at 100 Hz; dopri5 at rtol 1e-10, atol 1e-12 (far below the plot's resolution).
inline SimulationOptions options(const Figure& f) {
  SimulationOptions o;
  o.t_end = f.t_end;
  o.dt = 0.01;
  o.rtol = 1e-10;
  o.atol = 1e-12;
  return o;
}

/// One variant's run in memory.
inline RecordedRun run(const Figure& f, const Variant& v) {
  const Model<double> model(v.model);
  return simulate(model, upright(v.model), push(), options(f));
}

/// Runs every variant of f, writing <dir>/<id>_<variant>.csv; prints files and wall times.
/// Returns the wall time of the whole figure in seconds.
inline double write_figure(const Figure& f, const std::string& dir, std::ostream& log = std::cout) {
  const auto start = std::chrono::steady_clock::now();
  for (const Variant& v : f.variants) {
    const std::string path = dir + "/" + f.id + "_" + v.name + ".csv";
    std::ofstream out(path);
    if (!out) throw std::runtime_error("cannot write " + path);
    const Model<double> model(v.model);
    const CsvWriter csv(out, model.links());
    const auto t0 = std::chrono::steady_clock::now();
    const SimulationResult r =
        simulate(model, upright(v.model), push(), options(f), [&](const Sample& s) { csv(s); });
    out.close();
    if (!out) throw std::runtime_error("cannot write " + path);
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    log << f.id << " " << v.name << " (" << v.source << "): " << path << " (" << r.samples
        << " samples, " << r.steps << " steps, " << ms << " ms)\n";
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  log << f.id << ": " << f.title << ", " << f.variants.size() << " variants in " << seconds
      << " s wall time\n";
  return seconds;
}

/// main() of a figure program: `figN [output-dir [models-dir]]` (default: results and the
/// source tree's examples/models).
inline int figure_main(int argc, char** argv, Figure (*figure)()) {
  try {
    if (argc > 3)
      throw InvalidArgument(std::string("usage: ") + argv[0] + " [output-dir [models-dir]]");
    if (argc == 3) models_dir() = argv[2];
    write_figure(figure(), argc >= 2 ? argv[1] : "results");
    return 0;
  } catch (const std::exception& e) {
    std::cerr << argv[0] << ": " << e.what() << "\n";
    return 2;
  }
}

}  // namespace ipend::paper
