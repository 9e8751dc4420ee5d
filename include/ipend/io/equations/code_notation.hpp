// SPDX-License-Identifier: MIT
#pragma once

/// What the code formats of ipend::equations (octave.hpp, c.hpp, python.hpp) write alike: the
/// operators, cos(…)/sin(…), q[i] and qdot[i], the parameters through `p`, and the lumped
/// constants of --symbolic as locals.

#include <string>
#include <vector>

#include "ipend/io/equations/model_terms.hpp"
#include "ipend/io/equations/terms.hpp"
#include "ipend/io/equations/writer.hpp"

namespace ipend::detail::eq {

/// Code: m1*l1*l1, qdot[1], cos(q[2] - q[1]), (2.0/5.0); a primitive parameter is read through
/// parameter() (p.m1, p->m1, p['m1']), a lumped one is the local of its name.
class CodeNotation : public Notation {
 public:
  bool code() const override { return true; }
  /// The primitive `id` read from the parameter argument p.
  virtual std::string parameter(const std::string& id) const = 0;
  std::string symbol(const Sym& s) const override {
    return s.lumped() ? s.id() : parameter(s.id());
  }
  std::string variable(int i, int order) const override {
    return std::string(names[order]) + "[" + std::to_string(i) + "]";
  }
  std::string fraction(int num, int den) const override {
    return "(" + std::to_string(num) + ".0/" + std::to_string(den) + ".0)";
  }
  std::string power(const std::string& x, int p) const override {
    std::string r = x;
    for (int k = 1; k < p; ++k) r = join(r, x);
    return r;
  }
  std::string trig(const std::string& f, const std::string& arg, bool) const override {
    return f + "(" + arg + ")";
  }

 protected:
  /// The arrays of q, q̇ and q̈.
  static constexpr const char* names[] = {"q", "qdot", "qdd"};
};

/// With --symbolic, the lumped constants as `name = formula` (the printer adds the declaration and
/// the end of the statement); none with numbers.
inline std::vector<std::string> locals(const ModelTerms& terms, const Writer& w) {
  std::vector<std::string> r;
  if (!terms.symbolic()) return r;
  for (const Sym& s : terms.params().lumped)
    r.push_back(s.id() + " = " + w.formula(terms.params().formulas.at(s)));
  return r;
}

}  // namespace ipend::detail::eq
