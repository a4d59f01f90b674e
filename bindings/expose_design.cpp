// Bindings of the Theorem 1 certifier (certify.hpp): pointwise M_x eigenvalues, k_g, k_c.
#include <nanobind/eigen/dense.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <optional>

#include "exoctl/certify.hpp"
#include "expose.hpp"

namespace nb = nanobind;
using namespace nb::literals;

namespace exoctl::bindings {

namespace {
using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
}

void expose_design(nb::module_& m) {
  bind_params<CertifierParams>(m, "CertifierParams");
  nb::class_<Certifier>(
      m, "Certifier",
      "Pointwise quantities of Theorem 1 (seed 000, Eq. 21): eigenvalues of M_x = J^-T M J^-1, "
      "k_g(q) = |(dg_x/dq) J^-1|_2 (P3), k_c(q, u) = |C_x u| (P2), max |m_ij| (Remark 1) and "
      "sigma_min(J), with J the augmented Jacobian (Eqs. 3-4) or a plain square J_1.")
      .def("__init__", init_from_mjcf<Certifier, CertifierParams>(), "mjcf_path"_a, "params"_a)
      .def_prop_ro("joints", &Certifier::joints)
      .def_prop_ro("augmented", &Certifier::augmented)
      .def(
          "evaluate",
          [](const Certifier& c, const nb::DRef<const RowMatrix>& q,
             const nb::DRef<const RowMatrix>& directions, int threads) {
            if (q.cols() != c.joints() || directions.rows() != q.rows() ||
                directions.cols() != c.joints()) {
              throw nb::value_error(
                  ("q and directions must both be (N, " + std::to_string(c.joints()) + ")")
                      .c_str());
            }
            Eigen::MatrixXd out(q.rows(), 6);
            {
              nb::gil_scoped_release release;
              c.evaluate_batch(q, directions, threads, out);
            }
            return out;
          },
          "q"_a, "directions"_a, "threads"_a = 1,
          "q (N, n) joint values, rad; directions (N, n) task-velocity directions u. Returns (N, "
          "6): "
          "lambda_min(M_x), lambda_max(M_x), k_g(q), |C_x u|/|u|^2, max |m_ij|, sigma_min(J).")
      .def(
          "task_quantities",
          [](const Certifier& c, const Eigen::VectorXd& q) {
            Eigen::MatrixXd jacobian, mass_task;
            Eigen::VectorXd gravity_task;
            c.task_quantities(q, jacobian, mass_task, gravity_task);
            return nb::make_tuple(jacobian, mass_task, gravity_task);
          },
          "q"_a, "Returns (J (n, n), M_x (n, n), g_x (n,)) at joint values q (n,).");
}

}  // namespace exoctl::bindings
