#pragma once
#include <nanobind/nanobind.h>
#include <nanobind/stl/string.h>

#include <boost/pfr/core.hpp>
#include <boost/pfr/core_name.hpp>
#include <string>
#include <string_view>
#include <utility>

#include "exoctl/models/robot_model.hpp"

namespace exoctl::bindings {
void expose_kinematics(nanobind::module_& m);
void expose_controllers(nanobind::module_& m);
void expose_pipeline(nanobind::module_& m);
void expose_controller_factories(nanobind::module_& m);
void expose_sim(nanobind::module_& m);
void expose_design(nanobind::module_& m);
void expose_safety(nanobind::module_& m);
void expose_models(nanobind::module_& m);
void expose_device(nanobind::module_& m);
/// exoctl._core.device.canopen, after expose_device.
void expose_canopen(nanobind::module_& m);

/// The `__init__(mjcf_path, params)` of a T built from the robot model of an MJCF file (read by
/// pinocchio) and its Params.
template <typename T, typename Params>
auto init_from_mjcf() {
  return [](T* self, const std::string& mjcf_path, Params params) {
    new (self) T(models::load_robot_model(mjcf_path), std::move(params));
  };
}

namespace detail {
template <typename Params, std::size_t... Field>
void def_fields(nanobind::class_<Params>& cls, std::index_sequence<Field...>) {
  constexpr auto names = boost::pfr::names_as_array<Params>();
  // As def_rw does: the getter returns a reference kept alive by the struct, the setter assigns.
  (cls.def_prop_rw(
       std::string(names[Field]).c_str(),
       [](const Params& p) -> const auto& { return boost::pfr::get<Field>(p); },
       [](Params& p, const boost::pfr::tuple_element_t<Field, Params>& value) {
         boost::pfr::get<Field>(p) = value;
       }),
   ...);
}
}  // namespace detail

/// The class of a Params struct (an aggregate): default-constructible with the C++ defaults, and
/// every field read-write under its C++ name. Boost.PFR reads the fields and their names from the
/// struct's declaration, so a field added to the struct needs no edit here.
template <typename Params, typename... Extra>
nanobind::class_<Params> bind_params(nanobind::handle scope, const char* name,
                                     const Extra&... extra) {
  nanobind::class_<Params> cls(scope, name, extra...);
  cls.def(nanobind::init<>());
  detail::def_fields(cls, std::make_index_sequence<boost::pfr::tuple_size_v<Params>>{});
  nanobind::list fields;  // FIELDS: every field's name in declaration order (exoctl.params.as_dict)
  for (std::string_view field : boost::pfr::names_as_array<Params>()) {
    fields.append(std::string(field));
  }
  cls.attr("FIELDS") = nanobind::tuple(fields);
  return cls;
}

/// A dict of every field of an aggregate under its C++ name (Boost.PFR, as bind_params).
template <typename Aggregate>
nanobind::dict fields_as_dict(const Aggregate& value) {
  nanobind::dict d;
  boost::pfr::for_each_field_with_name(value, [&d](std::string_view name, const auto& field) {
    d[std::string(name).c_str()] = field;
  });
  return d;
}
}  // namespace exoctl::bindings
