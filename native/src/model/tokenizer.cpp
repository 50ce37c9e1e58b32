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

size_t edit_distance(const std::string& a, const std::string& b) {
  // Rows i-2, i-1 and i of the dynamic programme over prefixes (Damerau's restricted form).
  std::vector<size_t> before(b.size() + 1), previous(b.size() + 1), current(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) previous[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    current[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      current[j] = std::min({previous[j] + 1, current[j - 1] + 1, previous[j - 1] + (a[i - 1] != b[j - 1])});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) current[j] = std::min(current[j], before[j - 2] + 1);
    }
    std::swap(before, previous);
    std::swap(previous, current);
  }
  return previous[b.size()];
}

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

const std::vector<std::string>* Vocabulary::known_alternative(const Reading& reading) const {
  for (const auto& alternative : reading.alternatives)
    if (std::all_of(alternative.begin(), alternative.end(), [&](const std::string& w) { return ids_.count(w) > 0; }))
      return &alternative;
  return nullptr;
}

std::string Vocabulary::typo_of(const std::string& word, const Lexicon& lexicon) const {
  if (word.size() < kMinTypoLetters || lexicon.unread(word)) return "";
  const size_t allowed = word.size() <= kShortWordLetters ? kShortTypoEdits : kTypoEdits;
  size_t nearest = allowed + 1;
  std::vector<const std::string*> candidates;
  for (size_t id = kUnknownToken + 1; id < words_.size(); ++id) {
    const size_t edits = edit_distance(word, words_[id]);
    if (edits > allowed) continue;
    if (edits < nearest) {
      nearest = edits;
      candidates = {&words_[id]};
    } else if (edits == nearest) {
      candidates.push_back(&words_[id]);
    }
  }
  if (candidates.size() != 1) return "";  // none, or several as near: no telling which was meant
  for (const std::string& opposite : lexicon.opposites(*candidates[0]))
    if (edit_distance(word, opposite) <= nearest) return "";  // as near a word of the opposite meaning
  return *candidates[0];
}

Tokens Vocabulary::encode(const std::string& text, size_t max_tokens, const Lexicon& lexicon) const {
  if (max_tokens < 1) throw std::invalid_argument("max_tokens must be positive");
  const std::vector<std::string> words = words_of(text);
  if (words.empty()) throw std::invalid_argument("text holds no word: '" + text + "'");
  Tokens tokens;
  const auto read_as = [&](const std::string& what, const std::vector<std::string>& known, const std::string& how) {
    std::string joined_known;
    for (const std::string& word : known) {
      tokens.ids.push_back(ids_.at(word));
      joined_known += (joined_known.empty() ? "" : " ") + word;
    }
    tokens.warnings.push_back("'" + what + "' read as '" + joined_known + "' (" + how + ")");
  };
  for (size_t i = 0; i < words.size(); ++i) {
    if (const auto [count, reading] = lexicon.phrase(words, i); reading) {
      if (const auto* known = known_alternative(*reading)) {
        std::string phrase = words[i];
        for (size_t k = 1; k < count; ++k) phrase += " " + words[i + k];
        read_as(phrase, *known, reading->how);
        i += count - 1;
        continue;
      }
    }
    const std::string& word = words[i];
    if (auto found = ids_.find(word); found != ids_.end()) {
      tokens.ids.push_back(found->second);
    } else if (auto spelled = ids_.find(number_word(word)); spelled != ids_.end()) {
      tokens.ids.push_back(spelled->second);
    } else if (const Reading* reading = lexicon.word(word); reading && known_alternative(*reading)) {
      read_as(word, *known_alternative(*reading), reading->how);
    } else if (const std::string typo = typo_of(word, lexicon); !typo.empty()) {
      read_as(word, {typo}, "spelling");
    } else {
      const std::string* why = lexicon.unread(word);
      tokens.warnings.push_back("'" + word + "' unknown: " + (why ? *why : std::string("not in the repertoire")));
      tokens.ids.push_back(kUnknownToken);
    }
  }
  if (tokens.ids.size() > max_tokens) {
    tokens.warnings.push_back("text of " + std::to_string(tokens.ids.size()) + " words truncated to the encoder's " +
                              std::to_string(max_tokens) + ": '" + text + "'");
    tokens.ids.resize(max_tokens);
  }
  return tokens;
}

}  // namespace flowmotion
