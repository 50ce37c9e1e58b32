// One init function per area; each lives in its own file of this folder.
#pragma once

#include <pybind11/pybind11.h>

namespace flowmotion::bindings {

void init_errors(pybind11::module_& m);
void init_runtime(pybind11::module_& m);
void init_features(pybind11::module_& m);
void init_io(pybind11::module_& m);
void init_corpus(pybind11::module_& m);
void init_generation(pybind11::module_& m);  // before init_model, whose Sampler takes its request
void init_model(pybind11::module_& m);
void init_metrics(pybind11::module_& m);
void init_evaluation(pybind11::module_& m);

}  // namespace flowmotion::bindings
