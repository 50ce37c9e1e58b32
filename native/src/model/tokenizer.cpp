#include "flowmotion/model/tokenizer.hpp"

#include <algorithm>
#include <map>
#include <stdexcept>

#include "flowmotion/common/number_words.hpp"

namespace flowmotion {
namespace {

const char* const kSpecialWords[] = {"<pad>", "<unk>"};

bool is_word_char(char c) { return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9'); }
bool is_compound_char(char c) { return is_word_char(c) || c == '-'; }

// Lower-cased runs of the characters `keep` accepts.
std::vector<std::string> lower_case_runs(const std::string& text, bool (*keep)(char)) {
  std::vector<std::string> runs;
  std::string current;
  for (char raw : text) {
    const char c = (raw >= 'A' && raw <= 'Z') ? static_cast<char>(raw - 'A' + 'a') : raw;
    if (keep(c)) {
      current.push_back(c);
    } else if (!current.empty()) {
      runs.push_back(std::move(current));
      current.clear();
    }
  }
  if (!current.empty()) runs.push_back(std::move(current));
  return runs;
}

// The number word of a digit string 0 .. 10 ("3" -> "three"); "" for anything else.
std::string number_word(const std::string& word) {
  if (word.empty() || word.size() > 2 || !std::all_of(word.begin(), word.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return "";
  const size_t value = std::stoul(word);
  return value < kNumberWords.size() ? kNumberWords[value] : "";
}

}  // namespace

std::vector<std::string> split_words(const std::string& text) { return lower_case_runs(text, is_word_char); }

Vocabulary Vocabulary::build(const std::vector<std::string>& captions, int64_t min_count) {
  std::map<std::string, int64_t> counts;
  for (const auto& caption : captions)
    for (const auto& word : split_words(caption)) ++counts[word];
  std::vector<std::pair<std::string, int64_t>> ranked(counts.begin(), counts.end());
  std::stable_sort(ranked.begin(), ranked.end(), [](const auto& a, const auto& b) { return a.second > b.second; });
  std::vector<std::string> words(std::begin(kSpecialWords), std::end(kSpecialWords));
  for (const auto& [word, count] : ranked)
    if (count >= min_count) words.push_back(word);
  return from_words(std::move(words));
}

Vocabulary Vocabulary::from_words(std::vector<std::string> words) {
  if (words.size() < 2 || words[kPadToken] != kSpecialWords[0] || words[kUnknownToken] != kSpecialWords[1])
    throw std::invalid_argument("vocabulary must start with <pad> and <unk>");
  Vocabulary vocabulary;
  for (size_t i = 0; i < words.size(); ++i)
    if (!vocabulary.ids_.emplace(words[i], static_cast<int64_t>(i)).second)
      throw std::invalid_argument("vocabulary repeats the word '" + words[i] + "'");
  vocabulary.words_ = std::move(words);
  return vocabulary;
}

std::vector<std::string> Vocabulary::words_of(const std::string& text) const {
  std::vector<std::string> words;
  for (const std::string& compound : lower_case_runs(text, is_compound_char)) {
    std::string joined = compound;
    joined.erase(std::remove(joined.begin(), joined.end(), '-'), joined.end());
    if (joined.size() < compound.size() && ids_.count(joined)) {
      words.push_back(std::move(joined));
    } else {
      for (std::string& word : split_words(compound)) words.push_back(std::move(word));
    }
  }
  return words;
}

Tokens Vocabulary::encode(const std::string& text, size_t max_tokens) const {
  if (max_tokens < 1) throw std::invalid_argument("max_tokens must be positive");
  std::vector<std::string> words = words_of(text);
  if (words.empty()) throw std::invalid_argument("text holds no word: '" + text + "'");
  Tokens tokens;
  if (words.size() > max_tokens) {
    tokens.warnings.push_back("text of " + std::to_string(words.size()) + " words truncated to the encoder's " +
                              std::to_string(max_tokens) + ": '" + text + "'");
    words.resize(max_tokens);
  }
  for (const auto& word : words) {
    if (auto found = ids_.find(word); found != ids_.end()) {
      tokens.ids.push_back(found->second);
      continue;
    }
    if (auto spelled = ids_.find(number_word(word)); spelled != ids_.end()) {
      tokens.ids.push_back(spelled->second);
      continue;
    }
    int64_t id = kUnknownToken;
    for (size_t length = word.size() - 1; length >= kMinPrefixLetters && 2 * length >= word.size(); --length)
      if (auto prefix = ids_.find(word.substr(0, length)); prefix != ids_.end()) {
        id = prefix->second;
        break;
      }
    tokens.warnings.push_back(id == kUnknownToken
                                  ? "unknown word '" + word + "' ignored"
                                  : "unknown word '" + word + "' read as '" + words_[size_t(id)] + "'");
    tokens.ids.push_back(id);
  }
  return tokens;
}

}  // namespace flowmotion
