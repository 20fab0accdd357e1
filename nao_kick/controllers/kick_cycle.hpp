// One control cycle of the WBOSC kick, compiled: what wbosc_kick.py does in `act` between the kick
// plans — the state estimate with the feet's contacts from the FSRs (and its prediction to when the command
// acts), the plan's clock (it waits for a late touchdown), the
// plan's references (kick_planner.KickPlan, support_step.SupportStep), the gaze, the balance law (balance.py),
// the task set, the prioritized solve (NaoCore), the τ → q_des interface (interfaces.py) and the normalized action
// (nao_kick/robot/action.py). The Python code stays the reference: tests/test_wbosc_core.py holds the two to the
// same references and actions. Planning stays in Python; it hands each plan over with `set_plan`.
//
// Conventions as in wbosc_core.hpp; feet 0 = left, 1 = right; plan times [s] from the kick command.

#pragma once

#include <array>
#include <optional>
#include <tuple>
#include <type_traits>
#include <vector>

#include "wbosc_core.hpp"

namespace nao_kick {

using Vec2 = Eigen::Vector2d;
using Coefficients = Eigen::Matrix<double, 4, 3>;  // rows p0, h·v0, p1, h·v1 of a cubic Hermite segment
using SegmentSpec = std::tuple<double, double, Coefficients>;  // (t0, t1, coefficients)
using PitchSegmentSpec = std::tuple<double, double, Eigen::Vector4d>;  // a 1-D segment (the sole's pitch [rad])
// compiled.kick_spec: (foot, t_start, t_lift, t_retracted, t_strike, t_through, t_wrapped, t_recovered, t_landed,
// t_placed, shift, unshift, direction, support_com_x, strike_com_shift, sole_start, ball_xy, segments, pitch_segments)
using KickSpec = std::tuple<int, double, double, double, double, double, double, double, double, double, double,
                            double, double, double, double, Vec3, Vec2, std::vector<SegmentSpec>, std::vector<PitchSegmentSpec>>;
// compiled.step_spec: (foot, t_start, t_lift, t_apex, t_landed, t_done, shift, start, end, segments)
using StepSpec = std::tuple<int, double, double, double, double, double, double, Vec3, Vec3, std::vector<SegmentSpec>>;

inline double clamp01(double s) { return std::min(std::max(s, 0.0), 1.0); }

inline double smoothstep(double s) {  // kick_planner.smoothstep
  s = clamp01(s);
  return s * s * (3 - 2 * s);
}

// The value, first and second derivative at t of the cubic Hermite segment covering t (the last one past the end)
// among `segments` (t0, t1, coefficients: rows p0, h·v0, p1, h·v1): rows of a 3 × columns matrix.
template <class Spec>
auto hermite_at(const std::vector<Spec>& segments, double t) {
  const Spec* seg = &segments.back();
  for (const auto& candidate : segments)
    if (t < std::get<1>(candidate)) {
      seg = &candidate;
      break;
    }
  const auto& [t0, t1, c] = *seg;
  const double h = t1 - t0, s = clamp01((t - t0) / h), s2 = s * s, s3 = s2 * s;
  Eigen::Matrix<double, 3, 4> basis;
  basis << 2 * s3 - 3 * s2 + 1, s3 - 2 * s2 + s, -2 * s3 + 3 * s2, s3 - s2,
      (6 * s2 - 6 * s) / h, (3 * s2 - 4 * s + 1) / h, (-6 * s2 + 6 * s) / h, (3 * s2 - 2 * s) / h,
      (12 * s - 6) / (h * h), (6 * s - 4) / (h * h), (-12 * s + 6) / (h * h), (6 * s - 2) / (h * h);
  return Eigen::Matrix<double, 3, std::decay_t<decltype(c)>::ColsAtCompileTime>(basis * c);
}

// The controller's constants, filled in by WboscKickController (wbosc_kick.py) from its config and the model.
struct CycleConfig {
  // observation layout: where each reading starts
  int obs_time = 0, obs_joints = 0, obs_gyro = 0, obs_angles = 0, obs_fsr = 0, obs_ball_visible = 0, obs_ball = 0;
  double dt = 0.01;          // [s] control period
  double command_delay = 0;  // [s] from the reading to when the command acts
  bool predict_state = true;
  // balance (balance.py): capture point (k_xi, kp_z, kd_z) or centroidal momentum (kp, kd), angular damping
  bool balance_enabled = true, balance_first = true, capture_point = false;
  double k_xi = 0, kp_z = 0, kd_z = 0, kp = 0, kd = 0, k_angular = 0;
  std::vector<int> angular_rows_standing, angular_rows_swinging;  // rows (3-5) of h_G damped
  // the torso-upright task (optional)
  bool torso = false, torso_below_kick = false;
  int torso_frame = 0;
  double torso_kp = 0, torso_kd = 0, torso_swing_kp = 0, torso_swing_kd = 0;  // (while the kick leg swings)
  double torso_lean = 0;  // [rad] forward lean before the strike (WboscKickController._torso_pitch)
  double kick_kp = 0, kick_kd = 0, strike_kp = 0, strike_kd = 0, posture_kp = 0, posture_kd = 0;
  double contact_kp = 0, contact_kd = 0;  // the support feet held where they stand (WboscConfig.contact_gains)
  double max_touchdown_wait = 0.5;        // [s] the longest the plan waits for a late foot
  VectorXd posture_target;  // (25) [rad]; the head entries follow the gaze
  // gaze: the bottom camera's frame, HeadYaw/HeadPitch (LoLA index, q index, limits [rad])
  int camera_frame = 0;
  std::array<int, 2> head_joints{}, head_q{};
  Vec2 head_lower = Vec2::Zero(), head_upper = Vec2::Zero();
  double ball_radius = 0;  // [m]
  // geometry [m]
  std::array<int, 2> soles{};  // sole frames
  double crouch = 0, step_com_inward = 0, sole_center_x = 0, sole_center_y_outboard = 0;
  Vec2 sole_half = Vec2::Zero();  // half the sole, less the CoP margin
  std::vector<VectorXd> cop_boxes;  // per sole: (lo_x, lo_y, hi_x, hi_y) [m] of its CoP on one foot, sole frame
                                    // (WboscConfig.support_cop_margin); empty: the CoP is free
  // interface (interfaces.py): black box, or integration (lookahead [cycles], pure); both blend the speed they feed
  // forward (drift_correction: the measured share)
  bool integration = false, pure = false;
  double drift_correction = 1.0, lookahead = 1.0;  // (the Python side always sets drift_correction)
  VectorXd K, D;  // identified servo gains (25)
  // action (action.py)
  VectorXd home, lower, upper;
  int stiffness_actions = 0;  // trailing stiffness entries of the action, all 1 (full stiffness)
};

// A sole moving through Hermite segments over single support [t_lift, t_end), at `rest` outside it.
struct FootMotion {
  int foot = 0;
  double t_lift = 0, t_end = 0;
  Vec3 rest = Vec3::Zero();
  std::vector<SegmentSpec> segments;
  // heading: turns to `direction` over [t_lift, t_turned], holds it to t_hold, turns back by t_back
  bool turns = false;
  double direction = 0, t_turned = 0, t_hold = 0, t_back = 0;

