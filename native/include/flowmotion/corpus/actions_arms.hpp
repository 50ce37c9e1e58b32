// Arm families done standing: waving, raising the arms, clapping, punching, throwing and
// stretching (arms overhead, then wide). Keyframed hand targets, with the trunk turning into the
// punch and the throw.
#pragma once

#include <vector>

#include "flowmotion/corpus/actions_builder.hpp"

namespace flowmotion::corpus::families {

// In registry order.
const std::vector<Family>& arm_families();

}  // namespace flowmotion::corpus::families
