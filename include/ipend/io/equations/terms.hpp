// SPDX-License-Identifier: MIT
#pragma once

/// The term algebra of ipend::equations (docs/EQUATIONS.md): parameter symbols, the monomials of
/// the lumped constants' formulas, the terms of an entry of M or h (constants · trig · velocity ·
/// acceleration) and their sums with equal terms collected. It knows no model and no format.

#include <algorithm>
#include <cstddef>
#include <map>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace ipend::detail::eq {

/// A parameter symbol: primitive (g, m, L, l, J, delta, coulomb, vc, mw, pw, rw, hw, riw, row, Jw;
/// index i) or lumped (mtot, beta, alpha).
struct Sym {
  std::string base;
  int index = -1;
  bool operator<(const Sym& o) const { return base != o.base ? base < o.base : index < o.index; }
  bool operator==(const Sym& o) const { return base == o.base && index == o.index; }
  bool lumped() const { return base == "mtot" || base == "beta" || base == "alpha"; }
  /// The name in code: base and index ("beta2", "g").
  std::string id() const { return base + (index >= 0 ? std::to_string(index) : ""); }
};

/// num/den · Π factors.
struct Monomial {
  int num = 1, den = 1;
  std::vector<Sym> factors;
};
using Formula = std::vector<Monomial>;

/// mult · Π consts · trig(arg) · vel^vel_pow · acceleration, or with `coulomb` (vel_pow 1) the
/// velocity factor tanh(vel / v_c) of the Coulomb law.
struct Term {
  int mult = 1;
  std::vector<Sym> consts;
  int trig = 0;          // 0 none, 1 cos, 2 sin
  std::vector<int> arg;  // coefficients of q_0..q_n in the trig argument
  int vel_pow = 0;
  std::vector<int> vel;  // coefficients of q̇_0..q̇_n
  int acc = -1;          // q̈ index, −2 for the input u (ẍ = u), −1 none
  bool coulomb = false;  // the velocity factor is tanh(vel / v_c)
  std::string key() const {
    std::ostringstream k;
    for (const Sym& s : consts) k << s.base << s.index << '*';
    k << '|' << trig << ':';
    for (int a : arg) k << a << ',';
    k << '|' << vel_pow << ':';
    for (int a : vel) k << a << ',';
    k << '|' << acc;
    if (coulomb) k << "|tanh";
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

}  // namespace ipend::detail::eq
