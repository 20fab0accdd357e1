// The WBOSC's per-cycle hot path, compiled: the state estimator, the dynamics update, the task terms and the
// prioritized solve of robot/estimation.py, robot/dynamics.py, tasks.py and wbosc.py, which stay the readable
// reference (tests/test_wbosc_core.py holds this to them at 1e-9).
//
// The Pinocchio model is not parsed here: Python hands over the joints, bodies and frames of the model it built
// from the project's parameter table (compiled.py), so frame ids are the same on both sides.
// Conventions as in Python: q (33) = free-flyer (position [m], quaternion x y z w) + 26 joints; v (32); frame
// Jacobians and drifts in LOCAL_WORLD_ALIGNED (linear, angular); torques in LoLA order (25).

#pragma once

#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <Eigen/Cholesky>
#include <Eigen/LU>

#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "pinocchio/algorithm/cholesky.hpp"
#include "pinocchio/algorithm/compute-all-terms.hpp"
#include "pinocchio/algorithm/frames.hpp"
#include "pinocchio/algorithm/jacobian.hpp"
#include "pinocchio/algorithm/joint-configuration.hpp"
#include "pinocchio/algorithm/kinematics.hpp"
#include "pinocchio/math.hpp"
#include "pinocchio/multibody.hpp"
#include "pinocchio/spatial.hpp"

namespace py = pybind11;
namespace pin = pinocchio;
using Eigen::MatrixXd;
using Eigen::VectorXd;
using Mat3 = Eigen::Matrix3d;
using Vec3 = Eigen::Vector3d;
using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

namespace nao_kick {

constexpr double kRegularization = 1e-10;  // as wbosc.REGULARIZATION
constexpr double kPinvCutoff = 1e-9;       // as wbosc.PINV_CUTOFF
constexpr auto kWorld = pin::LOCAL_WORLD_ALIGNED;

enum TaskKind { kFrame = 0, kCom = 1, kMomentum = 2, kPosture = 3 };

// One level of the hierarchy, as tasks.Task.core_spec() describes it: the task's rows of its quantity
// (frame: 0-2 position, 3-5 orientation; CoM: x y z; momentum: linear, angular), its gains and references.
using TaskSpec = std::tuple<int, int, std::vector<int>, double, double, VectorXd, Mat3, VectorXd, VectorXd>;

Mat3 yaw_rotation(double yaw) { return pin::rpy::rpyToMatrix(0.0, 0.0, yaw); }

double yaw_of(const Mat3& r) { return std::atan2(r(1, 0), r(0, 0)); }

// The inverse of a symmetric positive definite matrix (Cholesky; LU where rounding makes it indefinite). An
// exactly singular matrix gives a non-finite result, which the caller reports as a breakdown (numpy raises).
MatrixXd spd_inverse(const MatrixXd& m) {
  const Eigen::LLT<MatrixXd> llt(m);
  if (llt.info() == Eigen::Success) return llt.solve(MatrixXd::Identity(m.rows(), m.cols()));
  return m.partialPivLu().inverse();
}

// The inverse of a square matrix by LU (numpy.linalg.inv's algorithm), or false where a pivot is exactly zero
// (where numpy raises LinAlgError).
bool lu_inverse(const MatrixXd& m, MatrixXd& inverse) {
  const Eigen::PartialPivLU<MatrixXd> lu(m);
  if (!(lu.matrixLU().diagonal().array() != 0.0).all()) return false;
  inverse = lu.inverse();
  return true;
}

// The WBOSC's metric W = (Φ* + εI)⁻¹ (wbosc.solve), never formed: W = Hᵀ S H with H = L⁻¹ from its Cholesky
// factor L and S = I; where rounding makes Φ* + εI indefinite, from a factorization with diagonal pivoting,
// P (Φ* + εI) Pᵀ = L D Lᵀ, H = |D|^(-1/2) L⁻¹ P and S = sign D. For a task's d × n x: B = H xᵀ, x W xᵀ = Bᵀ S B
// (half a product where S = I) and W xᵀ u = Hᵀ S (B u) — products with H (one triangular inverse per cycle) in
// place of the triangular solves with each task's right-hand sides.
class Metric {
 public:
  Metric() = default;
  explicit Metric(const MatrixXd& m) { compute(m); }

