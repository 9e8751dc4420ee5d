// SPDX-License-Identifier: MIT
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <type_traits>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/StdVector>

#include "ipend/core/check.hpp"
#include "ipend/model/description.hpp"
#include "ipend/core/spatial.hpp"
#include "ipend/core/trig.hpp"

namespace ipend {

/// Sizes for a model of N links (N = Eigen::Dynamic: chosen at run time).
template <int N>
struct Sizes {
  static_assert(N == Eigen::Dynamic || N >= 1, "a model needs at least one link");
  /// Generalized coordinates q = (x, θ_1, …, θ_n): n + 1; also the number of bodies (cart first).
  static constexpr int NV = N == Eigen::Dynamic ? Eigen::Dynamic : N + 1;
};

/// The most links a Model takes. Its Data holds dense (n+1)×(n+1) matrices (M, the links' block,
/// the derivative Jacobians): `ipend eval` peaks at 257 MB for 2000 links and 1.6 GB for 5000
/// (about 64 (n+1)² bytes; docs/CLI.md, "Model size").
inline constexpr int max_model_links = 5000;

/// The immutable model: a validated Description turned into the canonical chain's parameters.
///
/// Internally the chain uses joint angles ψ (ψ_1 = φ_1, ψ_i = φ_i − φ_{i−1}, clockwise), so the
/// algorithms are the textbook tree algorithms; the user's coordinates q (docs/MODEL.md §2, any frame,
/// absolute or relative angles) are an affine map ψ = ψ_ref + T q, T constant, applied on the way
/// in and out (M_q = Tᵀ M_ψ T, h_q = Tᵀ h_ψ).
template <typename Scalar_ = double, int N = Eigen::Dynamic>
class Model {
 public:
  using Scalar = Scalar_;
  static constexpr int Links = N;
  static constexpr int NV = Sizes<N>::NV;
  using VectorV = Eigen::Matrix<Scalar, NV, 1>;

