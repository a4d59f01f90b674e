#pragma once
// pinocchio's library ships its algorithms (aba, crba, rnea, ...) compiled for Eigen::Ref
// arguments (PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION declares them extern). Called with a plain
// VectorXd, the templates are compiled again in every translation unit, about a minute of CPU each;
// called through as_ref they link to the library's copy. A Ref of a VectorXd only points at it.

#include <Eigen/Core>

namespace exoctl {

inline Eigen::Ref<const Eigen::VectorXd> as_ref(const Eigen::VectorXd& v) noexcept { return v; }

}  // namespace exoctl
