#pragma once
// What the libFuzzer targets share: the models, and a check that aborts with one line naming
// the property (libFuzzer then saves the input that broke it as a crash file).
#include <Eigen/Core>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "fuzz_draw.hpp"

#define EXOCTL_FUZZ_CHECK(condition)                                                     \
  do {                                                                                   \
    if (!(condition)) {                                                                  \
      std::fprintf(stderr, "fuzz property violated: %s (%s:%d)\n", #condition, __FILE__, \
                   __LINE__);                                                            \
      std::abort();                                                                      \
    }                                                                                    \
  } while (0)

namespace exoctl::fuzz {

inline const std::string kExoUl7 = std::string(EXOCTL_MODELS_DIR) + "/exo-ul7.xml";
inline const std::string kLExos = std::string(EXOCTL_MODELS_DIR) + "/l-exos.xml";

/// Fills v from the next 8-byte doubles of the input (any bit pattern).
template <typename Derived>
void read(BytesDraw& draw, Eigen::DenseBase<Derived>& v) {
  for (Eigen::Index i = 0; i < v.size(); ++i) v.derived().data()[i] = draw.real();
}

/// Every |x_i| <= limit_i (and finite).
inline bool within(const Eigen::VectorXd& x, const Eigen::VectorXd& limit) {
  return x.allFinite() && (x.array().abs() <= limit.array()).all();
}

/// No more than this many control cycles per input: a long input is many cycles of one run.
constexpr int kMaxCycles = 256;

}  // namespace exoctl::fuzz
