// SPDX-License-Identifier: MIT
// Errors that name the right thing and options that do not apply (docs/CLI.md, "Errors" and
// "Files"; docs/EQUATIONS.md): a run too long blames --t-end, a model whose numbers overflow
// blames the model, a repeated option says so, --standalone outside LaTeX and an image name of
// another format are refused, and every write error has one wording.
#include "cli_runner.hpp"
#include "support.hpp"

#ifndef IPEND_CLI

TEST_CASE("cli messages: not built") { ipend::test::skip_test("IPEND_BUILD_CLI is off: no CLI to test"); }

#else

#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

// Everything in a namespace named for the file: the CLI tests compile as unity TUs.
namespace ipend_test_cli_messages {

using namespace ipend::test;

namespace {

std::string model(const char* name) {
  return quote(std::string(IPEND_SOURCE_DIR) + "/examples/models/" + name);
}

/// A run CSV of the single pendulum (ipend simulate's) in `dir`.
std::string write_run(const ScratchFolder& dir) {
  const std::string run = (dir / "run.csv").string();
  REQUIRE(ipend_cli("simulate " + model("single.json") + " --t-end 0.5 -q -o " + quote(run)).code == 0);
  return run;
}

}  // namespace

TEST_CASE("cli messages: too many samples blame --t-end and --dt together") {
  // 1e12 s at the default --dt 0.01 is 1e14 samples: the run is too long.
  const Result r = ipend_cli("simulate " + model("single.json") + " --t-end 1e12 -q");
  check_one_line_error(r, "ipend: --t-end: 1e+12 s at --dt 0.01 gives 1e+14 samples, more than the "
                          "1e12 of a run: shorten the run or raise --dt");
  // With --dt given: the same count, both named.
  check_one_line_error(ipend_cli("simulate " + model("single.json") + " --t-end 2e3 --dt 1e-9 -q"),
                       "ipend: --t-end: 2000 s at --dt 1e-09 gives 2e+12 samples");
}

TEST_CASE("cli messages: a model whose numbers overflow is named instead of the state") {
  const ScratchFolder dir("cli_messages_big");
  const std::string big = (dir / "big.json").string();
  // m L^2 = 1e900 and m g L = 1e600 overflow a double (about 1.8e308) at any state.
  std::ofstream(big) << R"({"cart": {"mass": 1e300}, "links": [{"mass": 1e300, "length": 1e300}]})";
  const std::string model_blamed =
      "the model's masses, lengths or inertias are too large for double precision";
  for (const std::string& args : {"eval " + quote(big) + " --q 0,0.1",
                                  "linearize " + quote(big) + " --at upright",
                                  "lqr " + quote(big) + " --at upright"}) {
    CAPTURE(args);
    const Result r = ipend_cli(args);
    CHECK(r.code == 2);
    CHECK(r.out.empty());
    CHECK(r.err.find(model_blamed) != std::string::npos);
    CHECK(r.err.find("the state or force") == std::string::npos);
    CHECK(r.err.find("the operating point is too large") == std::string::npos);
  }
  // A state too large on a model of ordinary numbers still blames the state.
  check_one_line_error(ipend_cli("eval " + model("single.json") + " --q 0,0.1 --v 1e200,1e200"),
                       "the result h is not finite: the state or force is too large for double "
                       "precision");
}

TEST_CASE("cli messages: an option given twice says so") {
  check_one_line_error(ipend_cli("eval " + model("single.json") + " --q 0,0.1 --q 0,0"),
                       "ipend: --q: given 2 times; give it once");
  const Result r = ipend_cli("simulate " + model("single.json") + " --t-end 1 --t-end 2 --t-end 3");
  check_one_line_error(r, "ipend: --t-end: given 3 times; give it once");
  CHECK(r.err.find("At Most") == std::string::npos);
}

TEST_CASE("cli messages: equations names --name and refuses --standalone outside latex") {
  check_one_line_error(ipend_cli("equations " + model("single.json") + " --format c --name 1bad"),
                       "ipend: --name: must be an identifier (letters, digits, _), got '1bad'");
  for (const char* format : {"text", "octave", "c", "python"}) {
    CAPTURE(format);
    check_one_line_error(
        ipend_cli("equations " + model("single.json") + " --standalone --format " + format),
        std::string("ipend: --standalone: applies to the latex format only (a complete "
                    "document), got format ") +
            format);
  }
  const Result latex = ipend_cli("equations " + model("single.json") + " --standalone --format latex");
  CHECK(latex.code == 0);
  CHECK(latex.out.rfind("\\documentclass", 0) == 0);
}

TEST_CASE("cli messages: animate and plot refuse an image name of another format") {
  const ScratchFolder dir("cli_messages_images");
  const std::string run = write_run(dir);
  const std::string animate = "animate " + quote(run) + " --model " + model("single.json") + " --fps 5";
  for (const char* name : {"x.png", "x.PNG", "x.jpg", "x.svg"}) {
    CAPTURE(name);
    const std::string out = (dir / name).string();
    check_one_line_error(ipend_cli(animate + " -o " + quote(out)),
                         "-o: " + out + ": the name says a");
    CHECK(!std::filesystem::exists(out));
  }
  check_one_line_error(ipend_cli(animate + " -o " + quote((dir / "y.png").string())),
                       "the name says a PNG image, but animate writes a GIF; give a .gif name");
  const std::string gif = (dir / "x.GIF").string();
  check_one_line_error(ipend_cli("plot " + quote(run) + " -o " + quote(gif)),
                       "-o: " + gif + ": the name says a GIF image, but plot writes a PNG; give a .png name");
  CHECK(!std::filesystem::exists(gif));
  // The right extension, and a name that is no image format, are written as given.
  const std::string right = (dir / "run.gif").string(), other = (dir / "run.out").string();
  REQUIRE(ipend_cli(animate + " -o " + quote(right)).code == 0);
  REQUIRE(ipend_cli("plot " + quote(run) + " -o " + quote(other)).code == 0);
  CHECK(ipend::test::slurp(right).rfind("GIF89a", 0) == 0);
  CHECK(ipend::test::slurp(other).rfind("\x89PNG", 0) == 0);
}

TEST_CASE("cli messages: every write error is option: file: cannot write: reason") {
  const ScratchFolder dir("cli_messages_write");
  const std::string run = write_run(dir);
  const std::string missing = (dir / "no" / "such" / "x").string();
  // The scratch file beside the output cannot be made: no such folder.
  for (const std::string& args :
       {"equations " + model("single.json") + " -o " + quote(missing + ".txt"),
        "simulate " + model("single.json") + " --t-end 0.1 -q -o " + quote(missing + ".csv"),
        "plot " + quote(run) + " -o " + quote(missing + ".png"),
        "animate " + quote(run) + " --model " + model("single.json") + " --fps 5 -o " +
            quote(missing + ".gif")}) {
    CAPTURE(args);
    const Result r = ipend_cli(args);
    check_one_line_error(r, ": cannot write: No such file or directory");
    CHECK(r.err.rfind("ipend: -o: " + missing, 0) == 0);
    CHECK(r.err.find("(") == std::string::npos);
  }
  // gnuplot that cannot be started: the reason after a colon too, not in parentheses. A file
  // named gnuplot without execute permission first on PATH: posix_spawnp gives EACCES.
  const std::string bin = (dir / "bin").string();
  std::filesystem::create_directories(bin);
  std::ofstream(bin + "/gnuplot") << "#!/bin/sh\n";
  std::filesystem::permissions(bin + "/gnuplot", std::filesystem::perms::owner_read);
  const std::string png = (dir / "x.png").string();
  const Result g = ipend_cli("plot " + quote(run) + " -o " + quote(png), "PATH=" + quote(bin));
  check_one_line_error(g, "ipend: " + png + ": cannot run gnuplot: Permission denied");
  CHECK(g.err.find("(") == std::string::npos);
  CHECK(!std::filesystem::exists(png));
}

TEST_CASE("cli messages: an output that is a FIFO or device is written into and not replaced") {
  // A scratch file renamed over /dev/null made it a regular file (as root). A FIFO stands in
  // for the device here: it must still be a FIFO afterwards, its reader given the whole text.
  const ScratchFolder dir("cli_messages_fifo");
  const std::string fifo = (dir / "pipe").string(), got = (dir / "got.txt").string();
  REQUIRE(mkfifo(fifo.c_str(), 0600) == 0);
  const std::string reader = "timeout 60 cat " + quote(fifo) + " > " + quote(got) + " &";
  REQUIRE(std::system(reader.c_str()) == 0);
  const Result r = ipend_cli("equations " + model("single.json") + " --format c -o " + quote(fifo));
  CHECK(r.code == 0);
  CHECK(r.err.empty());
  struct stat st;
  REQUIRE(::stat(fifo.c_str(), &st) == 0);
  CHECK(S_ISFIFO(st.st_mode));
  // The reader ends when the writer closes: wait for its file to be complete.
  const Result expected = ipend_cli("equations " + model("single.json") + " --format c");
  REQUIRE(expected.code == 0);
  std::string text;
  for (int k = 0; k < 600 && text != expected.out; ++k) {
    text = ipend::test::slurp(got);
    if (text != expected.out) usleep(100000);
  }
  CHECK(text == expected.out);
  // No scratch file was left beside it.
  int entries = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) entries += e.exists();
  CHECK(entries == 2);
}

}  // namespace ipend_test_cli_messages

#endif
