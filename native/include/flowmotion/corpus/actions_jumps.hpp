// Jumping families: jumping in place and forward (both feet), hopping on one foot, and jumping
// jacks. Keyframed: the pelvis crouches, rises and lands while the feet leave the floor straight
// up and come down straight.
#pragma once

#include <vector>

#include "flowmotion/corpus/actions_builder.hpp"

namespace flowmotion::corpus::families {

// In registry order.
const std::vector<Family>& jump_families();

}  // namespace flowmotion::corpus::families
