// SPDX-License-Identifier: MIT
#pragma once

/// The equations of motion as text: plain text, LaTeX, MATLAB/Octave, C99 and Python, for any n,
/// frame, angle convention, friction, weight, the simplified model and the acceleration input,
/// without a computer algebra system (docs/EQUATIONS.md). The Lagrangian of lagrangian_form.hpp in
/// absolute angles φ, with m the total mass and β_j, α_j of Model::beta/alpha,
///   M_φ,00 = m, M_φ,0j = β_j cos φ_j, M_φ,jj = α_j, M_φ,jk = L_min(j,k) β_max(j,k) cos(φ_j − φ_k),
///   h_φ,0 = −Σ_j β_j sin φ_j φ̇_j² + δ_0 ẋ,
///   h_φ,j = Σ_{k≠j} L_min β_max sin(φ_j − φ_k) φ̇_k² − g β_j sin φ_j + ∂D/∂φ̇_j,
/// is mapped term by term to the user's coordinates q (φ_j = φ_ref + s a_j, a_j = θ_j or
/// Σ_{k≤j} θ_k; cos φ_j, sin φ_j become ±cos a_j or ±sin a_j), M_q = Eᵀ M_φ E, h_q = Eᵀ h_φ, and
/// equal terms are collected. Each row reads Σ_k M_ik q̈_k + h_i = Q_i, Q = (F, 0, …, 0).

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "ipend/core/check.hpp"
#include "ipend/model/model.hpp"

namespace ipend {

enum class EquationFormat { text, latex, octave, c, python };

inline const char* to_string(EquationFormat f) {
  switch (f) {
    case EquationFormat::text:
      return "text";
    case EquationFormat::latex:
      return "latex";
    case EquationFormat::octave:
      return "octave";
    case EquationFormat::c:
      return "c";
    case EquationFormat::python:
      return "python";
  }
  return "?";
}

inline EquationFormat parse_equation_format(const std::string& text,
                                            const std::string& field = "format") {
  static constexpr EquationFormat all[] = {EquationFormat::text, EquationFormat::latex,
                                           EquationFormat::octave, EquationFormat::c,
                                           EquationFormat::python};
  return detail::parse_enum(field, text, all);
}

struct EquationOptions {
  EquationFormat format = EquationFormat::text;
  /// Parameters as symbols (m₀, δ₀, m_i, L_i, l_i, J_i, δ_i, weights, g) instead of numbers.
  bool symbolic = false;
  /// Function name of the code formats (a C/Octave/Python identifier).
  std::string name = "ipend_dynamics";
  /// LaTeX only: a complete document instead of a fragment.
  bool standalone = false;
};

/// Links up to which text and LaTeX print the Euler–Lagrange equations written out next to the
/// matrix form; above, only the matrix form's entries (the same terms, printed once).
inline constexpr int equations_written_out_max_links = 6;
/// Relative angles: up to this n the entries are written out in θ (M_q = Eᵀ M_φ E expanded has
/// O(n⁴) terms: 3.4 MB at n = 20); above, the output gives the O(n²) entries P = M_φ and
/// G = h_φ in the absolute link angles and the map M = Eᵀ P E, h = Eᵀ G (code applies it).
inline constexpr int equations_relative_expanded_max_links = 4;

namespace detail::eq {

/// A parameter symbol: primitive (g, m, L, l, J, delta, mw, pw, rw, hw, riw, row, Jw; index i)
/// or lumped (mtot, beta, alpha).
struct Sym {
  std::string base;
  int index = -1;
  bool operator<(const Sym& o) const { return base != o.base ? base < o.base : index < o.index; }
  bool operator==(const Sym& o) const { return base == o.base && index == o.index; }
  bool lumped() const { return base == "mtot" || base == "beta" || base == "alpha"; }
};

/// num/den · Π factors.
struct Monomial {
  int num = 1, den = 1;
  std::vector<Sym> factors;
};
using Formula = std::vector<Monomial>;

/// mult · Π consts · trig(arg) · vel^vel_pow · acceleration.
struct Term {
  int mult = 1;
  std::vector<Sym> consts;
  int trig = 0;          // 0 none, 1 cos, 2 sin
  std::vector<int> arg;  // coefficients of q_0..q_n in the trig argument
  int vel_pow = 0;
  std::vector<int> vel;  // coefficients of q̇_0..q̇_n
  int acc = -1;          // q̈ index, −2 for the input u (ẍ = u), −1 none
  std::string key() const {
    std::ostringstream k;
    for (const Sym& s : consts) k << s.base << s.index << '*';
    k << '|' << trig << ':';
    for (int a : arg) k << a << ',';
    k << '|' << vel_pow << ':';
    for (int a : vel) k << a << ',';
    k << '|' << acc;
    return k.str();
  }
};

/// A sum of terms, equal terms collected (first occurrence keeps its place).
struct Sum {
  std::vector<Term> terms;
  std::map<std::string, std::size_t> where;
  void add(Term t) {
    std::sort(t.consts.begin(), t.consts.end(), [](const Sym& a, const Sym& b) {
      // Lumped constants after the primitive ones they multiply (L₁ β₂), g first.
      const int ra = a.base == "g" ? 0
                     : a.lumped()  ? 2
                                   : 1,
                rb = b.base == "g" ? 0
                     : b.lumped()  ? 2
                                   : 1;
      return ra != rb ? ra < rb : a < b;
    });
    const std::string k = t.key();
    const auto it = where.find(k);
    if (it == where.end()) {
      where.emplace(k, terms.size());
      terms.push_back(std::move(t));
    } else {
      terms[it->second].mult += t.mult;
    }
  }
  void add(const Sum& s, int sign) {
    for (Term t : s.terms) {
      t.mult *= sign;
      add(std::move(t));
    }
  }
};

inline Monomial mono(std::vector<Sym> f, int num = 1, int den = 1) {
  return {num, den, std::move(f)};
}

/// The generator's state: the model, its symbols and values, the entries of M and h.
class Generator {
 public:
  Generator(const Model<double>& model, const EquationOptions& o) : model_(model), opt_(o) {
    n_ = model.links();
    build_formulas();
    build_entries();
  }

