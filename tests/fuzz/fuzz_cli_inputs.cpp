// SPDX-License-Identifier: MIT
// libFuzzer target over what the CLI reads from its options and its CSV files (docs/FUZZING.md):
// the first byte picks a reader, the rest of the input is its text. Option values go through the
// CLI's own real()/whole() transforms as CLI11 runs them (src/commands.hpp), through
// parse_number_list and through the equilibrium names of --at/--q; file contents through
// read_motion, read_run_series, read_plan and the CSV dialect itself (ipend/io/csv.hpp). The
// documented outcome of bad text is an ipend::InvalidArgument, an ipend::cli::UsageError or (on
// the CLI11 path) a CLI::ParseError with a one-line message; any other exception, a crash, a
// sanitizer report or a leak is a finding and aborts. So is accepted text that breaks a property:
// a number that is not finite or does not read back bit for bit, a whole() value that is not an
// int, a CSV with a non-finite value, times that do not increase, or sizes that do not agree.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <ipend/io/animation.hpp>
#include <ipend/io/csv.hpp>
#include <ipend/control/equilibria.hpp>
#include <ipend/io/plot.hpp>
#include <ipend/io/plan_csv.hpp>
#include <sstream>
#include <string>
#include <typeinfo>
#include <vector>

#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "files.hpp"

