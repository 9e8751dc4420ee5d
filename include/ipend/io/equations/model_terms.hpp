// SPDX-License-Identifier: MIT
#pragma once

/// The model's equations of motion as terms (docs/EQUATIONS.md), what every printer of
/// ipend::equations prints: the parameters as symbols with their values and the lumped constants'
/// formulas, M_φ and h_φ of the Lagrangian in absolute link angles φ, and their map to the user's
/// coordinates q, M_q = Eᵀ M_φ E, h_q = Eᵀ h_φ, equal terms collected.

#include <algorithm>
#include <map>
#include <utility>
#include <vector>

#include "ipend/io/equations/terms.hpp"
#include "ipend/model/model.hpp"

namespace ipend::detail::eq {

/// True when the equations carry friction terms (δ₀, δ_j): every model but the simplified one.
inline bool has_friction_terms(const Model<double>& model) { return !model.simplified(); }

/// The parameters as symbols: the primitives with the model's values (in the order the code
/// formats declare them) and the lumped constants m, β_j, α_j as formulas over the primitives.
struct Parameters {
  std::vector<std::pair<Sym, double>> primitives;
  std::map<Sym, Formula> formulas;
  std::vector<Sym> lumped;  // the lumped constants in the order they are defined
};

/// The parameters of `model`: m = m₀ + Σ_i μ_i, β_j = m_j l_j + m_wj p_wj + L_j Σ_{i>j} μ_i and
/// α_j = J_j + m_j l_j² + J_wj + m_wj p_wj² + L_j² Σ_{i>j} μ_i, μ_i = m_i + m_wi, J_wj the weight's
/// shape formula.
inline Parameters parameters(const Model<double>& model) {
  const Description& d = model.description();
  const int n = model.links();
  Parameters p;
  auto& primitives = p.primitives;
  primitives.push_back({{"g", -1}, d.gravity});
  primitives.push_back({{"m", 0}, d.cart.mass});
  if (has_friction_terms(model)) primitives.push_back({{"delta", 0}, d.cart.damping});
  if (model.has_coulomb()) {
    primitives.push_back({{"coulomb", 0}, d.cart.coulomb});
    primitives.push_back({{"vc", -1}, d.coulomb_velocity});
  }
  Formula mtot{mono({{"m", 0}})};
  std::vector<Formula> mu(n + 1), first(n + 1), inertia(n + 1);
  for (int i = 1; i <= n; ++i) {
    const LinkSpec& l = d.links[i - 1];
    const WeightSpec& w = l.weight;
    const Sym m{"m", i}, L{"L", i}, c{"l", i}, J{"J", i};
    primitives.push_back({m, l.mass});
    primitives.push_back({L, l.length});
    primitives.push_back({c, l.com_or_default()});
    primitives.push_back({J, l.inertia_or_default()});
    if (has_friction_terms(model)) primitives.push_back({{"delta", i}, l.damping});
    if (model.has_coulomb()) primitives.push_back({{"coulomb", i}, l.coulomb});
    mu[i] = {mono({m})};
    first[i] = {mono({m, c})};
    inertia[i] = {mono({J}), mono({m, c, c})};
    if (model.has_weight(i)) {
      const Sym mw{"mw", i}, pw{"pw", i};
      primitives.push_back({mw, w.mass});
      primitives.push_back({pw, w.position.value_or(l.length)});
      mu[i].push_back(mono({mw}));
      first[i].push_back(mono({mw, pw}));
      const Sym r{"rw", i}, hh{"hw", i}, ri{"riw", i}, ro{"row", i}, Jw{"Jw", i};
      switch (w.shape) {
        case Shape::sphere:
          primitives.push_back({r, w.radius});
          inertia[i].push_back(mono({mw, r, r}, 2, 5));
          break;
        case Shape::cylinder:
          primitives.push_back({r, w.radius});
          if (w.axis == Axis::normal) {
            inertia[i].push_back(mono({mw, r, r}, 1, 2));
          } else {
            primitives.push_back({hh, w.height});
            inertia[i].push_back(mono({mw, r, r}, 1, 4));
            inertia[i].push_back(mono({mw, hh, hh}, 1, 12));
          }
          break;
        case Shape::ring:
          primitives.push_back({ri, w.inner_radius});
          primitives.push_back({ro, w.outer_radius});
          inertia[i].push_back(mono({mw, ri, ri}, 1, 2));
          inertia[i].push_back(mono({mw, ro, ro}, 1, 2));
          break;
        case Shape::custom:
          primitives.push_back({Jw, w.inertia});
          inertia[i].push_back(mono({Jw}));
          break;
        default:
          break;
      }
      inertia[i].push_back(mono({mw, pw, pw}));
    }
    for (const Monomial& x : mu[i]) mtot.push_back(x);
  }
  p.formulas[{"mtot", -1}] = mtot;
  p.lumped.push_back({"mtot", -1});
  for (int j = 1; j <= n; ++j) {
    const Sym L{"L", j};
    Formula beta = first[j], alpha = inertia[j];
    for (int i = j + 1; i <= n; ++i)
      for (Monomial x : mu[i]) {
        x.factors.insert(x.factors.begin(), L);
        beta.push_back(x);
        x.factors.insert(x.factors.begin(), L);
        alpha.push_back(x);
      }
    p.formulas[{"beta", j}] = beta;
    p.formulas[{"alpha", j}] = alpha;
    p.lumped.push_back({"beta", j});
    p.lumped.push_back({"alpha", j});
  }
  return p;
}

/// The link angles in the user's coordinates: φ_j = φ_ref + s a_j with a_j = θ_j (absolute angles)
/// or Σ_{k≤j} θ_k (relative), written as coefficients over q_0..q_n = (x, θ_1, …, θ_n).
class Coordinates {
 public:
  explicit Coordinates(const Model<double>& model)
      : n_(model.links()),
        s_(model.sign() > 0 ? 1 : -1),
        absolute_(model.uses_absolute_angles()),
        reference_(model.description().frame.reference) {}

