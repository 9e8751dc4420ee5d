// SPDX-License-Identifier: MIT
#pragma once

/// Discrete Kalman filters for a plant sampled every T with measurements y_k = C z_k + v_k
/// (v_k ~ N(0, R)) and process noise w_k ~ N(0, Q) per sample (docs/ESTIMATION.md):
///  - KalmanFilter, linear about an operating point (z*, u*):
///      z_{k+1} − z* = A (z_k − z*) + B (u_k − u*) + w_k,
///    time-varying (P propagated) or with a fixed steady-state gain (dlqe's M, control/kalman.hpp);
///  - ExtendedKalmanFilter on the RK4 step of the nonlinear model, z_{k+1} = Φ(z_k, u_k; T) + w_k,
///    with F_k = ∂Φ/∂z from rk4_step_derivatives (analytic).
/// Both take the measurement first, then the input (the order of a sampled loop):
///   update(y_k):  S = C P⁻ Cᵀ + R,  M = P⁻ Cᵀ S⁻¹,  ẑ_k = ẑ_k⁻ + M (y_k − C ẑ_k⁻),
///                 P = (I − M C) P⁻ (I − M C)ᵀ + M R Mᵀ  (Joseph form: symmetric, ≥ 0);
///   predict(u_k): ẑ_{k+1}⁻ = Φ(ẑ_k, u_k) (or the linear map),  P⁻ = F P Fᵀ + Q.
/// Every buffer is sized at construction and every matrix product is a lazy (coefficient-wise)
/// one: update and predict allocate nothing at any size (Eigen's blocked products would take a
/// heap buffer above EIGEN_STACK_ALLOCATION_LIMIT, from about 64 links).

#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "ipend/core/check.hpp"
#include "ipend/core/matrix_check.hpp"
#include "ipend/integration/step.hpp"
#include "ipend/model/model.hpp"

namespace ipend {

/// What a sampled output-feedback loop drives (estimation/output_feedback.hpp): the estimate
/// ẑ of z = (q, v) from the measurements y_k and the applied inputs u_k.
class StateEstimator {
 public:
  virtual ~StateEstimator() = default;
  /// The measurement y_k at t_k: returns the updated estimate ẑ_k.
  virtual const Eigen::VectorXd& update(const Eigen::VectorXd& y) = 0;
  /// The input u_k held over [t_k, t_k+1): ẑ becomes the prediction ẑ_{k+1}⁻.
  virtual void predict(double u) = 0;
  /// ẑ: after update() the updated estimate, after predict() the prediction.
  virtual const Eigen::VectorXd& estimate() const = 0;
  /// Its error covariance P (updated or predicted, as estimate()).
  virtual const Eigen::MatrixXd& covariance() const = 0;
  /// The number of measured outputs m (rows of C).
  virtual Eigen::Index outputs() const = 0;
};

namespace detail {

/// The measurement update shared by the filters, in preallocated buffers (n states, m outputs).
class KalmanUpdate {
 public:
  KalmanUpdate() = default;
  KalmanUpdate(const Eigen::MatrixXd& C, const Eigen::MatrixXd& R)
      : C_(C), R_(R), PCt_(C.cols(), C.rows()), gainT_(C.rows(), C.cols()), gain_(C.cols(), C.rows()),
        S_(C.rows(), C.rows()), IMC_(C.cols(), C.cols()), work_(C.cols(), C.cols()),
        MR_(C.cols(), C.rows()), innovation_(C.rows()), correction_(C.cols()), llt_(C.rows()) {
    gain_.setZero();
  }

