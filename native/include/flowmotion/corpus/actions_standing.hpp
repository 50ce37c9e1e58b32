// Standing families of the trunk and head: bowing, looking around, standing still and shifting
// the weight from foot to foot.
#pragma once

#include <vector>

#include "flowmotion/corpus/actions_builder.hpp"

namespace flowmotion::corpus::families {

// In registry order.
const std::vector<Family>& standing_families();

}  // namespace flowmotion::corpus::families
