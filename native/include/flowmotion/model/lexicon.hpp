// What the tokenizer knows of words outside the vocabulary, by meaning rather than spelling: the table
// native/src/model/lexicon.tsv, derived by scripts/derive_lexicon.py from WordNet 3.0 and the default
// model's vocabulary, reviewed by hand, and compiled into the core (no data file is read at run time).
//   word      "dashes" -> runs (WordNet), "ran" -> runs (word form): a word and what it stands for
//   phrase    "counter clockwise" -> counterclockwise, "does not move" -> stays still
//   opposite  clockwise | counterclockwise anticlockwise: classes a typo correction never crosses
//   unknown   real English words near the vocabulary by spelling ("wall", "not"), a row of them per
//             reason they are not read: a typo correction must leave them alone
// Each reading lists alternatives, best first; the tokenizer takes the first its vocabulary holds.
#pragma once

#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

namespace flowmotion {

struct Reading {
  std::vector<std::vector<std::string>> alternatives;  // each the words read instead, best first
  std::string how;                                     // "WordNet synonym", "word form", "the corpus's stillness"
};

class Lexicon {
 public:
  // Parses rows "kind<TAB>words<TAB>read as (alternatives split by '|')<TAB>how"; '#' starts a
  // comment line. Throws std::invalid_argument naming the line of a malformed row.
  static Lexicon parse(const std::string& table);
  // The table compiled into the core, parsed once.
  static const Lexicon& builtin();

  // The reading of one word outside the vocabulary; nullptr where the table has none.
  const Reading* word(const std::string& word) const;
  // The longest phrase of the table at words[begin ..]: its length in words (0 where none) and reading.
  std::pair<size_t, const Reading*> phrase(const std::vector<std::string>& words, size_t begin) const;
  // The words of opposite meaning to `word` (empty where it has none listed).
  const std::vector<std::string>& opposites(const std::string& word) const;
  // Why a real word that no row maps is not read ("not in the repertoire"); nullptr where unlisted.
  const std::string* unread(const std::string& word) const;

 private:
  std::unordered_map<std::string, Reading> words_;
  std::unordered_map<std::string, Reading> phrases_;  // key: the phrase's words joined by single spaces
  size_t longest_phrase_ = 0;                         // in words
  std::unordered_map<std::string, std::vector<std::string>> opposites_;
  std::unordered_map<std::string, std::string> unread_;
};

}  // namespace flowmotion