  bool single_support(double t) const { return t_lift <= t && t < t_end; }

  // position, velocity, acceleration [m, m/s, m/s²] (robot frame) and yaw [rad], yaw rate [rad/s] at t
  void reference(double t, Vec3& p, Vec3& v, Vec3& a, double& yaw, double& yaw_rate) const {
    yaw = yaw_rate = 0.0;
    if (!single_support(t)) {
      p = rest;
      v.setZero();
      a.setZero();
      return;
    }
    const Mat3 pva = hermite_at(segments, t);
    p = pva.row(0).transpose();
    v = pva.row(1).transpose();
    a = pva.row(2).transpose();
    if (!turns) return;
    double s_turn, rate_scale, sign;
    if (t < t_turned) {
      rate_scale = t_turned - t_lift;
      s_turn = (t - t_lift) / rate_scale;
      yaw = direction * smoothstep(s_turn);
      sign = 1.0;
    } else if (t < t_hold) {
      yaw = direction;
      return;
    } else {
      rate_scale = t_back - t_hold;
      s_turn = (t - t_hold) / rate_scale;
      yaw = direction * (1 - smoothstep(s_turn));
      sign = -1.0;
    }
    s_turn = clamp01(s_turn);
    yaw_rate = sign * direction * 6 * s_turn * (1 - s_turn) / rate_scale;
  }
};

inline FootMotion foot_motion(int foot, double t_lift, double t_end, const Vec3& rest, std::vector<SegmentSpec> segments) {
  if (foot != 0 && foot != 1) throw std::invalid_argument("KickCycle: a foot is 0 (left) or 1 (right)");
  if (segments.empty()) throw std::invalid_argument("KickCycle: a foot motion needs segments");
  FootMotion m;
  m.foot = foot;
  m.t_lift = t_lift;
  m.t_end = t_end;
  m.rest = rest;
  m.segments = std::move(segments);
  return m;
}

struct Kick {  // the cycle's part of a KickPlan
  FootMotion motion;
  double t_start = 0, t_retracted = 0, t_strike = 0, t_through = 0, t_wrapped = 0, t_recovered = 0, t_landed = 0,
         shift = 0, unshift = 0;
  double support_com_x = 0, strike_com_shift = 0;  // [m] the CoM reference on one leg (KickPlan.com_ahead)
  Vec2 ball_xy = Vec2::Zero();
  std::vector<PitchSegmentSpec> pitch;  // KickPlan.pitch_segments, over [t_lift, t_recovered)