  /// Validates d (throws InvalidArgument naming the field) and builds the model.
  explicit Model(const Description& d) : desc_(d) {
    validate(d);
    if (d.links.size() > static_cast<std::size_t>(max_model_links))
      detail::fail("links", "at most " + std::to_string(max_model_links) +
                                " links (Data holds dense (n+1)^2 matrices), got " +
                                std::to_string(d.links.size()));
    if (N != Eigen::Dynamic && static_cast<int>(d.links.size()) != N)
      detail::fail("links", "this Model is built for " + std::to_string(N) + " links, got " +
                                std::to_string(d.links.size()));
    n_ = static_cast<int>(d.links.size());
    const int nv = n_ + 1;
    mass_.resize(nv);
    com_.resize(nv);
    weight_position_.resize(nv);
    has_weight_.assign(nv, false);
    first_moment_.resize(nv);
    pivot_inertia_.resize(nv);
    length_.resize(nv);
    damping_.resize(nv);
    coulomb_.resize(nv);
    mass_(0) = Scalar(d.cart.mass);
    com_(0) = Scalar(0);
    weight_position_(0) = Scalar(0);
    first_moment_(0) = Scalar(0);
    pivot_inertia_(0) = Scalar(0);
    length_(0) = Scalar(0);
    damping_(0) = Scalar(d.simplified ? 0.0 : d.cart.damping);
    coulomb_(0) = Scalar(d.simplified ? 0.0 : d.cart.coulomb);
    has_coulomb_ = !d.simplified && has_coulomb_friction(d);
    double total = d.cart.mass;
    std::vector<double> body_mass(nv, 0.0), body_first(nv, 0.0), body_inertia(nv, 0.0);
    for (int i = 1; i <= n_; ++i) {
      const LinkSpec& l = d.links[i - 1];
      const double c = l.com_or_default();
      const double J = l.inertia_or_default();
      double m = l.mass, h = l.mass * c, Io = J + l.mass * c * c;
      const WeightSpec& w = l.weight;
      const double p = w.position.value_or(l.length);
      com_(i) = Scalar(c);
      weight_position_(i) = Scalar(p);
      if (w.shape != Shape::none && w.mass != 0.0) {
        has_weight_[i] = true;
        m += w.mass;
        h += w.mass * p;
        Io += weight_inertia(w) + w.mass * p * p;
      }
      total += m;
      body_mass[i] = m;
      body_first[i] = h;
      body_inertia[i] = Io;
      mass_(i) = Scalar(m);
      first_moment_(i) = Scalar(h);
      pivot_inertia_(i) = Scalar(Io);
      length_(i) = Scalar(l.length);
      damping_(i) = Scalar(d.simplified ? 0.0 : l.damping);
      coulomb_(i) = Scalar(d.simplified ? 0.0 : l.coulomb);
    }
    coulomb_velocity_ = Scalar(d.coulomb_velocity);
    total_mass_ = Scalar(total);
    // Lagrangian constants in absolute angles: β_j = h_j + L_j Σ_{i>j} m_i, α_j = Io_j + L_j²
    // Σ_{i>j} m_i.
    beta_.resize(nv);
    alpha_.resize(nv);
    beta_(0) = Scalar(0);
    alpha_(0) = Scalar(0);
    double outboard = 0.0, worst = 0.0;
    for (int j = n_; j >= 1; --j) {
      const double L = d.links[j - 1].length;
      beta_(j) = Scalar(body_first[j] + L * outboard);
      alpha_(j) = Scalar(body_inertia[j] + L * L * outboard);
      worst = std::max(worst, (body_inertia[j] + L * L * outboard) / body_inertia[j]);
      outboard += body_mass[j];
    }
    carried_inertia_ratio_ = Scalar(d.input == Input::acceleration || d.simplified
                                        ? worst
                                        : std::max(worst, total / d.cart.mass));
    gravity_ = Scalar(d.gravity);
    sign_ = Scalar(d.frame.direction == Direction::cw ? 1 : -1);
    quarter_ = quarter_turns(d.frame.reference);
    if (n_ <= 2) {
      ClosedFormConstants& k = closed_form_;
      k.inv_m = Scalar(1) / total_mass_;
      k.quarter = d.frame.direction == Direction::cw ? quarter_ : -quarter_;
      for (int j = 1; j <= n_; ++j) {
        k.sb[j] = sign_ * beta_(j);
        k.gb[j] = gravity_ * beta_(j);
        k.cb[j] = k.sb[j] * k.inv_m;
      }
      if (n_ == 2) k.a12 = length_(1) * beta_(2);
    }
  }

  /// Constants of closed_form_dynamics for n ≤ 2 (s = sign(), m = total_mass(), β = beta()):
  /// sb_j = s β_j, gb_j = g β_j, cb_j = s β_j / m, a12 = α_12 = L_1 β_2,
  /// quarter = s · quarter().
  /// Zero for n > 2.
  struct ClosedFormConstants {
    Scalar inv_m{0}, sb[3]{}, gb[3]{}, cb[3]{}, a12{0};
    int quarter = 0;
  };

  /// The same model with another scalar type (e.g. an autodiff scalar for derivatives).
  template <typename Other>
  Model<Other, N> cast() const {
    return Model<Other, N>(desc_);
  }