  int links() const { return n_; }
  /// s, the frame's direction: φ̇_j = s ȧ_j.
  int sign() const { return s_; }
  /// a_j as coefficients over q (absolute angles θ_j, relative Σ_{k≤j} θ_k).
  std::vector<int> angle(int j) const {
    std::vector<int> a(n_ + 1, 0);
    for (int k = absolute_ ? j : 1; k <= j; ++k) a[k] = 1;
    return a;
  }
  /// q_i alone.
  std::vector<int> unit(int i) const {
    std::vector<int> e(n_ + 1, 0);
    e[i] = 1;
    return e;
  }
  /// a_j − a_k.
  std::vector<int> difference(int j, int k) const {
    std::vector<int> a = angle(j), b = angle(k);
    for (int i = 0; i <= n_; ++i) a[i] -= b[i];
    return a;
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
  /// cos φ_j (which = 1) or sin φ_j (which = 2) as sign · trig(a_j), the same for every link.
  std::pair<int, int> link_trig(int which) const {
    switch (reference_) {
      case Reference::top:
        return which == 1 ? std::make_pair(1, 1) : std::make_pair(s_, 2);
      case Reference::bottom:
        return which == 1 ? std::make_pair(-1, 1) : std::make_pair(-s_, 2);
      case Reference::right:
        return which == 1 ? std::make_pair(-s_, 2) : std::make_pair(1, 1);
      case Reference::left:
        return which == 1 ? std::make_pair(s_, 2) : std::make_pair(-1, 1);
    }
    return {1, 1};
  }
  /// The φ-coordinates that q_j moves, the non-zero rows of column j of E: 0 for the cart, j for
  /// absolute angles, j..n for relative ones.
  std::vector<int> moved_by(int j) const {
    if (j == 0) return {0};
    std::vector<int> r;
    for (int a = j; a <= (absolute_ ? j : n_); ++a) r.push_back(a);
    return r;
  }

 private:
  int n_, s_;
  bool absolute_;
  Reference reference_;
};

/// Sets t's trig factor to trig(arg), arg = a_j − a_k normalized (first non-zero coefficient
/// positive, sin changing sign).
inline void difference_trig(Term& t, int trig, std::vector<int> arg) {
  const auto first = std::find_if(arg.begin(), arg.end(), [](int x) { return x != 0; });
  if (first != arg.end() && *first < 0) {
    for (int& x : arg) x = -x;
    if (trig == 2) t.mult = -t.mult;
  }
  t.trig = trig;
  t.arg = std::move(arg);
}

/// L_min(j,k) β_max(j,k), the constant of M_φ,jk.
inline std::vector<Sym> pair_const(int j, int k) {
  return {{"L", std::min(j, k)}, {"beta", std::max(j, k)}};
}

/// M_φ and h_φ, entries over q.
struct PhiEquations {
  std::vector<std::vector<Sum>> M;
  std::vector<Sum> h;
};

/// M_φ and h_φ without friction: M_φ,00 = m, M_φ,0j = β_j cos φ_j, M_φ,jj = α_j,
/// M_φ,jk = L_min β_max cos(φ_j − φ_k), h_φ,0 = −Σ_j β_j sin φ_j φ̇_j² and
/// h_φ,j = Σ_{k≠j} L_min β_max sin(φ_j − φ_k) φ̇_k² − g β_j sin φ_j.
inline PhiEquations phi_equations(const Coordinates& q) {
  const int n = q.links(), nv = n + 1, s = q.sign();
  PhiEquations e{std::vector<std::vector<Sum>>(nv, std::vector<Sum>(nv)), std::vector<Sum>(nv)};
  auto& Mp = e.M;
  auto& hp = e.h;
  Mp[0][0].add(Term{1, {{"mtot", -1}}, 0, {}, 0, {}, -1});
  for (int j = 1; j <= n; ++j) {
    const auto [cs, cf] = q.link_trig(1);
    const auto [ss, sf] = q.link_trig(2);
    Term b{cs, {{"beta", j}}, cf, q.angle(j), 0, {}, -1};
    Mp[0][j].add(b);
    Mp[j][0].add(b);
    Mp[j][j].add(Term{1, {{"alpha", j}}, 0, {}, 0, {}, -1});
    for (int k = 1; k <= n; ++k) {
      if (k == j) continue;
      Term t{1, pair_const(j, k), 0, {}, 0, {}, -1};
      difference_trig(t, 1, q.difference(j, k));
      Mp[j][k].add(t);
      // α_jk sin(φ_j − φ_k) φ̇_k², sin(φ_j − φ_k) = s sin(a_j − a_k), φ̇_k² = ȧ_k².
      Term v{s, pair_const(j, k), 0, {}, 2, q.angle(k), -1};
      difference_trig(v, 2, q.difference(j, k));
      hp[j].add(v);
    }
    hp[0].add(Term{-ss, {{"beta", j}}, sf, q.angle(j), 2, q.angle(j), -1});
  }
  for (int j = 1; j <= n; ++j) {
    const auto [ss, sf] = q.link_trig(2);
    hp[j].add(Term{-ss, {{"g", -1}, {"beta", j}}, sf, q.angle(j), 0, {}, -1});
  }
  return e;
}

/// Adds the friction terms ∂D/∂φ̇ of D = Σ_j ½ δ_j ω_j² + c_j v_c ln cosh(ω_j / v_c) (ω_0 = ẋ) to
/// h_φ (none in the simplified model; the Coulomb terms only for a model with Coulomb friction):
/// with Q_j(ω) = δ_j ω + c_j tanh(ω / v_c), odd, and φ̇ = s ȧ, h_φ,0 += Q_0(ẋ) and
/// h_φ,j += s Q_j(ω_j) − s Q_{j+1}(ω_{j+1}) (relative friction, ω_j = ȧ_j − ȧ_{j−1}, no j = n + 1
/// term) or h_φ,j += s Q_j(ȧ_j) (absolute friction).
inline void add_friction_terms(const Model<double>& model, const Coordinates& q,
                               std::vector<Sum>& hp) {
  if (!has_friction_terms(model)) return;
  const int n = q.links(), s = q.sign();
  const auto law = [&](Sum& e, int mult, int j, const std::vector<int>& rate) {
    e.add(Term{mult, {{"delta", j}}, 0, {}, 1, rate, -1});
    if (model.has_coulomb()) e.add(Term{mult, {{"coulomb", j}}, 0, {}, 1, rate, -1, true});
  };
  law(hp[0], 1, 0, q.unit(0));
  for (int j = 1; j <= n; ++j) {
    if (model.absolute_friction()) {
      law(hp[j], s, j, q.angle(j));
    } else {
      law(hp[j], s, j, q.omega(j));
      if (j < n) law(hp[j], -s, j + 1, q.omega(j + 1));
    }
  }
}

/// The model's equations as terms: its parameters, and the entries printed, M_q and h_q, or with
/// `factored` P = M_φ and G = h_φ (M_q = Eᵀ P E, h_q = Eᵀ G left to the reader or the code).
/// Terms that collect to 0 are dropped, and with numbers those whose value is 0 (no friction,
/// g = 0).
class ModelTerms {
 public:
  ModelTerms(const Model<double>& model, bool symbolic, bool factored)
      : model_(model), symbolic_(symbolic), factored_(factored), parameters_(parameters(model)) {
    const Coordinates q(model);
    PhiEquations phi = phi_equations(q);
    add_friction_terms(model, q, phi.h);
    if (factored_) {
      M_ = std::move(phi.M);
      h_ = std::move(phi.h);
    } else {
      to_coordinates(q, phi);
    }
    for (auto& row : M_)
      for (Sum& e : row) prune(e);
    for (Sum& e : h_) prune(e);
  }