  // W = m⁻¹ from now on (the Cholesky factor's and H's storage reused from one cycle to the next)
  void compute(const MatrixXd& m) {
    sign_.resize(0);
    definite_ = true;
    llt_.compute(m);
    h_.setIdentity(m.rows(), m.cols());
    if (llt_.info() == Eigen::Success) {  // the usual case: P = I, D = S = I, H = L⁻¹
      llt_.matrixL().solveInPlace(h_);
      return;
    }
    const Eigen::LDLT<MatrixXd> ldlt(m);
    const VectorXd d = ldlt.vectorD();
    MatrixXd l_inv_p = ldlt.transpositionsP() * MatrixXd::Identity(m.rows(), m.cols());
    ldlt.matrixL().solveInPlace(l_inv_p);
    // an exactly singular m: an infinite scale, a breakdown downstream
    h_ = d.cwiseAbs().cwiseSqrt().cwiseInverse().asDiagonal() * l_inv_p;
    sign_ = (d.array() < 0.0).select(VectorXd::Constant(d.size(), -1.0), VectorXd::Ones(d.size()));
    definite_ = (d.array() > 0.0).all();
  }

  void half(const MatrixXd& x, MatrixXd& b) const { b.noalias() = h_ * x.transpose(); }  // B = H xᵀ

  void inner(const MatrixXd& b, MatrixXd& out) const {  // x W xᵀ = Bᵀ S B
    if (!definite_) {
      out.noalias() = b.transpose() * sign_.asDiagonal() * b;
      return;
    }
    out.setZero(b.cols(), b.cols());
    out.selfadjointView<Eigen::Lower>().rankUpdate(b.transpose());
    out.triangularView<Eigen::StrictlyUpper>() = out.transpose();
  }

  void lift(const MatrixXd& bu, MatrixXd& out) const {  // W xᵀ u = Hᵀ S (B u), from B u
    if (!definite_) out.noalias() = h_.transpose() * (sign_.asDiagonal() * bu);
    else out.noalias() = h_.transpose() * bu;
  }

  MatrixXd half(const MatrixXd& x) const { MatrixXd b; half(x, b); return b; }
  MatrixXd inner(const MatrixXd& b) const { MatrixXd out; inner(b, out); return out; }
  MatrixXd lift(const MatrixXd& bu) const { MatrixXd out; lift(bu, out); return out; }

