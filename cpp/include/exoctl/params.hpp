#pragma once
// Validation of parameters at construction (never inside update()): every failure throws
// std::invalid_argument with the field and the numbers, e.g. "Kd must have 7 entries, got 6".

#include <Eigen/Core>
#include <cmath>
#include <cstdio>
#include <initializer_list>
#include <stdexcept>
#include <string>

namespace exoctl::params {

inline std::string number(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%g", value);
  return buffer;
}

inline void require(bool condition, const std::string& message) {
  if (!condition) throw std::invalid_argument(message);
}

inline void require_size(const std::string& name, const Eigen::Ref<const Eigen::VectorXd>& value,
                         Eigen::Index size) {
  require(value.size() == size, name + " must have " + std::to_string(size) + " entries, got " +
                                    std::to_string(value.size()));
}

inline void require_finite(const std::string& name, double value) {
  require(std::isfinite(value), name + " must be finite, got " + number(value));
}

inline void require_positive(const std::string& name, double value) {
  require(std::isfinite(value) && value > 0, name + " must be > 0, got " + number(value));
}

inline void require_nonnegative(const std::string& name, double value) {
  require(std::isfinite(value) && value >= 0, name + " must be >= 0, got " + number(value));
}

/// Each entry finite and > 0 (or >= 0 when allow_zero).
inline void require_positive(const std::string& name,
                             const Eigen::Ref<const Eigen::VectorXd>& value,
                             bool allow_zero = false) {
  for (Eigen::Index i = 0; i < value.size(); ++i) {
    const double v = value[i];
    require(std::isfinite(v) && (allow_zero ? v >= 0 : v > 0),
            name + "[" + std::to_string(i) + "] must be " + (allow_zero ? ">= 0" : "> 0") +
                ", got " + number(v));
  }
}

/// A per-axis gain vector of a law, for require_gains.
struct Gain {
  const char* name;
  const Eigen::VectorXd& value;
  bool allow_zero = false;  ///< >= 0 instead of > 0
};

/// Every gain has `size` entries (all sizes checked first, in order), then each entry is finite
/// and > 0 (>= 0 where allowed).
inline void require_gains(Eigen::Index size, std::initializer_list<Gain> gains) {
  for (const Gain& g : gains) require_size(g.name, g.value, size);
  for (const Gain& g : gains) require_positive(g.name, g.value, g.allow_zero);
}

/// An empty vector means "the default for every entry": it becomes `size` copies of `fill`.
inline void fill_if_empty(Eigen::VectorXd& value, Eigen::Index size, double fill) {
  if (value.size() == 0) value = Eigen::VectorXd::Constant(size, fill);
}

/// Each entry > 0, +inf allowed (meaning "no bound").
inline void require_bound(const std::string& name, const Eigen::Ref<const Eigen::VectorXd>& value) {
  for (Eigen::Index i = 0; i < value.size(); ++i) {
    require(
        !std::isnan(value[i]) && value[i] > 0,
        name + "[" + std::to_string(i) + "] must be > 0 (inf for none), got " + number(value[i]));
  }
}

}  // namespace exoctl::params