  const Description& description() const { return desc_; }
  int links() const { return n_; }
  /// Number of generalized coordinates, n + 1.
  int nv() const { return n_ + 1; }
  /// Body i (0 = cart, 1..n = links incl. weight): mass, first moment m·c along the link,
  /// inertia about its pivot, length (0 for the cart), damping (δ, 0 in the simplified model).
  const VectorV& mass() const { return mass_; }
  const VectorV& first_moment() const { return first_moment_; }
  const VectorV& pivot_inertia() const { return pivot_inertia_; }
  const VectorV& length() const { return length_; }
  const VectorV& damping() const { return damping_; }
  /// Joint j's Coulomb coefficient c_j (0 = the cart; 0 in the simplified model), the velocity
  /// v_c of the smooth law c_j tanh(ω_j / v_c) (model/friction.hpp), and whether any c_j ≠ 0
  /// (when none is, the friction kernels compute exactly the viscous law's operations).
  const VectorV& coulomb() const { return coulomb_; }
  const Scalar& coulomb_velocity() const { return coulomb_velocity_; }
  bool has_coulomb() const { return has_coulomb_; }
  /// Body i: CoG distance c_i of the bare link, and the weight's distance from the pivot.
  const VectorV& com() const { return com_; }
  const VectorV& weight_position() const { return weight_position_; }
  /// Whether link i carries a weight of non-zero mass (a zero mass is exactly no weight).
  bool has_weight(int i) const { return has_weight_[static_cast<std::size_t>(i)]; }
  /// Constants of the Lagrangian in absolute angles φ (body j = 1..n, index 0 unused):
  /// β_j = h_j + L_j Σ_{i>j} m_i and α_j = Io_j + L_j² Σ_{i>j} m_i, so that
  /// M_xφj = β_j cos φ_j, M_φjφj = α_j, M_φjφk = L_j β_k cos(φ_j − φ_k) (j < k), V = g Σ β_j cos
  /// φ_j.
  const VectorV& beta() const { return beta_; }
  const VectorV& alpha() const { return alpha_; }
  const ClosedFormConstants& closed_form_constants() const { return closed_form_; }
  /// What the bodies carry over what they are, fixed at construction:
  ///   max(M_00 / m0, max_j α_j / Io_j)   (with a known cart acceleration: max_j α_j / Io_j),
  /// α_j = Io_j + L_j² Σ_{k>j} m_k (link j moving the outer links with it) against its own inertia
  /// about its pivot, and the total mass against the cart's. The articulated inertia of the outer
  /// links is positive semidefinite, so every articulated pivot d_j ≥ Io_j and D_0 ≥ m0: the pivot
  /// terms of mass_matrix_condition_estimate never exceed this ratio (may_be_ill_conditioned).
  /// A large ratio says only that M(q) can be ill-conditioned: a light link between heavy bodies
  /// is so at some angles, or at none (a 1e12 kg cart under two light rods: the ratio is 4).
  const Scalar& carried_inertia_ratio() const { return carried_inertia_ratio_; }
  /// m0 + Σ m_i + Σ m_w.
  const Scalar& total_mass() const { return total_mass_; }
  const Scalar& gravity() const { return gravity_; }
  /// s = +1 for cw, −1 for ccw.
  const Scalar& sign() const { return sign_; }
  /// φ_ref in quarter turns (top 0, right 1, bottom 2, left −1).
  int quarter() const { return quarter_; }
  bool uses_absolute_angles() const { return desc_.angles == Angles::absolute; }
  [[deprecated("use uses_absolute_angles()")]] bool absolute_angles() const {
    return uses_absolute_angles();
  }
  bool absolute_friction() const { return desc_.friction == Friction::absolute; }
  bool simplified() const { return desc_.simplified; }
  Input input() const { return desc_.input; }

 private:
  Description desc_;
  int n_ = 0;
  VectorV mass_, com_, weight_position_, first_moment_, pivot_inertia_, length_, damping_, coulomb_,
      beta_, alpha_;
  std::vector<bool> has_weight_;
  bool has_coulomb_ = false;
  Scalar total_mass_{0}, gravity_{0}, sign_{1}, carried_inertia_ratio_{0}, coulomb_velocity_{0.01};
  ClosedFormConstants closed_form_;
  int quarter_ = 0;
};

/// Preallocated workspace for one Model: every algorithm writes here and returns a const
/// reference into it. Build once (this allocates for Eigen::Dynamic); calls do not allocate.
template <typename Scalar_ = double, int N = Eigen::Dynamic>
struct Data {
  using Scalar = Scalar_;
  static constexpr int NV = Sizes<N>::NV;
  using VectorV = Eigen::Matrix<Scalar, NV, 1>;
  using MatrixV = Eigen::Matrix<Scalar, NV, NV>;
  using VectorN = Eigen::Matrix<Scalar, N, 1>;
  using MatrixN = Eigen::Matrix<Scalar, N, N>;
  using Vec3 = spatial::Vec3<Scalar>;
  using Mat3 = spatial::Mat3<Scalar>;
  using Motions = Eigen::Matrix<Scalar, 3, NV>;
  using Mat3s =
      std::conditional_t<N == Eigen::Dynamic, std::vector<Mat3, Eigen::aligned_allocator<Mat3>>,
                         std::array<Mat3, (N == Eigen::Dynamic ? 1 : N + 1)>>;
  using Points = Eigen::Matrix<Scalar, 2, NV>;
  using LinkPoints = Eigen::Matrix<Scalar, 2, N>;
  /// [∂q̈/∂q ∂q̈/∂v ∂q̈/∂u] row by row, (n+1) × (2n+3) (derivatives.hpp's workspace).
  static constexpr int NZU = NV == Eigen::Dynamic ? Eigen::Dynamic : 2 * NV + 1;
  using DerivativeRows = Eigen::Matrix<Scalar, NV, NZU, Eigen::RowMajor>;
  /// Planar vectors per body, x in column 0 and y in column 1 (each contiguous).
  using LinkVectors = Eigen::Matrix<Scalar, NV, 2>;
  /// Row-major (n+1)², so that row i (the gradient of q̈_i or τ_i) is contiguous.
  using MatrixVR = Eigen::Matrix<Scalar, NV, NV, Eigen::RowMajor>;

