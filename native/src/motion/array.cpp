#include "flowmotion/motion/array.hpp"

#include <sstream>
#include <stdexcept>
#include <utility>

namespace flowmotion {

int64_t shape_numel(const std::vector<int64_t>& shape) {
  int64_t n = 1;
  for (int64_t extent : shape) {
    if (extent < 0) throw std::invalid_argument("negative extent in shape " + shape_string(shape));
    n *= extent;
  }
  return n;
}

std::string shape_string(const std::vector<int64_t>& shape) {
  std::ostringstream out;
  out << '(';
  for (size_t i = 0; i < shape.size(); ++i) {
    if (i) out << ", ";
    out << shape[i];
  }
  if (shape.size() == 1) out << ',';
  out << ')';
  return out.str();
}

FloatArray::FloatArray(std::vector<int64_t> shape_)
    : shape(std::move(shape_)), data(static_cast<size_t>(shape_numel(shape)), 0.0f) {}

FloatArray::FloatArray(std::vector<int64_t> shape_, std::vector<float> data_) : shape(std::move(shape_)), data(std::move(data_)) {
  if (shape_numel(shape) != numel())
    throw std::invalid_argument("array of shape " + flowmotion::shape_string(shape) + " needs " +
                                std::to_string(shape_numel(shape)) + " values, got " + std::to_string(numel()));
}

std::string FloatArray::shape_string() const { return flowmotion::shape_string(shape); }

}  // namespace flowmotion
