#pragma once
/// @file bindings.hpp
/// The submodule binders of `frdac._core` (one file per stage), called from module.cpp.
#include <pybind11/pybind11.h>

namespace frdac::python {
void bind_proximity(pybind11::module_& m);
void bind_registration(pybind11::module_& m);
void bind_control(pybind11::module_& m);
}  // namespace frdac::python

using frdac::python::bind_control;
using frdac::python::bind_proximity;
using frdac::python::bind_registration;
