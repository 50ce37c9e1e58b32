// English number words 0 .. 10: how the procedural corpus's captions spell a count, and so the word
// the tokenizer reads a count written in digits as.
#pragma once

#include <array>

namespace flowmotion {

inline constexpr std::array<const char*, 11> kNumberWords = {"zero", "one",   "two",   "three", "four", "five",
                                                             "six",  "seven", "eight", "nine",  "ten"};

}  // namespace flowmotion