 private:
  Eigen::LLT<MatrixXd> llt_;
  MatrixXd h_;
  VectorXd sign_;
  bool definite_ = true;
};

// The minimum-norm least-squares solution of m·x = b for a symmetric positive semi-definite m, the rank cut at
// kPinvCutoff relative to the largest pivot: wbosc._psd_pinv(m) @ b without an eigen-decomposition (the WBOSC's
// spectra have a gap of eight orders of magnitude around the cut-off, so both ranks agree). A Cholesky with
// complete diagonal pivoting (each step pivots on the largest diagonal entry of the Schur complement left, so
// the pivots come out non-increasing; Eigen's LDLT pivots on the original diagonal and does not reveal the
// rank) stops at rank r: P m Pᵀ ≈ L D Lᵀ with L (n × r) unit lower trapezoidal, so
// m⁺ = Pᵀ L C⁻¹ D⁻¹ C⁻¹ Lᵀ P with C = Lᵀ L (r × r; |L| ≤ 1 keeps it well conditioned in practice). Not a basic
// solution (a pivoted QR's put large components in the directions cut off, which are small, not null: a test's
// torques differed by 90 N·m). A non-finite m gives NaN (a breakdown the caller reports).
VectorXd psd_lstsq(const MatrixXd& m, const VectorXd& b) {
  const Eigen::Index n = m.rows();
  if (m.cols() != n || b.size() != n) throw std::invalid_argument("psd_lstsq: m must be square and b of its size");
  if (!m.allFinite()) return VectorXd::Constant(n, std::numeric_limits<double>::quiet_NaN());
  MatrixXd a = 0.5 * (m + m.transpose());  // columns < r: L below the diagonal; the rest: the Schur complement
  Eigen::VectorXi perm = Eigen::VectorXi::LinSpaced(n, 0, static_cast<int>(n) - 1);
  VectorXd d(n);
  double cut = 0.0;
  Eigen::Index r = 0;
  for (; r < n; ++r) {
    Eigen::Index j;
    const double pivot = a.diagonal().tail(n - r).maxCoeff(&j);
    if (r == 0) cut = kPinvCutoff * std::max(pivot, 1e-300);
    if (!(pivot > cut)) break;
    j += r;
    a.row(r).swap(a.row(j));
    a.col(r).swap(a.col(j));
    std::swap(perm(r), perm(j));
    d(r) = pivot;
    const Eigen::Index rest = n - r - 1;
    a.col(r).tail(rest) /= pivot;
    a.bottomRightCorner(rest, rest).noalias() -= (pivot * a.col(r).tail(rest)) * a.col(r).tail(rest).transpose();
  }
  MatrixXd l = MatrixXd::Identity(n, r);
  l.triangularView<Eigen::StrictlyLower>() = a.leftCols(r);
  VectorXd pb(n);
  for (Eigen::Index i = 0; i < n; ++i) pb(i) = b(perm(i));
  MatrixXd lower = MatrixXd::Zero(r, r);  // C's lower triangle, all LLT reads
  lower.selfadjointView<Eigen::Lower>().rankUpdate(l.transpose());
  const Eigen::LLT<MatrixXd> c(lower);
  VectorXd y = c.solve(l.transpose() * pb);
  y.array() /= d.head(r).array();
  const VectorXd z = l * c.solve(y);
  VectorXd x(n);
  for (Eigen::Index i = 0; i < n; ++i) x(perm(i)) = z(i);
  return x;
}

struct Pose {
  Mat3 rotation;
  Vec3 translation;
};

class NaoCore {
 public:
  NaoCore(const py::list& joints, const py::list& frames, std::vector<int> lola_q, std::vector<int> lola_v,
          std::vector<std::tuple<int, int, int, int>> coupled, std::vector<int> soles, double control_dt,
          double velocity_filter, std::tuple<double, double, double> contact_thresholds)
      : lola_q_(std::move(lola_q)), lola_v_(std::move(lola_v)), coupled_(std::move(coupled)),
        soles_(std::move(soles)), dt_(control_dt), filter_(velocity_filter) {
    std::tie(touchdown_kg_, liftoff_kg_, support_share_) = contact_thresholds;
    for (const auto& item : joints) {
      auto [kind, axis, parent, rot, pos, mass, lever, inertia, name] =
          item.cast<std::tuple<std::string, Vec3, int, Mat3, Vec3, double, Vec3, Mat3, std::string>>();
      const pin::SE3 placement(rot, pos);
      pin::JointIndex id;
      if (kind == "JointModelFreeFlyer") id = model_.addJoint(parent, pin::JointModelFreeFlyer(), placement, name);
      else if (kind == "JointModelRX") id = model_.addJoint(parent, pin::JointModelRX(), placement, name);
      else if (kind == "JointModelRY") id = model_.addJoint(parent, pin::JointModelRY(), placement, name);
      else if (kind == "JointModelRZ") id = model_.addJoint(parent, pin::JointModelRZ(), placement, name);
      else if (kind == "JointModelRevoluteUnaligned")
        id = model_.addJoint(parent, pin::JointModelRevoluteUnaligned(axis), placement, name);
      else throw std::invalid_argument("NaoCore: unsupported joint type " + kind);
      model_.appendBodyToJoint(id, pin::Inertia(mass, lever, inertia));
    }
    for (const auto& item : frames) {
      auto [name, parent_joint, parent_frame, rot, pos, type] =
          item.cast<std::tuple<std::string, int, int, Mat3, Vec3, int>>();
      model_.addFrame(pin::Frame(name, parent_joint, parent_frame, pin::SE3(rot, pos),
                                 static_cast<pin::FrameType>(type)), false);  // inertia is on the joints
    }
    if (lola_q_.size() != lola_v_.size() || soles_.size() != 2)
      throw std::invalid_argument("NaoCore: lola_q/lola_v sizes differ or soles is not (left, right)");
    data_ = pin::Data(model_);
    kin_ = pin::Data(model_);
    nv_ = model_.nv;
    n_act_ = static_cast<int>(lola_v_.size());
    mass_ = 0.0;
    for (const auto& inertia : model_.inertias) mass_ += inertia.mass();
    q_ = pin::neutral(model_);
    v_ = VectorXd::Zero(nv_);
    est_q_ = q_;
    est_v_ = v_;
    feet_.assign(2, pin::SE3::Identity());
    minv_.resize(nv_, nv_);
    frame_j_.resize(6, nv_);
    frame_j_task_.resize(6, nv_);
  }

