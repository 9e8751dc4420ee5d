// SPDX-License-Identifier: MIT
// Animations (ipend/io/animation.hpp, `ipend animate`): frame geometry against the closed form of
// the chain, the resampling times, the CSV reader's checks, the gnuplot script's frames and
// delay; the CLI's GIF parsed byte by byte (signature, size, frame count, delays), and bad input
// giving exit code 2 and one line on stderr with no file left behind.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <ipend/io/animation.hpp>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#include "cli_runner.hpp"
#include "support.hpp"

using namespace ipend;
using namespace ipend::test;

namespace {

/// A single pendulum (top/cw by default), optionally with a point weight at `weight_at` [m].
Description single(double length, double weight_at = -1.0) {
  Description d;
  d.cart.mass = 0.5;
  d.links = {rod(0.2, length)};
  if (weight_at >= 0.0) {
    d.links[0].weight.shape = Shape::point;
    d.links[0].weight.mass = 0.1;
    d.links[0].weight.position = weight_at;
  }
  return d;
}

/// A run of a 1-link model sampled every dt on [t0, t1]: x = 0.1 t, θ = 0.5 t.
std::string single_csv(double t0, double t1, double dt, const std::string& header = "") {
  std::ostringstream s;
  s << (header.empty() ? "t,x,theta1,x_dot,theta1_dot,force,kinetic,potential" : header) << "\n";
  const int n = static_cast<int>(std::lround((t1 - t0) / dt));
  const std::size_t extra =
      header.empty() ? 5
                     : static_cast<std::size_t>(std::count(header.begin(), header.end(), ',')) - 2;
  for (int k = 0; k <= n; ++k) {
    const double t = t0 + k * dt;
    s << format_number(t) << "," << format_number(0.1 * t) << "," << format_number(0.5 * t);
    for (std::size_t i = 0; i < extra; ++i) s << ",0";
    s << "\n";
  }
  return s.str();
}

Motion motion_of(const std::string& text, int links, const std::string& source = "run.csv") {
  std::istringstream in(text);
  return read_motion(in, links, source);
}

/// The message of the InvalidArgument that f throws ("" and a failed check if none).
template <typename F>
std::string error_of(F f) {
  try {
    f();
  } catch (const InvalidArgument& e) {
    return e.what();
  }
  FAIL_CHECK("no InvalidArgument thrown");
  return "";
}

#define CHECK_CONTAINS(text, part)                      \
  do {                                                  \
    const std::string ipend_text_ = (text);             \
    INFO("text: " << ipend_text_);                      \
    CHECK(ipend_text_.find(part) != std::string::npos); \
  } while (0)

std::size_t count_of(const std::string& text, const std::string& part) {
  std::size_t n = 0;
  for (std::size_t at = text.find(part); at != std::string::npos; at = text.find(part, at + 1)) ++n;
  return n;
}

}  // namespace

TEST_CASE("animate: single pendulum frame is the closed form x + L sin theta and L cos theta") {
  const double L = 0.5, p = 0.3;
  const Model<double> model(single(L, p));
  Data<double> data(model);
  for (const double x : {0.0, 0.2, -1.5})
    for (const double th : {0.0, 0.4, -2.0, 3.0}) {
      Eigen::VectorXd q(2);
      q << x, th;
      const FrameGeometry f = frame_geometry(model, data, 1.25, q);
      INFO("x " << x << " theta " << th);
      CHECK(f.t == 1.25);
      REQUIRE(f.chain.cols() == 2);
      REQUIRE(f.weights.cols() == 1);
      CHECK(f.chain(0, 0) == doctest::Approx(x));
      CHECK(f.chain(1, 0) == doctest::Approx(0.0));
      CHECK(f.chain(0, 1) == doctest::Approx(x + L * std::sin(th)));
      CHECK(f.chain(1, 1) == doctest::Approx(L * std::cos(th)));
      CHECK(f.weights(0, 0) == doctest::Approx(x + p * std::sin(th)));
      CHECK(f.weights(1, 0) == doctest::Approx(p * std::cos(th)));
    }
  // Without a weight there is no weight centre to draw.
  const Model<double> bare(single(L));
  Data<double> bare_data(bare);
  CHECK(frame_geometry(bare, bare_data, 0.0, Eigen::Vector2d(0.1, 0.2)).weights.cols() == 0);
  CHECK_CONTAINS(
      error_of([&] { frame_geometry(bare, bare_data, 0.0, Eigen::Vector3d(0.0, 0.0, 0.0)); }),
      "q: expected 2 entries, got 3");
}

