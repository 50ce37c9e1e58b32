// Repertoire 2's standing gestures: saluting, pointing, drinking, talking on the phone, clapping
// above the head, nodding and boxing (jabs and crosses from a guard). Keyframed hand targets and
// head angles, like the arm families.
#pragma once

#include <vector>

#include "flowmotion/corpus/actions_builder.hpp"

namespace flowmotion::corpus::families {

// In registry order.
const std::vector<Family>& gesture_families();

}  // namespace flowmotion::corpus::families