  // ------------------------------------------------------------------ estimator (estimation.StateEstimator)
  void estimator_reset(const VectorXd& encoders, const Eigen::Vector2d& angles, const VectorXd& fsr) {
    VectorXd q = configuration(Vec3::Zero(), pin::rpy::rpyToMatrix(angles(0), angles(1), 0.0), encoders);
    pin::framesForwardKinematics(model_, kin_, q);
    const double lowest = std::min(kin_.oMf[soles_[0]].translation()(2), kin_.oMf[soles_[1]].translation()(2));
    for (int k = 0; k < 2; ++k) {
      const pin::SE3& placement = kin_.oMf[soles_[k]];
      Vec3 pos = placement.translation();
      pos(2) -= lowest;
      feet_[k] = pin::SE3(yaw_rotation(yaw_of(placement.rotation())), pos);
    }
    q(2) = -lowest;
    est_q_ = q;
    est_v_ = VectorXd::Zero(nv_);
    last_encoders_ = encoders;
    const std::array<double, 2> loads = foot_loads(fsr);  // estimation.ContactEstimator.reset
    for (int k = 0; k < 2; ++k) down_[k] = loads[k] > touchdown_kg_;
    support_ = loads[0] >= loads[1] ? 0 : 1;
  }

  void estimator_set_support(int foot) {  // (one support variable: the contacts' and the estimate's)
    if (foot == support_) return;
    put_down(foot);
    support_ = foot;
  }

  // where a foot stands on the ground (flat: its yaw only), as when it last touched down or took over the support
  Pose ground_pose(int foot) const { return {feet_.at(foot).rotation(), feet_.at(foot).translation()}; }

  // One kinematics pass, where estimation.py has three: with the torso at the origin, turning it by the yaw
  // correction turns every frame and every Jacobian row alike, so the sole's position is the turned one and the
  // base velocity's equations (J_lin rows, both sides) are the same before and after the turn.
  std::pair<VectorXd, VectorXd> estimate(const VectorXd& encoders, const Vec3& gyro, const Eigen::Vector2d& angles,
                                         const VectorXd& fsr) {
    // contacts and the support foot from the FSRs (estimation.ContactEstimator.update), a foot that touched
    // down put on the ground where it is
    const std::array<double, 2> loads = foot_loads(fsr);
    const std::array<bool, 2> was_down = down_;
    for (int k = 0; k < 2; ++k) down_[k] = loads[k] > (down_[k] ? liftoff_kg_ : touchdown_kg_);
    int support = support_;
    if (loads[1 - support] > support_share_ * (loads[0] + loads[1]) && down_[1 - support]) support = 1 - support;
    for (int k = 0; k < 2; ++k)
      if (down_[k] && !was_down[k] && k != support_) put_down(k);
    estimator_set_support(support);
    const Mat3 rot_rp = pin::rpy::rpyToMatrix(angles(0), angles(1), 0.0);
    VectorXd q = configuration(Vec3::Zero(), rot_rp, encoders);
    // the support sole's placement and Jacobian, the kinematics of its chain only (what computeJointJacobians,
    // updateFramePlacement and getFrameJacobian give for it)
    const pin::FrameIndex sole = soles_[support_];
    frame_j_.setZero();
    pin::computeFrameJacobian(model_, kin_, q, sole, kWorld, frame_j_);
    const pin::SE3 sole_now = kin_.oMf[sole];
    const pin::SE3& ground = feet_[support_];
    const Mat3 yaw_fix = yaw_rotation(-(yaw_of(sole_now.rotation()) - yaw_of(ground.rotation())));
    q.segment<4>(3) = Eigen::Quaterniond(Mat3(yaw_fix * rot_rp)).coeffs();
    q.head<3>() = ground.translation() - yaw_fix * sole_now.translation();
    VectorXd v = VectorXd::Zero(nv_);
    for (int i = 0; i < n_act_; ++i) {
      const double raw = (encoders(i) - last_encoders_(i)) / dt_;
      v(lola_v_[i]) = filter_ * raw + (1.0 - filter_) * est_v_(lola_v_[i]);
    }
    last_encoders_ = encoders;
    for (const auto& [q_child, v_child, q_parent, v_parent] : coupled_) v(v_child) = v(v_parent);
    v.segment<3>(3) = gyro;
    // the linear base velocity keeping the support foot still (the Jacobian of the pass above: see the top)
    const Eigen::Matrix<double, 3, Eigen::Dynamic> jl = frame_j_.topRows<3>();
    v.head<3>() = jl.leftCols<3>().partialPivLu().solve(-(jl.rightCols(nv_ - 3) * v.tail(nv_ - 3)));
    est_q_ = q;
    est_v_ = v;
    return {q, v};
  }

