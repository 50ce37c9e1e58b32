// Repertoire 2's rhythmic families done in place: dancing (the hips swaying from side to side
// with the knees bouncing and the arms waving overhead) and jumping rope (small quick two-footed
// jumps, the hands turning the rope by the hips).
#pragma once

#include <vector>

#include "flowmotion/corpus/actions_builder.hpp"

namespace flowmotion::corpus::families {

// In registry order.
const std::vector<Family>& rhythm_families();

}  // namespace flowmotion::corpus::families