TEST_CASE("animate: double pendulum frame with relative angles in the bottom/ccw frame") {
  // Bottom/ccw: φ_ref = π, s = −1; relative angles: φ1 = π − θ1, φ2 = φ1 − θ2.
  Description d = bogdanov();
  d.frame = {Reference::bottom, Direction::ccw};
  d.angles = Angles::relative;
  const Model<double, 2> model(d);
  Data<double, 2> data(model);
  const double x = 0.3, t1 = 0.4, t2 = -0.7, L1 = 0.5, L2 = 0.75;
  const FrameGeometry f = frame_geometry(model, data, 0.0, Eigen::Vector3d(x, t1, t2));
  const double phi1 = EIGEN_PI - t1, phi2 = phi1 - t2;
  REQUIRE(f.chain.cols() == 3);
  CHECK(f.chain(0, 1) == doctest::Approx(x + L1 * std::sin(phi1)));
  CHECK(f.chain(1, 1) == doctest::Approx(L1 * std::cos(phi1)));
  CHECK(f.chain(0, 2) == doctest::Approx(x + L1 * std::sin(phi1) + L2 * std::sin(phi2)));
  CHECK(f.chain(1, 2) == doctest::Approx(L1 * std::cos(phi1) + L2 * std::cos(phi2)));
  // Hanging straight down at θ = 0 in the bottom frame.
  const FrameGeometry down = frame_geometry(model, data, 0.0, Eigen::Vector3d(0.0, 0.0, 0.0));
  CHECK(down.chain(1, 2) == doctest::Approx(-(L1 + L2)));
  CHECK(down.chain(0, 2) == doctest::Approx(0.0).epsilon(1e-12));
}

TEST_CASE("animate: frame times are 0 then 1/fps and so on up to the end and speed scales them") {
  const Motion m = motion_of(single_csv(0.0, 1.0, 0.01), 1);
  AnimationOptions o;  // 25 fps
  CHECK(frame_delay(o) == 4);
  std::vector<double> t = frame_times(m, o);
  REQUIRE(t.size() == 26);
  for (std::size_t k = 0; k < t.size(); ++k) CHECK(t[k] == doctest::Approx(k / 25.0));
  o.speed = 2.0;  // twice as fast: every 0.08 s of the run, 0 … 0.96
  t = frame_times(m, o);
  REQUIRE(t.size() == 13);
  CHECK(t.back() == doctest::Approx(0.96));
  o.speed = 1.0;
  o.fps = 10.0;
  CHECK(frame_delay(o) == 10);
  CHECK(frame_times(m, o).size() == 11);
  // 30 fps: the delay is rounded to 3/100 s and the frames follow it (real time kept).
  o.fps = 30.0;
  CHECK(frame_delay(o) == 3);
  t = frame_times(m, o);
  REQUIRE(t.size() == 34);
  CHECK(t[1] == doctest::Approx(0.03));
  // A run that starts later starts its frames at its first time.
  const Motion late = motion_of(single_csv(2.5, 3.0, 0.05), 1);
  o.fps = 25.0;
  t = frame_times(late, o);
  REQUIRE(t.size() == 13);
  CHECK(t.front() == 2.5);
  CHECK(t.back() == doctest::Approx(2.98));
  // A GIF of a few hundred megabytes is refused before anything is drawn.
  const Motion day = motion_of("t,x,theta1\n0,0,0\n86400,0,0\n", 1);
  CHECK_CONTAINS(error_of([&] { frame_times(day, o); }),
                 "frames: a run of 86400 s at fps 25 and speed 1 needs 2160001 frames");
  o.speed = 100.0;
  CHECK(frame_times(day, o).size() == 21601);
}