  // ------------------------------------------------------------------ dynamics (dynamics.NaoDynamics.update)
  void update(const VectorXd& q, const VectorXd& v) {
    if (q.size() != model_.nq || v.size() != nv_) throw std::invalid_argument("NaoCore.update: wrong q/v size");
    q_ = q;
    v_ = v;
    data_.f[0].setZero();  // computeAllTerms adds the bodies' forces into it without clearing it (see below)
    pin::computeAllTerms(model_, data_, q_, v_);
    pin::cholesky::decompose(model_, data_);
    pin::cholesky::computeMinv(model_, data_, minv_);
    nle_ = data_.nle;
    com_ = data_.com[0];
    com_velocity_ = data_.vcom[0];
    jcom_ = data_.Jcom;
    ag_ = data_.Ag;
    pin::updateFramePlacements(model_, data_);
    hg_ = data_.hg.toVector();
    // computeAllTerms also leaves data.a at q̈ = 0 (the frame drifts read it) and data.dhg, from data.f[0], at
    // q̈ = 0 with the weight in it (its forces are I·(a − g) + v × I·v): without the weight, it is
    // computeCentroidalMomentumTimeVariation's rate (what dynamics.py uses) without that function's two passes.
    // (Pinocchio 4.1 never zeroes data.f[0] there, so its dhg grows by the weight on every call: cleared above.)
    hg_drift_ = data_.dhg.toVector();
    hg_drift_.head<3>() += mass_ * model_.gravity.linear();
  }

  Pose frame_pose(int frame) const { return {data_.oMf.at(frame).rotation(), data_.oMf.at(frame).translation()}; }

  MatrixXd frame_jacobian(int frame) {
    MatrixXd j(6, nv_);
    frame_jacobian_into(frame, j);
    return j;
  }

  // the same into six rows of the caller's, zeroed first (no allocation)
  template <typename Rows>
  void frame_jacobian_into(int frame, Rows&& j) {
    j.setZero();
    pin::getFrameJacobian(model_, data_, frame, kWorld, j);
  }

  Eigen::Matrix<double, 6, 1> frame_drift(int frame) const {
    return pin::getFrameClassicalAcceleration(model_, data_, frame, kWorld).toVector();
  }

