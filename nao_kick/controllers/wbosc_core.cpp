// The Python module of the compiled WBOSC: NaoCore (wbosc_core.hpp: estimator, dynamics, tasks, prioritized solve)
// and KickCycle (kick_cycle.hpp: one control cycle of the WBOSC kick on a NaoCore).

#include "kick_cycle.hpp"

using namespace nao_kick;  // NOLINT: the module binds this namespace's classes


PYBIND11_MODULE(_wbosc_core, m) {
  m.doc() = "The WBOSC's compiled hot path: NaoCore (estimator, dynamics, tasks, solve) and KickCycle (a kick cycle)";
  // the solve's two numerical kernels, for their tests
  m.def("psd_lstsq", &psd_lstsq, py::arg("m"), py::arg("b"),
        "m⁺ b for a symmetric positive semi-definite m (ranks cut at 1e-9 of the largest pivot)");
  m.def("metric_products", [](const MatrixXd& m, const MatrixXd& x, const VectorXd& u) {
    if (m.rows() != m.cols() || x.cols() != m.rows() || u.size() != x.rows())
      throw std::invalid_argument("metric_products: m must be n × n, x d × n and u of size d");
    const Metric w(m);
    const MatrixXd b = w.half(x);
    return std::make_pair(w.inner(b), VectorXd(w.lift(b * u)));
  }, py::arg("m"), py::arg("x"), py::arg("u"),
        "(x W xᵀ, W xᵀ u) with W = m⁻¹ for a symmetric m (as the solve applies W)");
  py::class_<Pose>(m, "Pose")
      .def_readonly("rotation", &Pose::rotation)
      .def_readonly("translation", &Pose::translation);
  py::class_<NaoCore>(m, "NaoCore")
      .def(py::init<const py::list&, const py::list&, std::vector<int>, std::vector<int>,
                    std::vector<std::tuple<int, int, int, int>>, std::vector<int>, double, double,
                    std::tuple<double, double, double>>(),
           py::arg("joints"), py::arg("frames"), py::arg("lola_q"), py::arg("lola_v"), py::arg("coupled"),
           py::arg("soles"), py::arg("control_dt"), py::arg("velocity_filter"), py::arg("contact_thresholds"))
      .def("estimator_reset", &NaoCore::estimator_reset, py::arg("encoders"), py::arg("angles"), py::arg("fsr"))
      .def("estimator_set_support", &NaoCore::estimator_set_support, py::arg("foot"))
      .def("estimate", &NaoCore::estimate, py::arg("encoders"), py::arg("gyro"), py::arg("angles"), py::arg("fsr"))
      .def("ground_pose", &NaoCore::ground_pose, py::arg("foot"))
      .def("update", &NaoCore::update, py::arg("q"), py::arg("v"))
      .def("frame_pose", &NaoCore::frame_pose, py::arg("frame"))
      .def("frame_jacobian", &NaoCore::frame_jacobian, py::arg("frame"))
      .def("frame_drift", &NaoCore::frame_drift, py::arg("frame"))
      .def("solve", &NaoCore::solve, py::arg("contacts"), py::arg("tasks"),
           py::arg("contact_acceleration") = VectorXd(), py::arg("cop_box") = VectorXd())
      .def_property_readonly("mass", &NaoCore::mass)
      .def_property_readonly("q", &NaoCore::q)
      .def_property_readonly("v", &NaoCore::v)
      .def_property_readonly("com", &NaoCore::com)
      .def_property_readonly("com_velocity", &NaoCore::com_velocity)
      .def_property_readonly("hg", &NaoCore::hg)
      .def_property_readonly("hg_drift", &NaoCore::hg_drift)
      .def_property_readonly("M_inv", &NaoCore::m_inv)
      .def_property_readonly("nle", &NaoCore::nle)
      .def_property_readonly("task_torques", &NaoCore::task_torques)
      .def_property_readonly("P", &NaoCore::p)
      .def_property_readonly("qdd0", &NaoCore::qdd0)
      .def_property_readonly("contact_force", &NaoCore::contact_force)
      .def_property_readonly("estimator_q", &NaoCore::estimator_q)
      .def_property_readonly("estimator_v", &NaoCore::estimator_v)
      .def_property_readonly("support", &NaoCore::support)
      .def_property_readonly("estimator_down", &NaoCore::estimator_down);
  py::class_<CycleConfig>(m, "CycleConfig")
      .def(py::init<>())
      .def_readwrite("obs_time", &CycleConfig::obs_time)
      .def_readwrite("obs_joints", &CycleConfig::obs_joints)
      .def_readwrite("obs_gyro", &CycleConfig::obs_gyro)
      .def_readwrite("obs_angles", &CycleConfig::obs_angles)
      .def_readwrite("obs_fsr", &CycleConfig::obs_fsr)
      .def_readwrite("obs_ball_visible", &CycleConfig::obs_ball_visible)
      .def_readwrite("obs_ball", &CycleConfig::obs_ball)
      .def_readwrite("dt", &CycleConfig::dt)
      .def_readwrite("command_delay", &CycleConfig::command_delay)
      .def_readwrite("predict_state", &CycleConfig::predict_state)
      .def_readwrite("balance_enabled", &CycleConfig::balance_enabled)
      .def_readwrite("balance_first", &CycleConfig::balance_first)
      .def_readwrite("capture_point", &CycleConfig::capture_point)
      .def_readwrite("k_xi", &CycleConfig::k_xi)
      .def_readwrite("kp_z", &CycleConfig::kp_z)
      .def_readwrite("kd_z", &CycleConfig::kd_z)
      .def_readwrite("kp", &CycleConfig::kp)
      .def_readwrite("kd", &CycleConfig::kd)
      .def_readwrite("k_angular", &CycleConfig::k_angular)
      .def_readwrite("angular_rows_standing", &CycleConfig::angular_rows_standing)
      .def_readwrite("angular_rows_swinging", &CycleConfig::angular_rows_swinging)
      .def_readwrite("torso", &CycleConfig::torso)
      .def_readwrite("torso_below_kick", &CycleConfig::torso_below_kick)
      .def_readwrite("torso_frame", &CycleConfig::torso_frame)
      .def_readwrite("torso_kp", &CycleConfig::torso_kp)
      .def_readwrite("torso_kd", &CycleConfig::torso_kd)
      .def_readwrite("torso_swing_kp", &CycleConfig::torso_swing_kp)
      .def_readwrite("torso_swing_kd", &CycleConfig::torso_swing_kd)
      .def_readwrite("torso_lean", &CycleConfig::torso_lean)
      .def_readwrite("kick_kp", &CycleConfig::kick_kp)
      .def_readwrite("kick_kd", &CycleConfig::kick_kd)
      .def_readwrite("strike_kp", &CycleConfig::strike_kp)
      .def_readwrite("strike_kd", &CycleConfig::strike_kd)
      .def_readwrite("posture_kp", &CycleConfig::posture_kp)
      .def_readwrite("posture_kd", &CycleConfig::posture_kd)
      .def_readwrite("contact_kp", &CycleConfig::contact_kp)
      .def_readwrite("contact_kd", &CycleConfig::contact_kd)
      .def_readwrite("max_touchdown_wait", &CycleConfig::max_touchdown_wait)
      .def_readwrite("posture_target", &CycleConfig::posture_target)
      .def_readwrite("camera_frame", &CycleConfig::camera_frame)
      .def_readwrite("head_joints", &CycleConfig::head_joints)
      .def_readwrite("head_q", &CycleConfig::head_q)
      .def_readwrite("head_lower", &CycleConfig::head_lower)
      .def_readwrite("head_upper", &CycleConfig::head_upper)
      .def_readwrite("ball_radius", &CycleConfig::ball_radius)
      .def_readwrite("soles", &CycleConfig::soles)
      .def_readwrite("cop_boxes", &CycleConfig::cop_boxes)
      .def_readwrite("crouch", &CycleConfig::crouch)
      .def_readwrite("step_com_inward", &CycleConfig::step_com_inward)
      .def_readwrite("sole_center_x", &CycleConfig::sole_center_x)
      .def_readwrite("sole_center_y_outboard", &CycleConfig::sole_center_y_outboard)
      .def_readwrite("sole_half", &CycleConfig::sole_half)
      .def_readwrite("integration", &CycleConfig::integration)
      .def_readwrite("pure", &CycleConfig::pure)
      .def_readwrite("drift_correction", &CycleConfig::drift_correction)
      .def_readwrite("lookahead", &CycleConfig::lookahead)
      .def_readwrite("K", &CycleConfig::K)
      .def_readwrite("D", &CycleConfig::D)
      .def_readwrite("home", &CycleConfig::home)
      .def_readwrite("lower", &CycleConfig::lower)
      .def_readwrite("upper", &CycleConfig::upper)
      .def_readwrite("stiffness_actions", &CycleConfig::stiffness_actions);
  py::class_<CycleReferences>(m, "CycleReferences")
      .def_readonly("stance", &CycleReferences::stance)
      .def_readonly("single", &CycleReferences::single)
      .def_readonly("swinging", &CycleReferences::swinging)
      .def_readonly("striking", &CycleReferences::striking)
      .def_readonly("feet", &CycleReferences::feet)
      .def_readonly("com_xy", &CycleReferences::com_xy)
      .def_readonly("crouch", &CycleReferences::crouch)
      .def_readonly("foot", &CycleReferences::foot)
      .def_readonly("p", &CycleReferences::p)
      .def_readonly("v", &CycleReferences::v)
      .def_readonly("a", &CycleReferences::a)
      .def_readonly("yaw", &CycleReferences::yaw)
      .def_readonly("yaw_rate", &CycleReferences::yaw_rate)
      .def_readonly("torso_pitch", &CycleReferences::torso_pitch)
      .def_readonly("pitch", &CycleReferences::pitch)
      .def_readonly("pitch_rate", &CycleReferences::pitch_rate)
      .def_readonly("pitch_acceleration", &CycleReferences::pitch_acceleration);
  py::class_<KickCycle>(m, "KickCycle")
      .def(py::init<NaoCore&, CycleConfig>(), py::arg("core"), py::arg("config"), py::keep_alive<1, 2>())
      .def("reset", &KickCycle::reset, py::arg("left_xy"), py::arg("right_xy"), py::arg("com_height"))
      .def("set_plan", &KickCycle::set_plan, py::arg("kick"), py::arg("step"))
      .def("set_drift_correction", &KickCycle::set_drift_correction, py::arg("share"))
      .def("references", &KickCycle::references, py::arg("t"))
      .def("act", &KickCycle::act, py::arg("obs"))
      .def("plan_time", &KickCycle::plan_time, py::arg("t"), py::arg("down"))
      .def_property_readonly("delay", &KickCycle::delay)
      .def("replay", &KickCycle::replay)
      .def_property_readonly("last_state", &KickCycle::last_state)
      .def_property_readonly("failures", &KickCycle::failures);
}