TEST_CASE("animate: interpolate is linear between the samples around t") {
  const Motion m = motion_of("t,x,theta1\n0,0,1\n1,2,3\n3,0,-1\n", 1);
  CHECK(interpolate(m, 0.0)(0) == 0.0);
  CHECK(interpolate(m, 0.25)(0) == doctest::Approx(0.5));
  CHECK(interpolate(m, 0.25)(1) == doctest::Approx(1.5));
  CHECK(interpolate(m, 1.0)(0) == doctest::Approx(2.0));
  CHECK(interpolate(m, 2.0)(1) == doctest::Approx(1.0));
  CHECK(interpolate(m, 3.0)(1) == doctest::Approx(-1.0));
  CHECK_CONTAINS(error_of([&] { interpolate(m, 3.5); }),
                 "t: must be within the run [0, 3], got 3.5");
  CHECK_CONTAINS(error_of([&] { interpolate(m, std::nan("")); }), "t: must be finite, got nan");
}

TEST_CASE("animate: read_motion takes t x theta of a simulate CSV and of a swing-up plan CSV") {
  const Motion sim = motion_of(
      "t,x,theta1,theta2,x_dot,theta1_dot,theta2_dot,force,kinetic,potential\n"
      "0,0.1,0.2,0.3,9,9,9,9,9,9\r\n0.5,1e-3,-2,4,9,9,9,9,9,9\n\n",
      2);
  REQUIRE(sim.t.size() == 2);
  CHECK(sim.t[1] == 0.5);
  REQUIRE(sim.q.rows() == 3);
  REQUIRE(sim.q.cols() == 2);
  CHECK(sim.q(0, 0) == 0.1);
  CHECK(sim.q(2, 0) == 0.3);
  CHECK(sim.q(0, 1) == 1e-3);
  CHECK(sim.q(1, 1) == -2.0);
  const Motion plan =
      motion_of(single_csv(0.0, 0.2, 0.1, "t,x,theta1,x_dot,theta1_dot,u,k0,k1,k2,k3"), 1);
  REQUIRE(plan.t.size() == 3);
  CHECK(plan.q(1, 2) == doctest::Approx(0.1));
  CHECK(plan.q(0, 2) == doctest::Approx(0.02));
}

TEST_CASE("animate: read_motion names the file line and column of bad input") {
  const std::string two = "t,x,theta1,theta2,x_dot,theta1_dot,theta2_dot\n";
  // A run of the wrong model: too few angles, too many, other names.
  CHECK_CONTAINS(error_of([&] { motion_of(single_csv(0, 1, 0.1), 2, "a.csv"); }),
                 "a.csv: expected the header to start with t,x,theta1,theta2 (a run of the "
                 "2-link model), got t,x,theta1,x_dot,theta1_dot,...");
  CHECK_CONTAINS(error_of([&] { motion_of(two + "0,0,0,0,0,0,0\n", 1, "b.csv"); }),
                 "b.csv: expected the header to start with t,x,theta1 (a run of the 1-link "
                 "model), got t,x,theta1,theta2");
  CHECK_CONTAINS(error_of([&] { motion_of("time,x,theta1\n0,0,0\n", 1); }), "got time,x,theta1");
  CHECK_CONTAINS(error_of([&] { motion_of("", 1); }), "run.csv: empty file");
  CHECK_CONTAINS(error_of([&] { motion_of(two, 2); }), "run.csv: no samples after the header");
  CHECK_CONTAINS(error_of([&] { motion_of(two + "0,0,0,0,0,0,0\n0.1,0,nan,0,0,0,0\n", 2); }),
                 "run.csv:3: theta1: 'nan' is not a finite number");
  CHECK_CONTAINS(error_of([&] { motion_of(two + "0,0,0,0,0,0,0\n0.1,0,1,abc,0,0,0\n", 2); }),
                 "run.csv:3: theta2: 'abc' is not a number");
  CHECK_CONTAINS(error_of([&] { motion_of(two + "0,0,0,0,0,0,0\n0.1,0,1,0,0,0\n", 2); }),
                 "run.csv:3: expected 7 fields as in the header, got 6");
  CHECK_CONTAINS(error_of([&] { motion_of(two + "0.5,0,0,0,0,0,0\n0.5,0,0,0,0,0,0\n", 2); }),
                 "run.csv:3: t: must be greater than the previous time 0.5, got 0.5");
  CHECK_CONTAINS(error_of([&] { motion_of(two + "0,0,0,0,0,0,0\n1e400,0,0,0,0,0,0\n", 2); }),
                 "run.csv:3: t: '1e400' is beyond the range of a double");
}