  /// Per-link products of the Lagrangian form (lagrangian_form.hpp), index 0 unused:
  /// β_j (cos φ_j, sin φ_j) and L_j (cos φ_j, sin φ_j).
  struct LinkProducts {
    VectorV beta_cos, beta_sin, length_cos, length_sin;
  };
  /// Column terms of the inverse-dynamics derivatives (derivatives.hpp), per link k, with
  /// P_k = cos φ_k φ̈_k − sin φ_k φ̇_k², R_k = sin φ_k φ̈_k + cos φ_k φ̇_k²:
  /// L_k (P_k, R_k), β_k (P_k, R_k), L_k (2 cos φ_k φ̇_k, 2 sin φ_k φ̇_k), β_k (the same); for
  /// relative angles the L terms become their prefix sums Σ_{i<k} and the β terms their suffix
  /// sums Σ_{i≥k}.
  struct DerivativeTerms {
    VectorV length_p, length_r, beta_p, beta_r, length_cw, length_sw, beta_cw, beta_sw;
  };
  /// The articulated-body factorization of M_φ (the mass matrix in x and the absolute angles
  /// φ) at q, per link i (index 0 unused): 1/d_i with d_i = IA_i,00, (IA_i,01, IA_i,02),
  /// U_i/d_i = (IA_i,01, IA_i,02)/d_i, g_i = (IA_i,01, IA_i,02)·e_i, the shift e_i from the
  /// parent's pivot; cart_mass = IA_0,11 (the cart's articulated mass).
  struct ArticulatedFactor {
    VectorV inv_d, A01, A02, g, w1, w2, ex, ey;
    Scalar cart_mass{0};
  };

  explicit Data(const Model<Scalar, N>& model) : llt(model.nv()), llt_links(model.links()) {
    const int n = model.links(), nv = n + 1;
    cos_psi = VectorV::Ones(nv);
    sin_psi = VectorV::Zero(nv);
    dpsi = VectorV::Zero(nv);
    ddpsi = VectorV::Zero(nv);
    tau = VectorV::Zero(nv);
    cos_phi = VectorV::Ones(nv);
    sin_phi = VectorV::Zero(nv);
    v = Motions::Zero(3, nv);
    a = Motions::Zero(3, nv);
    f = Motions::Zero(3, nv);
    if constexpr (N == Eigen::Dynamic) IC.resize(nv);
    for (Mat3& m : IC) m.setZero();
    M = MatrixV::Zero(nv, nv);
    h = VectorV::Zero(nv);
    g = VectorV::Zero(nv);
    Q = VectorV::Zero(nv);
    qdd = VectorV::Zero(nv);
    rhs = VectorV::Zero(nv);
    work = VectorV::Zero(nv);
    Mlinks = MatrixN::Zero(n, n);
    rhs_links = VectorN::Zero(n);
    pivots = Points::Zero(2, nv);
    cogs = LinkPoints::Zero(2, n);
    weights = LinkPoints::Zero(2, n);
    phi = VectorN::Zero(n);
    phi_rate = VectorV::Zero(nv);
    phi_acc = VectorV::Zero(nv);
    for (VectorV* x :
         {&products.beta_cos, &products.beta_sin, &products.length_cos, &products.length_sin,
          &terms.length_p,    &terms.length_r,    &terms.beta_p,        &terms.beta_r,
          &terms.length_cw,   &terms.length_sw,   &terms.beta_cw,       &terms.beta_sw,
          &factor.inv_d,      &factor.A01,        &factor.A02,          &factor.g,
          &factor.w1,         &factor.w2,         &factor.ex,           &factor.ey,
          &subtree_inertia})
      *x = VectorV::Zero(nv);
    subtree_first_moment = LinkVectors::Zero(nv, 2);
    pivot_offsets = LinkVectors::Zero(nv, 2);
    solve_rows = Eigen::Matrix<Scalar, 4, NZU, Eigen::RowMajor>::Zero(4, 2 * nv + 1);
    dqdd_dq = MatrixVR::Zero(nv, nv);
    dqdd_dv = MatrixVR::Zero(nv, nv);
    dqdd_du = VectorV::Zero(nv);
    derivative_rows = DerivativeRows::Zero(nv, 2 * nv + 1);
    dtau_dq = MatrixVR::Zero(nv, nv);
    dtau_dv = MatrixVR::Zero(nv, nv);
  }