  const Model<double>& model() const { return model_; }
  int links() const { return model_.links(); }
  bool symbolic() const { return symbolic_; }
  /// P and G in φ instead of M and h in q (relative angles with many links).
  bool factored() const { return factored_; }
  /// s of φ̇ = s E θ̇, the frame's direction (±1).
  int sign() const { return model_.sign() > 0 ? 1 : -1; }
  bool simplified() const { return model_.simplified(); }
  /// The input u is ẍ, not the cart force F.
  bool acceleration_input() const { return model_.input() == Input::acceleration; }
  /// ẍ is known (F/m or the input u): the code solves only the link rows.
  bool known_xdd() const { return simplified() || acceleration_input(); }
  const Parameters& params() const { return parameters_; }
  /// M_ik, or P_ik when factored().
  const Sum& matrix(int i, int k) const { return M_[i][k]; }
  /// h_i, or G_i when factored().
  const Sum& bias(int i) const { return h_[i]; }

  /// Row i of the equations: Σ_k M_ik q̈_k + h_i (ẍ → u for the acceleration input).
  std::vector<Term> row(int i) const {
    std::vector<Term> r;
    for (int k = 0; k <= links(); ++k)
      for (Term t : M_[i][k].terms) {
        t.acc = (k == 0 && acceleration_input()) ? -2 : k;
        r.push_back(t);
      }
    for (const Term& t : h_[i].terms) r.push_back(t);
    return r;
  }