  std::string run() const {
    switch (opt_.format) {
      case EquationFormat::text:
      case EquationFormat::latex:
        return document(opt_.format == EquationFormat::latex);
      case EquationFormat::octave:
        return octave();
      case EquationFormat::c:
        return c_header();
      case EquationFormat::python:
        return python();
    }
    return {};
  }

 private:
  const Model<double>& model_;
  EquationOptions opt_;
  int n_ = 0;
  std::vector<std::pair<Sym, double>> primitives_;  // symbolic parameters and their values
  std::map<Sym, Formula> formulas_;                 // lumped constants (symbolic)
  std::vector<Sym> lumped_order_;
  std::vector<std::vector<Sum>> M_, P_;
  std::vector<Sum> h_, G_;
  bool factored_ = false;  // relative angles above equations_relative_expanded_max_links

  bool known_xdd() const { return model_.simplified() || model_.input() == Input::acceleration; }
  bool friction() const { return !model_.simplified(); }

  // ---- parameters -------------------------------------------------------------------------

  double value(const Sym& s) const {
    const int i = s.index;
    if (s.base == "g") return model_.gravity();
    if (s.base == "mtot") return model_.total_mass();
    if (s.base == "beta") return model_.beta()(i);
    if (s.base == "alpha") return model_.alpha()(i);
    if (s.base == "L") return model_.length()(i);
    if (s.base == "delta") return model_.damping()(i);
    for (const auto& [p, v] : primitives_)
      if (p == s) return v;
    return 0.0;
  }

  void build_formulas() {
    const Description& d = model_.description();
    primitives_.push_back({{"g", -1}, d.gravity});
    primitives_.push_back({{"m", 0}, d.cart.mass});
    if (friction()) primitives_.push_back({{"delta", 0}, d.cart.damping});
    Formula mtot{mono({{"m", 0}})};
    std::vector<Formula> mu(n_ + 1), first(n_ + 1), inertia(n_ + 1);
    for (int i = 1; i <= n_; ++i) {
      const LinkSpec& l = d.links[i - 1];
      const WeightSpec& w = l.weight;
      const Sym m{"m", i}, L{"L", i}, c{"l", i}, J{"J", i};
      primitives_.push_back({m, l.mass});
      primitives_.push_back({L, l.length});
      primitives_.push_back({c, l.com_or_default()});
      primitives_.push_back({J, l.inertia_or_default()});
      if (friction()) primitives_.push_back({{"delta", i}, l.damping});
      mu[i] = {mono({m})};
      first[i] = {mono({m, c})};
      inertia[i] = {mono({J}), mono({m, c, c})};
      if (model_.has_weight(i)) {
        const Sym mw{"mw", i}, pw{"pw", i};
        primitives_.push_back({mw, w.mass});
        primitives_.push_back({pw, w.position.value_or(l.length)});
        mu[i].push_back(mono({mw}));
        first[i].push_back(mono({mw, pw}));
        const Sym r{"rw", i}, hh{"hw", i}, ri{"riw", i}, ro{"row", i}, Jw{"Jw", i};
        switch (w.shape) {
          case Shape::sphere:
            primitives_.push_back({r, w.radius});
            inertia[i].push_back(mono({mw, r, r}, 2, 5));
            break;
          case Shape::cylinder:
            primitives_.push_back({r, w.radius});
            if (w.axis == Axis::normal) {
              inertia[i].push_back(mono({mw, r, r}, 1, 2));
            } else {
              primitives_.push_back({hh, w.height});
              inertia[i].push_back(mono({mw, r, r}, 1, 4));
              inertia[i].push_back(mono({mw, hh, hh}, 1, 12));
            }
            break;
          case Shape::ring:
            primitives_.push_back({ri, w.inner_radius});
            primitives_.push_back({ro, w.outer_radius});
            inertia[i].push_back(mono({mw, ri, ri}, 1, 2));
            inertia[i].push_back(mono({mw, ro, ro}, 1, 2));
            break;
          case Shape::custom:
            primitives_.push_back({Jw, w.inertia});
            inertia[i].push_back(mono({Jw}));
            break;
          default:
            break;
        }
        inertia[i].push_back(mono({mw, pw, pw}));
      }
      for (const Monomial& x : mu[i]) mtot.push_back(x);
    }
    formulas_[{"mtot", -1}] = mtot;
    lumped_order_.push_back({"mtot", -1});
    for (int j = 1; j <= n_; ++j) {
      const Sym L{"L", j};
      Formula beta = first[j], alpha = inertia[j];
      for (int i = j + 1; i <= n_; ++i)
        for (Monomial x : mu[i]) {
          x.factors.insert(x.factors.begin(), L);
          beta.push_back(x);
          x.factors.insert(x.factors.begin(), L);
          alpha.push_back(x);
        }
      formulas_[{"beta", j}] = beta;
      formulas_[{"alpha", j}] = alpha;
      lumped_order_.push_back({"beta", j});
      lumped_order_.push_back({"alpha", j});
    }
  }

  // ---- the entries ------------------------------------------------------------------------

