// SPDX-License-Identifier: MIT
// ipend::equations: the textbook forms literally, the generated C and Python executed at
// random states against mass_matrix, bias_forces and forward_dynamics, the zero-mass weight.
#include <doctest/doctest.h>
#include <stdlib.h>
#include <unistd.h>

#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <ipend/algorithm/forward_dynamics.hpp>
#include <ipend/algorithm/lagrangian_form.hpp>
#include <ipend/io/equations.hpp>
#include <ipend/io/json.hpp>
#include <map>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "cli_runner.hpp"

namespace {

using namespace ipend;

/// A fresh folder (mkdtemp), removed with its files when the Folder goes.
struct Folder {
  std::filesystem::path path;
  Folder() {
    std::string t = (std::filesystem::temp_directory_path() / "ipend_equations_XXXXXX").string();
    REQUIRE(mkdtemp(t.data()) != nullptr);
    path = t;
  }
  ~Folder() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
  std::string file(const std::string& name, const std::string& text) const {
    const std::string p = (path / name).string();
    std::ofstream(p, std::ios::binary) << text;
    return p;
  }
};

int run(const std::string& command) {
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string slurp_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// The single pendulum of the textbook: rod on a cart, every parameter non-zero.
Description single_pendulum(Reference r, Direction d) {
  Description m;
  m.cart.mass = 1.5;
  m.cart.damping = 0.5;
  m.links.push_back(rod(0.5, 0.5, 0.05));
  m.frame = {r, d};
  return m;
}

/// A weight of the given shape with every dimension set.
WeightSpec weight(Shape shape, double mass, std::mt19937& rng) {
  std::uniform_real_distribution<double> U(0.02, 0.1);
  WeightSpec w;
  w.shape = shape;
  w.mass = mass;
  w.radius = U(rng);
  w.height = U(rng);
  w.axis = rng() % 2 ? Axis::normal : Axis::along;
  w.inner_radius = U(rng);
  w.outer_radius = w.inner_radius + U(rng);
  w.inertia = shape == Shape::custom ? U(rng) * 1e-2 : 0.0;
  if (rng() % 2) w.position = 0.3 + U(rng);
  return w;
}

/// The option space, covered: for each n = 1..5 every one of the 32 combinations of the 8 frames,
/// absolute/relative angles and relative/absolute friction (`combo` 0..31), 160 (n, combo) pairs.
/// Across them the weight walks through no weight and the five shapes (on link combo mod n, a
/// cylinder's axis at random); simplified takes every third pair and acceleration input a quarter
/// of them, staggered so that each meets every frame, convention and n; sample_cases makes half of
/// them symbolic, in the same way. Masses, lengths, CoGs, inertias and damping are random.
Description sample_model(int n, int combo, std::mt19937& rng) {
  std::uniform_real_distribution<double> U(0.2, 1.5);
  Description d;
  const Reference refs[] = {Reference::top, Reference::right, Reference::bottom, Reference::left};
  d.frame.reference = refs[combo % 4];
  d.frame.direction = (combo / 4) % 2 ? Direction::ccw : Direction::cw;
  d.angles = (combo / 8) % 2 ? Angles::relative : Angles::absolute;
  d.friction = (combo / 16) % 2 ? Friction::absolute : Friction::relative;
  const int pair = 32 * (n - 1) + combo;
  d.simplified = pair % 3 == 2;
  d.input = (pair + pair / 8) % 4 == 3 ? Input::acceleration : Input::force;
  d.gravity = 9.81;
  d.cart.mass = U(rng);
  d.cart.damping = 0.3 * U(rng);
  for (int i = 0; i < n; ++i) {
    LinkSpec l = rod(0.5 * U(rng), U(rng), 0.05 * U(rng));
    if (rng() % 2) l.com = 0.5 * U(rng);
    if (rng() % 2) l.inertia = 0.01 * U(rng);
    d.links.push_back(l);
  }
  const Shape shapes[] = {Shape::none,     Shape::point, Shape::sphere,
                          Shape::cylinder, Shape::ring,  Shape::custom};
  const Shape shape = shapes[(pair + n) % 6];
  if (shape != Shape::none) d.links[combo % n].weight = weight(shape, 0.3, rng);
  // Every fifth model with Coulomb friction (tanh in every format), on the cart and every other
  // link, v_c of the rates' order (they are drawn in ±3).
  if (pair % 5 == 1) {
    d.coulomb_velocity = 0.1 + 0.05 * (pair % 7);
    d.cart.coulomb = 2 * d.cart.damping;
    for (int i = 0; i < n; i += 2)
      d.links[std::size_t(i)].coulomb = 3 * d.links[std::size_t(i)].damping;
  }
  return d;
}

/// The same for the tests that need one model of a given option index k (n = 1 + k mod 5).
Description sample_model(int k, std::mt19937& rng) { return sample_model(1 + k % 5, k % 32, rng); }

/// One model and the random states it is evaluated at.
struct Case {
  Description d;
  bool symbolic;
  std::vector<Eigen::VectorXd> q, v;
  std::vector<double> u;
};

std::vector<Case> sample_cases(int states) {
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> A(-3.0, 3.0);
  std::vector<Case> cases;
  for (int pair = 0; pair < 5 * 32; ++pair) {
    const bool symbolic = (pair / 4 + pair) % 2 == 1;  // both modes meet every frame and every n
    Case c{sample_model(1 + pair / 32, pair % 32, rng), symbolic, {}, {}, {}};
    const int nv = static_cast<int>(c.d.links.size()) + 1;
    for (int s = 0; s < states; ++s) {
      Eigen::VectorXd q(nv), v(nv);
      for (int i = 0; i < nv; ++i) q(i) = A(rng), v(i) = A(rng);
      c.q.push_back(q);
      c.v.push_back(v);
      c.u.push_back(A(rng));
    }
    cases.push_back(c);
  }
  return cases;
}

std::string list(const Eigen::VectorXd& x, const char* open, const char* close) {
  std::string r = open;
  for (Eigen::Index i = 0; i < x.size(); ++i) r += (i ? ", " : "") + format_number(x(i));
  return r + close;
}

/// Worst normwise relative error of the numbers `got` (M row-major, h, qdd per state, in the
/// order of the cases) against the library.
double compare(const std::vector<Case>& cases, const std::vector<double>& got, int& compared) {
  double worst = 0.0;
  std::size_t at = 0;
  compared = 0;
  for (const Case& c : cases) {
    const Model<double> model(c.d);
    Data<double> data(model);
    const int nv = model.nv();
    for (std::size_t s = 0; s < c.q.size(); ++s) {
      const Eigen::MatrixXd M = mass_matrix(model, data, c.q[s]);
      const Eigen::VectorXd h = bias_forces(model, data, c.q[s], c.v[s]);
      const Eigen::VectorXd qdd = forward_dynamics(model, data, c.q[s], c.v[s], c.u[s]);
      REQUIRE(got.size() >= at + static_cast<std::size_t>(nv * nv + 2 * nv));
      auto block = [&](const double* ref, int count) {
        double scale = 0.0, err = 0.0;
        for (int i = 0; i < count; ++i) scale = std::max(scale, std::abs(ref[i]));
        for (int i = 0; i < count; ++i) err = std::max(err, std::abs(got[at + i] - ref[i]));
        at += static_cast<std::size_t>(count);
        const double e = err / std::max(scale, 1e-300);
        worst = std::max(worst, std::isnan(e) ? 1e300 : e);
      };
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> Mr = M;
      block(Mr.data(), nv * nv);
      block(h.data(), nv);
      block(qdd.data(), nv);
      ++compared;
    }
  }
  CHECK(at == got.size());
  return worst;
}

std::vector<double> numbers(const std::string& text) {
  std::vector<double> r;
  std::istringstream in(text);
  for (std::string w; in >> w;) r.push_back(std::strtod(w.c_str(), nullptr));
  return r;
}

const std::vector<Case>& cases() {
  static const std::vector<Case> all = sample_cases(3);
  return all;
}

bool have(const char* tool) {
  return run(std::string("command -v ") + tool + " >/dev/null 2>&1") == 0;
}

/// A reader of the LaTeX that LatexNotation prints, written here from its output's grammar (not
/// from the printer): sums of signed products of juxtaposed factors, each factor a number
/// (1.5 \cdot 10^{-5}), \tfrac{a}{b}, a symbol (m_{1}, \delta_{0}, r_{i,w2}, v_{c}, g), a
/// coordinate (x, {\theta}_{1}, \dot{x}, \ddot{\theta}_{2}), u, \cos / \sin / \tanh of a bracket or
/// of one signed multiple of a coordinate, a bracketed sum, each optionally raised to ^{p}; "/"
/// inside \tanh. It evaluates the text at given coordinates and symbol values and fails on anything
/// else.
class LatexReader {
 public:
  std::map<std::string, double> symbols;  ///< m_{1} → value, …
  Eigen::VectorXd q, v, a;                ///< coordinates, rates, accelerations
  double u = 0.0;                         ///< the input of an acceleration-input model

  double evaluate(const std::string& text) {
    s_ = text;
    at_ = 0;
    const double r = sum();
    space();
    if (at_ != s_.size()) fail("trailing text");
    return r;
  }

 private:
  std::string s_;
  std::size_t at_ = 0;

  [[noreturn]] void fail(const std::string& what) const {
    throw std::runtime_error("LaTeX reader: " + what + " at '" + s_.substr(at_, 40) + "' in '" +
                             s_.substr(0, 200) + "'");
  }
  void space() {
    while (at_ < s_.size() && s_[at_] == ' ') ++at_;
  }
  bool take(const std::string& t) {
    space();
    if (s_.compare(at_, t.size(), t) != 0) return false;
    at_ += t.size();
    return true;
  }
  void expect(const std::string& t) {
    if (!take(t)) fail("expected '" + t + "'");
  }
  /// The text up to the brace that closes one opened just before.
  std::string braced() {
    const std::size_t end = s_.find('}', at_);
    if (end == std::string::npos) fail("unclosed brace");
    std::string r = s_.substr(at_, end - at_);
    at_ = end + 1;
    return r;
  }
  int integer() {
    space();
    char* end = nullptr;
    const long r = std::strtol(s_.c_str() + at_, &end, 10);
    if (end == s_.c_str() + at_) fail("expected an integer");
    at_ = static_cast<std::size_t>(end - s_.c_str());
    return static_cast<int>(r);
  }
  double sum() {
    double r = product();
    for (;;) {
      if (take("+"))
        r += product();
      else if (take("-"))
        r -= product();
      else
        return r;
    }
  }
  bool factor_ahead() {
    space();
    return at_ < s_.size() && s_[at_] != '+' && s_[at_] != '-' && s_[at_] != ')';
  }
  double product() {
    const double sign = take("-") ? -1.0 : 1.0;
    double r = power();
    while (factor_ahead()) r = take("/") ? r / power() : r * power();
    return sign * r;
  }
  double power() {
    double r = atom();
    while (take("^{")) {
      const int p = integer();
      expect("}");
      r = std::pow(r, p);
    }
    return r;
  }
  /// A coordinate of derivative order `order` (the \dot{ or \ddot{ already read).
  double coordinate(int order) {
    const Eigen::VectorXd& z = order == 0 ? q : order == 1 ? v : a;
    int i = 0;
    if (take("\\theta")) {
      expect("}");
      expect("_{");
      i = integer();
      expect("}");
    } else {
      expect("x");
      if (order > 0) expect("}");
    }
    if (i < 0 || i >= z.size()) fail("no coordinate " + std::to_string(i));
    return z(i);
  }
  double atom() {
    space();
    if (at_ >= s_.size()) fail("expected a factor");
    if (take("(")) {
      const double r = sum();
      expect(")");
      return r;
    }
    if (std::isdigit(static_cast<unsigned char>(s_[at_]))) {
      char* end = nullptr;
      double r = std::strtod(s_.c_str() + at_, &end);
      at_ = static_cast<std::size_t>(end - s_.c_str());
      if (take("\\cdot 10^{")) {
        const int e = integer();
        expect("}");
        r *= std::pow(10.0, e);
      }
      return r;
    }
    if (take("\\tfrac{")) {
      const int num = integer();
      expect("}{");
      const int den = integer();
      expect("}");
      return double(num) / den;
    }
    for (const char* f : {"\\cos", "\\sin", "\\tanh"}) {
      if (!take(f)) continue;
      double arg = 0.0;
      if (take("(")) {
        arg = sum();
        expect(")");
      } else {  // one signed multiple of a coordinate
        const double sign = take("-") ? -1.0 : 1.0;
        space();
        const int k = std::isdigit(static_cast<unsigned char>(s_[at_])) ? integer() : 1;
        arg = sign * k * atom();
      }
      return f[1] == 'c' ? std::cos(arg) : f[1] == 's' ? std::sin(arg) : std::tanh(arg);
    }
    if (take("\\ddot{")) return coordinate(2);
    if (take("\\dot{")) return coordinate(1);
    if (take("{\\theta}")) {  // as \dot{\theta}_{i} without the dot
      expect("_{");
      const int i = integer();
      expect("}");
      if (i < 1 || i >= q.size()) fail("no coordinate " + std::to_string(i));
      return q(i);
    }
    if (s_[at_] == 'x' && s_.compare(at_, 2, "x_") != 0) return coordinate(0);
    if (take("u")) return u;
    // A symbol: a letter or a backslash name, and its subscript.
    std::size_t end = at_ + 1;
    if (s_[at_] == '\\')
      while (end < s_.size() && std::isalpha(static_cast<unsigned char>(s_[end]))) ++end;
    std::string name = s_.substr(at_, end - at_);
    at_ = end;
    if (s_.compare(at_, 2, "_{") == 0) {
      at_ += 2;
      name += "_{" + braced() + "}";
    }
    const auto it = symbols.find(name);
    if (it == symbols.end()) fail("unknown symbol '" + name + "'");
    return it->second;
  }
};

/// The LaTeX names of the parameter symbols, from MODEL.md's notation (m_{1}, \delta_{0}, the
/// weight's m_{w1}, r_{i,w1}; m alone for the total mass).
std::string latex_symbol(const detail::eq::Sym& s) {
  static const std::map<std::string, std::string> base = {
      {"g", "g"},           {"m", "m"},   {"L", "L"},   {"l", "l"},         {"J", "J"},
      {"delta", "\\delta"}, {"mw", "m"},  {"pw", "p"},  {"rw", "r"},        {"hw", "h"},
      {"riw", "r"},         {"row", "r"}, {"Jw", "J"},  {"beta", "\\beta"}, {"alpha", "\\alpha"},
      {"coulomb", "c"},     {"vc", "v"},  {"mtot", "m"}};
  if (s.base == "g" || s.base == "mtot") return base.at(s.base);
  if (s.base == "vc") return "v_{c}";
  const std::string i = std::to_string(s.index);
  const std::string sub = s.base == "riw"                          ? "i,w" + i
                          : s.base == "row"                        ? "o,w" + i
                          : s.base.size() == 2 && s.base[1] == 'w' ? "w" + i
                                                                   : i;
  return base.at(s.base) + "_{" + sub + "}";
}

/// One LaTeX document's entries: "lhs &= rhs" lines by their lhs, and the written-out rows
/// ("& lhs = rhs") in order; the long sums' line breaks joined.
struct LatexEntries {
  std::vector<std::pair<std::string, std::string>> defined;  ///< in order
  std::vector<std::pair<std::string, std::string>> rows;
};

LatexEntries latex_entries(std::string t) {
  const std::string brk = " \\\\\n  &\\qquad";
  for (std::size_t p = t.find(brk); p != std::string::npos; p = t.find(brk, p))
    t.replace(p, brk.size(), " ");
  LatexEntries e;
  std::istringstream in(t);
  for (std::string line; std::getline(in, line);) {
    if (line.size() < 5 || line.compare(0, 2, "  ") != 0 ||
        line.compare(line.size() - 3, 3, " \\\\") != 0)
      continue;
    line = line.substr(2, line.size() - 5);
    if (line.compare(0, 2, "& ") == 0) {
      const std::size_t eq = line.rfind(" = ");
      REQUIRE(eq != std::string::npos);
      e.rows.push_back({line.substr(2, eq - 2), line.substr(eq + 3)});
    } else {
      const std::size_t eq = line.find(" &= ");
      REQUIRE(eq != std::string::npos);
      e.defined.push_back({line.substr(0, eq), line.substr(eq + 4)});
    }
  }
  return e;
}

}  // namespace

TEST_CASE("equations: the single pendulum in the top/cw frame reads like the textbook") {
  EquationOptions o;
  o.symbolic = true;
  const std::string t = equations(Model<double>(single_pendulum(Reference::top, Direction::cw)), o);
  INFO(t);
  CHECK(t.find("\n  (m₀ + m₁) ẍ + m₁ l₁ cos θ₁ θ̈₁ − m₁ l₁ θ̇₁² sin θ₁ + δ₀ ẋ = F\n") !=
        std::string::npos);
  CHECK(t.find("\n  m₁ l₁ cos θ₁ ẍ + (J₁ + m₁ l₁²) θ̈₁ − g m₁ l₁ sin θ₁ + δ₁ θ̇₁ = 0\n") !=
        std::string::npos);
  CHECK(t.find("\n  M₁₁ = J₁ + m₁ l₁²\n") != std::string::npos);
}

TEST_CASE("equations: the single pendulum in the bottom/ccw frame is the hanging pendulum") {
  EquationOptions o;
  o.symbolic = true;
  const std::string t =
      equations(Model<double>(single_pendulum(Reference::bottom, Direction::ccw)), o);
  INFO(t);
  CHECK(t.find("\n  (m₀ + m₁) ẍ + m₁ l₁ cos θ₁ θ̈₁ − m₁ l₁ θ̇₁² sin θ₁ + δ₀ ẋ = F\n") !=
        std::string::npos);
  CHECK(t.find("\n  m₁ l₁ cos θ₁ ẍ + (J₁ + m₁ l₁²) θ̈₁ + g m₁ l₁ sin θ₁ + δ₁ θ̇₁ = 0\n") !=
        std::string::npos);
}

TEST_CASE("equations: the acceleration input and the simplified model have their own forms") {
  EquationOptions o;
  o.symbolic = true;
  Description d = single_pendulum(Reference::top, Direction::cw);
  d.input = Input::acceleration;
  std::string t = equations(Model<double>(d), o);
  INFO(t);
  CHECK(t.find("\n  ẍ = u\n  m₁ l₁ cos θ₁ u + (J₁ + m₁ l₁²) θ̈₁ − g m₁ l₁ sin θ₁ + δ₁ θ̇₁ = 0\n") !=
        std::string::npos);
  d.input = Input::force;
  d.simplified = true;
  t = equations(Model<double>(d), o);
  CHECK(t.find("\n  (m₀ + m₁) ẍ = F\n  m₁ l₁ cos θ₁ ẍ + (J₁ + m₁ l₁²) θ̈₁ − g m₁ l₁ sin θ₁ = 0\n") !=
        std::string::npos);
}

TEST_CASE("equations: a weight of mass 0 gives the equations of the model without it") {
  std::mt19937 rng(3);
  for (EquationFormat f : {EquationFormat::text, EquationFormat::latex, EquationFormat::octave,
                           EquationFormat::c, EquationFormat::python})
    for (bool symbolic : {false, true})
      for (Shape shape : {Shape::point, Shape::sphere, Shape::cylinder, Shape::ring}) {
        CAPTURE(to_string(f));
        CAPTURE(symbolic);
        CAPTURE(to_string(shape));
        Description bare = sample_model(1, rng);  // two links
        bare.links[0].weight = bare.links[1].weight = WeightSpec{};
        Description zero = bare, heavy = bare;
        zero.links[1].weight = weight(shape, 0.0, rng);
        heavy.links[1].weight = weight(shape, 0.2, rng);
        EquationOptions o;
        o.format = f;
        o.symbolic = symbolic;
        const std::string e = equations(Model<double>(bare), o);
        CHECK(equations(Model<double>(zero), o) == e);
        CHECK(equations(Model<double>(heavy), o) != e);
      }
}

TEST_CASE("equations: bad options throw InvalidArgument naming the field") {
  const Model<double> m(single_pendulum(Reference::top, Direction::cw));
  EquationOptions o;
  o.name = "2fast";
  CHECK_THROWS_WITH_AS(equations(m, o), doctest::Contains("name:"), InvalidArgument);
  CHECK_THROWS_WITH_AS(parse_equation_format("fortran"), doctest::Contains("format:"),
                       InvalidArgument);
}

TEST_CASE("equations: the generated C runs and agrees with the library to 1e-12") {
  if (!have("cc")) {
    MESSAGE("no C compiler (cc): skipped");
    return;
  }
  const auto start = std::chrono::steady_clock::now();
  Folder dir;
  std::ostringstream prog;
  prog << "#include <stdio.h>\n";
  for (std::size_t k = 0; k < cases().size(); ++k) {
    EquationOptions o;
    o.format = EquationFormat::c;
    o.symbolic = cases()[k].symbolic;
    o.name = "f" + std::to_string(k);
    dir.file(o.name + ".h", equations(Model<double>(cases()[k].d), o));
    prog << "#include \"" << o.name << ".h\"\n";
  }
  prog << "static void put(const double* x, int n) {\n  int i;\n"
          "  for (i = 0; i < n; ++i) printf(\"%.17g\\n\", x[i]);\n}\n"
          "int main(void) {\n  double M[36], h[6], qdd[6];\n";
  for (std::size_t k = 0; k < cases().size(); ++k) {
    const Case& c = cases()[k];
    const int nv = static_cast<int>(c.d.links.size()) + 1;
    prog << "  {\n";
    if (c.symbolic) prog << "    const f" << k << "_params p = f" << k << "_default_params();\n";
    for (std::size_t s = 0; s < c.q.size(); ++s) {
      prog << "    {\n      const double q[] = " << list(c.q[s], "{", "}")
           << ", v[] = " << list(c.v[s], "{", "}") << ";\n      f" << k << "(q, v, "
           << format_number(c.u[s]) << (c.symbolic ? ", &p" : "") << ", M, h, qdd);\n"
           << "      put(M, " << nv * nv << ");\n      put(h, " << nv << ");\n      put(qdd, " << nv
           << ");\n    }\n";
    }
    prog << "  }\n";
  }
  prog << "  return 0;\n}\n";
  const std::string src = dir.file("main.c", prog.str());
  const std::string exe = (dir.path / "main").string(), out = (dir.path / "out.txt").string();
  REQUIRE(run("cc -std=c99 -Wall -Wextra -pedantic -Werror -O0 -o '" + exe + "' '" + src +
              "' -lm") == 0);
  REQUIRE(run("'" + exe + "' > '" + out + "'") == 0);
  int compared = 0;
  const double worst = compare(cases(), numbers(slurp_file(out)), compared);
  MESSAGE("C: " << cases().size() << " models, " << compared << " states, worst relative error "
                << worst << ", "
                << std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()
                << " s");
  CHECK(compared == 3 * static_cast<int>(cases().size()));
  CHECK(worst <= 1e-12);
}

TEST_CASE("equations: the generated Python runs and agrees with the library to 1e-12") {
  if (!have("python3")) {
    MESSAGE("no python3: skipped");
    return;
  }
  const auto start = std::chrono::steady_clock::now();
  Folder dir;
  std::ostringstream script;
  script << "import sys\nsys.path.insert(0, "
         << "'" << dir.path.string() << "')\n";
  for (std::size_t k = 0; k < cases().size(); ++k) {
    EquationOptions o;
    o.format = EquationFormat::python;
    o.symbolic = cases()[k].symbolic;
    dir.file("m" + std::to_string(k) + ".py", equations(Model<double>(cases()[k].d), o));
    script << "import m" << k << "\n";
  }
  script << "def put(M, h, qdd):\n"
            "    for x in [y for row in M for y in row] + h + qdd:\n"
            "        print(repr(float(x)))\n";
  for (std::size_t k = 0; k < cases().size(); ++k) {
    const Case& c = cases()[k];
    for (std::size_t s = 0; s < c.q.size(); ++s)
      script << "put(*m" << k << ".dynamics(" << list(c.q[s], "[", "]") << ", "
             << list(c.v[s], "[", "]") << ", " << format_number(c.u[s])
             << (c.symbolic ? ", m" + std::to_string(k) + ".PARAMS" : "") << "))\n";
  }
  const std::string py = dir.file("run.py", script.str());
  const std::string out = (dir.path / "out.txt").string();
  REQUIRE(run("python3 '" + py + "' > '" + out + "'") == 0);
  int compared = 0;
  const double worst = compare(cases(), numbers(slurp_file(out)), compared);
  MESSAGE(
      "Python: " << cases().size() << " models, " << compared << " states, worst relative error "
                 << worst << ", "
                 << std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()
                 << " s");
  CHECK(compared == 3 * static_cast<int>(cases().size()));
  CHECK(worst <= 1e-12);
}

// Octave comes from cmake/install-deps.sh (the test command requires it); in a build of your own
// without it this case is reported as skipped in CTest's terms (skip_test), as is the CTest test
// equations_octave.
TEST_CASE("equations: the generated Octave runs and agrees with the library to 1e-12") {
  if (!have("octave-cli")) {
    test::skip_test("no octave-cli: install Debian's octave to run this case");
    return;
  }
  const auto start = std::chrono::steady_clock::now();
  Folder dir;
  std::ostringstream script;
  script << "addpath('" << dir.path.string() << "');\n";
  for (std::size_t k = 0; k < cases().size(); ++k) {
    const Case& c = cases()[k];
    EquationOptions o;
    o.format = EquationFormat::octave;
    o.symbolic = c.symbolic;
    o.name = "f" + std::to_string(k);
    dir.file(o.name + ".m", equations(Model<double>(c.d), o));
    for (std::size_t s = 0; s < c.q.size(); ++s)
      script << "[M, h, qdd] = " << o.name << "(" << list(c.q[s], "[", "]'") << ", "
             << list(c.v[s], "[", "]'") << ", " << format_number(c.u[s])
             << ");\nprintf('%.17g\\n', [reshape(M', [], 1); h; qdd]);\n";
  }
  const std::string m = dir.file("run_all.m", script.str());
  const std::string out = (dir.path / "out.txt").string();
  REQUIRE(run("cd '" + dir.path.string() +
              "' && octave-cli --no-window-system --quiet run_all.m > '" + out + "' 2>/dev/null") ==
          0);
  int compared = 0;
  const double worst = compare(cases(), numbers(slurp_file(out)), compared);
  MESSAGE(
      "Octave: " << cases().size() << " models, " << compared << " states, worst relative error "
                 << worst << ", "
                 << std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()
                 << " s");
  CHECK(compared == 3 * static_cast<int>(cases().size()));
  CHECK(worst <= 1e-12);
}

TEST_CASE("equations: the LaTeX read back gives the library's M and h and Euler-Lagrange rows") {
  // Every model of the sample (every frame, convention, friction law, weight shape, the
  // simplified model, the acceleration input; numbers and symbols; expanded and, for relative
  // angles above 4 links, the factored P, G form) is printed, read back by LatexReader and
  // evaluated at its states; M and h must be the library's to 1e-12 and each written-out row,
  // at the library's q̈, its right-hand side F or 0.
  double worst = 0.0;
  int models = 0, factored = 0, rows = 0;
  for (const Case& c : cases()) {
    const Model<double> model(c.d);
    Data<double> data(model);
    const int nv = model.nv();
    EquationOptions o;
    o.format = EquationFormat::latex;
    o.symbolic = c.symbolic;
    const std::string tex = equations(model, o);
    CAPTURE(tex);
    const LatexEntries e = latex_entries(tex);
    LatexReader r;
    if (c.symbolic)
      for (const auto& [sym, value] : detail::eq::parameters(model).primitives)
        r.symbols[latex_symbol(sym)] = value;
    std::map<std::string, std::string> entry;
    for (const auto& [lhs, rhs] : e.defined) entry[lhs] = rhs;
    const bool is_factored = entry.count("P_{00}") > 0;
    factored += is_factored;
    for (std::size_t s = 0; s < c.q.size(); ++s) {
      r.q = c.q[s];
      r.v = c.v[s];
      r.u = c.u[s];
      // The lumped constants under "where", in their order, then the entries.
      for (const auto& [lhs, rhs] : e.defined)
        if (lhs[0] != 'M' && lhs[0] != 'h' && lhs[0] != 'P' && lhs[0] != 'G' && lhs != "Q")
          r.symbols[lhs] = r.evaluate(rhs);
      Eigen::MatrixXd M(nv, nv);
      Eigen::VectorXd h(nv);
      const char mat = is_factored ? 'P' : 'M', vec = is_factored ? 'G' : 'h';
      for (int i = 0; i < nv; ++i) {
        const std::string hi = std::string(1, vec) + "_{" + std::to_string(i) + "}";
        REQUIRE(entry.count(hi) == 1);
        h(i) = r.evaluate(entry[hi]);
        for (int k = 0; k < nv; ++k) {
          const std::string mik =
              std::string(1, mat) + "_{" + std::to_string(i) + std::to_string(k) + "}";
          REQUIRE(entry.count(mik) == 1);
          M(i, k) = r.evaluate(entry[mik]);
        }
      }
      if (is_factored) {  // M = Eᵀ P E, h = Eᵀ G, E = diag(1, s L), as the text above them says
        Eigen::MatrixXd E = Eigen::MatrixXd::Zero(nv, nv);
        E(0, 0) = 1.0;
        for (int i = 1; i < nv; ++i)
          for (int k = 1; k <= i; ++k) E(i, k) = model.sign();
        M = (E.transpose() * M * E).eval();
        h = (E.transpose() * h).eval();
        if (model.simplified()) {
          M.row(0).tail(nv - 1).setZero();
          h(0) = 0.0;
        }
      }
      const Eigen::MatrixXd M_ref = mass_matrix(model, data, c.q[s]);
      const Eigen::VectorXd h_ref = bias_forces(model, data, c.q[s], c.v[s]);
      worst = std::max(worst, (M - M_ref).cwiseAbs().maxCoeff() / M_ref.cwiseAbs().maxCoeff());
      worst = std::max(
          worst, (h - h_ref).cwiseAbs().maxCoeff() / std::max(h_ref.cwiseAbs().maxCoeff(), 1e-300));
      if (is_factored) continue;
      // The Euler–Lagrange rows at the library's accelerations.
      r.a = forward_dynamics(model, data, c.q[s], c.v[s], c.u[s]);
      REQUIRE(e.rows.size() == static_cast<std::size_t>(nv));
      double scale = std::abs(c.u[s]);
      Eigen::VectorXd residual(nv);
      for (int i = 0; i < nv; ++i) {
        const double rhs =
            e.rows[std::size_t(i)].second == "F" || e.rows[std::size_t(i)].second == "u" ? c.u[s]
                                                                                         : 0.0;
        CHECK((e.rows[std::size_t(i)].second ==
               (i == 0 ? (model.input() == Input::acceleration ? "u" : "F") : "0")));
        residual(i) = r.evaluate(e.rows[std::size_t(i)].first) - rhs;
        scale = std::max(scale, M_ref.row(i).cwiseAbs().dot(r.a.cwiseAbs()) + std::abs(h_ref(i)));
      }
      worst = std::max(worst, residual.cwiseAbs().maxCoeff() / scale);
      rows += nv;
    }
    ++models;
  }
  MESSAGE("LaTeX: " << models << " models (" << factored << " factored), " << rows
                    << " written-out rows, worst relative error " << worst);
  CHECK(models == static_cast<int>(cases().size()));
  CHECK(factored > 0);
  CHECK(worst <= 1e-12);
}

TEST_CASE("equations: n = 20 prints in well under a second") {
  for (Angles angles : {Angles::absolute, Angles::relative})
    for (EquationFormat f : {EquationFormat::text, EquationFormat::c}) {
      Description d;
      d.cart.mass = 1.0;
      d.angles = angles;
      for (int i = 0; i < 20; ++i) d.links.push_back(rod(0.1, 0.2, 0.01));
      const Model<double> m(d);
      EquationOptions o;
      o.format = f;
      o.symbolic = true;
      const auto start = std::chrono::steady_clock::now();
      const std::string t = equations(m, o);
      const double seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      MESSAGE(std::string(to_string(f)) << " " << std::string(to_string(angles)) << " n = 20: "
                                        << t.size() << " bytes in " << seconds << " s");
      CHECK(seconds < 1.0);
      // Above equations_written_out_max_links the text holds only the matrix form.
      if (f == EquationFormat::text) CHECK(t.find("Euler–Lagrange") == std::string::npos);
    }
}

#ifdef IPEND_CLI
TEST_CASE(
    "cli: equations prints the library's text and writes -o atomically and bad input exits 2") {
  using ipend::test::ipend_cli;
  using ipend::test::quote;
  const std::string model = std::string(IPEND_SOURCE_DIR) + "/examples/models/double.json";
  ipend::EquationOptions o;
  o.format = EquationFormat::python;
  o.symbolic = true;
  const std::string expected = equations(Model<double>(load_model(model)), o);
  ipend::test::Result r = ipend_cli("equations " + quote(model) + " --format python --symbolic");
  CHECK(r.code == 0);
  CHECK(r.out == expected);
  Folder dir;
  const std::string file = (dir.path / "eq.py").string();
  r = ipend_cli("equations " + quote(model) + " --format python --symbolic -o " + quote(file));
  CHECK(r.code == 0);
  CHECK(slurp_file(file) == expected);
  CHECK(std::distance(std::filesystem::directory_iterator(dir.path),
                      std::filesystem::directory_iterator()) == 1);
  r = ipend_cli("equations " + quote(model) + " --format fortran");
  CHECK(r.code == 2);
  CHECK(r.err.find("--format: unknown value 'fortran'") != std::string::npos);
  CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
  r = ipend_cli("equations " + quote(model) + " --format c --name 'a-b'");
  CHECK(r.code == 2);
  CHECK(r.err.find("name:") != std::string::npos);
  // A folder that does not exist: exit 2, nothing written.
  const std::string missing = (dir.path / "no" / "eq.c").string();
  r = ipend_cli("equations " + quote(model) + " --format c -o " + quote(missing));
  CHECK(r.code == 2);
  CHECK(!std::filesystem::exists(missing));
}
#endif