  // KickPlan.sole_pitch: the kick sole's pitch [rad] (toe down +), its rate [rad/s] and acceleration [rad/s²] at t
  void sole_pitch(double t, double& angle, double& rate, double& acceleration) const {
    angle = rate = acceleration = 0.0;
    if (pitch.empty() || t < motion.t_lift || t >= t_recovered) return;
    const Eigen::Vector3d pva = hermite_at(pitch, t);
    angle = pva(0);
    rate = pva(1);
    acceleration = pva(2);
  }

  double com_ahead(double t) const {  // KickPlan.com_ahead
    return support_com_x + strike_com_shift * (1.0 - smoothstep((t - t_wrapped) / (t_recovered - t_wrapped)));
  }

  double support_weight(double t) const {  // KickPlan.support_weight
    if (t < motion.t_lift) return smoothstep((t - t_start) / shift);
    if (t < motion.t_end) return 1.0;
    return 1.0 - smoothstep((t - motion.t_end) / unshift);
  }
};

struct Step {  // the cycle's part of a SupportStep
  FootMotion motion;
  double t_start = 0, t_apex = 0, t_landed = 0, shift = 0;
  Vec3 end = Vec3::Zero();
};

struct CycleReferences {  // what the plans ask of one cycle (WboscKickController's references at time t)
  int stance = 0;
  bool single = false, swinging = false, striking = false;
  std::array<Vec2, 2> feet;  // soles' ground positions [m]
  Vec2 com_xy = Vec2::Zero();
  double crouch = 0;  // 0…1 of CycleConfig::crouch
  int foot = 0;       // the foot in the air (if single)
  Vec3 p = Vec3::Zero(), v = Vec3::Zero(), a = Vec3::Zero();
  double yaw = 0, yaw_rate = 0;
  double torso_pitch = 0;  // [rad] forward +
  double pitch = 0, pitch_rate = 0, pitch_acceleration = 0;  // the kick sole's (Kick::sole_pitch), 0 while stepping
};

class KickCycle {
 public:
  KickCycle(NaoCore& core, CycleConfig config) : core_(core), c_(std::move(config)) {
    const int n = static_cast<int>(core_.lola_v_indices().size());
    for (const VectorXd* v : {&c_.posture_target, &c_.K, &c_.D, &c_.home, &c_.lower, &c_.upper})
      if (v->size() != n) throw std::invalid_argument("KickCycle: posture target, gains and limits need 25 values");
    if (!c_.cop_boxes.empty() && (c_.cop_boxes.size() != 2 || c_.cop_boxes[0].size() != 4 || c_.cop_boxes[1].size() != 4))
      throw std::invalid_argument("KickCycle: cop_boxes is empty or one (lo_x, lo_y, hi_x, hi_y) per sole");
    posture_target_ = c_.posture_target;
  }