  /// ẑ += M (y − C ẑ) with the gain M of P (time-varying; P updated, Joseph form).
  void apply(Eigen::VectorXd& z, Eigen::MatrixXd& P, const Eigen::VectorXd& y) {
    PCt_.noalias() = P.lazyProduct(C_.transpose());
    S_.noalias() = C_.lazyProduct(PCt_);
    S_ += R_;
    llt_.compute(S_);
    if (llt_.info() != Eigen::Success)
      throw InvalidArgument("R: the innovation covariance C P Cᵀ + R is not positive definite");
    gainT_ = PCt_.transpose();
    llt_.solveInPlace(gainT_);
    gain_ = gainT_.transpose();
    correct(z, y, gain_);
    IMC_.noalias() = -gain_.lazyProduct(C_);
    IMC_.diagonal().array() += 1.0;
    work_.noalias() = IMC_.lazyProduct(P);
    P.noalias() = work_.lazyProduct(IMC_.transpose());
    MR_.noalias() = gain_.lazyProduct(R_);
    P.noalias() += MR_.lazyProduct(gain_.transpose());
  }

  /// ẑ += M (y − C ẑ) with a fixed gain M.
  void correct(Eigen::VectorXd& z, const Eigen::VectorXd& y, const Eigen::MatrixXd& M) {
    innovation_ = y;
    innovation_.noalias() -= C_ * z;
    correction_.noalias() = M * innovation_;
    z += correction_;
  }

  const Eigen::MatrixXd& C() const { return C_; }
  const Eigen::MatrixXd& gain() const { return gain_; }

 private:
  Eigen::MatrixXd C_, R_, PCt_, gainT_, gain_, S_, IMC_, work_, MR_;
  Eigen::VectorXd innovation_, correction_;
  Eigen::LLT<Eigen::MatrixXd> llt_;
};

/// The checks every filter makes of its C (m × n, m ≥ 1), Q (n × n, symmetric ≥ 0), R (m × m,
/// symmetric > 0), z0 and P0 (n × n, symmetric ≥ 0).
inline void check_filter(Eigen::Index n, const Eigen::MatrixXd& C, const Eigen::MatrixXd& Q,
                         const Eigen::MatrixXd& R) {
  if (C.rows() == 0) fail("C", "must have at least one row (a measured output), got none");
  require_matrix("C", C, C.rows(), n);
  require_matrix("Q", Q, n, n);
  require_symmetric("Q", Q, false);
  require_matrix("R", R, C.rows(), C.rows());
  require_symmetric("R", R, true);
}

inline void check_start(Eigen::Index n, const Eigen::VectorXd& z0, const Eigen::MatrixXd& P0) {
  require_vector("z0", z0, n);
  require_matrix("P0", P0, n, n);
  require_symmetric("P0", P0, false);
}

}  // namespace detail

/// The linear discrete Kalman filter about (z*, u*) (see the header's equations). Time-varying
/// from its start (ẑ_0⁻, P_0⁻); fix_gain() makes it the steady-state filter of a constant gain
/// (then P is not propagated).
class KalmanFilter : public StateEstimator {
 public:
  /// A (n × n), B (n × 1): the discrete model about z_op, u_op; C, Q, R as in the header; the
  /// start ẑ_0⁻ = z_op, P_0⁻ = Q until reset(). Throws InvalidArgument naming the argument
  /// (shapes, finiteness, Q ≥ 0, R > 0).
  KalmanFilter(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& C,
               const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R, const Eigen::VectorXd& z_op,
               double u_op)
      : A_(A), B_(B), Q_(Q), z_op_(z_op), u_op_(u_op) {
    detail::require_square("A", A);
    const Eigen::Index n = A.rows();
    detail::require_matrix("B", B, n, 1);
    detail::check_filter(n, C, Q, R);
    detail::require_vector("z_op", z_op, n);
    detail::require_finite("u_op", u_op);
    update_ = detail::KalmanUpdate(C, R);
    z_ = z_op;
    P_ = Q;
    dz_.resize(n);
    next_.resize(n);
    AP_.resize(n, n);
  }

  /// The start: prediction ẑ_0⁻ and its covariance P_0⁻ (symmetric ≥ 0).
  void reset(const Eigen::VectorXd& z0, const Eigen::MatrixXd& P0) {
    detail::check_start(A_.rows(), z0, P0);
    z_ = z0;
    P_ = detail::symmetric_part(P0);
  }

  /// From now on the constant gain M (n × m), e.g. dlqe's steady-state gain; P is no longer
  /// propagated: covariance() is the P of the last reset() (dlqe's P for its M), after update()
  /// and predict() alike.
  void fix_gain(const Eigen::MatrixXd& M) {
    detail::require_matrix("M", M, A_.rows(), update_.C().rows());
    M_ = M;
    fixed_ = true;
  }

