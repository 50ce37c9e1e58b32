// Whole-body families done in place, legs and trunk together: squatting, lunging, kicking,
// sitting down (on an imagined seat), kneeling on one knee and picking something up from the floor.
#pragma once

#include <vector>

#include "flowmotion/corpus/actions_builder.hpp"

namespace flowmotion::corpus::families {

// In registry order.
const std::vector<Family>& body_families();
// Repertoire 2's: kneeling on both knees, the tree pose of yoga (standing on one leg), and
// stepping up onto a box and back down.
const std::vector<Family>& added_body_families();

}  // namespace flowmotion::corpus::families
