// SPDX-License-Identifier: MIT
#pragma once
// MuJoCo as a second, independent implementation of an ipend model (only built when MuJoCo is
// found): loads the MJCF of ipend::to_mjcf from memory, maps user coordinates to MuJoCo's and
// back, and runs MuJoCo's forward dynamics, full pipeline or dynamics stages only.

#include <mujoco/mujoco.h>

#include <memory>
#include <stdexcept>
#include <string>

#include <Eigen/Core>
#include <ipend/ipend.hpp>
#include <ipend/io/mjcf.hpp>

namespace ipend::peer {

class Mujoco {
 public:
  explicit Mujoco(const Description& d) : absolute_(d.angles == Angles::absolute) {
    const std::string xml = to_mjcf(d);
    auto vfs = std::make_unique<mjVFS>();
    mj_defaultVFS(vfs.get());
    const char* file = "ipend.xml";
    if (mj_makeEmptyFileVFS(vfs.get(), file, static_cast<int>(xml.size())) != 0)
      throw std::runtime_error("mujoco: cannot create the in-memory file");
    const int k = mj_findFileVFS(vfs.get(), file);
    std::copy(xml.begin(), xml.end(), static_cast<char*>(vfs->filedata[k]));
    char error[1000] = "";
    m_ = mj_loadXML(file, vfs.get(), error, sizeof error);
    mj_deleteVFS(vfs.get());
    if (!m_) throw std::runtime_error(std::string("mujoco: ") + error);
    d_ = mj_makeData(m_);
    dense_.resize(m_->nv, m_->nv);
  }
  ~Mujoco() {
    if (d_) mj_deleteData(d_);
    if (m_) mj_deleteModel(m_);
  }
  Mujoco(const Mujoco&) = delete;
  Mujoco& operator=(const Mujoco&) = delete;

  int nv() const { return m_->nv; }
  const mjModel* model() const { return m_; }
  mjData* data() const { return d_; }

  /// qpos = P q (and qvel = P v): x, θ_1, then θ_i (relative angles) or θ_i − θ_{i−1} (absolute).
  template <typename V>
  void to_mujoco(const V& user, mjtNum* out) const {
    for (Eigen::Index i = 0; i < user.size(); ++i)
      out[i] = absolute_ && i >= 2 ? user(i) - user(i - 1) : user(i);
  }
  /// Sets qpos, qvel and the cart force (as qfrc_applied on the slide joint).
  void set_state(const Eigen::VectorXd& q, const Eigen::VectorXd& v, double force) {
    to_mujoco(q, d_->qpos);
    to_mujoco(v, d_->qvel);
    mju_zero(d_->qfrc_applied, m_->nv);
    d_->qfrc_applied[0] = force;
  }

  /// The full pipeline; qacc holds the accelerations.
  void forward() const { mj_forward(m_, d_); }
  /// Only the stages forward dynamics needs (no collision, actuation, constraint solver or
  /// sensors): kinematics, composite inertia, its factorization, velocities, damping, bias forces
  /// and qacc_smooth = M⁻¹(qfrc_passive − qfrc_bias + qfrc_applied).
  void dynamics() const {
    mj_kinematics(m_, d_);
    mj_comPos(m_, d_);
    mj_crb(m_, d_);
    mj_factorM(m_, d_);
    mj_comVel(m_, d_);
    mj_passive(m_, d_);
    mj_rne(m_, d_, 0, d_->qfrc_bias);
    mj_fwdAcceleration(m_, d_);
  }
  /// Only the stages M(q) needs, then the dense matrix.
  const Eigen::MatrixXd& mass_matrix() {
    mj_kinematics(m_, d_);
    mj_comPos(m_, d_);
    mj_crb(m_, d_);
    return full_m();
  }
  /// mj_fullM of the current qM (row-major; M is symmetric).
  const Eigen::MatrixXd& full_m() {
    mj_fullM(m_, dense_.data(), d_->qM);
    return dense_;
  }

 private:
  mjModel* m_ = nullptr;
  mjData* d_ = nullptr;
  bool absolute_;
  Eigen::MatrixXd dense_;
};

/// Worst relative disagreement (norm-wise) of MuJoCo with ipend at (q, v, F): M against
/// Pᵀ M_mj P, h against Pᵀ(qfrc_bias − qfrc_passive), P q̈ against qacc (full pipeline) and
/// qacc_smooth (dynamics stages only). Force-input models.
inline double agreement(const Description& d, const Eigen::VectorXd& q, const Eigen::VectorXd& v,
                        double force) {
  const Model<double> model(d);
  Data<double> data(model);
  Mujoco mj(d);
  const int nv = model.nv();
  Eigen::MatrixXd P = Eigen::MatrixXd::Identity(nv, nv);
  if (d.angles == Angles::absolute)
    for (int i = 2; i < nv; ++i) P(i, i - 1) = -1.0;
  mj.set_state(q, v, force);
  mj.forward();
  const Eigen::MatrixXd Mm = P.transpose() * mj.full_m() * P;
  const Eigen::Map<const Eigen::VectorXd> bias(mj.data()->qfrc_bias, nv),
      passive(mj.data()->qfrc_passive, nv), qacc(mj.data()->qacc, nv);
  const Eigen::VectorXd h = P.transpose() * (bias - passive);
  const Eigen::VectorXd acc = qacc;
  mj.dynamics();
  const Eigen::Map<const Eigen::VectorXd> qacc_smooth(mj.data()->qacc_smooth, nv);
  const Eigen::MatrixXd M = crba(model, data, q);
  const Eigen::VectorXd hq = bias_forces(model, data, q, v);
  const Eigen::VectorXd a = P * aba(model, data, q, v, force);
  double worst = (Mm - M).norm() / M.norm();
  worst = std::max(worst, (h - hq).norm() / hq.norm());
  worst = std::max(worst, (acc - a).norm() / a.norm());
  worst = std::max(worst, (Eigen::VectorXd(qacc_smooth) - a).norm() / a.norm());
  return worst;
}

}  // namespace ipend::peer
