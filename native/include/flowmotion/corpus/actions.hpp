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

// Repertoires: 1 is the families and phrasings the shipped model was trained on; 2 adds
// stepping in place, stillness said with negation, gestures, sport swings, kneeling, lying down,
// stairs and dance. A repertoire draws only its own families, and repertoire 1 draws exactly as it
// always has.
constexpr int kDefaultRepertoire = 1;
constexpr int kLatestRepertoire = 2;
// Throws std::invalid_argument unless 1 <= repertoire <= kLatestRepertoire.
void require_repertoire(int repertoire);

// The family names of a repertoire, in a fixed order: each repertoire's list begins with the
// previous one's.
const std::vector<std::string>& family_names(int repertoire = kDefaultRepertoire);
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
