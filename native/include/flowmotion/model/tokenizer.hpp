// Words of a caption and the vocabulary learned from the training captions. No LibTorch here.
// Text is lower-cased and split into runs of letters and digits ("Walks, then jumps!" -> walks then
// jumps). A number written in digits that the vocabulary lacks is read as its word, 0 to 10
// ("claps 3 times" -> claps three times), as the corpus's captions spell their counts; a hyphenated
// compound is read as one word where the vocabulary has it joined ("counter-clockwise" ->
// counterclockwise). Another word
// outside the vocabulary is read as its longest known prefix of at least
// kMinPrefixLetters letters covering at least half of it ("walkin" -> walk); failing that it becomes
// the unknown token. Either way a warning names the word, so no prompt loses meaning silently.
#pragma once

#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

namespace flowmotion {

constexpr int64_t kPadToken = 0;
constexpr int64_t kUnknownToken = 1;
constexpr size_t kMinPrefixLetters = 3;

// Lower-cased runs of [a-z0-9].
std::vector<std::string> split_words(const std::string& text);

struct Tokens {
  std::vector<int64_t> ids;           // at most max_tokens, never empty for a non-empty text
  std::vector<std::string> warnings;  // unknown words, approximations, truncation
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

  // Throws std::invalid_argument for text holding no word.
  Tokens encode(const std::string& text, size_t max_tokens) const;

  size_t size() const { return words_.size(); }
  const std::vector<std::string>& words() const { return words_; }  // id -> word

 private:
  std::vector<std::string> words_;
  std::unordered_map<std::string, int64_t> ids_;
};

}  // namespace flowmotion
