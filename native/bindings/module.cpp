#include "bindings.hpp"

PYBIND11_MODULE(_native, m) {
  m.doc() = "FlowMotion's C++ core (use the flowmotion package rather than this module)";
  m.attr("__version__") = FLOWMOTION_VERSION;  // the VERSION file, through CMake
  flowmotion::bindings::init_errors(m);
  flowmotion::bindings::init_runtime(m);
  flowmotion::bindings::init_features(m);
  flowmotion::bindings::init_io(m);
  flowmotion::bindings::init_corpus(m);
  flowmotion::bindings::init_generation(m);
  flowmotion::bindings::init_model(m);
  flowmotion::bindings::init_metrics(m);
  flowmotion::bindings::init_evaluation(m);
}
