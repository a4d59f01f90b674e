// libFuzzer target: PidAdmittance::update (Eqs. 14-15), the properties of fuzz_reference.hpp.
// Replayed finding: regressions/<target>/overflowing-force.
#include "fuzz_reference.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const exoctl::PidAdmittance admittance(
      {1e-3, Eigen::VectorXd::Constant(6, 0.01), Eigen::VectorXd::Constant(6, 0.001),
       Eigen::VectorXd::Constant(6, 1e-4), 20, exoctl::fuzz::kReferenceBounds});
  return exoctl::fuzz::fuzz_reference<exoctl::PidAdmittance, exoctl::PidAdmittanceState>(
      admittance, data, size,
      [](const exoctl::PidAdmittanceState& before, const exoctl::PidAdmittanceState& after) {
        return after.x_desired == before.x_desired && after.force_integral == before.force_integral;
      });
}