  /// a_j as coefficients over q (absolute angles θ_j, relative Σ_{k≤j} θ_k).
  std::vector<int> angle(int j) const {
    std::vector<int> a(n_ + 1, 0);
    for (int k = model_.uses_absolute_angles() ? j : 1; k <= j; ++k) a[k] = 1;
    return a;
  }
  /// cos φ_j (which = 1) or sin φ_j (which = 2) as sign · trig(a_j), the same for every link.
  std::pair<int, int> link_trig(int which) const {
    const int s = model_.sign() > 0 ? 1 : -1;
    switch (model_.description().frame.reference) {
      case Reference::top:
        return which == 1 ? std::make_pair(1, 1) : std::make_pair(s, 2);
      case Reference::bottom:
        return which == 1 ? std::make_pair(-1, 1) : std::make_pair(-s, 2);
      case Reference::right:
        return which == 1 ? std::make_pair(-s, 2) : std::make_pair(1, 1);
      case Reference::left:
        return which == 1 ? std::make_pair(s, 2) : std::make_pair(-1, 1);
    }
    return {1, 1};
  }
  /// Term with trig(a_j − a_k), the argument normalized (first non-zero coefficient positive).
  static void difference_trig(Term& t, int trig, std::vector<int> arg) {
    const auto first = std::find_if(arg.begin(), arg.end(), [](int x) { return x != 0; });
    if (first != arg.end() && *first < 0) {
      for (int& x : arg) x = -x;
      if (trig == 2) t.mult = -t.mult;
    }
    t.trig = trig;
    t.arg = std::move(arg);
  }
  std::vector<int> diff(int j, int k) const {
    std::vector<int> a = angle(j), b = angle(k);
    for (int i = 0; i <= n_; ++i) a[i] -= b[i];
    return a;
  }
  static std::vector<Sym> pair_const(int j, int k) {
    return {{"L", std::min(j, k)}, {"beta", std::max(j, k)}};
  }

  void build_entries() {
    const int n = n_, nv = n + 1, s = model_.sign() > 0 ? 1 : -1;
    // In φ: Mp, hp.
    std::vector<std::vector<Sum>> Mp(nv, std::vector<Sum>(nv));
    std::vector<Sum> hp(nv);
    Mp[0][0].add(Term{1, {{"mtot", -1}}, 0, {}, 0, {}, -1});
    for (int j = 1; j <= n; ++j) {
      const auto [cs, cf] = link_trig(1);
      const auto [ss, sf] = link_trig(2);
      Term b{cs, {{"beta", j}}, cf, angle(j), 0, {}, -1};
      Mp[0][j].add(b);
      Mp[j][0].add(b);
      Mp[j][j].add(Term{1, {{"alpha", j}}, 0, {}, 0, {}, -1});
      for (int k = 1; k <= n; ++k) {
        if (k == j) continue;
        Term t{1, pair_const(j, k), 0, {}, 0, {}, -1};
        difference_trig(t, 1, diff(j, k));
        Mp[j][k].add(t);
        // α_jk sin(φ_j − φ_k) φ̇_k², sin(φ_j − φ_k) = s sin(a_j − a_k), φ̇_k² = ȧ_k².
        Term v{s, pair_const(j, k), 0, {}, 2, angle(k), -1};
        difference_trig(v, 2, diff(j, k));
        hp[j].add(v);
      }
      hp[0].add(Term{-ss, {{"beta", j}}, sf, angle(j), 2, angle(j), -1});
    }
    for (int j = 1; j <= n; ++j) {
      const auto [ss, sf] = link_trig(2);
      hp[j].add(Term{-ss, {{"g", -1}, {"beta", j}}, sf, angle(j), 0, {}, -1});
    }
    if (friction()) {
      hp[0].add(Term{1, {{"delta", 0}}, 0, {}, 1, unit(0), -1});
      for (int j = 1; j <= n; ++j) {
        // ∂D/∂φ̇_j with φ̇ = s ȧ: s δ_j ω_j (− s δ_{j+1} ω_{j+1}, relative friction).
        if (model_.absolute_friction()) {
          hp[j].add(Term{s, {{"delta", j}}, 0, {}, 1, angle(j), -1});
        } else {
          hp[j].add(Term{s, {{"delta", j}}, 0, {}, 1, omega(j), -1});
          if (j < n) hp[j].add(Term{-s, {{"delta", j + 1}}, 0, {}, 1, omega(j + 1), -1});
        }
      }
    }
    // To q: M_q = Eᵀ M_φ E with φ̇ = s E θ̇ (the s cancels between links), h_q = s Eᵀ h_φ.
    auto set = [&](int j) {
      std::vector<int> r;
      if (j == 0) return std::vector<int>{0};
      for (int a = j; a <= (model_.uses_absolute_angles() ? j : n); ++a) r.push_back(a);
      return r;
    };
    factored_ = !model_.uses_absolute_angles() && n > equations_relative_expanded_max_links;
    if (factored_) {
      P_ = Mp;
      G_ = hp;
      for (auto& r : P_)
        for (Sum& e : r) prune(e);
      for (Sum& e : G_) prune(e);
      return;
    }
    M_.assign(nv, std::vector<Sum>(nv));
    h_.assign(nv, Sum{});
    for (int j = 0; j <= n; ++j) {
      for (int k = 0; k <= n; ++k) {
        const int sign = (j == 0) == (k == 0) ? 1 : s;
        for (int a : set(j))
          for (int b : set(k)) M_[j][k].add(Mp[a][b], sign);
      }
      for (int a : set(j)) h_[j].add(hp[a], j == 0 ? 1 : s);
    }
    if (model_.simplified()) {
      for (int k = 1; k <= n; ++k) M_[0][k] = Sum{};
      h_[0] = Sum{};
    }
    for (auto& row : M_)
      for (Sum& e : row) prune(e);
    for (Sum& e : h_) prune(e);
  }
  std::vector<int> unit(int i) const {
    std::vector<int> e(n_ + 1, 0);
    e[i] = 1;
    return e;
  }
  /// ȧ_j − ȧ_{j−1} (ȧ_0 = 0).
  std::vector<int> omega(int j) const {
    std::vector<int> w = angle(j);
    if (j > 1) {
      const std::vector<int> p = angle(j - 1);
      for (int i = 0; i <= n_; ++i) w[i] -= p[i];
    }
    return w;
  }
  /// Drops collected-out terms and, with numbers, terms whose value is 0 (no friction, g = 0).
  void prune(Sum& e) const {
    std::vector<Term> kept;
    for (const Term& t : e.terms)
      if (t.mult != 0 && (opt_.symbolic || coefficient(t) != 0.0)) kept.push_back(t);
    e.terms = kept;
    e.where.clear();
  }
  double coefficient(const Term& t) const {
    double c = t.mult;
    for (const Sym& s : t.consts) c *= value(s);
    return c;
  }

