#include "flowmotion/corpus/actions.hpp"

#include <stdexcept>
#include <string>

#include "flowmotion/corpus/actions_arms.hpp"
#include "flowmotion/corpus/actions_body.hpp"
#include "flowmotion/corpus/actions_gestures.hpp"
#include "flowmotion/corpus/actions_jumps.hpp"
#include "flowmotion/corpus/actions_locomotion.hpp"
#include "flowmotion/corpus/actions_rhythm.hpp"
#include "flowmotion/corpus/actions_sport.hpp"
#include "flowmotion/corpus/actions_standing.hpp"

namespace flowmotion::corpus {

namespace {

// Every family, group by group; the order is family_names()'s, which the corpus draws from, and
// a later repertoire's groups come after the earlier ones'.
const std::vector<families::Family>& registry() {
  static const std::vector<families::Family> all = [] {
    std::vector<families::Family> out;
    for (const auto* group :
         {&families::locomotion_families(), &families::jump_families(), &families::body_families(), &families::arm_families(),
          &families::standing_families(), &families::gait_families(), &families::gesture_families(),
          &families::added_body_families(), &families::rhythm_families(), &families::sport_families()})
      out.insert(out.end(), group->begin(), group->end());
    return out;
  }();
  return all;
}

}  // namespace

void require_repertoire(int repertoire) {
  if (repertoire < 1 || repertoire > kLatestRepertoire)
    throw std::invalid_argument("repertoire must be between 1 and " + std::to_string(kLatestRepertoire) + ", got " +
                                std::to_string(repertoire));
}

const std::vector<std::string>& family_names(int repertoire) {
  require_repertoire(repertoire);
  static const std::vector<std::vector<std::string>> names = [] {
    std::vector<std::vector<std::string>> out(kLatestRepertoire + 1);
    for (int r = 1; r <= kLatestRepertoire; ++r)
      for (const auto& family : registry())
        if (family.repertoire <= r) out[static_cast<size_t>(r)].push_back(family.name);
    return out;
  }();
  return names[static_cast<size_t>(repertoire)];
}

bool family_is_solo(const std::string& family) {
  for (const auto& entry : registry())
    if (entry.name == family) return entry.solo;
  return false;
}

BuiltAction build_action(const std::string& family, const BodyModel& body, const Style& style, const BodyState& start,
                         double max_seconds, std::mt19937_64& rng) {
  for (const auto& entry : registry()) {
    if (entry.name != family) continue;
    families::Context context{body, style, start, max_seconds, rng};
    return entry.build(context);
  }
  throw std::invalid_argument("unknown action family '" + family + "'");
}

}  // namespace flowmotion::corpus
