#include "flowmotion/model/runtime.hpp"

#include "bindings.hpp"

namespace py = pybind11;

namespace flowmotion::bindings {

void init_runtime(py::module_& m) {
  auto runtime = m.def_submodule("runtime", "BLAS, thread settings and bfloat16 support of the native core");
  runtime.def(
      "loaded_blas",
      [] {
        BlasInfo info = loaded_blas();
        py::dict out;
        out["library"] = info.library;
        out["kind"] = info.kind;
        return out;
      },
      "The BLAS shared object LibTorch runs on: {'library': path, 'kind': name}");
  runtime.def("set_threads", &set_threads, py::arg("threads"), "Sets the number of CPU threads (0 = all cores)");
  runtime.def("threads", &threads, "The number of CPU threads in use");
  runtime.def("native_bfloat16", &native_bfloat16,
              "Whether this CPU computes bfloat16 natively (AVX512-BF16 or AMX-BF16); else LibTorch emulates it");
  runtime.def("torch_version", &torch_version);
}

}  // namespace flowmotion::bindings
