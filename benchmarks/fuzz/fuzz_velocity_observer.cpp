// libFuzzer target: VelocityObserver correct() + predict() on the L-Exos (30 Hz, handle force
// sensor), fed readings q, torques and the sensor force as raw doubles. Properties: no crash, no
// sanitizer report, and a cycle with non-finite inputs (the others of physical size, |x| <= 1e3)
// leaves a finite estimate of physical size finite.
#include <cstddef>
#include <cstdint>

#include "exoctl/kinematics.hpp"
#include "exoctl/velocity_observer.hpp"
#include "fuzz_check.hpp"
#include "mjcf_model.hpp"  // cpp/tests: pinocchio reads the shipped MJCF

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const exoctl::VelocityObserver observer(exoctl::load_mjcf_model(exoctl::fuzz::kLExos),
                                                 {1e-3, 30.0, "handle_sensor"});
  const Eigen::Index n = observer.model().nv;
  exoctl::fuzz::BytesDraw draw(data, size);
  exoctl::VelocityObserverState state(observer);
  Eigen::VectorXd q(n), tau(n);
  Eigen::Vector3d force;
  exoctl::fuzz::read(draw, q);
  // Reset at a physical posture: from q = 1e222 rad any estimate overflows (the first finding,
  // regressions/velocity_observer/absurd-reset, was this, not the observer).
  if (!q.allFinite() || (q.array().abs() > 1e3).any()) q.setZero();
  observer.reset(q, state);
  for (int k = 0; k < exoctl::fuzz::kMaxCycles && !draw.empty(); ++k) {
    exoctl::fuzz::read(draw, q);
    exoctl::fuzz::read(draw, tau);
    exoctl::fuzz::read(draw, force);
    // Non-finite entries and entries of physical size only (|x| <= 1e3).
    const auto physical = [](const auto& v) {
      return (!v.array().isFinite() || v.array().abs() <= 1e3).all();
    };
    // From a finite estimate of physical size: earlier cycles of absurd readings (q = 1e89 rad)
    // drive it to 1e247, where any step overflows (regressions/velocity_observer/absurd-state,
    // a finding of the target, not of the observer).
    const auto physical_state = [&] {
      return state.q.allFinite() && state.v.allFinite() && state.disturbance.allFinite() &&
             physical(state.q) && physical(state.v) && physical(state.disturbance);
    };
    const bool was_physical = physical_state();
    observer.correct(q, state);
    observer.predict(tau, force, state);
    const bool inputs_finite = q.allFinite() && tau.allFinite() && force.allFinite();
    if (was_physical && !inputs_finite && physical(q) && physical(tau) && physical(force)) {
      EXOCTL_FUZZ_CHECK(state.q.allFinite() && state.v.allFinite() &&
                        state.disturbance.allFinite());
    }
  }
  return 0;
}
