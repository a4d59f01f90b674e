// libFuzzer target: PidAdmittance::update (Eqs. 14-15), six axes with a deadband, velocity and
// workspace bounds, fed forces as raw doubles. Properties: the reference stays inside the
// workspace and under the velocity limit, and a non-finite force (or one too large to integrate)
// sets fault and leaves the state untouched. Replayed finding: regressions/<target>/overflowing-force.
#include <cstddef>
#include <cstdint>

#include "exoctl/admittance.hpp"
#include "fuzz_check.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const exoctl::ReferenceBounds bounds{Eigen::VectorXd::Constant(6, 0.5), Eigen::VectorXd::Constant(6, 0.25),
                                              Eigen::VectorXd::Constant(6, -0.5), Eigen::VectorXd::Constant(6, 0.75)};
  static const exoctl::PidAdmittance admittance({1e-3, Eigen::VectorXd::Constant(6, 0.01), Eigen::VectorXd::Constant(6, 0.001),
                                                 Eigen::VectorXd::Constant(6, 1e-4), 20, bounds});
  exoctl::fuzz::BytesDraw draw(data, size);
  exoctl::PidAdmittanceState state(6);
  exoctl::ReferenceOutput output(6);
  Eigen::VectorXd force(6), x0(6);
  exoctl::fuzz::read(draw, x0);
  if (!x0.allFinite()) x0.setZero();
  x0 = x0.cwiseMax(bounds.workspace_lower).cwiseMin(bounds.workspace_upper);
  admittance.reset(x0, state);
  for (int k = 0; k < exoctl::fuzz::kMaxCycles && !draw.empty(); ++k) {
    exoctl::fuzz::read(draw, force);
    const Eigen::VectorXd x_before = state.x_desired, integral_before = state.force_integral;
    admittance.update(force, state, output);
    // A non-finite force, or one too large to integrate, is a fault that leaves the state as it was.
    if (!force.allFinite()) EXOCTL_FUZZ_CHECK(output.fault);
    if (output.fault) {
      EXOCTL_FUZZ_CHECK(state.x_desired == x_before && state.force_integral == integral_before);
      continue;
    }
    EXOCTL_FUZZ_CHECK(output.x_desired.allFinite() && (output.x_desired.array() >= bounds.workspace_lower.array()).all() &&
                      (output.x_desired.array() <= bounds.workspace_upper.array()).all());
    EXOCTL_FUZZ_CHECK(exoctl::fuzz::within(output.xdot_desired, bounds.velocity_limit));
  }
  return 0;
}
