// SPDX-License-Identifier: MIT
// Bad input to the `ipend` CLI that once crashed, hung, destroyed a file or gave silent nonsense
// (docs/CLI.md, "Files" and "Numbers and lists"): a scratch name that replaced an input, unbounded
// reads, numbers outside the one syntax, counts that overflowed, errors that blamed the wrong
// thing. Hostile output names through every writing command: tests/hostile_names.sh.
#include "cli_runner.hpp"
#include "support.hpp"

#ifndef IPEND_CLI

TEST_CASE("cli hardening: not built") {
  ipend::test::skip_test("IPEND_BUILD_CLI is off: no CLI to test");
}

#else

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

// Everything in a namespace named for the file: the CLI tests compile as unity TUs.
namespace ipend_test_cli_hardening {

using namespace ipend::test;

namespace {

std::string model(const char* name) {
  return quote(std::string(IPEND_SOURCE_DIR) + "/examples/models/" + name);
}

/// A swing-up plan of the single pendulum (written by `ipend swingup`) at `path`.
void write_plan(const std::string& path) {
  const Result r = ipend_cli("swingup " + model("single.json") +
                             " --t-final 2 --sample-time 0.05 --u-max 20 --x-max 1 --hold 0.2 -q "
                             "-o " +
                             quote(path));
  REQUIRE(r.code == 0);
}

}  // namespace

TEST_CASE("cli hardening: an input named like the output's scratch file survives the run") {
  const ScratchFolder dir("hardening_partial");
  const std::string plan = (dir / "p.csv.partial").string(), out = (dir / "p.csv").string();
  write_plan(plan);
  const std::string before = slurp(plan);
  const Result r = ipend_cli("simulate " + model("single.json") + " --controller " + quote(plan) +
                             " --u-max 20 -q -o " + quote(out));
  INFO(r.err);
  CHECK(r.code == 0);
  CHECK(slurp(plan) == before);  // the plan is still there, unchanged
  CHECK(listing(dir.path()) == std::vector<std::string>{"p.csv", "p.csv.partial"});
  // The same for a recorded input and for swingup's own output.
  const std::string table = (dir / "u.csv.partial").string();
  std::ofstream(table) << "t,u\n0,1\n0.1,0\n";
  const Result u = ipend_cli("simulate " + model("single.json") + " --t-end 0.2 --u-table " +
                             quote(table) + " -q -o " + quote((dir / "u.csv").string()));
  CHECK(u.code == 0);
  CHECK(slurp(table) == "t,u\n0,1\n0.1,0\n");
}

TEST_CASE("cli hardening: reads stop at a cap per kind of file and devices are refused") {
  const ScratchFolder dir("hardening_reads");
  // A sparse 600 MB file: refused from its size, before a byte is read.
  const std::string big = (dir / "big.csv").string();
  std::ofstream(big).close();
  std::filesystem::resize_file(big, 600000000);
  check_one_line_error(ipend_cli("animate " + quote(big) + " --model " + model("single.json") +
                                 " -o " + quote((dir / "a.gif").string())),
                       big + ": larger than the 512 MiB ipend reads of a CSV (600 MB)");
  check_one_line_error(ipend_cli("eval " + quote(big) + " --q 0,0"),
                       big + ": larger than the 64 MiB ipend reads of a model file (600 MB)");
  // Standard input stops at the cap too: 70 MB of zeros through a pipe ("<&0" keeps the pipe as
  // standard input: ipend_cli gives /dev/null to a command without a redirection).
  check_one_line_error(ipend_cli("eval - --q 0,0 <&0", "head -c 70000000 /dev/zero |"),
                       "<stdin>: larger than the 64 MiB ipend reads of a model file");
  for (const std::string& command :
       {std::string("eval /dev/zero --q 0,0"),
        "eval " + model("single.json") + " --states /dev/zero",
        "plot /dev/zero -o " + quote((dir / "p.png").string()),
        "simulate " + model("single.json") + " --controller /dev/zero --u-max 1",
        "simulate " + model("single.json") + " --t-end 1 --u-table /dev/zero"})
    check_one_line_error(ipend_cli(command), "/dev/zero: not a regular file (a device)");
  // A directory where a file belongs: named as such, not "empty file".
  for (const char* option : {" --u-max 1 --controller ", " --t-end 1 --u-table "})
    check_one_line_error(
        ipend_cli("simulate " + model("single.json") + option + quote(dir.path().string())),
        dir.path().string() + ": cannot open: Is a directory");
  // Binary data where a CSV belongs: refused from its first line.
  const std::string binary = (dir / "x.bin").string();
  const std::string one_line = (dir / "y.bin").string();
  {  // 3 MB of every byte value in a fixed pattern; the same without line ends
    std::string chunk(4096, '\0');
    for (std::size_t k = 0; k < chunk.size(); ++k) chunk[k] = static_cast<char>(k * 37 % 251);
    std::ofstream b(binary, std::ios::binary), c(one_line, std::ios::binary);
    for (int k = 0; k < 768; ++k) b << chunk;
    for (char& byte : chunk) byte = byte == '\n' ? 'x' : byte;
    for (int k = 0; k < 768; ++k) c << chunk;
  }
  check_one_line_error(
      ipend_cli("plot " + quote(binary) + " -o " + quote((dir / "p.png").string())),
      binary + ": not a CSV: the header line holds control bytes");
  check_one_line_error(
      ipend_cli("plot " + quote(one_line) + " -o " + quote((dir / "p.png").string())),
      one_line + ": not a CSV: no line end in the first 1 MiB");
  CHECK(listing(dir.path()) == std::vector<std::string>{"big.csv", "x.bin", "y.bin"});
}

TEST_CASE("cli hardening: a command whose standard output cannot be written fails with one line") {
  // /dev/full takes the open and fails every write (ENOSPC): the output is lost, so exit 2.
  const std::string model = quote(std::string(IPEND_SOURCE_DIR) + "/examples/models/single.json");
  const std::string err = temp_path("full-err");
  if (!std::filesystem::exists("/dev/full")) skip_test("no /dev/full on this machine");
  for (const std::string& args :
       {"eval " + model + " --q 0,0.1", "linearize " + model + " --at upright", "lqr " + model + " --at upright",
        "equilibria " + model, "equations " + model, "export-mjcf " + model,
        "swingup " + model + " --t-final 2 --sample-time 0.05 --u-max 20 --x-max 1 -q",
        "place " + model + " --at upright --poles -1,-2,-3,-4",
        "kalman " + model + " --at upright --measure x,theta1 --process-noise 0,0,1,1 --measurement-noise 1,1"}) {
    const int status = std::system((quote(IPEND_CLI) + " " + args + " >/dev/full 2>" + quote(err)).c_str());
    const std::string text = slurp(err);
    INFO("ipend " << args << ": " << text);
    CHECK(WIFEXITED(status));
    CHECK(WEXITSTATUS(status) == 2);
    CHECK(std::count(text.begin(), text.end(), '\n') == 1);
    CHECK(text.find("cannot write to standard output") != std::string::npos);
  }
  std::filesystem::remove(err);
}

TEST_CASE("cli hardening: standard input serves one input only") {
  check_one_line_error(ipend_cli("eval - --states - < " + model("single.json")),
                       "--states: '-' is standard input, which the model already reads");
  check_one_line_error(ipend_cli("simulate - --controller - --u-max 1 < " + model("single.json")),
                       "--controller: '-' is standard input, which the model already reads");
}

TEST_CASE("cli hardening: every number option takes the one number syntax") {
  const std::string swingup = "swingup " + model("single.json") +
                              " --t-final 2 --sample-time 0.05 --x-max 1 -q -o /dev/null";
  for (const char* value : {"inf", "infinity", "nan"})
    check_one_line_error(ipend_cli(swingup + " --u-max " + value),
                         "--u-max: '" + std::string(value) + "' is not a finite number");
  check_one_line_error(ipend_cli(swingup + " --u-max 1e999"),
                       "--u-max: '1e999' is beyond the range of a double");
  check_one_line_error(ipend_cli(swingup + " --u-max 1e308"),
                       "--u-max: must be at most 1e150, got 1e+308");
  check_one_line_error(ipend_cli("swingup " + model("single.json") +
                                 " --t-final 2 --sample-time 0.05 --u-max 20 --x-max inf"),
                       "--x-max: 'inf' is not a finite number");
  check_one_line_error(ipend_cli("swingup " + model("single.json") +
                                 " --t-final 0x10 --sample-time 0.05 --u-max 20 --x-max 1"),
                       "--t-final: '0x10' is not a number");
  check_one_line_error(ipend_cli("simulate " + model("single.json") + " --t-end 1 --dt 0x1p-7"),
                       "--dt: '0x1p-7' is not a number");
  check_one_line_error(
      ipend_cli("simulate " + model("single.json") + " --lqr --u-max inf --t-end 1"),
      "--u-max: 'inf' is not a finite number");
  const ScratchFolder dir("hardening_numbers");
  const std::string run = (dir / "run.csv").string();
  REQUIRE(ipend_cli("simulate " + model("single.json") + " --t-end 0.5 -q -o " + quote(run)).code ==
          0);
  const std::string animate =
      "animate " + quote(run) + " --model " + model("single.json") + " -o /dev/null";
  check_one_line_error(ipend_cli(animate + " --fps 0x19"), "--fps: '0x19' is not a number");
  check_one_line_error(ipend_cli(animate + " --width 0x100"), "--width: '0x100' is not a number");
  check_one_line_error(ipend_cli(animate + " --width 640.5"),
                       "--width: '640.5' is not a whole number");
  check_one_line_error(ipend_cli(animate + " --width 1e12"),
                       "--width: '1e12' is not a whole number in the range of an int");
  // pi works in every number option; "1e3" is a whole 1000.
  const Result pi = ipend_cli("simulate " + model("single.json") + " --t-end pi/10 --dt pi/100");
  INFO(pi.err);
  CHECK(pi.code == 0);
  CHECK(pi.out.find("\n0.3141592653589793,") != std::string::npos);  // t_end = pi/10 sampled
  const Result wide =
      ipend_cli("plot " + quote(run) + " --width 1e3 -o " + quote((dir / "w.png").string()));
  INFO(wide.err);
  CHECK(wide.code == 0);
  // CSV cells follow the same rule: hexadecimal and inf are refused in a plan and a u-table.
  const std::string plan = (dir / "plan.csv").string();
  write_plan(plan);
  std::string text = slurp(plan);
  const std::size_t row = text.find('\n', text.find('\n') + 1) + 1;  // the second data row
  std::ofstream((dir / "hex.csv").string())
      << text.substr(0, row) << "0x1p-7" << text.substr(text.find(',', row));
  check_one_line_error(ipend_cli("simulate " + model("single.json") + " --controller " +
                                 quote((dir / "hex.csv").string()) + " --u-max 20"),
                       "hex.csv:3: t: '0x1p-7' is not a number");
  std::ofstream((dir / "u.csv").string()) << "t,u\n0,1\n0.1,inf\n";
  check_one_line_error(
      ipend_cli("simulate " + model("single.json") + " --t-end 1 --u-table " +
                quote((dir / "u.csv").string())),
      "--u-table: " + (dir / "u.csv").string() + ":3: u: 'inf' is not a finite number");
  // A plan with a UTF-8 byte order mark and CRLF line ends replays like the plain one.
  std::string crlf = "\xEF\xBB\xBF";
  for (const char c : text) crlf += c == '\n' ? std::string("\r\n") : std::string(1, c);
  std::ofstream((dir / "bom.csv").string(), std::ios::binary) << crlf;
  const Result plain = ipend_cli("simulate " + model("single.json") + " --controller " +
                                 quote(plan) + " --u-max 20 -q");
  const Result bom = ipend_cli("simulate " + model("single.json") + " --controller " +
                               quote((dir / "bom.csv").string()) + " --u-max 20 -q");
  INFO(bom.err);
  CHECK(plain.code == 0);
  CHECK(bom.code == 0);
  CHECK(bom.out == plain.out);
}

TEST_CASE("cli hardening: counts from a ratio of times are checked before anything is allocated") {
  const std::string swingup =
      "swingup " + model("single.json") + " --t-final 2 --sample-time 0.05 --u-max 20 --x-max 1 -q";
  for (const char* hold : {"1e308", "1e20", "1e9"})
    check_one_line_error(ipend_cli(swingup + " --hold " + hold),
                         "--hold: gives more than 1e7 rows of the sample time 0.05");
  check_one_line_error(
      ipend_cli("simulate " + model("single.json") + " --t-end 1 --stepper rk4 --h 1e-300 -q"),
      "--h: gives more than max_steps = 100000000 rk4 steps");
}

TEST_CASE("cli hardening: errors name the cause") {
  const ScratchFolder dir("hardening_messages");
  const std::string run = (dir / "run.csv").string();
  REQUIRE(ipend_cli("simulate " + model("double.json") + " --t-end 0.5 -q -o " + quote(run)).code ==
          0);
  check_one_line_error(ipend_cli("animate " + quote(run) + " --model " + model("double.json") +
                                 " --speed 1e308 -o " + quote((dir / "a.gif").string())),
                       "--speed: is too large: the run time between frames overflows");
  check_one_line_error(
      ipend_cli("linearize " + model("double.json") + " --discretization rk4 --dt 0.01 --u 1e308"),
      "--sample-time: one rk4 step of 0.01 s from the operating point (--at, --v, --u) leaves "
      "the range of a double");
  check_one_line_error(ipend_cli("linearize " + model("double.json") + " --dt 1e3"),
                       "--sample-time: e^(A dt) overflows the range of a double");
  check_one_line_error(ipend_cli("lqr " + model("double.json") + " --dt 1e3"),
                       "--sample-time: e^(A dt) overflows the range of a double");
  check_one_line_error(
      ipend_cli("simulate " + model("double.json") + " --lqr --sample-time 1e308 --t-end 1"),
      "--sample-time: e^(A dt) overflows the range of a double");
  check_one_line_error(
      ipend_cli("equations " + model("double.json") + " --format c --name " + quote("a\nb")),
      "--name: must be an identifier (letters, digits, _), got 'a\\x0ab'");
  CHECK(listing(dir.path()) == std::vector<std::string>{"run.csv"});
}

}  // namespace ipend_test_cli_hardening

#endif
