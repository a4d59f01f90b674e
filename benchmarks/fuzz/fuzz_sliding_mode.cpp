// libFuzzer target: SlidingModeForcePosition::update (L-Exos gains, 4 joints), with and without
// the time-base generator (the input's first byte picks), fed time steps, q, dq, q_d, dq_d,
// lambda, lambda_d and J_phi as raw doubles. Properties: the torque is finite and within its
// limit, and a flagged fault commands zero torque.
#include <cstddef>
#include <cstdint>

#include "exoctl/sliding_mode.hpp"
#include "fixtures.hpp"
#include "fuzz_check.hpp"

namespace {

exoctl::SlidingModeParams gains(bool time_base_generator) {
  exoctl::SlidingModeParams p = exoctl::testing::lexos_gains(4);
  p.use_time_base_generator = time_base_generator;
  p.time_base_generator = {0.8, 1.5, 0.01};
  return p;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const exoctl::SlidingModeForcePosition controllers[2] = {{4, gains(false)},
                                                                  {4, gains(true)}};
  if (size == 0) return 0;
  const exoctl::SlidingModeForcePosition& smc = controllers[data[0] % 2];
  exoctl::fuzz::BytesDraw draw(data + 1, size - 1);
  exoctl::SlidingModeState state(4);
  exoctl::SlidingModeOutput output(4);
  exoctl::SlidingModeInput in(4);
  smc.reset(state);
  for (int k = 0; k < exoctl::fuzz::kMaxCycles && !draw.empty(); ++k) {
    in.time += draw.real();
    exoctl::fuzz::read(draw, in.q);
    exoctl::fuzz::read(draw, in.dq);
    exoctl::fuzz::read(draw, in.q_desired);
    exoctl::fuzz::read(draw, in.dq_desired);
    in.lambda = draw.real();
    in.lambda_desired = draw.real();
    exoctl::fuzz::read(draw, in.constraint_jacobian);
    smc.update(in, state, output);
    EXOCTL_FUZZ_CHECK(exoctl::fuzz::within(output.tau, smc.params().torque_limit));
    if (output.flags.fault) EXOCTL_FUZZ_CHECK(output.tau.isZero(0));
  }
  return 0;
}