  // ---- printing: shared -------------------------------------------------------------------

  enum class Lang { text, latex, octave, c, python };
  Lang lang() const {
    switch (opt_.format) {
      case EquationFormat::text:
        return Lang::text;
      case EquationFormat::latex:
        return Lang::latex;
      case EquationFormat::octave:
        return Lang::octave;
      case EquationFormat::c:
        return Lang::c;
      case EquationFormat::python:
        return Lang::python;
    }
    return Lang::text;
  }
  bool code() const { return lang() != Lang::text && lang() != Lang::latex; }

  static std::string sub(int i) {
    static const char* digits[] = {"₀", "₁", "₂", "₃", "₄", "₅", "₆", "₇", "₈", "₉"};
    std::string d = std::to_string(i), r;
    for (char ch : d) r += digits[ch - '0'];
    return r;
  }

  std::string number(double x) const {
    std::string t = format_number(x);
    if (lang() == Lang::c && t.find_first_of(".e") == std::string::npos) t += ".0";
    if (lang() == Lang::latex) {
      const std::size_t e = t.find('e');
      if (e != std::string::npos)
        t = t.substr(0, e) + " \\cdot 10^{" + std::to_string(std::atoi(t.c_str() + e + 1)) + "}";
    }
    return t;
  }

  std::string sym_name(const Sym& s) const {
    const std::string i = s.index >= 0 ? std::to_string(s.index) : "";
    if (lang() == Lang::text) {
      static const std::map<std::string, std::string> t = {
          {"g", "g"},    {"m", "m"},     {"L", "L"},       {"l", "l"},
          {"J", "J"},    {"delta", "δ"}, {"mw", "m_w"},    {"pw", "p_w"},
          {"rw", "r_w"}, {"hw", "h_w"},  {"riw", "r_i,w"}, {"row", "r_o,w"},
          {"Jw", "J_w"}, {"mtot", "m"},  {"beta", "β"},    {"alpha", "α"}};
      return t.at(s.base) + (s.index >= 0 ? sub(s.index) : "");
    }
    if (lang() == Lang::latex) {
      static const std::map<std::string, std::string> t = {
          {"g", "g"},     {"m", "m_{"},           {"L", "L_{"},         {"l", "l_{"},
          {"J", "J_{"},   {"delta", "\\delta_{"}, {"mw", "m_{w"},       {"pw", "p_{w"},
          {"rw", "r_{w"}, {"hw", "h_{w"},         {"riw", "r_{i,w"},    {"row", "r_{o,w"},
          {"Jw", "J_{w"}, {"mtot", "m"},          {"beta", "\\beta_{"}, {"alpha", "\\alpha_{"}};
      const std::string b = t.at(s.base);
      return b.back() == '{' || b.back() == 'w' ? b + i + "}" : b;
    }
    const std::string id = s.base + i;
    if (s.lumped()) return id;
    switch (lang()) {
      case Lang::octave:
        return "p." + id;
      case Lang::c:
        return "p->" + id;
      default:
        return "p['" + id + "']";
    }
  }

  std::string formula(const Formula& f) const {
    std::string r;
    for (const Monomial& m : f) {
      if (!r.empty()) r += lang() == Lang::text ? " + " : " + ";
      std::string c;
      if (m.num != 1 || m.den != 1) {
        if (lang() == Lang::latex)
          c = "\\tfrac{" + std::to_string(m.num) + "}{" + std::to_string(m.den) + "}";
        else if (lang() == Lang::text)
          c = std::to_string(m.num) + "/" + std::to_string(m.den);
        else
          c = "(" + std::to_string(m.num) + ".0/" + std::to_string(m.den) + ".0)";
      }
      r += join(c, product(m.factors));
    }
    return r;
  }
  std::string join(const std::string& a, const std::string& b) const {
    if (a.empty()) return b;
    if (b.empty()) return a;
    return a + (code() ? "*" : " ") + b;
  }
  /// Π factors, repeated ones as squares (text, LaTeX).
  std::string product(std::vector<Sym> f) const {
    std::string r;
    for (std::size_t i = 0; i < f.size();) {
      std::size_t k = i;
      while (k < f.size() && f[k] == f[i]) ++k;
      const int pw = static_cast<int>(k - i);
      std::string x = sym_name(f[i]);
      if (code()) {
        for (int p = 0; p < pw; ++p) r = join(r, x);
      } else {
        if (pw > 1)
          x += lang() == Lang::text ? (pw == 2 ? "²" : "^" + std::to_string(pw))
                                    : "^{" + std::to_string(pw) + "}";
        r = join(r, x);
      }
      i = k;
    }
    return r;
  }
  /// A lumped constant written as its formula in text/LaTeX when it is short (≤ 2 monomials).
  bool inlined(const Sym& s) const {
    return opt_.symbolic && !code() && s.lumped() && formulas_.at(s).size() <= 2;
  }

