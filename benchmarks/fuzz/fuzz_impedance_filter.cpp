// libFuzzer target: ImpedanceFilter::update (Eq. 13, M, B, D = 1, 20, 100), the properties of
// fuzz_reference.hpp. Replayed finding: regressions/<target>/overflowing-force.
#include "fuzz_reference.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const exoctl::ImpedanceFilter filter(
      {1e-3, Eigen::VectorXd::Constant(6, 1.0), Eigen::VectorXd::Constant(6, 20.0),
       Eigen::VectorXd::Constant(6, 100.0), exoctl::fuzz::kReferenceBounds});
  return exoctl::fuzz::fuzz_reference<exoctl::ImpedanceFilter, exoctl::ImpedanceFilterState>(
      filter, data, size,
      [](const exoctl::ImpedanceFilterState& before, const exoctl::ImpedanceFilterState& after) {
        return after.offset == before.offset && after.velocity == before.velocity;
      });
}
