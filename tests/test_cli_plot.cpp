// SPDX-License-Identifier: MIT
// `ipend plot` and ipend/io/plot.hpp: the CSV columns read against hand-written files (any column
// order, extra columns, a swing-up plan's header), the errors naming file, line and column, the
// gnuplot script's data and panels; the CLI's PNG parsed (signature, IHDR size, IEND) for a real
// `ipend simulate` CSV, and bad input giving exit code 2, one line on stderr and no file.
#include <doctest/doctest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <ipend/io/plot.hpp>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#include "cli_runner.hpp"
#include "support.hpp"

// Everything in a namespace named for the file: the CLI tests compile as unity TUs
// (tests/CMakeLists.txt), where helpers of the same name in two files would clash.
namespace ipend_test_cli_plot {

using namespace ipend;

namespace {

RunSeries series_of(const std::string& csv, int links = -1) {
  std::istringstream in(csv);
  return read_run_series(in, "run.csv", links);
}

std::string error_of(const std::string& csv, int links = -1) {
  try {
    series_of(csv, links);
  } catch (const InvalidArgument& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

TEST_CASE("plot: read_run_series takes t x and theta1..thetaN by name from any column order") {
  // A simulate CSV of a 2-link model: the rates and energies are not read.
  const RunSeries s = series_of(
      "t,x,theta1,theta2,x_dot,theta1_dot,theta2_dot,force,kinetic,potential\n"
      "0,0,0.5,-0.25,9,9,9,9,9,9\n"
      "\n"
      "0.01,1e-3,0.75,-1.5e2,nan,x,9,9,9,9\r\n");
  CHECK(s.t == std::vector<double>{0.0, 0.01});
  CHECK(s.x == std::vector<double>{0.0, 1e-3});
  REQUIRE(s.angles.size() == 2);
  CHECK(s.angles[0] == std::vector<double>{0.5, 0.75});
  CHECK(s.angles[1] == std::vector<double>{-0.25, -150.0});
  // Columns in another order, blanks around fields; a plan's header (u and gains after q).
  const RunSeries p = series_of(" theta1 , t, u ,x, k0\n 1 , 0 ,5, 2,a\n3,1,6,4,b\n");
  CHECK(p.input == std::vector<double>{5.0, 6.0});
  CHECK(p.input_name == "u");
  CHECK(s.input_name == "force");
  CHECK(p.t == std::vector<double>{0.0, 1.0});
  CHECK(p.x == std::vector<double>{2.0, 4.0});
  REQUIRE(p.angles.size() == 1);
  CHECK(p.angles[0] == std::vector<double>{1.0, 3.0});
  // theta1..thetaN stop at the first missing number; with links the count must match.
  CHECK(series_of("t,x,theta1,theta3\n0,0,0,0\n1,0,0,0\n").angles.size() == 1);
  CHECK(series_of("\xEF\xBB\xBFt,x,theta1\n7,0,0\n8,0,0\n").t == std::vector<double>{7.0, 8.0});  // BOM
  CHECK(series_of("t,x,theta1,theta2\n0,0,0,0\n1,0,0,0\n", 2).angles.size() == 2);
}

TEST_CASE("plot: read_run_series names the file line and column of bad input") {
  CHECK(error_of("") == "run.csv: empty file (expected a CSV header t,x,theta1,...)");
  CHECK(error_of("time,x,theta1\n0,0,0\n") ==
        "run.csv: no column t in the header (expected a CSV of ipend simulate: t,x,theta1,...), "
        "got \"time,x,theta1\"");
  CHECK(error_of("t,x,theta2\n0,0,0\n") ==
        "run.csv: no column theta1 in the header, got \"t,x,theta2\"");
  CHECK(error_of("t,x,theta1,t\n0,0,0,0\n") == "run.csv: column t appears twice in the header");
  CHECK(error_of("t,x,theta1\n0,0,0\n", 2) ==
        "run.csv: expected 2 angle columns theta1..theta2 (the model's links), got 1");
  CHECK(error_of("t,x,theta1\n") == "run.csv: no samples after the header");
  // One row draws no line: refused, not an empty plot.
  CHECK(error_of("t,x,theta1\n0.5,0,0\n") == "run.csv: has one sample (t = 0.5): a plot needs two or more");
  CHECK(error_of("t,x,theta1\n0,0,0\n1,0\n") ==
        "run.csv:3: expected 3 fields as in the header, got 2");
  CHECK(error_of("t,x,theta1\n0,0,abc\n") == "run.csv:2: theta1: 'abc' is not a number");
  CHECK(error_of("t,x,theta1\n0,inf,0\n") == "run.csv:2: x: 'inf' is not a finite number");
  CHECK(error_of("t,x,theta1\n0,0,0\n0,0,0\n") ==
        "run.csv:3: t: must be greater than the previous time 0, got 0");
  // A binary file: the header is quoted short, control bytes escaped, on one line.
  const std::string png("\x89PNG\r\n\x1a\n\0\0\0\rIHDR", 16);
  const std::string e = error_of(png);
  CHECK(e ==
        "run.csv: no column t in the header (expected a CSV of ipend simulate: "
        "t,x,theta1,...), got \"\\x89PNG\"");
  CHECK(e.find('\n') == std::string::npos);
}

TEST_CASE("plot: the gnuplot script holds the run's numbers and draws x and every angle") {
  const RunSeries s = series_of("t,x,theta1,theta2\n0,0.5,1,2\n0.25,-0.125,3,4\n");
  PlotOptions o;
  o.width = 320;
  o.height = 200;
  o.title = "it's a run";
  const std::string g = gnuplot_run_plot(s, o, "/tmp/out.png");
  CHECK(g.find("$run << EOD\n0 0.5 1 2\n0.25 -0.125 3 4\nEOD\n") != std::string::npos);
  CHECK(g.find("set terminal pngcairo size 320,200") != std::string::npos);
  CHECK(g.find("set terminal png size 320,200") != std::string::npos);
  CHECK(g.find("set output '/tmp/out.png'") != std::string::npos);
  CHECK(g.find("set multiplot layout 2,1 title 'it''s a run'") != std::string::npos);
  CHECK(g.find("plot $run using 1:2 ") != std::string::npos);
  CHECK(g.find("plot for [i = 1:2] $run using 1:(column(i + 2))") != std::string::npos);
  CHECK(g.find("force") == std::string::npos);  // no input column: no input panel
  // A run with its input (a simulate CSV's force): a third panel, the force as steps.
  const RunSeries f = series_of("t,x,theta1,force\n0,0.5,1,2\n0.25,-0.125,3,-4\n");
  CHECK(f.input == std::vector<double>{2, -4});
  CHECK(f.input_name == "force");
  const std::string gf = gnuplot_run_plot(f, o, "/tmp/out.png");
  CHECK(gf.find("$run << EOD\n0 0.5 1 2\n0.25 -0.125 3 -4\nEOD\n") != std::string::npos);
  CHECK(gf.find("set multiplot layout 3,1") != std::string::npos);
  CHECK(gf.find("set ylabel 'force [N]'") != std::string::npos);
  CHECK(gf.find("plot $run using 1:4 with steps") != std::string::npos);
  CHECK(series_of("t,x,theta1,u\n0,0,0,1.5\n1,0,0,2\n").input_name == "u");
  o.width = 63;
  CHECK_THROWS_WITH_AS(gnuplot_run_plot(s, o, "a.png"),
                       "width: must be in [64, 4096] pixels, got 63", InvalidArgument);
}

#ifndef IPEND_CLI

TEST_CASE("plot cli: not built") {
  ipend::test::skip_test("IPEND_BUILD_CLI is off: no CLI to test");
}

#else

namespace {

using ipend::test::check_one_line_error;
using ipend::test::listing;
using ipend::test::quote;
using ipend::test::Result;
using ipend::test::ScratchFolder;

std::string model_path(const char* name) {
  return std::string(IPEND_SOURCE_DIR) + "/examples/models/" + name;
}

/// What the test reads from a PNG's bytes (PNG specification, 5.2–5.3 and 11.2.2): the
/// signature, the first chunk IHDR with width and height (big-endian), the last chunk IEND.
struct PngInfo {
  std::string error;
  unsigned width = 0, height = 0;
};

PngInfo parse_png(const std::string& b) {
  PngInfo p;
  const auto u32 = [&](std::size_t i) {
    unsigned v = 0;
    for (std::size_t k = 0; k < 4; ++k) v = (v << 8) | static_cast<unsigned char>(b[i + k]);
    return v;
  };
  if (b.size() < 8 + 25 + 12 || b.compare(0, 8, std::string("\x89PNG\r\n\x1a\n", 8)) != 0) {
    p.error = "no PNG signature";
    return p;
  }
  if (u32(8) != 13 || b.compare(12, 4, "IHDR") != 0) {
    p.error = "first chunk is not a 13-byte IHDR";
    return p;
  }
  p.width = u32(16);
  p.height = u32(20);
  if (b.compare(b.size() - 8, 4, "IEND") != 0) p.error = "last chunk is not IEND";
  return p;
}

}  // namespace

TEST_CASE("plot cli: a simulated double pendulum becomes a PNG of the asked size") {
  const ScratchFolder dir("plot_double");
  const std::string csv = (dir / "run.csv").string(), png = (dir / "run.png").string();
  const std::string model = quote(model_path("double.json"));
  const Result sim = ipend::test::ipend_cli("simulate " + model +
                                            " --t-end 5 --pulse 0.2,0,0.1 -q -o " + quote(csv));
  REQUIRE(sim.code == 0);
  const Result r = ipend::test::ipend_cli("plot " + quote(csv) + " -o " + quote(png) +
                                          " --width 800 --height 500");
  INFO("stderr: " << r.err);
  REQUIRE(r.code == 0);
  CHECK(r.out.empty());
  CHECK(r.err.empty());
  const PngInfo p = parse_png(ipend::test::slurp(png));
  INFO("parse: " << p.error);
  CHECK(p.error.empty());
  CHECK(p.width == 800);
  CHECK(p.height == 500);
  CHECK(listing(dir.path()) == std::vector<std::string>{"run.csv", "run.png"});  // no temporary

  // With the model (its link count must match) and the default size, over the existing PNG.
  const Result m = ipend::test::ipend_cli("plot " + quote(csv) + " --model " + model + " -o " +
                                          quote(png) + " --title 'double pendulum'");
  INFO("stderr: " << m.err);
  REQUIRE(m.code == 0);
  const PngInfo q = parse_png(ipend::test::slurp(png));
  CHECK(q.error.empty());
  CHECK(q.width == 1000);
  CHECK(q.height == 600);
  CHECK(listing(dir.path()) == std::vector<std::string>{"run.csv", "run.png"});
}

TEST_CASE("plot cli: bad input exits 2 with one line on stderr and writes nothing") {
  const ScratchFolder dir("plot_bad");
  const std::string csv = (dir / "run.csv").string(), png = (dir / "out.png").string();
  std::ofstream(csv) << "t,x,theta1\n0,0,0\n0.1,0.01,0.02\n";
  const std::string no_t = (dir / "no_t.csv").string();
  std::ofstream(no_t) << "time,x,theta1\n0,0,0\n";
  const std::string binary = (dir / "picture.png").string();
  std::ofstream(binary, std::ios::binary) << std::string("\x89PNG\r\n\x1a\n\0\0\0\rIHDR", 16);
  const std::string to = " -o " + quote(png);
  const auto plot = [](const std::string& args) { return ipend::test::ipend_cli("plot " + args); };

  check_one_line_error(plot(quote((dir / "missing.csv").string()) + to),
                       "missing.csv: cannot open: No such file or directory");
  check_one_line_error(plot(quote(no_t) + to), no_t + ": no column t in the header");
  check_one_line_error(plot(quote(binary) + to),
                       binary +
                           ": no column t in the header (expected a CSV of ipend simulate: "
                           "t,x,theta1,...), got \"\\x89PNG\"");
  check_one_line_error(plot(quote(csv) + " -o " + quote(csv)),
                       "-o: " + csv + " is an input file; refusing to overwrite it");
  check_one_line_error(plot(quote(csv) + " -o " + quote((dir / "./run.csv").string())),
                       "is an input file; refusing to overwrite it");
  check_one_line_error(
      plot(quote(csv) + " --model " + quote(model_path("double.json")) + to),
      csv + ": expected 2 angle columns theta1..theta2 (the model's links), got 1");
  check_one_line_error(plot(quote(csv) + to + " --width 10"),
                       "--width: must be in [64, 4096] pixels, got 10");
  check_one_line_error(plot(quote(csv) + " -o " + quote((dir / "no/x.png").string())),
                       "x.png: cannot write: No such file or directory");
  check_one_line_error(plot(quote(csv)), "--output is required");
  CHECK(listing(dir.path()) == std::vector<std::string>{"no_t.csv", "picture.png", "run.csv"});
  CHECK(ipend::test::slurp(csv) == "t,x,theta1\n0,0,0\n0.1,0.01,0.02\n");
}

TEST_CASE("plot cli: a missing or failing gnuplot is one error line and leaves no file") {
  const ScratchFolder dir("plot_gnuplot");
  const std::string csv = (dir / "run.csv").string(), png = (dir / "out.png").string();
  std::ofstream(csv) << "t,x,theta1\n0,0,0\n0.1,0.01,0.02\n";
  const std::string args = "plot " + quote(csv) + " -o " + quote(png);
  check_one_line_error(ipend::test::ipend_cli(args, "PATH=" + quote((dir / "empty").string())),
                       "out.png: gnuplot not found on PATH");
  const std::string bin = (dir / "bin").string();
  std::filesystem::create_directories(bin);
  const std::string fake = bin + "/gnuplot";
  std::ofstream(fake) << "#!/bin/sh\necho '\"x.gp\" line 3: boom' >&2\nexit 1\n";
  std::filesystem::permissions(fake, std::filesystem::perms::owner_all);
  check_one_line_error(ipend::test::ipend_cli(args, "PATH=" + quote(bin) + ":/usr/bin:/bin"),
                       "out.png: gnuplot failed (exit code 1): \"x.gp\" line 3: boom");
  std::ofstream(fake) << "#!/bin/sh\nexit 0\n";
  check_one_line_error(ipend::test::ipend_cli(args, "PATH=" + quote(bin) + ":/usr/bin:/bin"),
                       "out.png: gnuplot wrote no PNG");
  CHECK(listing(dir.path()) == std::vector<std::string>{"bin", "run.csv"});
}

#endif

}  // namespace ipend_test_cli_plot
