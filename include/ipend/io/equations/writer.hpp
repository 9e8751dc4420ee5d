// SPDX-License-Identifier: MIT
#pragma once

/// Terms as text for every format of ipend::equations: a Notation says how one format writes a
/// symbol, a number, a coordinate, a power or a trig factor; the Writer puts the terms and sums of
/// a ModelTerms together with it. The printers (document.hpp, octave.hpp, c.hpp, python.hpp) lay
/// out the rest.

#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <string>
#include <vector>

#include "ipend/core/check.hpp"
#include "ipend/io/equations/model_terms.hpp"
#include "ipend/io/equations/terms.hpp"

namespace ipend::detail::eq {

/// How one output format writes the pieces of a term.
class Notation {
 public:
  virtual ~Notation() = default;
  /// Code (Octave, C, Python): products with '*', lumped constants as locals, never written out
  /// in place, and the trig factor before the velocity factor.
  virtual bool code() const = 0;
  virtual std::string number(double x) const { return format_number(x); }
  virtual std::string symbol(const Sym& s) const = 0;
  /// q_i (order 0), q̇_i (1) or q̈_i (2).
  virtual std::string variable(int i, int order) const = 0;
  /// The factor num/den of a monomial.
  virtual std::string fraction(int num, int den) const = 0;
  /// x^p, p ≥ 2.
  virtual std::string power(const std::string& x, int p) const = 0;
  /// f(arg), f "cos", "sin" or "tanh" (the Coulomb law); `several` when arg has more than one
  /// term (always for tanh: its argument is a quotient).
  virtual std::string trig(const std::string& f, const std::string& arg, bool several) const = 0;
  virtual std::string minus() const { return "-"; }
  /// An empty sum.
  virtual std::string zero() const { return "0"; }
  /// Terms on one line of a long sum (0: no breaks), and what breaks the line.
  virtual int terms_per_line() const { return 0; }
  virtual std::string line_break() const { return ""; }

  /// a · b, either may be empty.
  std::string join(const std::string& a, const std::string& b) const {
    if (a.empty()) return b;
    if (b.empty()) return a;
    return a + (code() ? "*" : " ") + b;
  }
};

/// The terms and formulas of `terms` as text in `notation`.
class Writer {
 public:
  Writer(const ModelTerms& terms, const Notation& notation) : terms_(terms), notation_(notation) {}

  std::string formula(const Formula& f) const {
    std::string r;
    for (const Monomial& m : f) {
      if (!r.empty()) r += " + ";
      std::string c;
      if (m.num != 1 || m.den != 1) c = notation_.fraction(m.num, m.den);
      r += notation_.join(c, product(m.factors));
    }
    return r;
  }
  /// Π factors, repeated ones as powers.
  std::string product(const std::vector<Sym>& f) const {
    std::string r;
    for (std::size_t i = 0; i < f.size();) {
      std::size_t k = i;
      while (k < f.size() && f[k] == f[i]) ++k;
      const int pw = static_cast<int>(k - i);
      const std::string x = notation_.symbol(f[i]);
      r = notation_.join(r, pw > 1 ? notation_.power(x, pw) : x);
      i = k;
    }
    return r;
  }
  /// The terms' sum, the line broken after every Notation::terms_per_line() terms.
  std::string sum(const std::vector<Term>& terms) const {
    const int per_line = notation_.terms_per_line();
    std::string r;
    int count = 0;
    for (const Term& t : terms) {
      bool neg = false;
      const std::string x = term(t, neg);
      if (per_line > 0 && count > 0 && count % per_line == 0) r += notation_.line_break();
      ++count;
      if (r.empty())
        r = neg ? notation_.minus() + x : x;
      else
        r += (neg ? " " + notation_.minus() + " " : std::string(" + ")) + x;
    }
    return r.empty() ? notation_.zero() : r;
  }
  /// A lumped constant written as its formula in text/LaTeX when it is short (≤ 2 monomials).
  bool inlined(const Sym& s) const {
    return terms_.symbolic() && !notation_.code() && s.lumped() &&
           terms_.params().formulas.at(s).size() <= 2;
  }

 private:
  const ModelTerms& terms_;
  const Notation& notation_;

  /// Σ c_i var_i: positive coefficients first ("θ̇₂ − θ̇₁"); `several` when more than one.
  std::string combination(const std::vector<int>& c, int order, bool& several) const {
    std::string r;
    int count = 0;
    for (int pass = 0; pass < 2; ++pass)
      for (std::size_t i = 0; i < c.size(); ++i) {
        if (c[i] == 0 || (pass == 0) != (c[i] > 0)) continue;
        const bool neg = c[i] < 0;
        std::string x = notation_.variable(static_cast<int>(i), order);
        if (std::abs(c[i]) != 1) x = notation_.join(std::to_string(std::abs(c[i])), x);
        if (r.empty())
          r = neg ? notation_.minus() + x : x;
        else
          r += (neg ? " " + notation_.minus() + " " : std::string(" + ")) + x;
        ++count;
      }
    several = count > 1;
    return r;
  }
  std::string trig(const Term& t) const {
    if (t.trig == 0) return "";
    bool several = false;
    const std::string a = combination(t.arg, 0, several);
    return notation_.trig(t.trig == 1 ? "cos" : "sin", a, several);
  }
  std::string velocity(const Term& t) const {
    if (t.vel_pow == 0) return "";
    bool several = false;
    const std::string v = combination(t.vel, 1, several);
    const std::string base = several ? "(" + v + ")" : v;
    if (t.coulomb) {
      const Sym vc{"vc", -1};
      const std::string scale =
          terms_.symbolic() ? notation_.symbol(vc) : notation_.number(terms_.value(vc));
      return notation_.trig("tanh", base + "/" + scale, true);
    }
    return t.vel_pow == 1 ? base : notation_.power(base, 2);
  }
  /// |term| without its sign, and the sign.
  std::string term(const Term& t, bool& negative) const {
    std::string c;
    if (terms_.symbolic()) {
      negative = t.mult < 0;
      if (std::abs(t.mult) != 1) c = std::to_string(std::abs(t.mult));
      for (const Sym& s : t.consts) {
        if (inlined(s)) {
          const Formula& f = terms_.params().formulas.at(s);
          std::string x = formula(f);
          if (f.size() > 1 &&
              (t.consts.size() > 1 || !c.empty() || t.trig || t.vel_pow || t.acc != -1))
            x = "(" + x + ")";
          c = notation_.join(c, x);
        } else {
          c = notation_.join(c, product({s}));
        }
      }
    } else {
      const double k = terms_.coefficient(t);
      negative = k < 0;
      const double a = std::abs(k);
      if (a != 1.0 || (!t.trig && !t.vel_pow && t.acc == -1)) c = notation_.number(a);
    }
    const std::string v = velocity(t), tr = trig(t);
    std::string r = notation_.code() ? notation_.join(notation_.join(c, tr), v)
                                     : notation_.join(notation_.join(c, v), tr);
    if (t.acc == -2) r = notation_.join(r, "u");
    if (t.acc >= 0) r = notation_.join(r, notation_.variable(t.acc, 2));
    if (r.empty()) r = "1";
    return r;
  }
};

}  // namespace ipend::detail::eq