  // ------------------------------------------------------------------ solve (wbosc.solve)
  // cop_box: empty, or (lo_x, lo_y, hi_x, hi_y) [m] of the single support sole's CoP in its frame (wbosc.solve)
  std::pair<VectorXd, VectorXd> solve(const std::vector<int>& contacts, const std::vector<TaskSpec>& tasks,
                                      const VectorXd& contact_acceleration = VectorXd(),
                                      const VectorXd& cop_box = VectorXd()) {
    const int n_rows = 6 * static_cast<int>(contacts.size()) + static_cast<int>(coupled_.size());
    if (cop_box.size() != 0 && cop_box.size() != 4)
      throw std::invalid_argument("NaoCore.solve: cop_box needs lo_x, lo_y, hi_x, hi_y");
    // the solve's matrices are members: their storage is reused from one cycle to the next (reallocated only where
    // a size differs from the last use's, as between tasks of different dimension)
    MatrixXd& js = js_;
    VectorXd& js_drift = js_drift_;
    js.setZero(n_rows, nv_);
    js_drift.setZero(n_rows);
    for (size_t c = 0; c < contacts.size(); ++c) {
      frame_jacobian_into(contacts[c], js.middleRows<6>(6 * c));
      js_drift.segment<6>(6 * c) = frame_drift(contacts[c]);
    }
    if (contact_acceleration.size() > 6 * static_cast<Eigen::Index>(contacts.size()))
      throw std::invalid_argument("NaoCore.solve: more contact accelerations than contact rows");
    js_drift.head(contact_acceleration.size()) -= contact_acceleration;  // J_s q̈ = a*_s − J̇_s v
    for (size_t k = 0; k < coupled_.size(); ++k) {
      js(6 * contacts.size() + k, std::get<1>(coupled_[k])) = 1.0;
      js(6 * contacts.size() + k, std::get<3>(coupled_[k])) = -1.0;
    }
    MatrixXd& ajt = ajt_;
    ajt.noalias() = minv_ * js.transpose();
    support_inertia_.noalias() = js * ajt;
    if (!lu_inverse(support_inertia_, lam_s_) &&  // a singular support: damped, approximately consistent
        !lu_inverse(support_inertia_ + (1e-9 * support_inertia_.trace()) * MatrixXd::Identity(n_rows, n_rows), lam_s_))
      lam_s_ = MatrixXd::Constant(n_rows, n_rows, std::numeric_limits<double>::quiet_NaN());  // a breakdown
    abar_.noalias() = ajt * lam_s_;
    // P = A⁻¹ N_sᵀ Uᵀ = A⁻¹ Uᵀ − Ā (U A⁻¹ J_sᵀ)ᵀ; q̈₀ = −A⁻¹ N_sᵀ h − Ā J̇_s v = −A⁻¹ h + Ā bias
    MatrixXd& ajt_act = ajt_act_;
    ajt_act.resize(n_act_, n_rows);
    p_.resize(nv_, n_act_);
    for (int i = 0; i < n_act_; ++i) {
      p_.col(i) = minv_.col(lola_v_[i]);
      ajt_act.row(i) = ajt.row(lola_v_[i]);
    }
    p_.noalias() -= abar_ * ajt_act.transpose();
    VectorXd& bias = bias_;  // F₀ = Λ_s bias
    bias.noalias() = ajt.transpose() * nle_;
    bias -= js_drift;
    qdd0_.noalias() = -(minv_ * nle_);
    qdd0_.noalias() += abar_ * bias;
    MatrixXd& phi = phi_;
    phi.resize(n_act_, n_act_);
    for (int i = 0; i < n_act_; ++i) phi.row(i) = p_.row(lola_v_[i]);
    metric_input_ = phi;
    metric_input_.diagonal().array() += kRegularization * phi.trace() / n_act_;
    Metric& w = metric_;
    w.compute(metric_input_);

    // each task's T = J P and its residual ẍ* − c at zero torque
    std::vector<MatrixXd>& ts = ts_;
    std::vector<VectorXd>& residuals = residuals_;
    ts.resize(tasks.size());
    residuals.resize(tasks.size());
    for (size_t k = 0; k < tasks.size(); ++k) {
      const auto& [kind, frame, rows, kp, kd, target, rotation, v_ref, a_ref] = tasks[k];
      VectorXd &drift = drift_, &error = error_, &task_velocity = task_velocity_, &task_qdd0 = task_qdd0_;
      if (kind == kPosture) {  // J = U: T = U P = Φ*, J v and J q̈₀ the actuated entries
        if (target.size() != n_act_) throw std::invalid_argument("NaoCore.solve: posture target needs 25 angles");
        ts[k] = phi;
        error.resize(n_act_);
        task_velocity.resize(n_act_);
        task_qdd0.resize(n_act_);
        for (int i = 0; i < n_act_; ++i) {
          error(i) = target(i) - q_(lola_q_[i]);
          task_velocity(i) = v_(lola_v_[i]);
          task_qdd0(i) = qdd0_(lola_v_[i]);
        }
        drift.setZero(n_act_);
      } else {
        MatrixXd& jac = jac_;
        task_terms(kind, frame, rows, target, rotation, jac, drift, error);
        ts[k].noalias() = jac * p_;
        task_velocity.noalias() = jac * v_;
        task_qdd0.noalias() = jac * qdd0_;
      }
      const Eigen::Index dim = ts[k].rows();
      if (v_ref.size() != dim || a_ref.size() != dim)
        throw std::invalid_argument("NaoCore.solve: task " + std::to_string(k) + " references have the wrong size");
      residuals[k] = a_ref + kp * error + kd * (v_ref - task_velocity) - (task_qdd0 + drift);
    }
    VectorXd torque = prioritize(ts, residuals, w, VectorXd::Zero(n_act_), nullptr);

    // F_s = F₀ − G Γ; the single support sole's CoP kept in cop_box (wbosc._cop_rows)
    MatrixXd& g = g_;
    g.noalias() = lam_s_ * ajt_act.transpose();
    VectorXd& force0 = force0_;
    force0.noalias() = lam_s_ * bias;
    if (cop_box.size() == 4 && contacts.size() == 1) {
      const double yaw = yaw_of(data_.oMf[contacts[0]].rotation());
      const Vec3 ex(std::cos(yaw), std::sin(yaw), 0.0), ey(-std::sin(yaw), std::cos(yaw), 0.0), ez(0.0, 0.0, 1.0);
      std::array<bool, 2> bounded{false, false};
      std::vector<Eigen::Matrix<double, 6, 1>> bound_rows;
      while (true) {
        const VectorXd force = force0 - g * torque;
        const double fz = ez.dot(force.head<3>());
        if (!(fz > 0.0)) break;  // the foot is pulled, not pressed: no CoP to bound
        const double cop[2] = {-ey.dot(force.segment<3>(3)) / fz, ex.dot(force.segment<3>(3)) / fz};
        bool added = false;
        for (int axis = 0; axis < 2; ++axis) {  // p_x f_z = −m_y, p_y f_z = m_x
          if (bounded[axis]) continue;
          const double lo = cop_box(axis), hi = cop_box(2 + axis);
          if (!(cop[axis] > hi || cop[axis] < lo)) continue;
          const double bound = cop[axis] > hi ? hi : lo;
          Eigen::Matrix<double, 6, 1> row;
          row.head<3>() = -bound * ez;
          row.tail<3>() = axis == 0 ? Vec3(-ey) : ex;
          bound_rows.push_back(row);
          bounded[axis] = added = true;
        }
        if (!added) break;
        MatrixXd rows = MatrixXd::Zero(static_cast<Eigen::Index>(bound_rows.size()), n_rows);
        for (size_t i = 0; i < bound_rows.size(); ++i) rows.row(i).head<6>() = bound_rows[i].transpose();
        const MatrixXd c = rows * g;
        const VectorXd d = rows * force0;
        const MatrixXd b = w.half(c);
        const MatrixXd gain = w.lift(b * spd_inverse(w.inner(b)));
        MatrixXd projector = MatrixXd::Identity(n_act_, n_act_);
        projector.noalias() -= gain * c;
        torque = prioritize(ts, residuals, w, gain * d, &projector);
      }
    }
    qdd_ = p_ * torque + qdd0_;
    contact_force_ = force0 - g * torque;
    return {torque, qdd_};
  }