  /// The model's value of s.
  double value(const Sym& s) const {
    const int i = s.index;
    if (s.base == "g") return model_.gravity();
    if (s.base == "mtot") return model_.total_mass();
    if (s.base == "beta") return model_.beta()(i);
    if (s.base == "alpha") return model_.alpha()(i);
    if (s.base == "L") return model_.length()(i);
    if (s.base == "delta") return model_.damping()(i);
    for (const auto& [p, v] : parameters_.primitives)
      if (p == s) return v;
    return 0.0;
  }
  /// The term's number: mult · Π consts.
  double coefficient(const Term& t) const {
    double c = t.mult;
    for (const Sym& s : t.consts) c *= value(s);
    return c;
  }

 private:
  const Model<double>& model_;
  bool symbolic_, factored_;
  Parameters parameters_;
  std::vector<std::vector<Sum>> M_;
  std::vector<Sum> h_;

  /// M_q = Eᵀ M_φ E with φ̇ = s E θ̇ (the s cancels between links), h_q = s Eᵀ h_φ; the
  /// simplified model's cart row is then m ẍ = F.
  void to_coordinates(const Coordinates& q, const PhiEquations& phi) {
    const int n = q.links(), nv = n + 1, s = q.sign();
    M_.assign(nv, std::vector<Sum>(nv));
    h_.assign(nv, Sum{});
    for (int j = 0; j <= n; ++j) {
      for (int k = 0; k <= n; ++k) {
        const int sign = (j == 0) == (k == 0) ? 1 : s;
        for (int a : q.moved_by(j))
          for (int b : q.moved_by(k)) M_[j][k].add(phi.M[a][b], sign);
      }
      for (int a : q.moved_by(j)) h_[j].add(phi.h[a], j == 0 ? 1 : s);
    }
    if (model_.simplified()) {
      for (int k = 1; k <= n; ++k) M_[0][k] = Sum{};
      h_[0] = Sum{};
    }
  }
  /// Drops collected-out terms and, with numbers, terms whose value is 0.
  void prune(Sum& e) const {
    std::vector<Term> kept;
    for (const Term& t : e.terms)
      if (t.mult != 0 && (symbolic_ || coefficient(t) != 0.0)) kept.push_back(t);
    e.terms = kept;
    e.where.clear();
  }
};

}  // namespace ipend::detail::eq