  std::string var(int i, int order) const {
    if (code()) {
      const char* names[] = {"q", "qdot"};
      if (lang() == Lang::octave)
        return std::string(names[order]) + "(" + std::to_string(i + 1) + ")";
      return std::string(names[order]) + "[" + std::to_string(i) + "]";
    }
    if (lang() == Lang::text) {
      const char* dots[] = {"", "\u0307", "\u0308"};
      if (i == 0) return order == 0 ? "x" : order == 1 ? "ẋ" : "ẍ";
      return std::string("θ") + dots[order] + sub(i);
    }
    const char* dots[] = {"", "\\dot", "\\ddot"};
    if (i == 0) return std::string(dots[order]) + (order ? "{x}" : "x");
    return std::string(dots[order]) + "{\\theta}_{" + std::to_string(i) + "}";
  }
  /// Σ c_i var_i: positive coefficients first ("θ̇₂ − θ̇₁"); `paren` when more than one.
  std::string combination(const std::vector<int>& c, int order, bool& several) const {
    std::string r;
    int count = 0;
    for (int pass = 0; pass < 2; ++pass)
      for (std::size_t i = 0; i < c.size(); ++i) {
        if (c[i] == 0 || (pass == 0) != (c[i] > 0)) continue;
        const bool neg = c[i] < 0;
        std::string x = var(static_cast<int>(i), order);
        if (std::abs(c[i]) != 1) x = join(std::to_string(std::abs(c[i])), x);
        if (r.empty())
          r = neg ? minus() + x : x;
        else
          r += (neg ? " " + minus() + " " : std::string(" + ")) + x;
        ++count;
      }
    several = count > 1;
    return r;
  }
  std::string minus() const { return lang() == Lang::text ? "−" : "-"; }

  std::string trig(const Term& t) const {
    if (t.trig == 0) return "";
    bool several = false;
    const std::string a = combination(t.arg, 0, several);
    const std::string f = t.trig == 1 ? "cos" : "sin";
    switch (lang()) {
      case Lang::text:
        return f + (several ? "(" + a + ")" : " " + a);
      case Lang::latex:
        return "\\" + f + (several ? "(" + a + ")" : " " + a);
      case Lang::python:
        return "math." + f + "(" + a + ")";
      default:
        return f + "(" + a + ")";
    }
  }
  std::string velocity(const Term& t) const {
    if (t.vel_pow == 0) return "";
    bool several = false;
    const std::string v = combination(t.vel, 1, several);
    const std::string base = several ? "(" + v + ")" : v;
    if (t.vel_pow == 1) return base;
    if (code()) return base + "*" + base;
    return base + (lang() == Lang::text ? "²" : "^{2}");
  }

  /// |term| without its sign, and the sign.
  std::string term(const Term& t, bool& negative) const {
    std::string c;
    double k = t.mult;
    if (opt_.symbolic) {
      negative = t.mult < 0;
      if (std::abs(t.mult) != 1) c = std::to_string(std::abs(t.mult));
      for (const Sym& s : t.consts) {
        if (inlined(s)) {
          const Formula& f = formulas_.at(s);
          std::string x = formula(f);
          if (f.size() > 1 &&
              (t.consts.size() > 1 || !c.empty() || t.trig || t.vel_pow || t.acc != -1))
            x = "(" + x + ")";
          c = join(c, x);
        } else {
          c = join(c, product({s}));
        }
      }
    } else {
      k = coefficient(t);
      negative = k < 0;
      const double a = std::abs(k);
      if (a != 1.0 || (!t.trig && !t.vel_pow && t.acc == -1)) c = number(a);
    }
    std::string r = c;
    const std::string v = velocity(t), tr = trig(t);
    if (code()) {
      r = join(join(r, tr), v);
    } else {
      r = join(join(r, v), tr);
    }
    if (t.acc == -2) r = join(r, "u");
    if (t.acc >= 0) r = join(r, var(t.acc, 2));
    if (r.empty()) r = "1";
    return r;
  }
  /// The terms' sum; LaTeX breaks the line (inside align*) after every `per_line` terms.
  std::string sum(const std::vector<Term>& terms, int per_line = 0) const {
    std::string r;
    int count = 0;
    for (const Term& t : terms) {
      bool neg = false;
      const std::string x = term(t, neg);
      if (per_line > 0 && count > 0 && count % per_line == 0) r += " \\\\\n  &\\qquad";
      ++count;
      if (r.empty())
        r = neg ? minus() + x : x;
      else
        r += (neg ? " " + minus() + " " : std::string(" + ")) + x;
    }
    return r.empty() ? (code() && lang() == Lang::c ? "0.0" : "0") : r;
  }

  /// Row i of the equations: Σ_k M_ik q̈_k + h_i (ẍ → u for the acceleration input).
  std::vector<Term> row(int i) const {
    std::vector<Term> r;
    for (int k = 0; k <= n_; ++k)
      for (Term t : M_[i][k].terms) {
        t.acc = (k == 0 && model_.input() == Input::acceleration) ? -2 : k;
        r.push_back(t);
      }
    for (const Term& t : h_[i].terms) r.push_back(t);
    return r;
  }

  // ---- text and LaTeX ---------------------------------------------------------------------