  // accessors (copies: the values stay valid after the next update), named as on NaoDynamics / WboscSolution
  double mass() const { return mass_; }
  VectorXd q() const { return q_; }
  VectorXd v() const { return v_; }
  Vec3 com() const { return com_; }
  Vec3 com_velocity() const { return com_velocity_; }
  VectorXd hg() const { return hg_; }
  VectorXd hg_drift() const { return hg_drift_; }
  MatrixXd m_inv() const { return minv_; }
  VectorXd nle() const { return nle_; }
  std::vector<VectorXd> task_torques() const { return task_torques_; }
  MatrixXd p() const { return p_; }
  VectorXd qdd0() const { return qdd0_; }
  VectorXd contact_force() const { return contact_force_; }
  VectorXd estimator_q() const { return est_q_; }
  VectorXd estimator_v() const { return est_v_; }
  int support() const { return support_; }
  std::array<bool, 2> estimator_down() const { return down_; }
  // for the kick cycle (kick_cycle.hpp), in C++ only
  const pin::Model& model() const { return model_; }
  const pin::SE3& placement(int frame) const { return data_.oMf[frame]; }
  const std::vector<int>& lola_q_indices() const { return lola_q_; }
  const std::vector<int>& lola_v_indices() const { return lola_v_; }

 private:
  // the tasks' torques in priority order (wbosc._prioritize) from a torque and null-space projector of what is above
  // them (nullptr: I, its products skipped, they are exact copies); the sum, task_torques_ each task's
  VectorXd prioritize(const std::vector<MatrixXd>& ts, const std::vector<VectorXd>& residuals, const Metric& w,
                      VectorXd torque, const MatrixXd* start) {
    MatrixXd &projector = projector_, &t_tilde = t_tilde_, &b = b_, &inertia = inertia_, &gain = gain_;
    if (start) projector = *start;
    else projector.setIdentity(n_act_, n_act_);
    bool projected = start != nullptr;
    task_torques_.resize(ts.size());
    VectorXd &residual = residual_, &gamma = gamma_;
    for (size_t k = 0; k < ts.size(); ++k) {
      const MatrixXd& t = ts[k];
      const Eigen::Index dim = t.rows();
      residual = residuals[k];
      residual.noalias() -= t * torque;
      if (projected) t_tilde.noalias() = t * projector;
      else t_tilde = t;
      w.half(t_tilde, b);
      w.inner(b, inertia);
      if (k + 1 == ts.size()) {  // typically the posture: rank-deficient once projected
        bu_.noalias() = b * psd_lstsq(inertia, residual);
        w.lift(bu_, gain);
        if (projected) gamma.noalias() = projector * gain.col(0);
        else gamma = gain.col(0);
      } else {
        inertia.diagonal().array() += kRegularization * inertia.trace() / dim + 1e-14;
        bu_.noalias() = b * spd_inverse(inertia);
        w.lift(bu_, gain);
        if (projected) {
          gamma.noalias() = projector * (gain * residual);
          projected_gain_.noalias() = projector * gain;
          projector.noalias() -= projected_gain_ * t_tilde;
        } else {
          gamma.noalias() = gain * residual;
          projector.noalias() -= gain * t_tilde;
          projected = true;
        }
      }
      torque += gamma;
      task_torques_[k] = gamma;
    }
    return torque;
  }

