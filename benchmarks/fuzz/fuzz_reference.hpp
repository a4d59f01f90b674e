#pragma once
// The body shared by the targets of seed 000's reference generators (fuzz_pid_admittance,
// fuzz_impedance_filter): six axes with a deadband, velocity and workspace bounds, fed forces as
// raw doubles. Properties: the reference stays inside the workspace and under the velocity limit,
// and a non-finite force (or one too large to integrate) sets fault and leaves the state untouched.
#include <cstddef>
#include <cstdint>

#include "exoctl/admittance.hpp"
#include "fuzz_check.hpp"

namespace exoctl::fuzz {

inline const ReferenceBounds kReferenceBounds{
    Eigen::VectorXd::Constant(6, 0.5), Eigen::VectorXd::Constant(6, 0.25),
    Eigen::VectorXd::Constant(6, -0.5), Eigen::VectorXd::Constant(6, 0.75)};

/// `unchanged(before, after)`: the parts of the state a fault must leave as they were.
template <typename Filter, typename State, typename Unchanged>
int fuzz_reference(const Filter& filter, const std::uint8_t* data, std::size_t size,
                   Unchanged unchanged) {
  const ReferenceBounds& bounds = kReferenceBounds;
  BytesDraw draw(data, size);
  State state(6);
  ReferenceOutput output(6);
  Eigen::VectorXd force(6), x0(6);
  read(draw, x0);
  if (!x0.allFinite()) x0.setZero();
  x0 = x0.cwiseMax(bounds.workspace_lower).cwiseMin(bounds.workspace_upper);
  filter.reset(x0, state);
  for (int k = 0; k < kMaxCycles && !draw.empty(); ++k) {
    read(draw, force);
    const State before = state;
    filter.update(force, state, output);
    if (!force.allFinite()) EXOCTL_FUZZ_CHECK(output.fault);
    if (output.fault) {
      EXOCTL_FUZZ_CHECK(unchanged(before, state));
      continue;
    }
    EXOCTL_FUZZ_CHECK(output.x_desired.allFinite() &&
                      (output.x_desired.array() >= bounds.workspace_lower.array()).all() &&
                      (output.x_desired.array() <= bounds.workspace_upper.array()).all());
    EXOCTL_FUZZ_CHECK(within(output.xdot_desired, bounds.velocity_limit));
  }
  return 0;
}

}  // namespace exoctl::fuzz