  const Eigen::VectorXd& update(const Eigen::VectorXd& y) override {
    detail::require_vector("y", y, update_.C().rows());
    if (fixed_)
      update_.correct(z_, y, M_);
    else
      update_.apply(z_, P_, y);
    return z_;
  }

  void predict(double u) override {
    detail::require_finite("u", u);
    dz_ = z_ - z_op_;
    next_.noalias() = A_ * dz_;
    next_ += (u - u_op_) * B_.col(0);
    z_ = z_op_ + next_;
    if (fixed_) return;
    AP_.noalias() = A_.lazyProduct(P_);
    P_.noalias() = AP_.lazyProduct(A_.transpose());
    P_ += Q_;
  }

  const Eigen::VectorXd& estimate() const override { return z_; }
  const Eigen::MatrixXd& covariance() const override { return P_; }
  Eigen::Index outputs() const override { return update_.C().rows(); }
  /// The gain of the last update (zero before the first; the fixed gain once fix_gain() was
  /// called).
  const Eigen::MatrixXd& gain() const { return fixed_ ? M_ : update_.gain(); }

 private:
  Eigen::MatrixXd A_, B_, Q_, P_, M_, AP_;
  Eigen::VectorXd z_op_, z_, dz_, next_;
  double u_op_ = 0.0;
  bool fixed_ = false;
  detail::KalmanUpdate update_;
};

/// The extended Kalman filter on one RK4 step of the sample interval T of the nonlinear model
/// (see the header's equations): the prediction is rk4_step(ẑ, u, T), F = ∂Φ/∂z its analytic
/// Jacobian, so the filter follows the linearization along a swing-up.
template <int N = Eigen::Dynamic>
class ExtendedKalmanFilter : public StateEstimator {
 public:
  /// The model the filter believes (it need not be the plant's), T > 0, and C, Q, R as in the
  /// header; the start ẑ_0⁻ = z0, P_0⁻ = P0. Throws InvalidArgument naming the argument.
  ExtendedKalmanFilter(const Model<double, N>& model, double T, const Eigen::MatrixXd& C,
                       const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                       const Eigen::VectorXd& z0, const Eigen::MatrixXd& P0)
      : model_(model), step_(model_), T_(T) {
    if (!(T > 0) || !std::isfinite(T)) detail::fail("T", "must be > 0 and finite, got " + format_number(T));
    const Eigen::Index n = 2 * model.nv();
    detail::check_filter(n, C, Q, R);
    detail::check_start(n, z0, P0);
    update_ = detail::KalmanUpdate(C, R);
    Q_ = Q;
    z_ = z0;
    P_ = detail::symmetric_part(P0);
    FP_.resize(n, n);
  }

  const Eigen::VectorXd& update(const Eigen::VectorXd& y) override {
    detail::require_vector("y", y, update_.C().rows());
    update_.apply(z_, P_, y);
    return z_;
  }

  /// ẑ⁻ = Φ(ẑ, u; T), P⁻ = F P Fᵀ + Q. Throws InvalidArgument when the estimate leaves the finite
  /// numbers (a diverged filter).
  void predict(double u) override {
    rk4_step_derivatives(model_, step_, z_, u, T_);
    z_ = step_.next;
    FP_.noalias() = step_.A.lazyProduct(P_);
    P_.noalias() = FP_.lazyProduct(step_.A.transpose());
    P_ += Q_;
  }

  const Eigen::VectorXd& estimate() const override { return z_; }
  const Eigen::MatrixXd& covariance() const override { return P_; }
  Eigen::Index outputs() const override { return update_.C().rows(); }
  const Eigen::MatrixXd& gain() const { return update_.gain(); }

 private:
  Model<double, N> model_;
  StepData<double, N> step_;
  double T_;
  Eigen::MatrixXd Q_, P_, FP_;
  Eigen::VectorXd z_;
  detail::KalmanUpdate update_;
};

}  // namespace ipend
