#include "flowmotion/model/lexicon.hpp"

#include <algorithm>
#include <sstream>
#include <stdexcept>

namespace flowmotion {

extern const char* const kLexiconTable;  // lexicon_table.cpp, made by CMake from lexicon.tsv

namespace {

std::vector<std::string> split(const std::string& text, char separator) {
  std::vector<std::string> parts;
  std::string part;
  std::istringstream in(text);
  while (std::getline(in, part, separator)) parts.push_back(part);
  if (!text.empty() && text.back() == separator) parts.emplace_back();
  return parts;
}

std::vector<std::string> words_in(const std::string& text) {
  std::vector<std::string> words;
  std::istringstream in(text);
  for (std::string word; in >> word;) words.push_back(word);
  return words;
}

std::string joined(const std::vector<std::string>& words, size_t begin, size_t count) {
  std::string text;
  for (size_t i = begin; i < begin + count; ++i) text += (i > begin ? " " : "") + words[i];
  return text;
}

Reading reading_of(const std::string& alternatives, const std::string& how, const std::string& where) {
  Reading reading{{}, how};
  for (const std::string& alternative : split(alternatives, '|')) {
    reading.alternatives.push_back(words_in(alternative));
    if (reading.alternatives.back().empty()) throw std::invalid_argument(where + ": an empty reading");
  }
  if (reading.alternatives.empty()) throw std::invalid_argument(where + ": no reading");
  return reading;
}

}  // namespace

Lexicon Lexicon::parse(const std::string& table) {
  Lexicon lexicon;
  std::istringstream in(table);
  size_t number = 0;
  for (std::string line; std::getline(in, line);) {
    ++number;
    if (line.empty() || line[0] == '#') continue;
    const std::string where = "lexicon line " + std::to_string(number);
    const std::vector<std::string> columns = split(line, '\t');
    if (columns.size() != 4)
      throw std::invalid_argument(where + ": expected 4 tab-separated columns, got " + std::to_string(columns.size()));
    const std::string& kind = columns[0];
    const std::vector<std::string> words = words_in(columns[1]);
    if (words.empty()) throw std::invalid_argument(where + ": no word");
    if (kind == "word" && words.size() == 1) {
      lexicon.words_[words[0]] = reading_of(columns[2], columns[3], where);
    } else if (kind == "phrase" && words.size() > 1) {
      lexicon.phrases_[joined(words, 0, words.size())] = reading_of(columns[2], columns[3], where);
      lexicon.longest_phrase_ = std::max(lexicon.longest_phrase_, words.size());
    } else if (kind == "opposite") {
      const std::vector<std::string> others = words_in(columns[2]);
      if (others.empty()) throw std::invalid_argument(where + ": an opposite class needs words on both sides");
      for (const std::string& word : words)
        lexicon.opposites_[word].insert(lexicon.opposites_[word].end(), others.begin(), others.end());
      for (const std::string& other : others)
        lexicon.opposites_[other].insert(lexicon.opposites_[other].end(), words.begin(), words.end());
    } else if (kind == "unknown") {
      for (const std::string& word : words) lexicon.unread_[word] = columns[3];
    } else {
      throw std::invalid_argument(where + ": '" + kind + "' with " + std::to_string(words.size()) +
                                  " words is none of word (one), phrase (several), opposite, unknown");
    }
  }
  return lexicon;
}

const Lexicon& Lexicon::builtin() {
  static const Lexicon lexicon = parse(kLexiconTable);
  return lexicon;
}

const Reading* Lexicon::word(const std::string& word) const {
  const auto found = words_.find(word);
  return found == words_.end() ? nullptr : &found->second;
}

std::pair<size_t, const Reading*> Lexicon::phrase(const std::vector<std::string>& words, size_t begin) const {
  for (size_t count = std::min(longest_phrase_, words.size() - std::min(begin, words.size())); count > 1; --count)
    if (const auto found = phrases_.find(joined(words, begin, count)); found != phrases_.end()) return {count, &found->second};
  return {0, nullptr};
}

const std::vector<std::string>& Lexicon::opposites(const std::string& word) const {
  static const std::vector<std::string> none;
  const auto found = opposites_.find(word);
  return found == opposites_.end() ? none : found->second;
}

const std::string* Lexicon::unread(const std::string& word) const {
  const auto found = unread_.find(word);
  return found == unread_.end() ? nullptr : &found->second;
}

}  // namespace flowmotion