  // a new episode: the soles' ground positions (xy [m]) and the standing CoM height [m]
  void reset(const Vec2& left_xy, const Vec2& right_xy, double com_height) {
    feet_start_ = {left_xy, right_xy};
    com_height_ = com_height;
    interface_qd_.reset();
    last_qdd_.reset();
    last_tasks_.clear();
    failures_ = 0;
    delay_ = 0.0;
    waiting_since_.reset();
    waited_ = {false, false};
  }

  // the black box's measured share of the fed-forward speed from now on (the latency probe's answer)
  void set_drift_correction(double share) { c_.drift_correction = share; }

  void set_plan(const KickSpec& kick, const std::optional<StepSpec>& step) {
    const auto& [foot, t_start, t_lift, t_retracted, t_strike, t_through, t_wrapped, t_recovered, t_landed, t_placed,
                 shift, unshift, direction, support_com_x, strike_com_shift, sole_start, ball_xy, segments, pitch_segments] = kick;
    kick_.motion = foot_motion(foot, t_lift, t_placed, sole_start, segments);
    kick_.motion.turns = true;
    kick_.motion.direction = direction;
    kick_.motion.t_turned = t_retracted;
    kick_.motion.t_hold = t_wrapped;
    kick_.motion.t_back = t_recovered;
    kick_.t_start = t_start;
    kick_.t_retracted = t_retracted;
    kick_.t_strike = t_strike;
    kick_.t_through = t_through;
    kick_.t_wrapped = t_wrapped;
    kick_.t_recovered = t_recovered;
    kick_.t_landed = t_landed;
    kick_.shift = shift;
    kick_.unshift = unshift;
    kick_.support_com_x = support_com_x;
    kick_.strike_com_shift = strike_com_shift;
    kick_.ball_xy = ball_xy;
    kick_.pitch = pitch_segments;
    step_.reset();
    if (step) {
      const auto& [s_foot, s_start, s_lift, s_apex, s_landed, s_done, s_shift, start, end, s_segments] = *step;
      step_ = Step{foot_motion(s_foot, s_lift, s_done, start, s_segments), s_start, s_apex, s_landed, s_shift, end};
    }
    planned_ = true;
  }

  CycleReferences references(double t) const {
    if (!planned_) throw std::runtime_error("KickCycle: no plan (set_plan first)");
    CycleReferences r;
    const bool stepping = step_ && t < step_->motion.t_end;
    const int kick_foot = kick_.motion.foot;
    r.stance = stepping ? kick_foot : 1 - kick_foot;
    r.feet = feet_start_;
    if (step_ && t >= step_->motion.t_end) r.feet[step_->motion.foot] = step_->end.head<2>();
    const Vec2 middle = 0.5 * (r.feet[0] + r.feet[1]);
    if (stepping) {
      const double weight = smoothstep((t - step_->t_start) / step_->shift);
      r.com_xy = middle + weight * (step_com_xy(r.feet, kick_foot) - middle);
      r.crouch = weight;
    } else {
      const Vec2 center = r.feet[r.stance] + Vec2(kick_.com_ahead(t), 0.0);
      const Vec2 start = step_ ? step_com_xy(r.feet, kick_foot) : middle;
      const double weight = kick_.support_weight(t);
      r.crouch = step_ && t < kick_.motion.t_lift ? 1.0 : weight;
      r.com_xy = t < kick_.motion.t_lift ? Vec2(start + weight * (center - start))
                                         : Vec2(middle + weight * (center - middle));
    }
    const FootMotion& motion = stepping ? step_->motion : kick_.motion;
    r.single = motion.single_support(t);
    r.swinging = kick_.t_retracted <= t && t < kick_.t_wrapped;
    r.foot = motion.foot;
    if (r.single) motion.reference(t, r.p, r.v, r.a, r.yaw, r.yaw_rate);
    if (!stepping) {
      kick_.sole_pitch(t, r.pitch, r.pitch_rate, r.pitch_acceleration);
      r.striking = 0.5 * (kick_.t_retracted + kick_.t_strike) <= t && t < kick_.t_through;
      const double lean = c_.torso_lean;
      r.torso_pitch = t < kick_.t_strike
                          ? lean * smoothstep((t - kick_.t_start) / (kick_.t_retracted - kick_.t_start))
                          : lean * (1.0 - smoothstep((t - kick_.t_strike) / (kick_.t_recovered - kick_.t_strike)));
    }
    return r;
  }