TEST_CASE("animate: options out of range throw naming the option and the value") {
  AnimationOptions o;
  o.fps = 0.0;
  CHECK_CONTAINS(error_of([&] { frame_delay(o); }), "fps: must be in [0.01, 50]");
  CHECK_CONTAINS(error_of([&] { frame_delay(o); }), "got 0");
  o.fps = 60.0;
  CHECK_CONTAINS(error_of([&] { frame_delay(o); }), "got 60");
  o.fps = std::nan("");
  CHECK_CONTAINS(error_of([&] { frame_delay(o); }), "got nan");
  o = AnimationOptions();
  o.speed = -1.0;
  CHECK_CONTAINS(error_of([&] { frame_delay(o); }), "speed: must be > 0, got -1");
  o = AnimationOptions();
  o.width = 10;
  CHECK_CONTAINS(error_of([&] { frame_delay(o); }), "width: must be in [64, 4096] pixels, got 10");
  o = AnimationOptions();
  o.height = 5000;
  CHECK_CONTAINS(error_of([&] { frame_delay(o); }),
                 "height: must be in [64, 4096] pixels, got 5000");
}

TEST_CASE("animate: the viewport holds every point of the run and has the GIF's aspect") {
  const Description d = single(0.5, 0.5);
  const Model<double> model(d);
  const Motion m = motion_of(single_csv(0.0, 4.0, 0.01), 1);  // θ to 2 rad: the tip dips below 0
  AnimationOptions o;
  o.width = 400;
  o.height = 300;
  const std::vector<FrameGeometry> frames = animation_frames(model, m, o);
  REQUIRE(frames.size() == 101);
  const Scene s = scene(model);
  CHECK(s.cart_width == doctest::Approx(0.15));
  REQUIRE(s.weight_radii.size() == 1);
  CHECK(s.weight_radii[0] == doctest::Approx(0.02));  // point weight: 0.04 of the chain length
  const Viewport v = viewport(s, frames, o);
  CHECK((v.xmax - v.xmin) / (v.ymax - v.ymin) == doctest::Approx(400.0 / 300.0));
  double lowest = 0.0;
  for (const FrameGeometry& f : frames)
    for (Eigen::Index i = 0; i < f.chain.cols(); ++i) {
      CHECK(f.chain(0, i) > v.xmin);
      CHECK(f.chain(0, i) < v.xmax);
      CHECK(f.chain(1, i) > v.ymin);
      CHECK(f.chain(1, i) < v.ymax);
      lowest = std::min(lowest, f.chain(1, i));
    }
  CHECK(lowest == doctest::Approx(0.5 * std::cos(2.0)));  // the last frame, θ = 2
  CHECK(v.ymin < lowest - 0.02);                          // the weight circle fits too
  CHECK(v.ymax > 0.5);                                    // the upright start
}

TEST_CASE("animate: the gnuplot script has one plot per frame and the delay of the fps") {
  const Model<double> model(single(0.5, 0.4));
  const Motion m = motion_of(single_csv(0.0, 2.0, 0.01), 1);
  AnimationOptions o;
  const std::string g = gnuplot_animation(model, m, o, "/tmp/it's.gif");
  CHECK(count_of(g, "\nplot $chain index ") == 51);
  CHECK_CONTAINS(g, "\nplot $chain index 50 ");
  CHECK_CONTAINS(g, "set terminal gif animate delay 4 loop 0 size 640,360");
  CHECK_CONTAINS(g, "set output '/tmp/it''s.gif'\n");
  CHECK_CONTAINS(g, "'t = 0.04 s'");
  CHECK_CONTAINS(g, "'t = 2.00 s'");
  CHECK(count_of(g, "with circles") == 51);
  CHECK(count_of(g, "set object 1 rect") == 51);
  o.fps = 10.0;
  o.speed = 0.5;
  o.width = 320;
  o.height = 200;
  const Model<double> bare(single(0.5));
  const std::string slow = gnuplot_animation(bare, m, o, "a.gif");
  CHECK(count_of(slow, "\nplot $chain index ") == 41);  // every 0.05 s of the run
  CHECK_CONTAINS(slow, "delay 10 loop 0 size 320,200");
  CHECK(count_of(slow, "with circles") == 0);
  CHECK_CONTAINS(error_of([&] {
                   gnuplot_animation(model, motion_of("t,x,theta1,theta2\n0,0,0,0\n", 2), o,
                                     "a.gif");
                 }),
                 "motion: expected 2 coordinates per sample");
}