namespace {

[[noreturn]] void finding(const char* what, const std::string& detail) {
  std::fprintf(stderr, "fuzz_cli_inputs: %s: %s\n", what, detail.c_str());
  std::abort();
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

/// A documented rejection: its message is one non-empty line (main prints "ipend: <what>").
void one_line(const char* reader, const std::string& message) {
  if (message.empty() || message.find_first_of("\n\r") != std::string::npos)
    finding(reader, "the error message is not one non-empty line: " + message);
}

/// A rejection by a reader given `source`: one line that names the source first.
void names_source(const char* reader, const std::string& message, const std::string& source) {
  one_line(reader, message);
  if (message.rfind(source, 0) != 0)
    finding(reader, "the error message does not start with " + source + ": " + message);
}

/// An accepted number: finite, and its shortest text reads back to the same bits.
void accepted_number(const char* reader, double x, const std::string& text) {
  if (!std::isfinite(x)) finding(reader, "a non-finite number accepted from " + text);
  const std::string shortest = ipend::format_number(x);
  double again = 0.0;
  try {
    again = ipend::parse_number("again", shortest);
  } catch (const ipend::InvalidArgument& e) {
    finding(reader, "the shortest text of an accepted number does not read back: " + shortest +
                        ": " + e.what());
  }
  if (!same_bits(again, x)) finding(reader, "round trip changes " + shortest + " from " + text);
}

/// Times of an accepted CSV: at least one, finite, strictly increasing.
void increasing_times(const char* reader, const std::vector<double>& t) {
  if (t.empty()) finding(reader, "accepted with no samples");
  for (std::size_t k = 0; k < t.size(); ++k) {
    accepted_number(reader, t[k], "t");
    if (k > 0 && !(t[k] > t[k - 1]))
      finding(reader, "accepted times that do not increase: " + ipend::format_number(t[k - 1]) +
                          ", " + ipend::format_number(t[k]));
  }
}

void finite_entries(const char* reader, const Eigen::Ref<const Eigen::MatrixXd>& m) {
  for (Eigen::Index j = 0; j < m.cols(); ++j)
    for (Eigen::Index i = 0; i < m.rows(); ++i) accepted_number(reader, m(i, j), "a value");
}

// ---------------------------------------------------------------------------------------------
// Option values

/// What CLI11 made of argv {"prog", args...} for an App with `--x` a real() double and `--n` a
/// whole() int (src/commands.hpp), or `ok` false when it threw a (one-line) CLI::ParseError.
struct Parsed {
  bool ok = false;
  double x = 0.0;
  int n = 0;
  std::size_t x_count = 0, n_count = 0;
};

Parsed parse_options(const std::vector<std::string>& args) {
  CLI::App app{"fuzz_cli_inputs"};
  Parsed p;
  CLI::Option* x = ipend::cli::real(app.add_option("--x", p.x, "a real option"));
  CLI::Option* n = ipend::cli::whole(app.add_option("--n", p.n, "a whole option"));
  std::vector<const char*> argv{"prog"};
  for (const std::string& a : args) argv.push_back(a.c_str());
  try {
    app.parse(static_cast<int>(argv.size()), argv.data());
  } catch (const CLI::ParseError& e) {
    one_line("CLI11", e.what());
    return p;
  }
  p.ok = true;
  p.x_count = x->count();
  p.n_count = n->count();
  return p;
}

/// The text as argv holds it: up to its first NUL byte.
std::string as_argument(const std::string& text) { return text.substr(0, text.find('\0')); }

/// `--x text` and `--x=text`: an accepted value is finite and is, bit for bit, what
/// parse_number reads from the text; what parse_number accepts, `--x=text` accepts.
void real_option(const std::string& text) {
  const std::string arg = as_argument(text);
  bool direct_ok = true;
  double direct = 0.0;
  try {
    direct = ipend::cli::parse_number("--x", arg);
  } catch (const ipend::cli::UsageError&) {
    direct_ok = false;
  }
  const Parsed spaced = parse_options({"--x", arg});
  const Parsed joined = parse_options({"--x=" + arg});
  for (const Parsed* p : {&spaced, &joined}) {
    if (!p->ok) continue;
    if (p->x_count != 1 || p->n_count != 0) finding("real()", "accepted without a value: " + arg);
    accepted_number("real()", p->x, arg);
    if (!direct_ok) finding("real()", "accepts what parse_number refuses: " + arg);
    if (!same_bits(p->x, direct))
      finding("real()", "stores " + ipend::format_number(p->x) + " where parse_number reads " +
                            ipend::format_number(direct) + " from " + arg);
  }
  if (direct_ok && !joined.ok) finding("real()", "refuses what parse_number reads: " + arg);
}

/// `--n text` and `--n=text`: an accepted value is a whole number in int range that
/// parse_number reads from the text; every whole number in [-2^31, 2^31) that parse_number
/// reads, `--n=text` accepts (docs/CLI.md, "Numbers and lists").
void whole_option(const std::string& text) {
  const std::string arg = as_argument(text);
  bool direct_ok = true;
  double direct = 0.0;
  try {
    direct = ipend::cli::parse_number("--n", arg);
  } catch (const ipend::cli::UsageError&) {
    direct_ok = false;
  }
  const bool whole =
      direct_ok && direct == std::floor(direct) && direct >= -2147483648.0 && direct < 2147483648.0;
  const Parsed spaced = parse_options({"--n", arg});
  const Parsed joined = parse_options({"--n=" + arg});
  for (const Parsed* p : {&spaced, &joined}) {
    if (!p->ok) continue;
    if (p->n_count != 1 || p->x_count != 0) finding("whole()", "accepted without a value: " + arg);
    if (!whole) finding("whole()", "accepts what is not a whole number in int range: " + arg);
    if (static_cast<double>(p->n) != direct)
      finding("whole()", "stores " + std::to_string(p->n) + " where parse_number reads " +
                             ipend::format_number(direct) + " from " + arg);
  }
  if (whole && !joined.ok) finding("whole()", "refuses a whole number in int range: " + arg);
}

/// parse_number_list: one line naming the option, or finite numbers that read back.
void number_list(const std::string& text) {
  Eigen::VectorXd v;
  try {
    v = ipend::cli::parse_number_list("--q", text);
  } catch (const ipend::cli::UsageError& e) {
    one_line("parse_number_list", e.what());
    if (std::string(e.what()).rfind("--q: ", 0) != 0)
      finding("parse_number_list", std::string("the error does not name --q: ") + e.what());
    return;
  }
  if (v.size() == 0) finding("parse_number_list", "an accepted list is empty: " + text);
  for (Eigen::Index i = 0; i < v.size(); ++i) accepted_number("parse_number_list", v(i), text);
}

/// A model of `links` uniform rods, one per link count, built once.
const ipend::Model<double>& model_of(int links) {
  static const std::vector<ipend::Model<double>> models = [] {
    std::vector<ipend::Model<double>> m;
    for (int n = 1; n <= 3; ++n) {
      ipend::Description d;
      d.cart.mass = 0.5;
      d.links.assign(static_cast<std::size_t>(n), ipend::rod(0.2, 0.5));
      m.emplace_back(d);
    }
    return m;
  }();
  return models[static_cast<std::size_t>(links - 1)];
}

/// parse_equilibrium_name (as --at reads it for simulate --lqr) and positions() (--q, --at) for
/// 1 to 3 links: an accepted name has one entry per link and its canonical name reads back to it;
/// accepted positions are n + 1 finite numbers, those of the equilibrium when a name was given.
void equilibrium(const std::string& text) {
  for (int links = 1; links <= 3; ++links) {
    try {
      const std::vector<bool> up = ipend::parse_equilibrium_name(text, links, "--at");
      if (static_cast<int>(up.size()) != links)
        finding("parse_equilibrium_name", "wrong count of links for " + text);
      if (ipend::parse_equilibrium_name(ipend::equilibrium_name(up), links) != up)
        finding("parse_equilibrium_name", "the canonical name does not read back: " + text);
    } catch (const ipend::InvalidArgument& e) {
      one_line("parse_equilibrium_name", e.what());
    }
    const ipend::Model<double>& model = model_of(links);
    std::string name;
    Eigen::VectorXd q;
    try {
      q = ipend::cli::positions(model, "--at", text, &name);
    } catch (const ipend::cli::UsageError& e) {
      one_line("positions", e.what());
      continue;
    }
    if (q.size() != links + 1) finding("positions", "wrong size for " + text);
    for (Eigen::Index i = 0; i < q.size(); ++i) accepted_number("positions", q(i), text);
    if (!name.empty() &&
        q != ipend::equilibrium_state(model, ipend::parse_equilibrium_name(name, links)))
      finding("positions", "the named equilibrium's positions differ: " + text);
  }
}

// ---------------------------------------------------------------------------------------------
// File contents (the bytes as the CLI's TextStream over read_text's result holds them)

void motion(const std::string& text, int links) {
  ipend::cli::TextStream in(text);
  ipend::Motion m;
  try {
    m = ipend::read_motion(in, links, "run.csv");
  } catch (const ipend::InvalidArgument& e) {
    names_source("read_motion", e.what(), "run.csv");
    return;
  }
  increasing_times("read_motion", m.t);
  if (m.q.rows() != links + 1 || m.q.cols() != static_cast<Eigen::Index>(m.t.size()))
    finding("read_motion", "q is " + std::to_string(m.q.rows()) + " x " +
                               std::to_string(m.q.cols()) + " for " + std::to_string(m.t.size()) +
                               " times of a " + std::to_string(links) + "-link run");
  finite_entries("read_motion", m.q);
}

void run_series(const std::string& text) {
  ipend::cli::TextStream in(text);
  ipend::RunSeries r;
  try {
    r = ipend::read_run_series(in, "run.csv");
  } catch (const ipend::InvalidArgument& e) {
    names_source("read_run_series", e.what(), "run.csv");
    return;
  }
  increasing_times("read_run_series", r.t);
  if (r.x.size() != r.t.size() || r.angles.empty())
    finding("read_run_series", "x or the angles do not match t");
  for (const double x : r.x) accepted_number("read_run_series", x, "x");
  for (const std::vector<double>& a : r.angles) {
    if (a.size() != r.t.size()) finding("read_run_series", "an angle column does not match t");
    for (const double v : a) accepted_number("read_run_series", v, "theta");
  }
}

/// read_plan: sizes of the link count, finite t0, dt > 0 and every time t0 + k dt finite and
/// increasing, finite z, u and K; write_plan of it reads back to the same t0, z, u and K.
void plan(const std::string& text, int links) {
  const double u_max = 10.0;
  ipend::cli::TextStream in(text);
  ipend::Plan p;
  try {
    p = ipend::read_plan(in, links, u_max, "plan.csv");
  } catch (const ipend::InvalidArgument& e) {
    names_source("read_plan", e.what(), "plan.csv");
    return;
  }
  const Eigen::Index nz = 2 * (links + 1), rows = p.rows();
  if (rows < 2 || p.maneuver_rows != rows || p.links != links || p.z.rows() != nz ||
      p.z.cols() != rows || p.K.rows() != rows || p.K.cols() != nz)
    finding("read_plan", "sizes do not match " + std::to_string(rows) + " rows of " +
                             std::to_string(links) + " links");
  accepted_number("read_plan", p.t0, "t0");
  accepted_number("read_plan", p.dt, "dt");
  if (!(p.dt > 0)) finding("read_plan", "dt " + ipend::format_number(p.dt) + " is not > 0");
  std::vector<double> times;
  for (Eigen::Index k = 0; k < rows; ++k) times.push_back(p.time(k));
  increasing_times("read_plan", times);
  finite_entries("read_plan", p.z);
  finite_entries("read_plan", p.u);
  finite_entries("read_plan", p.K);
  std::ostringstream out;
  ipend::write_plan(out, p);
  ipend::cli::TextStream again_in(out.str());
  ipend::Plan again;
  try {
    again = ipend::read_plan(again_in, links, u_max, "plan.csv");
  } catch (const ipend::InvalidArgument& e) {
    finding("read_plan",
            std::string("write_plan of an accepted plan does not read back: ") + e.what());
  }
  const auto same = [](const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
    return a.rows() == b.rows() && a.cols() == b.cols() &&
           std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<std::size_t>(a.size())) ==
               0;
  };
  if (!same_bits(again.t0, p.t0) || !same(again.z, p.z) || !same(again.u, p.u) ||
      !same(again.K, p.K))
    finding("read_plan", "write_plan of an accepted plan reads back different");
}

/// The CSV dialect as the recorded-input table (simulate --u-table) and every reader stand on it:
/// next_line, blank, split, require_fields and number over every cell under the header.
void csv_cells(const std::string& text) {
  ipend::cli::TextStream in(text);
  std::string line;
  long number = 0;
  try {
    if (!ipend::csv::next_line(in, line, number)) return;
    const std::vector<std::string> header = ipend::csv::split(line);
    if (header.empty()) finding("csv::split", "no field in a line");
    while (ipend::csv::next_line(in, line, number)) {
      if (ipend::csv::blank(line)) continue;
      const std::vector<std::string> cells = ipend::csv::split(line);
      ipend::csv::require_fields("table.csv", number, cells, header.size());
      for (std::size_t c = 0; c < cells.size(); ++c)
        accepted_number(
            "csv::number",
            ipend::csv::number("table.csv", number, ipend::csv::shown(header[c]), cells[c]),
            cells[c]);
    }
  } catch (const ipend::InvalidArgument& e) {
    names_source("csv", e.what(), "table.csv:");
  }
}

/// The readers, each named by the first byte of an input (any other byte: modes[byte % count]).
constexpr char modes[] = "rwle123spqc";

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::string text(reinterpret_cast<const char*>(data) + 1, size - 1);
  const char* known = std::strchr(modes, static_cast<char>(data[0]));
  const char mode = data[0] != 0 && known ? *known : modes[data[0] % (sizeof modes - 1)];
  try {
    switch (mode) {
      case 'r':
        real_option(text);
        break;
      case 'w':
        whole_option(text);
        break;
      case 'l':
        number_list(text);
        break;
      case 'e':
        equilibrium(text);
        break;
      case '1':
      case '2':
      case '3':
        motion(text, mode - '0');
        break;
      case 's':
        run_series(text);
        break;
      case 'p':
        plan(text, 1);
        break;
      case 'q':
        plan(text, 2);
        break;
      default:
        csv_cells(text);
        break;
    }
  } catch (const std::exception& e) {
    finding("an undocumented exception escaped", std::string(typeid(e).name()) + ": " + e.what());
  }
  return 0;
}