  // the action (25 joints + stiffness entries) for one observation, on the estimated state
  Eigen::VectorXf act(const Eigen::Ref<const Eigen::VectorXf>& obs) {
    const auto [q, v] = core_.estimate(reading(obs, c_.obs_joints, n_act()), reading(obs, c_.obs_gyro, 3),
                                       reading(obs, c_.obs_angles, 2), reading(obs, c_.obs_fsr, 8));
    const CycleReferences r = references(plan_time(obs(c_.obs_time), core_.estimator_down()));
    return control(obs, r, q, v);
  }

  // WboscKickController._plan_time: the plan's time at episode time t [s] given which feet are down — a foot
  // that touches down early in its put-down skips to its settling, the plan waits at the end of single support
  // for a foot that has not touched down (until it is first felt there, max_touchdown_wait at most; once per
  // put-down)
  double plan_time(double t, const std::array<bool, 2>& down) {
    if (!planned_) throw std::runtime_error("KickCycle: no plan (set_plan first)");
    double tau = t - delay_;
    // the step's foot is the one in question until the step ends, and while its touchdown is awaited after that
    const bool stepping = step_ && (tau < step_->motion.t_end ||
                                    (tau < step_->motion.t_end + c_.max_touchdown_wait && !waited_[1]));
    const FootMotion& motion = stepping ? step_->motion : kick_.motion;
    const double t_place = stepping ? step_->t_apex : kick_.t_recovered;
    const double t_landed = stepping ? step_->t_landed : kick_.t_landed;
    const double t_end = motion.t_end;
    const bool foot_down = down[motion.foot];
    if (t_place <= tau && tau < t_landed && foot_down) {
      tau = t_landed;
    } else if (t_end <= tau && tau < t_end + c_.max_touchdown_wait && !waited_[stepping]) {
      // one wait per put-down: until the foot is first felt, max_touchdown_wait at most
      if (!waiting_since_) waiting_since_ = t;
      if (!foot_down && t - *waiting_since_ < c_.max_touchdown_wait) {
        tau = t_end - 1e-9;
      } else {
        waited_[stepping] = true;
        waiting_since_.reset();
      }
    }
    delay_ = t - tau;
    return tau;
  }

  double delay() const { return delay_; }

  // the last cycle's dynamics update and prioritized solve again (benchmarks), nothing else changed
  void replay() {
    if (last_tasks_.empty()) throw std::runtime_error("KickCycle.replay: no cycle solved yet");
    core_.update(last_q_, last_v_);
    core_.solve(last_contacts_, last_tasks_, last_contact_acc_, last_cop_box_);
  }

  std::pair<VectorXd, VectorXd> last_state() const { return {last_q_, last_v_}; }
  int failures() const { return failures_; }

 private:
  int n_act() const { return static_cast<int>(core_.lola_v_indices().size()); }

  static VectorXd reading(const Eigen::Ref<const Eigen::VectorXf>& obs, int start, int size) {
    if (start < 0 || start + size > obs.size()) throw std::invalid_argument("KickCycle: observation too short");
    return obs.segment(start, size).cast<double>();
  }

  static double side(int foot) { return foot == 0 ? 1.0 : -1.0; }  // wbosc_kick._side: +1 left, −1 right