TEST_CASE(
    "animate: the script plays the run forwards with each frame's cart and time on its chain") {
  // x = 0.1 t and θ = 0.5 t on [0.5, 2]: frame k is the run at t = 0.5 + 0.04 k, so its cart sits
  // at 0.1 t and the cart's rectangle, the time label and the datablock index must all be frame
  // k's, in increasing time from the first row (a script that plays the frames in reverse, or
  // pairs one frame's cart with another's chain, fails here).
  const Model<double> model(single(0.5));
  const Motion m = motion_of(single_csv(0.5, 2.0, 0.01), 1);
  const AnimationOptions o;
  const double half_width = scene(model).cart_width / 2;
  const std::string g = gnuplot_animation(model, m, o, "a.gif");
  // The chain datablock: blocks separated by a blank line pair, the cart's point first.
  const std::size_t begin = g.find("$chain << EOD\n"), end = g.find("EOD\n", begin + 14);
  REQUIRE(begin != std::string::npos);
  REQUIRE(end != std::string::npos);
  std::vector<double> chain_x;
  bool first_of_block = true;
  std::istringstream block(g.substr(begin + 14, end - begin - 14));
  for (std::string line; std::getline(block, line);) {
    if (line.empty()) {
      first_of_block = true;
      continue;
    }
    if (first_of_block) chain_x.push_back(std::stod(line.substr(0, line.find(' '))));
    first_of_block = false;
  }
  std::vector<double> rect_x, label_t;
  std::vector<int> index;
  std::istringstream script(g.substr(end));
  for (std::string line; std::getline(script, line);) {
    if (line.rfind("set object 1 rect from ", 0) == 0)
      rect_x.push_back(std::stod(line.substr(23)) + half_width);
    else if (line.rfind("set label 1 't = ", 0) == 0)
      label_t.push_back(std::stod(line.substr(17)));
    else if (line.rfind("plot $chain index ", 0) == 0)
      index.push_back(std::stoi(line.substr(18)));
  }
  REQUIRE(chain_x.size() == 38);  // 0.5, 0.54, … 1.98
  REQUIRE(rect_x.size() == chain_x.size());
  REQUIRE(label_t.size() == chain_x.size());
  REQUIRE(index.size() == chain_x.size());
  for (std::size_t k = 0; k < chain_x.size(); ++k) {
    CAPTURE(k);
    const double t = 0.5 + 0.04 * static_cast<double>(k);
    CHECK(index[k] == static_cast<int>(k));
    CHECK(std::abs(label_t[k] - t) <= 1e-9);  // t has two decimals, as printed
    CHECK(chain_x[k] == doctest::Approx(0.1 * t).epsilon(1e-9));
    CHECK(rect_x[k] == doctest::Approx(chain_x[k]).epsilon(1e-9));
  }
}

#ifndef IPEND_CLI

TEST_CASE("animate cli: not built") {
  ipend::test::skip_test("IPEND_BUILD_CLI is off: no CLI to test");
}

#else