  std::string document(bool tex) const {
    const Description& d = model_.description();
    std::ostringstream o;
    const std::string nl = tex ? " \\\\\n" : "\n";
    auto header = [&](const std::string& title) {
      if (tex)
        o << "\\paragraph{" << title << "}\n";
      else
        o << title << ":\n";
    };
    if (tex && opt_.standalone)
      o << "\\documentclass{article}\n\\usepackage{amsmath}\n\\usepackage[margin=2cm]{geometry}"
           "\n\\allowdisplaybreaks\n"
           "\\begin{document}\n";
    const std::string what = "n = " + std::to_string(n_) + ", frame " +
                             to_string(d.frame.reference) + "/" + to_string(d.frame.direction) +
                             ", " + to_string(d.angles) + " angles, " + to_string(d.friction) +
                             " friction, input " + to_string(d.input) +
                             (d.simplified ? ", simplified model" : "");
    if (tex)
      o << "% ipend equations: " << what << "\n";
    else
      o << "Equations of motion (" << what << ")\n";
    const std::string F = model_.input() == Input::acceleration ? "u" : "F";
    if (opt_.symbolic) {
      std::vector<Sym> defs;
      for (const Sym& s : lumped_order_)
        if (!inlined(s)) defs.push_back(s);
      if (!defs.empty()) {
        header("where");
        if (tex) o << "\\begin{align*}\n";
        for (const Sym& s : defs)
          o << (tex ? "  " + product({s}) + " &= " : "  " + product({s}) + " = ")
            << formula(formulas_.at(s)) << (tex ? nl : "\n");
        if (tex) o << "\\end{align*}\n";
      }
    }
    const bool ddx_known = known_xdd();
    if (factored_) {
      o << (tex ? "With the absolute link angles $\\varphi_j$ and\n"
                  "$E = \\mathrm{diag}(1, s L)$, $L$ the lower triangle of ones, $s = "
                : "With the absolute link angles φ_j and E = diag(1, s L), L the lower triangle "
                  "of ones, s = ")
        << (model_.sign() > 0 ? "1" : "-1")
        << (tex ? "$: $M = E^{T} P E$, $h = E^{T} G$" : ": M = Eᵀ P E, h = Eᵀ G")
        << (model_.simplified() ? (tex ? ", then $M_{0k} = 0$ ($k \\ge 1$), $h_{0} = 0$"
                                       : ", then M₀ₖ = 0 (k ≥ 1), h₀ = 0")
                                : "")
        << ".\n";
      if (tex) o << "\\begin{align*}\n";
      for (int i = 0; i <= n_; ++i)
        for (int k = 0; k <= n_; ++k)
          o << "  P" << (tex ? "_{" + std::to_string(i) + std::to_string(k) + "}" : sub(i) + sub(k))
            << (tex ? " &= " : " = ") << sum(P_[i][k].terms, tex ? 4 : 0) << (tex ? nl : "\n");
      for (int i = 0; i <= n_; ++i)
        o << "  G" << (tex ? "_{" + std::to_string(i) + "}" : sub(i)) << (tex ? " &= " : " = ")
          << sum(G_[i].terms, tex ? 4 : 0) << (tex ? nl : "\n");
      if (tex) o << "\\end{align*}\n";
      if (tex && opt_.standalone) o << "\\end{document}\n";
      return o.str();
    }
    if (n_ <= equations_written_out_max_links) {
      header("Euler–Lagrange equations");
      if (tex) o << "\\begin{align*}\n";
      for (int i = 0; i <= n_; ++i) {
        std::string lhs, rhs;
        if (i == 0 && model_.input() == Input::acceleration) {
          lhs = var(0, 2);
          rhs = "u";
        } else {
          lhs = sum(row(i), tex ? 4 : 0);
          rhs = i == 0 ? "F" : "0";
        }
        o << (tex ? "  & " : "  ") << lhs << " = " << rhs << (tex ? nl : "\n");
      }
      if (tex) o << "\\end{align*}\n";
    }
    header("Matrix form M(q) q̈ + h(q, q̇) = Q");
    if (tex) o << "\\begin{align*}\n";
    auto idx = [&](int i, int k) {
      return tex ? "_{" + std::to_string(i) + std::to_string(k) + "}" : sub(i) + sub(k);
    };
    for (int i = 0; i <= n_; ++i)
      for (int k = 0; k <= n_; ++k)
        o << "  M" << idx(i, k) << (tex ? " &= " : " = ") << sum(M_[i][k].terms, tex ? 4 : 0)
          << (tex ? nl : "\n");
    for (int i = 0; i <= n_; ++i)
      o << "  h" << (tex ? "_{" + std::to_string(i) + "}" : sub(i)) << (tex ? " &= " : " = ")
        << sum(h_[i].terms, tex ? 4 : 0) << (tex ? nl : "\n");
    o << "  Q" << (tex ? " &= " : " = ") << "("
      << (model_.input() == Input::acceleration ? "F" : F);
    for (int i = 1; i <= n_; ++i) o << ", 0";
    o << ")" << (tex ? "^{T}" : "ᵀ") << (tex ? nl : "\n");
    if (tex) o << "\\end{align*}\n";
    if (ddx_known) {
      const std::string x = model_.input() == Input::acceleration ? "u" : "F/m";
      if (tex)
        o << "Known cart acceleration $\\ddot{x} = " << (x == "u" ? "u" : "F/m")
          << "$: the rows $1..n$ are solved for $\\ddot\\theta$.\n";
      else
        o << "Known cart acceleration ẍ = " << x << ": rows 1…n are solved for θ̈.\n";
    }
    if (tex && opt_.standalone) o << "\\end{document}\n";
    std::string out = o.str();
    if (tex) {
      // LaTeX math in the headings and text.
      auto replace = [&](const std::string& a, const std::string& b) {
        for (std::size_t p = out.find(a); p != std::string::npos; p = out.find(a, p + b.size()))
          out.replace(p, a.size(), b);
      };
      replace("Matrix form M(q) q̈ + h(q, q̇) = Q",
              "Matrix form $M(q)\\,\\ddot q + h(q, \\dot q) = Q$");
      replace("Euler–Lagrange", "Euler--Lagrange");
    }
    return out;
  }

  // ---- code -------------------------------------------------------------------------------

  /// Symbolic code: the lumped constants as locals computed from the parameters.
  std::vector<std::string> locals() const {
    std::vector<std::string> r;
    if (!opt_.symbolic) return r;
    for (const Sym& s : lumped_order_)
      r.push_back(s.base + (s.index >= 0 ? std::to_string(s.index) : "") + " = " +
                  formula(formulas_.at(s)));
    return r;
  }
  std::string primitive_id(const Sym& s) const {
    return s.base + (s.index >= 0 ? std::to_string(s.index) : "");
  }