  Vec2 step_com_xy(const std::array<Vec2, 2>& feet, int stance) const {  // WboscKickController._step_com_xy
    return feet[stance] + Vec2(c_.sole_center_x, -side(stance) * c_.step_com_inward);
  }

  std::pair<Vec2, Vec2> sole_box(const Vec2& center, int foot) const {  // wbosc_kick._sole_box
    const Vec2 middle(center(0) + c_.sole_center_x, center(1) + side(foot) * c_.sole_center_y_outboard);
    return {middle - c_.sole_half, middle + c_.sole_half};
  }

  // the cycle after the support foot is set, at state (q, v) and the references r of the observation's time
  Eigen::VectorXf control(const Eigen::Ref<const Eigen::VectorXf>& obs, const CycleReferences& r, VectorXd q,
                          VectorXd v) {
    const VectorXd encoders = reading(obs, c_.obs_joints, n_act());
    VectorXd joints = encoders;
    const double delay = c_.command_delay;
    if (c_.predict_state && last_qdd_ && delay > 0) {  // the state when the command acts, with the last q̈
      const VectorXd& qdd = *last_qdd_;
      q = pin::integrate(core_.model(), q, VectorXd(v * delay + 0.5 * qdd * delay * delay));
      v += qdd * delay;
      for (int i = 0; i < n_act(); ++i) joints(i) = q(core_.lola_q_indices()[i]);
    }
    const bool visible = obs(c_.obs_ball_visible) > 0;
    const Vec2 ball = visible ? Vec2(reading(obs, c_.obs_ball, 2)) : kick_.ball_xy;
    VectorXd torque, qdd;
    if (!solve_at(q, v, r, ball, torque, qdd)) {  // a fall under way: hold the posture
      last_qdd_.reset();
      ++failures_;
      return action(encoders);
    }
    last_qdd_ = qdd;
    VectorXd qd(n_act()), qdd_act(n_act());
    for (int i = 0; i < n_act(); ++i) {
      qd(i) = v(core_.lola_v_indices()[i]);
      qdd_act(i) = qdd(core_.lola_v_indices()[i]);
    }
    return action(interface_targets(joints, qd, torque, qdd_act));
  }