namespace {

/// What the test reads from a GIF's bytes: the logical screen size, the image descriptors and
/// the delays of the graphic control extensions; `error` says why parsing stopped early.
struct GifInfo {
  std::string error;
  int width = 0, height = 0, images = 0;
  std::vector<int> delays;
};

GifInfo parse_gif(const std::string& b) {
  GifInfo g;
  const auto byte = [&](std::size_t i) { return static_cast<unsigned char>(b[i]); };
  const auto u16 = [&](std::size_t i) { return byte(i) | (byte(i + 1) << 8); };
  if (b.size() < 13 || b.compare(0, 6, "GIF89a") != 0) {
    g.error = "no GIF89a signature";
    return g;
  }
  g.width = u16(6);
  g.height = u16(8);
  std::size_t pos = 13;
  if (byte(10) & 0x80) pos += 3u << ((byte(10) & 7) + 1);
  const auto skip_blocks = [&]() {
    while (pos < b.size()) {
      const std::size_t n = byte(pos++);
      if (n == 0) return true;
      pos += n;
    }
    return false;
  };
  while (pos < b.size()) {
    const unsigned char kind = byte(pos++);
    if (kind == 0x3B) return g;  // trailer
    if (kind == 0x21 && pos < b.size()) {
      const unsigned char label = byte(pos++);
      if (label == 0xF9 && pos + 4 < b.size()) g.delays.push_back(u16(pos + 2));
      if (!skip_blocks()) break;
    } else if (kind == 0x2C && pos + 9 < b.size()) {
      ++g.images;
      const unsigned char packed = byte(pos + 8);
      pos += 9;
      if (packed & 0x80) pos += 3u << ((packed & 7) + 1);
      ++pos;  // LZW minimum code size
      if (!skip_blocks()) break;
    } else {
      g.error = "unknown block " + std::to_string(kind) + " at byte " + std::to_string(pos - 1);
      return g;
    }
  }
  g.error = "truncated: no trailer";
  return g;
}

bool gnuplot_has_gif() {
  return std::system("echo 'set terminal' | gnuplot 2>&1 | grep -qw gif") == 0;
}

std::string model_path(const char* name) {
  return std::string(IPEND_SOURCE_DIR) + "/examples/models/" + name;
}

}  // namespace

TEST_CASE("animate cli: a simulated 5 s double pendulum becomes a GIF89a of 126 frames") {
  if (!gnuplot_has_gif()) {
    skip_test("gnuplot with the gif terminal is not installed");
    return;
  }
  const ScratchFolder dir("animate_double");
  const std::string csv = (dir / "run.csv").string(), gif = (dir / "run.gif").string();
  const std::string model = quote(model_path("double.json"));
  const Result sim =
      ipend_cli("simulate " + model + " --t-end 5 --pulse 0.2,0,0.1 -q -o " + quote(csv));
  REQUIRE(sim.code == 0);
  const Result r = ipend_cli("animate " + quote(csv) + " --model " + model + " -o " + quote(gif));
  INFO("stderr: " << r.err);
  REQUIRE(r.code == 0);
  CHECK(r.err.empty());
  CHECK(r.out.empty());
  const std::string bytes = slurp(gif);
  CHECK(bytes.compare(0, 6, "GIF89a") == 0);
  const GifInfo g = parse_gif(bytes);
  INFO("parse: " << g.error);
  CHECK(g.error.empty());
  CHECK(g.width == 640);
  CHECK(g.height == 360);
  CHECK(g.images == 126);  // 0, 0.04, … 5 s
  REQUIRE(g.delays.size() == 126);
  CHECK(std::count(g.delays.begin(), g.delays.end(), 4) == 126);
  MESSAGE("5 s double pendulum, 25 fps, 640x360: " << bytes.size() << " bytes");
  CHECK(bytes.size() < 1000000);
  CHECK(listing(dir.path()) ==
        std::vector<std::string>{"run.csv", "run.gif"});  // no temporary left

  // A weighted model, --fps, --speed and the size: 0 … 5 s of the run every 0.2 s at 10 fps.
  const std::string sphere = quote(model_path("double_sphere.json"));
  const Result w = ipend_cli("animate " + quote(csv) + " --model " + sphere + " -o " + quote(gif) +
                             " --fps 10 --speed 2 --width 320 --height 240");
  INFO("stderr: " << w.err);
  REQUIRE(w.code == 0);
  const GifInfo h = parse_gif(slurp(gif));
  CHECK(h.error.empty());
  CHECK(h.width == 320);
  CHECK(h.height == 240);
  CHECK(h.images == 26);
  CHECK(std::count(h.delays.begin(), h.delays.end(), 10) == 26);
}

