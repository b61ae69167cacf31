#pragma once
// The parts of the Python module modloco._core, one function per file (module.cpp calls them in order).
#include <pybind11/pybind11.h>

#include <string>

#include "modloco/params.hpp"

namespace modloco::python {

namespace py = pybind11;

void bind_scenario(py::module_& m);
void bind_world(py::module_& m);
void bind_experiments(py::module_& m);

/// a Scenario from what Python passes where one is expected: a Scenario, a dict (nested or dotted keys, as
/// Scenario.from_dict) or None (the defaults); validated, so that bad input is refused before anything runs
Scenario scenario_arg(const py::object& o);

/// set every key of a dict (nested or dotted keys) over `s` as --set would, naming the source "dict"
void apply_dict(Scenario& s, const py::dict& values);

/// a JSON text as Python objects (the json module's loads), so that results read as the files they come from
py::object json_loads(const std::string& text);

}  // namespace modloco::python
