// numpy <-> FloatArray at the binding boundary: any real dtype in, float32 out.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstring>
#include <stdexcept>
#include <string>

#include "flowmotion/motion/array.hpp"

namespace flowmotion::bindings {

// Copies `value` into a float32 FloatArray. `what` names the argument in error messages.
inline FloatArray from_numpy(const pybind11::handle& value, const std::string& what) {
  namespace py = pybind11;
  py::array any = py::array::ensure(value);
  if (!any) throw std::invalid_argument(what + " must be an array of numbers");
  const char kind = any.dtype().kind();
  if (kind != 'f' && kind != 'i' && kind != 'u')
    throw std::invalid_argument(what + " must hold real numbers, got dtype " + std::string(py::str(any.dtype())));
  auto as_float = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(any);
  FloatArray out;
  out.shape.assign(as_float.shape(), as_float.shape() + as_float.ndim());
  out.data.resize(static_cast<size_t>(as_float.size()));
  if (!out.data.empty()) std::memcpy(out.data.data(), as_float.data(), out.data.size() * sizeof(float));
  return out;
}

inline pybind11::array_t<float> to_numpy(const FloatArray& array) {
  pybind11::array_t<float> out(array.shape);
  if (!array.data.empty()) std::memcpy(out.mutable_data(), array.data.data(), array.data.size() * sizeof(float));
  return out;
}

}  // namespace flowmotion::bindings
