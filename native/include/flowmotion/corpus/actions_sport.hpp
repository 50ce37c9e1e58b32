// Repertoire 2's swings of sport done standing: a golf swing (both hands together on the club:
// address, backswing, downswing through the ball, follow-through) and a tennis forehand (the
// racket hand back, then across the body and over the other shoulder).
#pragma once

#include <vector>

#include "flowmotion/corpus/actions_builder.hpp"

namespace flowmotion::corpus::families {

// In registry order.
const std::vector<Family>& sport_families();

}  // namespace flowmotion::corpus::families
