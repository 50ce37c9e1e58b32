// A training progress report as the dict the Python callbacks receive (generator and evaluator).
#pragma once

#include <pybind11/pybind11.h>

#include "flowmotion/model/trainer.hpp"

namespace flowmotion::bindings {

inline pybind11::dict progress_dict(const TrainProgress& p) {
  pybind11::dict d;
  d["phase"] = p.phase;
  d["step"] = p.step;
  d["steps"] = p.steps;
  d["loss"] = p.loss;
  d["samples_per_second"] = p.samples_per_second;
  d["eta_seconds"] = p.eta_seconds;
  d["communication_seconds"] = p.communication_seconds;
  return d;
}

}  // namespace flowmotion::bindings
