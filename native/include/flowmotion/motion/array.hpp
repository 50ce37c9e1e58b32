// A dense row-major float32 array with a shape: the currency of the motion core.
// Kept free of LibTorch so the motion core builds and runs without it.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace flowmotion {

struct FloatArray {
  std::vector<int64_t> shape;
  std::vector<float> data;

  FloatArray() = default;
  explicit FloatArray(std::vector<int64_t> shape_);                   // zero-filled
  FloatArray(std::vector<int64_t> shape_, std::vector<float> data_);  // checks sizes agree

  int64_t ndim() const { return static_cast<int64_t>(shape.size()); }
  int64_t dim(int64_t axis) const { return shape.at(static_cast<size_t>(axis)); }
  int64_t numel() const { return static_cast<int64_t>(data.size()); }

  // "(170, 22, 3)", for error messages.
  std::string shape_string() const;
};

// Number of elements of a shape; throws std::invalid_argument on a negative extent.
int64_t shape_numel(const std::vector<int64_t>& shape);

std::string shape_string(const std::vector<int64_t>& shape);

}  // namespace flowmotion