  // Canonical chain state (index 0 = cart: cos/sin unused, dpsi(0) = ẋ).
  VectorV cos_psi, sin_psi, dpsi, ddpsi, tau;
  // World directions of the links for aba: cos and sin of the absolute angle φ_i (index 0 unused).
  VectorV cos_phi, sin_phi;
  // RNEA: body velocities v, accelerations a (incl. gravity), forces f.
  Motions v, a, f;
  // CRBA composite inertias.
  Mat3s IC;
  // Results in user coordinates.
  MatrixV M;        ///< joint-space inertia matrix
  VectorV h;        ///< bias forces
  VectorV g;        ///< gravity forces
  VectorV Q;        ///< generalized forces of inverse dynamics
  VectorV qdd;      ///< accelerations of forward dynamics
  Scalar force{0};  ///< cart force F of the last forward dynamics (the input, or implied by ẍ)
  // Forward dynamics workspaces.
  VectorV rhs, work;
  Eigen::LLT<MatrixV> llt;
  MatrixN Mlinks;
  VectorN rhs_links;
  Eigen::LLT<MatrixN> llt_links;
  // Kinematics: pivots p_1..p_{n+1} (the last one is the tip), CoGs, weight centres, φ.
  Points pivots;
  LinkPoints cogs, weights;
  VectorN phi;
  // Lagrangian form and derivatives: (ẋ, φ̇_1..φ̇_n) and (ẍ, φ̈_1..φ̈_n), the per-link products,
  // the subtrees' first moments h̄_j and inertias Ī_j about pivot j, the pivots p_j − p_1.
  VectorV phi_rate, phi_acc;
  LinkProducts products;
  LinkVectors subtree_first_moment;
  VectorV subtree_inertia;
  LinkVectors pivot_offsets;
  // Derivatives (derivatives.hpp): results, row-major; the factor, row terms and solve rows.
  MatrixVR dqdd_dq;  ///< ∂q̈/∂q of forward_dynamics_derivatives
  MatrixVR dqdd_dv;  ///< ∂q̈/∂v
  VectorV dqdd_du;   ///< ∂q̈/∂u
  MatrixVR dtau_dq;  ///< ∂τ/∂q of rnea_derivatives (∂τ/∂q̈ = M)
  MatrixVR dtau_dv;  ///< ∂τ/∂v
  ArticulatedFactor factor;
  DerivativeRows derivative_rows;
  DerivativeTerms terms;
  Eigen::Matrix<Scalar, 4, NZU, Eigen::RowMajor> solve_rows;
};

/// Xup_i, the transform from body i−1 to body i (i ≥ 1) at the angles of the last joint_angles.
template <typename Scalar, int N>
spatial::JointTransform<Scalar> Xup(const Model<Scalar, N>& model, const Data<Scalar, N>& data,
                                    int i) {
  return {data.cos_psi(i), data.sin_psi(i), model.length()(i - 1)};
}

}  // namespace ipend
