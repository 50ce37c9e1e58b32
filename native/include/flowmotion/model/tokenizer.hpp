// Words of a caption and the vocabulary learned from the training captions. No LibTorch here.
// Text is lower-cased and split into runs of letters and digits ("Walks, then jumps!" -> walks then
// jumps); a hyphenated compound is read as one word where the vocabulary has it joined
// ("counter-clockwise" -> counterclockwise). A word or phrase outside the vocabulary is read, in this
// order, as:
//   - a phrase the lexicon (lexicon.hpp) says the corpus words otherwise ("counter clockwise" ->
//     counterclockwise, "on the spot" -> in place, "does not move" -> stays still);
//   - its number word, 0 to 10, where written in digits ("claps 3 times" -> claps three times), as
//     the corpus's captions spell their counts;
//   - the vocabulary word the lexicon maps it onto by meaning ("dashes" -> runs, WordNet) or form
//     ("ran" -> runs);
//   - a typo's nearest vocabulary word: at most kShortTypoEdits edits (insertions, deletions,
//     substitutions, swaps of neighbours) for a word of up to kShortWordLetters letters,
//     kTypoEdits for a longer one, one word nearest, and no word of opposite meaning (the lexicon's
//     classes: left/right, with/without, ...) as near; never a real English word the lexicon lists
//     as unknown ("wall" is not "walks"), never a word under kMinTypoLetters letters;
//   - else the unknown token.
// Each is said in a warning ("'dashes' read as 'runs' (WordNet definition)", "'lefft' read as
// 'left' (spelling)", "'cartwheel' unknown: not in the repertoire"), so no word is dropped silently.
#pragma once

#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

#include "flowmotion/model/lexicon.hpp"

namespace flowmotion {

constexpr int64_t kPadToken = 0;
constexpr int64_t kUnknownToken = 1;
constexpr size_t kMinTypoLetters = 3;
constexpr size_t kShortWordLetters = 6;
constexpr size_t kShortTypoEdits = 1;
constexpr size_t kTypoEdits = 2;

// Lower-cased runs of [a-z0-9].
std::vector<std::string> split_words(const std::string& text);

// Edits (insertions, deletions, substitutions, swaps of neighbouring letters) from a to b: the
// optimal string alignment distance.
size_t edit_distance(const std::string& a, const std::string& b);

struct Tokens {
  std::vector<int64_t> ids;           // at most max_tokens, never empty for a non-empty text
  std::vector<std::string> warnings;  // unknown words, words read as others, truncation
};

class Vocabulary {
 public:
  // Words of `captions` seen at least `min_count` times, most frequent first (ties alphabetical),
  // after the two special tokens <pad> and <unk>.
  static Vocabulary build(const std::vector<std::string>& captions, int64_t min_count = 1);
  // Restores a vocabulary from words(); throws std::invalid_argument if the specials are not first
  // or a word repeats.
  static Vocabulary from_words(std::vector<std::string> words);

  // The words of `text` as encode reads them: split_words, except that a hyphenated compound whose
  // joined form is a known word is that word ("counter-clockwise" -> counterclockwise, as most
  // captions spell it: read apart, its "clockwise" says the opposite).
  std::vector<std::string> words_of(const std::string& text) const;

  // The ids of `text` read as the header says, cut to max_tokens (with a warning). Throws
  // std::invalid_argument for text holding no word.
  Tokens encode(const std::string& text, size_t max_tokens, const Lexicon& lexicon = Lexicon::builtin()) const;

  size_t size() const { return words_.size(); }
  const std::vector<std::string>& words() const { return words_; }  // id -> word

 private:
  // The reading's first alternative all of whose words are known; nullptr where none is.
  const std::vector<std::string>* known_alternative(const Reading& reading) const;
  // The one vocabulary word `word` is a typo of (see the header); "" where none.
  std::string typo_of(const std::string& word, const Lexicon& lexicon) const;

  std::vector<std::string> words_;
  std::unordered_map<std::string, int64_t> ids_;
};

}  // namespace flowmotion