  std::string c_header() const {
    const int nv = n_ + 1;
    const std::string& f = opt_.name;
    std::ostringstream o;
    o << "/* Generated by ipend equations: the motion equations M(q) qdd + h(q, qdot) = Q of a\n"
         "   cart with "
      << n_ << " link(s). M is row-major (" << nv << " x " << nv
      << "); qdd solves them for the input u. */\n";
    std::string guard = f;
    for (char& ch : guard) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
    o << "#ifndef " << guard << "_H\n#define " << guard << "_H\n\n#include <math.h>\n\n";
    std::string pargs;
    if (opt_.symbolic) {
      o << "typedef struct {\n";
      for (const auto& pv : primitives_) o << "  double " << primitive_id(pv.first) << ";\n";
      o << "} " << f << "_params;\n\n";
      o << "/* The model's values. */\nstatic inline " << f << "_params " << f
        << "_default_params(void) {\n  " << f << "_params p;\n";
      for (const auto& [s, v] : primitives_)
        o << "  p." << primitive_id(s) << " = " << number(v) << ";\n";
      o << "  return p;\n}\n\n";
      pargs = "const " + f + "_params* p, ";
    }
    o << "static inline void " << f << "(const double q[], const double qdot[], double u, " << pargs
      << "double M[], double h[], double qdd[]) {\n";
    o << "  double A[" << nv << "][" << nv + 1 << "];\n  int i, j, k, K, o;\n";
    o << "  (void)q;\n  (void)qdot;\n";
    for (const std::string& l : locals()) o << "  const double " << l << ";\n";
    if (factored_) {
      for (int i = 0; i <= n_; ++i)
        for (int k = 0; k <= n_; ++k)
          o << "  M[" << i * nv + k << "] = " << sum(P_[i][k].terms) << ";\n";
      for (int i = 0; i <= n_; ++i) o << "  h[" << i << "] = " << sum(G_[i].terms) << ";\n";
      const std::string N = std::to_string(nv), s = model_.sign() > 0 ? "1.0" : "-1.0";
      o << "  /* M = E^T P E, h = E^T G (E = diag(1, s L), L the lower triangle of ones). */\n"
        << "  for (j = 0; j < " << N << "; ++j)\n    for (k = " << N << " - 2; k >= 1; --k) M[j * "
        << N << " + k] += M[j * " << N << " + k + 1];\n"
        << "  for (k = 0; k < " << N << "; ++k)\n    for (j = " << N << " - 2; j >= 1; --j) M[j * "
        << N << " + k] += M[(j + 1) * " << N << " + k];\n"
        << "  for (j = " << N << " - 2; j >= 1; --j) h[j] += h[j + 1];\n"
        << "  for (k = 1; k < " << N << "; ++k) {\n    M[k] *= " << s << ";\n    M[k * " << N
        << "] *= " << s << ";\n    h[k] *= " << s << ";\n  }\n";
      if (model_.simplified())
        o << "  for (k = 1; k < " << N << "; ++k) M[k] = 0.0;\n  h[0] = 0.0;\n";
    } else {
      for (int i = 0; i <= n_; ++i)
        for (int k = 0; k <= n_; ++k)
          o << "  M[" << i * nv + k << "] = " << sum(M_[i][k].terms) << ";\n";
      for (int i = 0; i <= n_; ++i) o << "  h[" << i << "] = " << sum(h_[i].terms) << ";\n";
    }
    if (!known_xdd()) {
      o << "  K = " << nv << ";\n  o = 0;\n";
      o << "  for (i = 0; i < K; ++i) {\n    for (j = 0; j < K; ++j) A[i][j] = M[i * " << nv
        << " + j];\n    A[i][K] = (i == 0 ? u : 0.0) - h[i];\n  }\n";
    } else {
      o << "  qdd[0] = " << (model_.input() == Input::acceleration ? "u" : "u / M[0]") << ";\n";
      o << "  K = " << n_ << ";\n  o = 1;\n";
      o << "  for (i = 0; i < K; ++i) {\n    for (j = 0; j < K; ++j) A[i][j] = M[(i + 1) * " << nv
        << " + j + 1];\n    A[i][K] = -h[i + 1] - M[(i + 1) * " << nv << "] * qdd[0];\n  }\n";
    }
    o << "  /* Gaussian elimination with partial pivoting. */\n"
         "  for (k = 0; k < K; ++k) {\n"
         "    int r = k;\n"
         "    for (i = k + 1; i < K; ++i) if (fabs(A[i][k]) > fabs(A[r][k])) r = i;\n"
         "    for (j = k; j <= K; ++j) { double t = A[k][j]; A[k][j] = A[r][j]; A[r][j] = t; }\n"
         "    for (i = k + 1; i < K; ++i) {\n"
         "      double f = A[i][k] / A[k][k];\n"
         "      for (j = k; j <= K; ++j) A[i][j] -= f * A[k][j];\n"
         "    }\n"
         "  }\n"
         "  for (i = K - 1; i >= 0; --i) {\n"
         "    double s = A[i][K];\n"
         "    for (j = i + 1; j < K; ++j) s -= A[i][j] * qdd[j + o];\n"
         "    qdd[i + o] = s / A[i][i];\n"
         "  }\n"
         "}\n\n#endif\n";
    return o.str();
  }

