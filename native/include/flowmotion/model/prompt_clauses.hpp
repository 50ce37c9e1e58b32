// A prompt of several actions in a row ("a person walks forward, then jumps twice and waves") split
// into one prompt per action ("a person walks forward", "a person jumps twice", "a person waves"),
// so that each action can be generated on its own time window and the windows joined (sampler.hpp).
// Why: the network renders one action per prompt far better than a sequence of them (the label checks
// of 2-3-action test prompts passed 0.42 of the time generated whole and 0.72 clause by clause, QUICK
// protocol with 10 replications: models/README.md).
//
// The joins recognised are the English ones of sequences: ", then", "then", "and then", ", and then",
// ", after that", "after that", "afterwards", "finally", "before" + a verb in -ing, and "and" + a verb
// ("and waves", "and is jumping"; not "up and down"), except where the two verbs tell one action: the
// second returns from or ends the first ("squats and stands back up", "walks and stops"), or the first
// is only the stance or reach the second is done from ("stands on one foot and hops", "bends over and
// picks up a box", "raises one hand and waves"); before that rule 2072 of the corpus's 7245 test
// captions split into another number of clauses than they have actions, after it 694 (mostly "walks
// and then stops", which the corpus labels one action and a reader may take as two). The sentence's
// subject ("a person", "the man", "someone") starts every clause that does not name its own; a leading
// "first" is dropped.
//
// Actions at once: "and" joins a sequence, as in every caption of the corpus (which has no actions at
// the same time), unless the clause says "at the same time" or "simultaneously"; "while" and "as
// he/she/they" join two actions at once, and so does such an "and". A clause of two actions at once,
// one of the whole body ("walks forward", "runs in a circle") and one of the upper body (waves,
// claps, punches, throws, raises or stretches the arms; looks around), is split into the two: the
// sampler generates the first for the body and layers the second on the arms or the head.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace flowmotion {

// The clauses of `prompt` in order; the prompt itself, unchanged, when it holds one action.
std::vector<std::string> split_into_clauses(const std::string& prompt);

// A clause of two actions at once, each with the clause's subject: "a person walks forward while
// waving" -> {"a person walks forward", "a person waving", {"arms"}}.
struct SimultaneousActions {
  std::string whole_body;          // the action of the whole body
  std::string alongside;           // the upper body's action meanwhile
  std::vector<std::string> parts;  // the body parts the second is layered on: {"arms"} or {"head"}
};

// The clause's two actions at once, or none when it names one action, two of the same kind, or
// actions in a row.
std::optional<SimultaneousActions> split_simultaneous(const std::string& clause);

}  // namespace flowmotion
