#include "exoctl/controller_factories.hpp"

#include <cmath>
#include <pinocchio/algorithm/rnea.hpp>
#include <stdexcept>

#include "exoctl/params.hpp"

namespace exoctl {

pinocchio::Model with_inertia_error(pinocchio::Model model, double mass_scale,
                                    const Eigen::Vector3d& com_shift) {
  params::require(std::isfinite(mass_scale) && mass_scale > 0 && com_shift.allFinite(),
                  "model_mass_scale must be > 0 and model_com_shift finite");
  for (std::size_t i = 1; i < model.inertias.size(); ++i) {
    const pinocchio::Inertia& link = model.inertias[i];
    pinocchio::Symmetric3 rotational = link.inertia();  // about the centre of mass
    rotational.data() *= mass_scale;
    model.inertias[i] =
        pinocchio::Inertia(mass_scale * link.mass(), link.lever() + com_shift, rotational);
  }
  return model;
}

Eigen::VectorXd model_gravity(const pinocchio::Model& model, const Eigen::VectorXd& q,
                              double mass_scale, const Eigen::Vector3d& com_shift) {
  const pinocchio::Model wrong = with_inertia_error(model, mass_scale, com_shift);
  params::require(q.size() == wrong.nq, "q must have " + std::to_string(wrong.nq) +
                                            " entries, got " + std::to_string(q.size()));
  pinocchio::Data data(wrong);
  return pinocchio::computeGeneralizedGravity(wrong, data, q);
}

PipelineController make_pipeline_controller(const pinocchio::Model& robot,
                                            TaskSpacePipelineParams params) {
  return PipelineController(TaskSpacePipeline(robot, std::move(params)));
}

SlidingModeController make_sliding_mode_controller(const pinocchio::Model& robot,
                                                   const SlidingModeSetup& s) {
  const auto n = static_cast<Eigen::Index>(s.actuated.size());
  const bool filtered = s.velocity_estimate == "encoder-filter",
             differentiated = s.velocity_estimate == "differentiator",
             observed = s.velocity_estimate == "model-observer";
  params::require(
      filtered || differentiated || observed,
      "velocity_estimate must be encoder-filter, differentiator or model-observer, got '" +
          s.velocity_estimate + "'");
  SlidingModeForcePosition law(n, s.law);
  std::optional<VelocityObserver> observer;
  if (observed) {
    observer.emplace(with_inertia_error(robot, s.model_mass_scale, s.model_com_shift),
                     VelocityObserverParams{s.law.dt, s.velocity_observer_hz, s.sensor_frame});
  }
  std::optional<LevantDifferentiator> levant;
  if (differentiated) {
    LevantDifferentiatorParams p = s.differentiator;
    p.dt = s.law.dt;  // one period: the law's
    levant.emplace(robot.nv, p);
  }
  std::optional<SlidingModeController::Start> start;
  if (s.start_q_desired.size() > 0) {
    SlidingModeParams position_only = s.law;  // Sec. VI-A: the same law without the force loop
    position_only.force_control = false;
    position_only.use_time_base_generator = false;
    start.emplace(SlidingModeController::Start{SlidingModeForcePosition(n, position_only),
                                               s.start_q_desired, s.start_dq_desired,
                                               s.start_average_steps});
  }
  return SlidingModeController(std::move(law),
                               Kinematics(robot, {{s.task_frame}, {s.sensor_frame}}), s.actuated,
                               s.sensor, PlaneConstraint{s.plane_normal, s.plane_offset},
                               {s.q_desired, s.dq_desired, s.lambda_desired, s.engage_torque},
                               std::move(observer), std::move(levant), std::move(start));
}

}  // namespace exoctl