TEST_CASE("animate cli: bad input exits 2 with one line on stderr and writes nothing") {
  const ScratchFolder dir("animate_bad");
  const std::string single_model = quote(model_path("single.json"));
  const std::string double_model = model_path("double.json");
  const std::string gif = (dir / "out.gif").string();
  const std::string csv = (dir / "run.csv").string();
  std::ofstream(csv) << single_csv(0.0, 1.0, 0.1);
  const std::string to = " -o " + quote(gif);

  check_one_line_error(ipend_cli("animate " + quote((dir / "missing.csv").string()) + " --model " +
                                 single_model + to),
                       "missing.csv: cannot open: No such file or directory");
  check_one_line_error(ipend_cli("animate " + quote(csv) + " --model " + quote(double_model) + to),
                       csv + ": expected the header to start with t,x,theta1,theta2");
  const std::string nan_csv = (dir / "nan.csv").string();
  std::ofstream(nan_csv) << "t,x,theta1\n0,0,0\n0.1,nan,0\n";
  check_one_line_error(ipend_cli("animate " + quote(nan_csv) + " --model " + single_model + to),
                       nan_csv + ":3: x: 'nan' is not a finite number");
  check_one_line_error(ipend_cli("animate " + quote(csv) + " --model " + quote(double_model) +
                                 " -o " + quote(double_model)),
                       "is an input file; refusing to overwrite it");
  check_one_line_error(ipend_cli("animate " + quote(csv) + " --model " + single_model + " -o " +
                                 quote((dir / "." / "run.csv").string())),
                       "is an input file; refusing to overwrite it");
  check_one_line_error(
      ipend_cli("animate " + quote(csv) + " --model " + single_model + to + " --fps 0"),
      "--fps: must be in [0.01, 50]");
  check_one_line_error(
      ipend_cli("animate " + quote(csv) + " --model " + single_model + to + " --speed -2"),
      "--speed: must be > 0, got -2");
  check_one_line_error(ipend_cli("animate " + quote(csv) + " --model " + single_model + " -o " +
                                 quote((dir / "no" / "such" / "x.gif").string())),
                       "x.gif: cannot write: No such file or directory");
  check_one_line_error(ipend_cli("animate " + quote(csv) + to), "--model is required");
  CHECK(listing(dir.path()) == std::vector<std::string>{"nan.csv", "run.csv"});
  // The model file is untouched.
  CHECK(slurp(double_model).find("\"links\"") != std::string::npos);
}

TEST_CASE("animate cli: a missing or failing gnuplot is one error line and leaves no file") {
  const ScratchFolder dir("animate_gnuplot");
  const std::string csv = (dir / "run.csv").string(), gif = (dir / "out.gif").string();
  std::ofstream(csv) << single_csv(0.0, 1.0, 0.1);
  const std::string args = "animate " + quote(csv) + " --model " +
                           quote(model_path("single.json")) + " -o " + quote(gif);
  check_one_line_error(ipend_cli(args, "PATH=" + quote((dir / "empty").string())),
                       "out.gif: gnuplot not found on PATH");
  // A gnuplot that fails, and one that succeeds without writing a GIF.
  const std::filesystem::path bin = dir / "bin";
  std::filesystem::create_directories(bin);
  const std::string fake = (bin / "gnuplot").string();
  std::ofstream(fake)
      << "#!/bin/sh\necho 'first line' >&2\necho '\"x.gp\" line 7: boom' >&2\nexit 1\n";
  std::filesystem::permissions(fake, std::filesystem::perms::owner_all);
  check_one_line_error(ipend_cli(args, "PATH=" + quote(bin.string()) + ":/usr/bin:/bin"),
                       "out.gif: gnuplot failed (exit code 1): \"x.gp\" line 7: boom");
  std::ofstream(fake) << "#!/bin/sh\nexit 0\n";
  check_one_line_error(ipend_cli(args, "PATH=" + quote(bin.string()) + ":/usr/bin:/bin"),
                       "out.gif: gnuplot wrote no GIF");
  std::filesystem::remove_all(bin);
  CHECK(listing(dir.path()) == std::vector<std::string>{"run.csv"});
}

#endif