  std::string python() const {
    const int nv = n_ + 1;
    std::ostringstream o;
    o << "\"\"\"Generated by ipend equations: M(q) qdd + h(q, qdot) = Q for a cart with " << n_
      << " link(s).\"\"\"\nimport math\n\n";
    if (opt_.symbolic) {
      o << "PARAMS = {\n";
      for (const auto& [s, v] : primitives_)
        o << "    '" << primitive_id(s) << "': " << number(v) << ",\n";
      o << "}\n\n";
    }
    o << "\n\ndef _solve(A, b):\n"
         "    K = len(b)\n"
         "    A = [row[:] + [b[i]] for i, row in enumerate(A)]\n"
         "    for k in range(K):\n"
         "        r = max(range(k, K), key=lambda i: abs(A[i][k]))\n"
         "        A[k], A[r] = A[r], A[k]\n"
         "        for i in range(k + 1, K):\n"
         "            f = A[i][k] / A[k][k]\n"
         "            for j in range(k, K + 1):\n"
         "                A[i][j] -= f * A[k][j]\n"
         "    x = [0.0] * K\n"
         "    for i in range(K - 1, -1, -1):\n"
         "        s = A[i][K]\n"
         "        for j in range(i + 1, K):\n"
         "            s -= A[i][j] * x[j]\n"
         "        x[i] = s / A[i][i]\n"
         "    return x\n\n\n";
    o << "def dynamics(q, qdot, u" << (opt_.symbolic ? ", p=PARAMS" : "") << "):\n";
    o << "    \"\"\"(M, h, qdd) at q, qdot for the input u; M a list of rows.\"\"\"\n";
    for (const std::string& l : locals()) o << "    " << l << "\n";
    o << "    M = [[0.0] * " << nv << " for _ in range(" << nv << ")]\n";
    const auto& Me = factored_ ? P_ : M_;
    const auto& he = factored_ ? G_ : h_;
    for (int i = 0; i <= n_; ++i)
      for (int k = 0; k <= n_; ++k)
        o << "    M[" << i << "][" << k << "] = " << sum(Me[i][k].terms) << "\n";
    o << "    h = [0.0] * " << nv << "\n";
    for (int i = 0; i <= n_; ++i) o << "    h[" << i << "] = " << sum(he[i].terms) << "\n";
    if (factored_) {
      const std::string N = std::to_string(nv), s = model_.sign() > 0 ? "1.0" : "-1.0";
      o << "    # M = E^T P E, h = E^T G (E = diag(1, s L), L the lower triangle of ones).\n"
        << "    for j in range(" << N << "):\n        for k in range(" << N
        << " - 2, 0, -1):\n            M[j][k] += M[j][k + 1]\n"
        << "    for k in range(" << N << "):\n        for j in range(" << N
        << " - 2, 0, -1):\n            M[j][k] += M[j + 1][k]\n"
        << "    for j in range(" << N << " - 2, 0, -1):\n        h[j] += h[j + 1]\n"
        << "    for k in range(1, " << N << "):\n        M[0][k] *= " << s
        << "\n        M[k][0] *= " << s << "\n        h[k] *= " << s << "\n";
      if (model_.simplified())
        o << "    for k in range(1, " << N << "):\n        M[0][k] = 0.0\n    h[0] = 0.0\n";
    }
    if (!known_xdd()) {
      o << "    qdd = _solve(M, [(u if i == 0 else 0.0) - h[i] for i in range(" << nv << ")])\n";
    } else {
      o << "    xdd = " << (model_.input() == Input::acceleration ? "u" : "u / M[0][0]") << "\n";
      o << "    qdd = [xdd] + _solve([row[1:] for row in M[1:]], [-h[i] - M[i][0] * xdd for i in "
           "range(1, "
        << nv << ")])\n";
    }
    o << "    return M, h, qdd\n";
    return o.str();
  }

  std::string octave() const {
    const int nv = n_ + 1;
    const std::string& f = opt_.name;
    std::ostringstream o;
    o << "function [M, h, qdd] = " << f << "(q, qdot, u" << (opt_.symbolic ? ", p" : "") << ")\n";
    o << "  % Generated by ipend equations: M(q) qdd + h(q, qdot) = Q for a cart with " << n_
      << " link(s).\n";
    if (opt_.symbolic) o << "  if nargin < 4\n    p = " << f << "_params();\n  end\n";
    for (const std::string& l : locals()) o << "  " << l << ";\n";
    o << "  M = zeros(" << nv << ", " << nv << ");\n";
    const auto& Me = factored_ ? P_ : M_;
    const auto& he = factored_ ? G_ : h_;
    for (int i = 0; i <= n_; ++i)
      for (int k = 0; k <= n_; ++k)
        o << "  M(" << i + 1 << ", " << k + 1 << ") = " << sum(Me[i][k].terms) << ";\n";
    o << "  h = zeros(" << nv << ", 1);\n";
    for (int i = 0; i <= n_; ++i) o << "  h(" << i + 1 << ") = " << sum(he[i].terms) << ";\n";
    if (factored_) {
      o << "  % M = E' P E, h = E' G (E = diag(1, s L), L the lower triangle of ones).\n"
        << "  E = blkdiag(1, " << (model_.sign() > 0 ? "" : "-") << "tril(ones(" << n_ << ")));\n"
        << "  M = E' * M * E;\n  h = E' * h;\n";
      if (model_.simplified()) o << "  M(1, 2:end) = 0;\n  h(1) = 0;\n";
    }
    if (!known_xdd()) {
      o << "  qdd = M \\ ([u; zeros(" << n_ << ", 1)] - h);\n";
    } else {
      o << "  xdd = " << (model_.input() == Input::acceleration ? "u" : "u / M(1, 1)") << ";\n";
      o << "  qdd = [xdd; M(2:end, 2:end) \\ (-h(2:end) - M(2:end, 1) * xdd)];\n";
    }
    o << "end\n";
    if (opt_.symbolic) {
      o << "\nfunction p = " << f << "_params()\n  % The model's values.\n";
      for (const auto& [s, v] : primitives_)
        o << "  p." << primitive_id(s) << " = " << number(v) << ";\n";
      o << "end\n";
    }
    return o.str();
  }
};

/// True for a C/Octave/Python identifier.
inline bool identifier(const std::string& s) {
  if (s.empty() || std::isdigit(static_cast<unsigned char>(s[0]))) return false;
  return std::all_of(s.begin(), s.end(), [](char ch) {
    return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_';
  });
}

}  // namespace detail::eq

/// The equations of motion of `model` as text in `options.format` (docs/EQUATIONS.md): one
/// Euler–Lagrange equation per coordinate, Σ_k M_ik q̈_k + h_i = Q_i, and the matrix form's entries
/// (text, latex), or code computing (M, h, q̈) at (q, q̇, u) (octave, c, python). Throws
/// InvalidArgument("name: ...") for a name that is not an identifier.
inline std::string equations(const Model<double>& model, const EquationOptions& options = {}) {
  if (!detail::eq::identifier(options.name))
    detail::fail("name", "must be an identifier (letters, digits, _), got '" +
                             detail::shown(options.name) + "'");
  return detail::eq::Generator(model, options).run();
}

}  // namespace ipend