  bool solve_at(const VectorXd& q, const VectorXd& v, const CycleReferences& r, const Vec2& ball, VectorXd& torque,
                VectorXd& qdd) {
    core_.update(q, v);
    look_at(q, ball);
    const double com_height = com_height_ - c_.crouch * r.crouch;
    std::pair<Vec2, Vec2> polygon;
    std::vector<int> contacts;
    if (r.single) {
      polygon = sole_box(r.feet[r.stance], r.stance);
      contacts = {c_.soles[r.stance]};
    } else {
      const auto [lo_l, hi_l] = sole_box(r.feet[0], 0);
      const auto [lo_r, hi_r] = sole_box(r.feet[1], 1);
      polygon = {lo_l.cwiseMin(lo_r), hi_l.cwiseMax(hi_r)};
      contacts = {c_.soles[0], c_.soles[1]};
    }
    VectorXd contact_acc(6 * static_cast<Eigen::Index>(contacts.size()));  // _contact_accelerations
    for (size_t k = 0; k < contacts.size(); ++k) {
      const Pose ground = core_.ground_pose(contacts[k] == c_.soles[0] ? 0 : 1);
      const pin::SE3& now = core_.placement(contacts[k]);
      Eigen::Matrix<double, 6, 1> error;
      error.head<3>() = ground.translation - now.translation();
      error.tail<3>() = pin::log3(Mat3(ground.rotation * now.rotation().transpose()));
      contact_j_.resize(6, v.size());
      core_.frame_jacobian_into(contacts[k], contact_j_);
      contact_acc.segment<6>(6 * k) = c_.contact_kp * error - c_.contact_kd * (contact_j_ * v);
    }
    std::vector<TaskSpec> upper;
    if (c_.balance_enabled) upper.push_back(balance_task(r.com_xy, com_height, polygon, r.swinging));
    if (c_.torso) {  // upright (leaning as the plan asks): roll 0, the yaw as it is
      const Mat3 target = yaw_rotation(yaw_of(core_.placement(c_.torso_frame).rotation())) *
                          pin::rpy::rpyToMatrix(0.0, r.torso_pitch, 0.0);
      upper.emplace_back(kFrame, c_.torso_frame, std::vector<int>{3, 4}, r.swinging ? c_.torso_swing_kp : c_.torso_kp,
                         r.swinging ? c_.torso_swing_kd : c_.torso_kd, VectorXd(), target, VectorXd::Zero(2),
                         VectorXd::Zero(2));
    }
    std::vector<TaskSpec> tasks;
    if (!r.single) {
      tasks = std::move(upper);
    } else {
      // the sole turned by the yaw, then pitched about its own y axis y' = (−sin yaw, cos yaw, 0)
      const double c = std::cos(r.yaw), s = std::sin(r.yaw);
      VectorXd v_ref(6), a_ref(6);
      v_ref << r.v, -s * r.pitch_rate, c * r.pitch_rate, r.yaw_rate;
      a_ref << r.a, -s * r.pitch_acceleration - c * r.pitch_rate * r.yaw_rate,
          c * r.pitch_acceleration - s * r.pitch_rate * r.yaw_rate, 0.0;
      const TaskSpec kick(kFrame, c_.soles[r.foot], std::vector<int>{0, 1, 2, 3, 4, 5},
                          r.striking ? c_.strike_kp : c_.kick_kp, r.striking ? c_.strike_kd : c_.kick_kd,
                          VectorXd(r.p), Mat3(yaw_rotation(r.yaw) * pin::rpy::rpyToMatrix(0.0, r.pitch, 0.0)), v_ref,
                          a_ref);
      if (c_.torso && c_.torso_below_kick) {  // [balance,] kick, torso — or kick[, balance], torso
        if (!c_.balance_first) tasks.push_back(kick);
        tasks.insert(tasks.end(), upper.begin(), upper.end() - 1);
        if (c_.balance_first) tasks.push_back(kick);
        tasks.push_back(upper.back());
      } else {
        if (!c_.balance_first) tasks.push_back(kick);
        tasks.insert(tasks.end(), upper.begin(), upper.end());
        if (c_.balance_first) tasks.push_back(kick);
      }
    }
    const int n = n_act();
    tasks.emplace_back(kPosture, 0, std::vector<int>{}, c_.posture_kp, c_.posture_kd, posture_target_, Mat3::Identity(),
                       VectorXd::Zero(n), VectorXd::Zero(n));
    last_q_ = q;
    last_v_ = v;
    last_contacts_ = std::move(contacts);  // kept for replay(), solved from where they are kept
    last_tasks_ = std::move(tasks);
    last_contact_acc_ = std::move(contact_acc);
    last_cop_box_ = r.single && !c_.cop_boxes.empty() ? c_.cop_boxes[r.stance] : VectorXd();
    std::tie(torque, qdd) = core_.solve(last_contacts_, last_tasks_, last_contact_acc_, last_cop_box_);
    return std::isfinite(torque.sum() + qdd.sum());
  }

  // the balance law's momentum task (balance._MomentumBalance.update)
  TaskSpec balance_task(const Vec2& reference, double com_height, const std::pair<Vec2, Vec2>& polygon,
                        bool swinging) {
    const Vec3 com = core_.com(), com_velocity = core_.com_velocity();
    Vec3 acc;
    if (c_.capture_point) {
      const double omega = std::sqrt(kGravity / std::max(com(2), 0.05));
      const Vec2 xi = com.head<2>() + com_velocity.head<2>() / omega;
      const Vec2 cop = (xi + (c_.k_xi / omega) * (xi - reference)).cwiseMax(polygon.first).cwiseMin(polygon.second);
      acc.head<2>() = omega * omega * (com.head<2>() - cop);
      acc(2) = c_.kp_z * (com_height - com(2)) - c_.kd_z * com_velocity(2);
    } else {
      const Vec2 xy = reference.cwiseMax(polygon.first).cwiseMin(polygon.second);
      acc = c_.kp * (Vec3(xy(0), xy(1), com_height) - com) - c_.kd * com_velocity;
    }
    const std::vector<int>& angular = swinging ? c_.angular_rows_swinging : c_.angular_rows_standing;
    std::vector<int> rows{0, 1, 2};
    rows.insert(rows.end(), angular.begin(), angular.end());
    VectorXd rate(rows.size());
    rate.head<3>() = core_.mass() * acc;
    const VectorXd hg = core_.hg();
    for (size_t k = 0; k < angular.size(); ++k) rate(3 + k) = -c_.k_angular * hg(angular[k]);
    const auto dim = static_cast<Eigen::Index>(rows.size());
    return {kMomentum, 0, rows, 0.0, 0.0, VectorXd(), Mat3::Identity(), VectorXd::Zero(dim), rate};
  }

