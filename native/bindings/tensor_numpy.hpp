// LibTorch tensor -> numpy at the binding boundary (float32 out), for the bindings that hold tensors.
#pragma once

#include <torch/torch.h>

#include <vector>

#include "numpy.hpp"

namespace flowmotion::bindings {

inline pybind11::array_t<float> tensor_to_numpy(const torch::Tensor& tensor) {
  const torch::Tensor t = tensor.to(torch::kFloat32).contiguous();
  FloatArray array(std::vector<int64_t>(t.sizes().begin(), t.sizes().end()),
                   std::vector<float>(t.data_ptr<float>(), t.data_ptr<float>() + t.numel()));
  return to_numpy(array);
}

}  // namespace flowmotion::bindings
