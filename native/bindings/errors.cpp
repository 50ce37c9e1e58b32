#include "flowmotion/common/error.hpp"

#include "bindings.hpp"

namespace py = pybind11;

namespace flowmotion::bindings {

void init_errors(py::module_& m) {
  static py::exception<FormatError> format_error(m, "FormatError", PyExc_ValueError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const IoError& e) {
      PyErr_SetString(PyExc_OSError, e.what());
    } catch (const FormatError& e) {
      format_error(e.what());
    }
  });
}

}  // namespace flowmotion::bindings
