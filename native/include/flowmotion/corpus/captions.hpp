// Captions of corpus clips, written from the clip's actual action labels by a small grammar
// (subjects, verbs with their tenses, adverbs, prepositional phrases, sequence joiners). Every
// word carries its lemma and part-of-speech tag from the grammar itself, which gives HumanML3D's
// text line format without a tagger: `caption#lemma/POS lemma/POS ...#0.0#0.0`.
#pragma once

#include <random>
#include <string>
#include <vector>

#include "flowmotion/corpus/actions.hpp"
#include "flowmotion/corpus/labels.hpp"

namespace flowmotion::corpus {

struct Token {
  std::string lemma;
  std::string pos;  // Universal POS tags: NOUN, VERB, AUX, ADP, DET, ADJ, ADV, NUM, PRON, CCONJ
};

struct Caption {
  std::string text;           // the sentence as written
  std::vector<Token> tokens;  // its words (no punctuation)
};

// 3 to 5 distinct captions for a clip performing `actions` in order, in the phrasings of
// `repertoire` (actions.hpp: a later repertoire adds phrasings, e.g. stillness with negation).
std::vector<Caption> write_captions(const std::vector<ActionLabel>& actions, std::mt19937_64& rng,
                                    int repertoire = kDefaultRepertoire);

// "text#lemma/POS ...#0.0#0.0"
std::string caption_line(const Caption& caption);

}  // namespace flowmotion::corpus