  static std::array<double, 2> foot_loads(const VectorXd& fsr) {  // estimation.foot_loads [kg]
    if (fsr.size() != 8) throw std::invalid_argument("NaoCore: the FSR reading needs 8 values");
    return {fsr(0) + fsr(1) + fsr(2) + fsr(3), fsr(4) + fsr(5) + fsr(6) + fsr(7)};
  }

  void put_down(int foot) {  // StateEstimator._put_down: the foot flat on the ground where the last estimate has it
    pin::framesForwardKinematics(model_, kin_, est_q_);
    const pin::SE3& placement = kin_.oMf[soles_[foot]];
    Vec3 pos = placement.translation();
    pos(2) = 0.0;
    feet_[foot] = pin::SE3(yaw_rotation(yaw_of(placement.rotation())), pos);
  }

  VectorXd configuration(const Vec3& base_position, const Mat3& base_rotation, const VectorXd& lola) const {
    if (lola.size() != n_act_) throw std::invalid_argument("NaoCore: expected 25 joint angles (LoLA order)");
    VectorXd q(model_.nq);
    q.head<3>() = base_position;
    q.segment<4>(3) = Eigen::Quaterniond(base_rotation).coeffs();
    for (int i = 0; i < n_act_; ++i) q(lola_q_[i]) = lola(i);
    for (const auto& [q_child, v_child, q_parent, v_parent] : coupled_) q(q_child) = q(q_parent);
    return q;
  }

  void task_terms(int kind, int frame, const std::vector<int>& rows, const VectorXd& target, const Mat3& rotation,
                  MatrixXd& jac, VectorXd& drift, VectorXd& error) {
    switch (kind) {
      case kFrame: {
        const pin::SE3& current = data_.oMf.at(frame);
        Eigen::Matrix<double, 6, 1> e;
        e.head<3>() = target.size() == 3 ? Vec3(target - current.translation()) : Vec3::Zero();
        e.tail<3>() = pin::log3(Mat3(rotation * current.rotation().transpose()));
        frame_jacobian_into(frame, frame_j_task_);
        jac = frame_j_task_(rows, Eigen::all);
        drift = frame_drift(frame)(rows);
        error = e(rows);
        break;
      }
      case kCom:
        jac = jcom_(rows, Eigen::all);
        drift = (hg_drift_.head<3>() / mass_)(rows);
        error = target - com_(rows);
        break;
      case kMomentum:
        jac = ag_(rows, Eigen::all);
        drift = hg_drift_(rows);
        error = VectorXd::Zero(static_cast<Eigen::Index>(rows.size()));
        break;
      default:
        throw std::invalid_argument("NaoCore.solve: unknown task kind " + std::to_string(kind));
    }
    if (kind == kCom && error.size() != jac.rows())
      throw std::invalid_argument("NaoCore.solve: task target has the wrong size");
  }

  pin::Model model_;
  pin::Data data_, kin_;
  std::vector<int> lola_q_, lola_v_;
  std::vector<std::tuple<int, int, int, int>> coupled_;  // (q child, v child, q parent, v parent)
  std::vector<int> soles_;
  double dt_, filter_, mass_ = 0.0, touchdown_kg_ = 0.4, liftoff_kg_ = 0.15, support_share_ = 0.6;
  std::array<bool, 2> down_{true, true};
  int nv_ = 0, n_act_ = 0, support_ = 0;
  VectorXd q_, v_, nle_, hg_, hg_drift_, qdd_, qdd0_, contact_force_;
  Vec3 com_, com_velocity_;
  MatrixXd minv_, jcom_, ag_, p_, lam_s_;
  // the solve's work (members so that their storage is reused from one cycle to the next: solve and prioritize)
  MatrixXd js_, ajt_, support_inertia_, abar_, ajt_act_, phi_, metric_input_, g_, jac_;
  MatrixXd projector_, t_tilde_, b_, inertia_, gain_, projected_gain_, bu_;
  VectorXd js_drift_, bias_, force0_, drift_, error_, task_velocity_, task_qdd0_, residual_, gamma_;
  std::vector<MatrixXd> ts_;
  std::vector<VectorXd> residuals_;
  Metric metric_;
  Eigen::Matrix<double, 6, Eigen::Dynamic> frame_j_, frame_j_task_;
  std::vector<VectorXd> task_torques_;
  // estimator state
  VectorXd est_q_, est_v_, last_encoders_;
  std::vector<pin::SE3> feet_;
};

}  // namespace nao_kick
