// modloco._core: the C++ library for Python (docs/python.md). The package python/modloco re-exports it.
#include <pybind11/pybind11.h>

#include "bindings.hpp"
#include "modloco/config.hpp"
#include "modloco/files.hpp"
#include "modloco/version.hpp"
#include "modloco/world_file.hpp"

namespace modloco::python {

py::object json_loads(const std::string& text) { return py::module_::import("json").attr("loads")(text); }

namespace {

// an exception class of the module, a subclass of `base`, raised with the C++ message and the given attributes
template <class Fill>
void raise(const py::object& cls, const char* what, Fill fill) {
  py::object e = cls(what);
  fill(e);
  PyErr_SetObject(cls.ptr(), e.ptr());
}

}  // namespace

}  // namespace modloco::python

PYBIND11_MODULE(_core, m) {
  namespace py = pybind11;
  using namespace modloco;
  using namespace modloco::python;
  m.doc() = "modloco's C++ library: scenarios, worlds, controllers and the experiments (docs/python.md)";
  m.attr("__version__") = version();

  // bad input raises these (the command line's exit code 2); all are ValueErrors, so `except ValueError` catches
  // every refusal
  static py::exception<ConfigError> config_error(m, "ConfigError", PyExc_ValueError);
  config_error.doc() =
      "a refused scenario, option or file: str(e) is the command line's message 'file:line: key: problem'; "
      "e.key, e.file, e.line name where";
  static py::exception<WorldFileError> world_error(m, "WorldFileError", PyExc_ValueError);
  world_error.doc() = "a refused world file: str(e) is 'source: field: problem'; e.field names the field";
  static py::exception<OutputDirError> dir_error(m, "OutputDirError", PyExc_ValueError);
  dir_error.doc() = "an output folder that cannot be used (or holds another run's files); nothing was written";
  for (const py::object& cls : {py::object(config_error), py::object(world_error), py::object(dir_error)})
    cls.attr("__module__") = "modloco";  // shown as modloco.ConfigError, as it is imported
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const ConfigError& e) {
      raise(config_error, e.what(), [&](py::object& o) {
        o.attr("key") = e.key();
        o.attr("file") = e.file();
        o.attr("line") = e.line();
      });
    } catch (const WorldFileError& e) {
      raise(world_error, e.what(), [&](py::object& o) { o.attr("field") = e.field(); });
    } catch (const OutputDirError& e) {
      raise(dir_error, e.what(), [](py::object&) {});
    }
  });

  bind_scenario(m);
  bind_world(m);
  bind_experiments(m);
}
