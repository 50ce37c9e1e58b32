// Locomotion families: walking forward, backward and sideways, jogging, running, walking a circle,
// turning on the spot, walking with a turn, walking then stopping, and zigzagging. Each plans
// footsteps (make_locomotion) from a gait whose speed, heading and step count it draws.
#pragma once

#include <vector>

#include "flowmotion/corpus/actions_builder.hpp"

namespace flowmotion::corpus::families {

// In registry order; the long ones and those ending far from their start are solo.
const std::vector<Family>& locomotion_families();
// Repertoire 2's gaits: walking, marching, jogging and running in place, marching forward,
// tiptoeing.
const std::vector<Family>& gait_families();

}  // namespace flowmotion::corpus::families
