// The action families of the procedural corpus. Each family samples its parameters (side,
// direction, speed, count, turn) and style-dependent timing, and builds the motion segment that
// performs exactly those parameters; the same parameters feed the labels and the captions.
#pragma once

#include <memory>
#include <random>
#include <string>
#include <vector>

#include "flowmotion/corpus/labels.hpp"
#include "flowmotion/corpus/segments.hpp"

namespace flowmotion::corpus {

// All family names, in a fixed order.
const std::vector<std::string>& family_names();
// Families that make a clip on their own (they are long or end far from where they began).
bool family_is_solo(const std::string& family);

struct BuiltAction {
  ActionLabel label;  // start/end times are left to the caller
  std::unique_ptr<Segment> segment;
};

// Samples the family's parameters and builds its segment, starting at `start`, lasting at most
// `max_seconds`; returns an empty segment when the family cannot fit. Unknown names throw
// std::invalid_argument.
BuiltAction build_action(const std::string& family, const BodyModel& body, const Style& style, const BodyState& start,
                         double max_seconds, std::mt19937_64& rng);

}  // namespace flowmotion::corpus