  // head targets centring the ball in the bottom camera (WboscKickController._look_at)
  void look_at(const VectorXd& q, const Vec2& ball) {
    const pin::SE3& camera = core_.placement(c_.camera_frame);
    const Vec3 local = camera.rotation().transpose() * (Vec3(ball(0), ball(1), c_.ball_radius) - camera.translation());
    const double errors[2] = {std::atan2(local(1), local(0)), std::atan2(-local(2), std::hypot(local(0), local(1)))};
    for (int k = 0; k < 2; ++k)
      posture_target_(c_.head_joints[k]) =
          std::min(std::max(q(c_.head_q[k]) + errors[k], c_.head_lower(k)), c_.head_upper(k));
  }

  VectorXd interface_targets(const VectorXd& q, const VectorXd& qd, const VectorXd& torque, const VectorXd& qdd) {
    // interfaces.blended_velocity: both interfaces feed forward the measured speed blended with the integrated one
    const VectorXd velocity = interface_qd_ && c_.drift_correction != 1.0
                                  ? VectorXd(c_.drift_correction * qd + (1 - c_.drift_correction) * *interface_qd_)
                                  : qd;
    interface_qd_ = velocity + qdd * c_.dt;
    if (!c_.integration) return q + ((torque + c_.D.cwiseProduct(velocity)).array() / c_.K.array()).matrix();
    const double h = c_.lookahead * c_.dt;
    const VectorXd qd_next = velocity + qdd * h;
    const VectorXd q_next = q + velocity * h + 0.5 * qdd * h * h;
    if (c_.pure) return q_next;
    return q_next + ((torque + c_.D.cwiseProduct(qd_next)).array() / c_.K.array()).matrix();
  }

  Eigen::VectorXf action(const VectorXd& targets) const {  // action.targets_to_action, then the stiffness
    const int n = n_act();
    Eigen::VectorXf out(n + c_.stiffness_actions);
    for (int i = 0; i < n; ++i) {
      const double d = std::min(std::max(targets(i), c_.lower(i)), c_.upper(i)) - c_.home(i);
      out(i) = static_cast<float>(d >= 0.0 ? d / (c_.upper(i) - c_.home(i)) : d / (c_.home(i) - c_.lower(i)));
    }
    out.tail(c_.stiffness_actions).setOnes();
    return out;
  }

  static constexpr double kGravity = 9.81;  // as balance.GRAVITY
  NaoCore& core_;
  CycleConfig c_;
  VectorXd posture_target_;
  std::array<Vec2, 2> feet_start_{Vec2::Zero(), Vec2::Zero()};
  double com_height_ = 0;
  Kick kick_;
  std::optional<Step> step_;
  bool planned_ = false;
  std::optional<VectorXd> interface_qd_, last_qdd_;
  VectorXd last_q_, last_v_;
  std::vector<int> last_contacts_;
  std::vector<TaskSpec> last_tasks_;
  VectorXd last_contact_acc_, last_cop_box_;
  MatrixXd contact_j_;  // a support sole's Jacobian (its storage reused from one cycle to the next)
  int failures_ = 0;
  double delay_ = 0.0;  // [s] the plan's clock behind the episode's (plan_time)
  std::optional<double> waiting_since_;
  std::array<bool, 2> waited_{false, false};  // the kick's put-down, the support step's: its wait is over
};

}  // namespace nao_kick
