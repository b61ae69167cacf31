// modloco.Scenario: the parameters of a run, set from a dict, a TOML file or key by key, checked as the command
// line's --config and --set are (the same messages, raised as modloco.ConfigError).
#include <pybind11/stl.h>

#include <string>

#include "bindings.hpp"
#include "modloco/config.hpp"

namespace modloco::python {

using namespace pybind11::literals;

namespace {

const ParamInfo* info_of(const std::string& key) {
  for (const ParamInfo& p : parameter_table())
    if (p.key == key) return &p;
  return nullptr;
}

// a Python value as the text --set would be given: repr() of a float round-trips exactly
std::string value_text(const std::string& key, const py::handle& v, const std::string& source) {
  if (py::isinstance<py::bool_>(v)) return v.cast<bool>() ? "true" : "false";
  if (py::isinstance<py::int_>(v) || py::isinstance<py::str>(v)) return py::str(v);
  if (py::isinstance<py::float_>(v)) return py::repr(v);
  throw ConfigError(source, 0, key,
                    "cannot read a " + std::string(py::str(v.get_type().attr("__name__"))) +
                        " (allowed: a number, a bool or a string)");
}

// nested dicts are tables: {"dock": {"l_max_cm": 0.6}} is the key dock.l_max_cm, as in a TOML file
void set_from_dict(Scenario& s, const py::dict& d, const std::string& prefix, const std::string& source) {
  for (const auto& [k, v] : d) {
    const std::string key = prefix + std::string(py::str(k));
    if (py::isinstance<py::dict>(v))
      set_from_dict(s, v.cast<py::dict>(), key + ".", source);
    else
      set_param(s, key, value_text(key, v, source), source);
  }
}

py::object typed_value(const Scenario& s, const std::string& key) {
  const std::string text = get_param(s, key);  // refuses an unknown key with the CLI's message
  const ParamInfo* p = info_of(key);
  if (p->type == "float") return py::float_(std::stod(text));
  if (p->type == "integer") return py::int_(py::str(text));
  if (p->type == "bool") return py::bool_(text == "true");
  return py::str(text);
}

}  // namespace

void apply_dict(Scenario& s, const py::dict& values) { set_from_dict(s, values, "", "dict"); }

Scenario scenario_arg(const py::object& o) {
  Scenario s;
  if (o.is_none()) {
  } else if (py::isinstance<Scenario>(o)) {
    s = o.cast<Scenario>();
  } else if (py::isinstance<py::dict>(o)) {
    set_from_dict(s, o.cast<py::dict>(), "", "dict");
  } else {
    throw py::type_error("expected a modloco.Scenario, a dict of parameters or None");
  }
  validate(s);
  return s;
}

void bind_scenario(py::module_& m) {
  py::class_<Scenario> sc(m, "Scenario", R"(The parameters of a run: every key of 'modloco config --dump', with the
seed's defaults. Keys are dotted ("dock.l_max_cm"); units and ranges: modloco.parameters() or docs/parameters.md.
Values are checked as the command line's --set checks them: a bad key or value raises modloco.ConfigError
(a ValueError) naming the key.)");
  sc.def(py::init([](const py::object& values) { return scenario_arg(values); }), py::arg("values") = py::none(),
         "the defaults, with `values` (a dict, nested or dotted keys) set over them; validated");
  sc.def_static(
      "from_dict",
      [](const py::dict& values) { return scenario_arg(values); }, py::arg("values"),
      "the defaults with a dict set over them: {'dock': {'l_max_cm': 0.6}} or {'dock.l_max_cm': 0.6}; validated");
  sc.def_static(
      "from_toml",
      [](const std::string& path, const py::object& overrides) {
        Scenario s;
        apply_toml_file(s, path);
        if (!overrides.is_none()) set_from_dict(s, overrides.cast<py::dict>(), "", "dict");
        validate(s);
        return s;
      },
      py::arg("path"), py::arg("overrides") = py::none(),
      "a scenario file (TOML, as --config) over the defaults, then `overrides` (a dict, as --set); validated");
  sc.def_static(
      "from_toml_text",
      [](const std::string& text, const std::string& source) {
        Scenario s;
        apply_toml(s, text, source);
        validate(s);
        return s;
      },
      py::arg("text"), py::arg("source") = "<text>", "a TOML document over the defaults; `source` names it in errors");
  sc.def(
      "set",
      [](Scenario& s, const std::string& key, const py::object& value) {
        set_param(s, key, value_text(key, value, "set"), "set");
      },
      py::arg("key"), py::arg("value"),
      "set one key (a number, bool or string) as --set does; cross-key checks run when the scenario is used "
      "(or by validate())");
  sc.def(
      "update", [](Scenario& s, const py::dict& values) { set_from_dict(s, values, "", "dict"); }, py::arg("values"),
      "set every key of a dict (nested or dotted keys)");
  sc.def("get", &typed_value, py::arg("key"), "one key's value, as a float, int, bool or str");
  sc.def("__getitem__", &typed_value, py::arg("key"));
  sc.def(
      "__setitem__",
      [](Scenario& s, const std::string& key, const py::object& value) {
        set_param(s, key, value_text(key, value, "set"), "set");
      },
      py::arg("key"), py::arg("value"));
  sc.def(
      "to_dict",
      [](const Scenario& s) {
        py::dict d;
        for (const ParamInfo& p : parameter_table()) d[py::str(p.key)] = typed_value(s, p.key);
        return d;
      },
      "every key and its value, dotted keys in canonical order");
  sc.def("to_toml", &dump_toml, "the scenario as TOML, every key, units and ranges as comments (config --dump)");
  sc.def("config_hash", &config_hash, "16 hex digits identifying every value (recorded in result files)");
  sc.def("validate", &validate,
         "check the cross-key constraints (e.g. the step against the period); raises ConfigError");
  sc.def("copy", [](const Scenario& s) { return s; }, "an independent copy");
  sc.def("__copy__", [](const Scenario& s) { return s; });
  sc.def("__deepcopy__", [](const Scenario& s, const py::dict&) { return s; }, py::arg("memo"));
  sc.def("__eq__", [](const Scenario& a, const Scenario& b) { return dump_toml(a) == dump_toml(b); }, py::arg("other"));
  sc.def("__repr__", [](const Scenario& s) { return "<modloco.Scenario " + config_hash(s) + ">"; });

  m.def(
      "parameters",
      [] {
        py::list out;
        for (const ParamInfo& p : parameter_table()) {
          py::dict d("key"_a = p.key,
                     "type"_a = p.type,
                     "min"_a = p.min,
                     "max"_a = p.max,
                     "unit"_a = p.unit,
                     "doc"_a = p.doc);
          out.append(d);
        }
        return out;
      },
      "every parameter as a dict: key, type ('float', 'integer', 'bool', 'string'), min, max, unit, doc");
}

}  // namespace modloco::python
