#include <nanobind/eigen/dense.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include "exoctl/kinematics.hpp"
#include "exoctl/levant_differentiator.hpp"
#include "exoctl/models/robot_model.hpp"
#include "exoctl/velocity_observer.hpp"
#include "expose.hpp"

namespace nb = nanobind;
using namespace nb::literals;

namespace exoctl::bindings {

namespace {

std::size_t checked_index(const KinematicsState& state, std::size_t i) {
  if (i >= state.position_base.size()) {
    throw nb::index_error(("frame index " + std::to_string(i) + " out of range for " +
                           std::to_string(state.position_base.size()) + " frames")
                              .c_str());
  }
  return i;
}

void require_joints(const VelocityObserver& o, const char* name, Eigen::Index size) {
  if (size != o.model().nv) {
    throw nb::value_error((std::string(name) + " must have " + std::to_string(o.model().nv) +
                           " entries, got " + std::to_string(size))
                              .c_str());
  }
}

void require_own_state(const VelocityObserver& o, const VelocityObserverState& state) {
  if (state.v.size() != o.model().nv || state.data.oMi.size() != o.model().joints.size()) {
    throw nb::value_error("state was made for another VelocityObserver");
  }
}

// reset and correct: a joint vector and the observer's own state, both checked.
template <void (VelocityObserver::*method)(const Eigen::Ref<const Eigen::VectorXd>&,
                                           VelocityObserverState&) const noexcept>
void with_joint_vector(const VelocityObserver& o, const nb::DRef<const Eigen::VectorXd>& q,
                       VelocityObserverState& state) {
  require_joints(o, "q", q.size());
  require_own_state(o, state);
  (o.*method)(q, state);
}

void expose_velocity_observer(nb::module_& m) {
  bind_params<VelocityObserverParams>(m, "VelocityObserverParams");
  nb::class_<VelocityObserver>(
      m, "VelocityObserver",
      "Model-based joint velocity observer (exoctl/velocity_observer.hpp): "
      "pinocchio's ABA under the applied torque and a 3-axis force sensor's "
      "reading, corrected by the encoder positions with an alpha-beta-gamma "
      "gain whose error poles sit at bandwidth_hz.")
      .def(
          "__init__",
          [](VelocityObserver* self, const std::string& mjcf_path, VelocityObserverParams params) {
            new (self) VelocityObserver(models::load_robot_model(mjcf_path), std::move(params));
          },
          "mjcf_path"_a, "params"_a)
      .def_prop_ro("nv", [](const VelocityObserver& o) { return o.model().nv; })
      .def_prop_ro(
          "gains", [](const VelocityObserver& o) { return Eigen::Vector3d(o.gains()); },
          "(alpha, beta, gamma): q^ += alpha e, v^ += beta / dt e, d^ += 2 gamma / dt^2 e.")
      .def("reset", &with_joint_vector<&VelocityObserver::reset>, "q"_a, "state"_a,
           "Start at rest at q (nv,), rad.")
      .def("correct", &with_joint_vector<&VelocityObserver::correct>, "q_measured"_a, "state"_a,
           "Correct with the encoder reading (nv,), rad; the estimate is then state.v.")
      .def(
          "predict",
          [](const VelocityObserver& o, const nb::DRef<const Eigen::VectorXd>& tau,
             const Eigen::Vector3d& force, VelocityObserverState& state) {
            require_joints(o, "tau", tau.size());
            require_own_state(o, state);
            o.predict(tau, force, state);
          },
          "tau"_a, "force"_a, "state"_a,
          "Predict one period under tau (nv,), N m, and the sensor's force (3,), sensor frame, N.");

  nb::class_<VelocityObserverState>(m, "VelocityObserverState",
                                    "Preallocated buffers of one VelocityObserver.")
      .def(nb::init<const VelocityObserver&>(), "observer"_a)
      .def_prop_ro(
          "q", [](const VelocityObserverState& s) { return Eigen::VectorXd(s.q); }, "q^, rad.")
      .def_prop_ro(
          "v", [](const VelocityObserverState& s) { return Eigen::VectorXd(s.v); }, "v^, rad/s.")
      .def_prop_ro(
          "disturbance",
          [](const VelocityObserverState& s) { return Eigen::VectorXd(s.disturbance); },
          "d^, rad/s^2.");
}

void require_signals(const LevantDifferentiator& d, const LevantDifferentiatorState& state,
                     Eigen::Index size) {
  if (size != d.signals()) {
    throw nb::value_error(
        ("f must have " + std::to_string(d.signals()) + " entries, got " + std::to_string(size))
            .c_str());
  }
  if (state.z.rows() != d.signals() || state.z.cols() != d.params().order + 1) {
    throw nb::value_error("state was made for another LevantDifferentiator");
  }
}

void expose_levant_differentiator(nb::module_& m) {
  bind_params<LevantDifferentiatorParams>(m, "LevantDifferentiatorParams");
  nb::class_<LevantDifferentiator>(
      m, "LevantDifferentiator",
      "Levant's robust exact differentiator of order n "
      "(exoctl/levant_differentiator.hpp), one per signal: no model of what "
      "produces the signal, only L >= |f^(n+1)|.")
      .def(nb::init<Eigen::Index, LevantDifferentiatorParams>(), "signals"_a, "params"_a)
      .def_prop_ro("signals", &LevantDifferentiator::signals)
      .def_prop_ro_static(
          "lambdas",
          [](nb::handle) {
            return std::vector<double>(LevantDifferentiator::kLambda.begin(),
                                       LevantDifferentiator::kLambda.end());
          },
          "lambda_0 .. lambda_5 of Levant 2003.")
      .def(
          "reset",
          [](const LevantDifferentiator& d, const nb::DRef<const Eigen::VectorXd>& f,
             LevantDifferentiatorState& state) {
            require_signals(d, state, f.size());
            d.reset(f, state);
          },
          "f"_a, "state"_a, "z_0 = f (signals,), every derivative 0.")
      .def(
          "update",
          [](const LevantDifferentiator& d, const nb::DRef<const Eigen::VectorXd>& f,
             LevantDifferentiatorState& state) {
            require_signals(d, state, f.size());
            d.update(f, state);
          },
          "f"_a, "state"_a,
          "One sampling period ending with the reading f (signals,); non-finite: predicted.")
      .def(
          "predict",
          [](const LevantDifferentiator& d, LevantDifferentiatorState& state) {
            require_signals(d, state, d.signals());
            d.predict(state);
          },
          "state"_a, "One sampling period without a reading.");
  nb::class_<LevantDifferentiatorState>(m, "LevantDifferentiatorState",
                                        "Preallocated buffers of one LevantDifferentiator.")
      .def(nb::init<const LevantDifferentiator&>(), "differentiator"_a)
      .def_prop_ro(
          "z", [](const LevantDifferentiatorState& s) { return Eigen::MatrixXd(s.z); },
          "(signals, order + 1): column i the estimate of the i-th derivative.");
}

}  // namespace

void expose_kinematics(nb::module_& m) {
  expose_velocity_observer(m);
  expose_levant_differentiator(m);
  nb::class_<Kinematics>(m, "Kinematics",
                         "Forward kinematics and base-frame Jacobians of named frames of an MJCF "
                         "model (pinocchio). Constant; buffers live in a KinematicsState.")
      .def(
          "__init__",
          [](Kinematics* self, const std::string& mjcf_path, std::vector<std::string> frames,
             std::vector<std::string> pose_frames) {
            new (self) Kinematics(models::load_robot_model(mjcf_path),
                                  KinematicsParams{std::move(frames), std::move(pose_frames)});
          },
          "mjcf_path"_a, "frames"_a, "pose_frames"_a = std::vector<std::string>{},
          "Parameters\n----------\nmjcf_path : str\n    MJCF file read by pinocchio.\n"
          "frames : list of str\n    Frames with pose and Jacobian (MJCF sites, then bodies, "
          "then joints).\npose_frames : list of str\n    Frames with pose only; indices follow "
          "`frames`.")
      .def_prop_ro("nq", [](const Kinematics& k) { return k.model().nq; })
      .def_prop_ro("nv", [](const Kinematics& k) { return k.model().nv; })
      .def_prop_ro("frame_names", &Kinematics::frame_names)
      .def("frame_index", &Kinematics::frame_index, "name"_a)
      .def(
          "update",
          [](const Kinematics& k, const nb::DRef<const Eigen::VectorXd>& q,
             KinematicsState& state) {
            if (q.size() != k.model().nq) {
              throw nb::value_error(("q must have " + std::to_string(k.model().nq) +
                                     " entries, got " + std::to_string(q.size()))
                                        .c_str());
            }
            if (state.data.oMi.size() != k.model().joints.size() ||
                state.position_base.size() != k.frame_names().size()) {
              throw nb::value_error("state was made for another Kinematics");
            }
            k.update(q, state);
          },
          "q"_a, "state"_a,
          "Compute every frame's pose and Jacobian at configuration q (shape (nq,), rad) into "
          "state.");

  nb::class_<KinematicsState>(m, "KinematicsState", "Preallocated buffers of one Kinematics.")
      .def(nb::init<const Kinematics&>(), "kinematics"_a)
      .def(
          "position",
          [](const KinematicsState& s, std::size_t i) {
            return Eigen::Vector3d(s.position_base[checked_index(s, i)]);
          },
          "index"_a, "Frame origin in the base frame, shape (3,), m.")
      .def(
          "rotation",
          [](const KinematicsState& s, std::size_t i) {
            return Eigen::Matrix3d(s.rotation_base[checked_index(s, i)]);
          },
          "index"_a, "R_base_frame, shape (3, 3).")
      .def(
          "jacobian",
          [](const KinematicsState& s, std::size_t i) {
            if (i >= s.jacobian_base.size()) {
              throw nb::index_error(("frame " + std::to_string(i) + " has no Jacobian (" +
                                     std::to_string(s.jacobian_base.size()) +
                                     " frames with Jacobians)")
                                        .c_str());
            }
            return Eigen::MatrixXd(s.jacobian_base[i]);
          },
          "index"_a,
          "Geometric Jacobian [v; w] in base-frame axes, shape (6, nv) (LOCAL_WORLD_ALIGNED).");

  nb::register_exception_translator([](const std::exception_ptr& p, void*) {
    try {
      std::rethrow_exception(p);
    } catch (const std::invalid_argument& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    }
  });
}

}  // namespace exoctl::bindings
