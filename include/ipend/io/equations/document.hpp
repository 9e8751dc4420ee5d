// SPDX-License-Identifier: MIT
#pragma once

/// The text and LaTeX formats of ipend::equations: one document layout (the model line, the
/// lumped constants under "where", the Euler–Lagrange rows, the matrix form's entries) in two
/// notations, Unicode text and LaTeX math (an align* fragment or a standalone article).

#include <cstdlib>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "ipend/core/check.hpp"
#include "ipend/io/equations/model_terms.hpp"
#include "ipend/io/equations/terms.hpp"
#include "ipend/io/equations/writer.hpp"
#include "ipend/model/description.hpp"

namespace ipend::detail::eq {

/// i in Unicode subscript digits ("₁₂").
inline std::string subscript(int i) {
  static const char* digits[] = {"₀", "₁", "₂", "₃", "₄", "₅", "₆", "₇", "₈", "₉"};
  std::string r;
  for (char ch : std::to_string(i)) r += digits[ch - '0'];
  return r;
}

/// The name of a symbol's base in Unicode text, or with `tex` in LaTeX, where the index follows
/// an open brace or a w (m_{1}, m_{w1}) and a name without either takes none (g, m).
inline const std::string& document_name(const std::string& base, bool tex) {
  static const std::map<std::string, std::string> text = {
      {"g", "g"},    {"m", "m"},     {"L", "L"},       {"l", "l"},
      {"J", "J"},    {"delta", "δ"}, {"mw", "m_w"},    {"pw", "p_w"},
      {"rw", "r_w"}, {"hw", "h_w"},  {"riw", "r_i,w"}, {"row", "r_o,w"},
      {"Jw", "J_w"}, {"mtot", "m"},  {"beta", "β"},    {"alpha", "α"},
      {"coulomb", "c"}, {"vc", "v_c"}};
  static const std::map<std::string, std::string> latex = {
      {"g", "g"},     {"m", "m_{"},           {"L", "L_{"},         {"l", "l_{"},
      {"J", "J_{"},   {"delta", "\\delta_{"}, {"mw", "m_{w"},       {"pw", "p_{w"},
      {"rw", "r_{w"}, {"hw", "h_{w"},         {"riw", "r_{i,w"},    {"row", "r_{o,w"},
      {"Jw", "J_{w"}, {"mtot", "m"},          {"beta", "\\beta_{"}, {"alpha", "\\alpha_{"},
      {"coulomb", "c_{"}, {"vc", "v_{c}"}};
  return (tex ? latex : text).at(base);
}

/// Unicode text: m₁ l₁², θ̇₁, cos(θ₂ − θ₁), 2/5.
class TextNotation final : public Notation {
 public:
  bool code() const override { return false; }
  std::string symbol(const Sym& s) const override {
    return document_name(s.base, false) + (s.index >= 0 ? subscript(s.index) : "");
  }
  std::string variable(int i, int order) const override {
    const char* dots[] = {"", "\u0307", "\u0308"};
    if (i == 0) return order == 0 ? "x" : order == 1 ? "ẋ" : "ẍ";
    return std::string("θ") + dots[order] + subscript(i);
  }
  std::string fraction(int num, int den) const override {
    return std::to_string(num) + "/" + std::to_string(den);
  }
  std::string power(const std::string& x, int p) const override {
    return x + (p == 2 ? "²" : "^" + std::to_string(p));
  }
  std::string trig(const std::string& f, const std::string& arg, bool several) const override {
    return f + (several ? "(" + arg + ")" : " " + arg);
  }
  std::string minus() const override { return "−"; }
};

/// LaTeX math: m_{1} l_{1}^{2}, \dot{\theta}_{1}, \cos(\theta_{2} - \theta_{1}), \tfrac{2}{5};
/// long sums break after four terms.
class LatexNotation final : public Notation {
 public:
  bool code() const override { return false; }
  std::string number(double x) const override {
    std::string t = format_number(x);
    const std::size_t e = t.find('e');
    if (e != std::string::npos)
      t = t.substr(0, e) + " \\cdot 10^{" + std::to_string(std::atoi(t.c_str() + e + 1)) + "}";
    return t;
  }
  std::string symbol(const Sym& s) const override {
    const std::string& b = document_name(s.base, true);
    const std::string i = s.index >= 0 ? std::to_string(s.index) : "";
    return b.back() == '{' || b.back() == 'w' ? b + i + "}" : b;
  }
  std::string variable(int i, int order) const override {
    const char* dots[] = {"", "\\dot", "\\ddot"};
    if (i == 0) return std::string(dots[order]) + (order ? "{x}" : "x");
    return std::string(dots[order]) + "{\\theta}_{" + std::to_string(i) + "}";
  }
  std::string fraction(int num, int den) const override {
    return "\\tfrac{" + std::to_string(num) + "}{" + std::to_string(den) + "}";
  }
  std::string power(const std::string& x, int p) const override {
    return x + "^{" + std::to_string(p) + "}";
  }
  std::string trig(const std::string& f, const std::string& arg, bool several) const override {
    return "\\" + f + (several ? "(" + arg + ")" : " " + arg);
  }
  int terms_per_line() const override { return 4; }
  std::string line_break() const override { return " \\\\\n  &\\qquad"; }
};

/// The document in `notation` (`tex`: LaTeX, a complete article with `standalone`); the
/// Euler–Lagrange rows only when `written_out`.
inline std::string document(const ModelTerms& terms, const Notation& notation, bool tex,
                            bool standalone, bool written_out) {
  const Writer w(terms, notation);
  const Description& d = terms.model().description();
  const int n = terms.links();
  std::ostringstream o;
  const std::string nl = tex ? " \\\\\n" : "\n", eq = tex ? " &= " : " = ";
  auto index = [&](int i) { return tex ? "_{" + std::to_string(i) + "}" : subscript(i); };
  auto index2 = [&](int i, int k) {
    return tex ? "_{" + std::to_string(i) + std::to_string(k) + "}" : subscript(i) + subscript(k);
  };
  auto header = [&](const std::string& title) {
    if (tex)
      o << "\\paragraph{" << title << "}\n";
    else
      o << title << ":\n";
  };
  if (tex && standalone)
    o << "\\documentclass{article}\n\\usepackage{amsmath}\n\\usepackage[margin=2cm]{geometry}"
         "\n\\allowdisplaybreaks\n"
         "\\begin{document}\n";
  const std::string what = "n = " + std::to_string(n) + ", frame " + to_string(d.frame.reference) +
                           "/" + to_string(d.frame.direction) + ", " + to_string(d.angles) +
                           " angles, " + to_string(d.friction) + " friction, input " +
                           to_string(d.input) + (d.simplified ? ", simplified model" : "");
  if (tex)
    o << "% ipend equations: " << what << "\n";
  else
    o << "Equations of motion (" << what << ")\n";
  if (terms.symbolic()) {
    std::vector<Sym> defs;
    for (const Sym& s : terms.params().lumped)
      if (!w.inlined(s)) defs.push_back(s);
    if (!defs.empty()) {
      header("where");
      if (tex) o << "\\begin{align*}\n";
      for (const Sym& s : defs)
        o << "  " << w.product({s}) << eq << w.formula(terms.params().formulas.at(s)) << nl;
      if (tex) o << "\\end{align*}\n";
    }
  }
  if (terms.factored()) {
    o << (tex ? "With the absolute link angles $\\varphi_j$ and\n"
                "$E = \\mathrm{diag}(1, s L)$, $L$ the lower triangle of ones, $s = "
              : "With the absolute link angles φ_j and E = diag(1, s L), L the lower triangle "
                "of ones, s = ")
      << (terms.sign() > 0 ? "1" : "-1")
      << (tex ? "$: $M = E^{T} P E$, $h = E^{T} G$" : ": M = Eᵀ P E, h = Eᵀ G")
      << (terms.simplified() ? (tex ? ", then $M_{0k} = 0$ ($k \\ge 1$), $h_{0} = 0$"
                                    : ", then M₀ₖ = 0 (k ≥ 1), h₀ = 0")
                             : "")
      << ".\n";
    if (tex) o << "\\begin{align*}\n";
    for (int i = 0; i <= n; ++i)
      for (int k = 0; k <= n; ++k)
        o << "  P" << index2(i, k) << eq << w.sum(terms.matrix(i, k).terms) << nl;
    for (int i = 0; i <= n; ++i) o << "  G" << index(i) << eq << w.sum(terms.bias(i).terms) << nl;
    if (tex) o << "\\end{align*}\n";
    if (tex && standalone) o << "\\end{document}\n";
    return o.str();
  }
  if (written_out) {
    header("Euler–Lagrange equations");
    if (tex) o << "\\begin{align*}\n";
    for (int i = 0; i <= n; ++i) {
      std::string lhs, rhs;
      if (i == 0 && terms.acceleration_input()) {
        lhs = notation.variable(0, 2);
        rhs = "u";
      } else {
        lhs = w.sum(terms.row(i));
        rhs = i == 0 ? "F" : "0";
      }
      o << (tex ? "  & " : "  ") << lhs << " = " << rhs << nl;
    }
    if (tex) o << "\\end{align*}\n";
  }
  header("Matrix form M(q) q̈ + h(q, q̇) = Q");
  if (tex) o << "\\begin{align*}\n";
  for (int i = 0; i <= n; ++i)
    for (int k = 0; k <= n; ++k)
      o << "  M" << index2(i, k) << eq << w.sum(terms.matrix(i, k).terms) << nl;
  for (int i = 0; i <= n; ++i) o << "  h" << index(i) << eq << w.sum(terms.bias(i).terms) << nl;
  o << "  Q" << eq << "(F";
  for (int i = 1; i <= n; ++i) o << ", 0";
  o << ")" << (tex ? "^{T}" : "ᵀ") << nl;
  if (tex) o << "\\end{align*}\n";
  if (terms.known_xdd()) {
    const std::string x = terms.acceleration_input() ? "u" : "F/m";
    if (tex)
      o << "Known cart acceleration $\\ddot{x} = " << x
        << "$: the rows $1..n$ are solved for $\\ddot\\theta$.\n";
    else
      o << "Known cart acceleration ẍ = " << x << ": rows 1…n are solved for θ̈.\n";
  }
  if (tex && standalone) o << "\\end{document}\n";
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

/// The text format: the document in Unicode text.
inline std::string text_document(const ModelTerms& terms, bool written_out) {
  return document(terms, TextNotation{}, false, false, written_out);
}

/// The LaTeX format: an align* fragment, or with `standalone` a complete article.
inline std::string latex_document(const ModelTerms& terms, bool standalone, bool written_out) {
  return document(terms, LatexNotation{}, true, standalone, written_out);
}

}  // namespace ipend::detail::eq
