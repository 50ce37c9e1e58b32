#include "flowmotion/model/prompt_clauses.hpp"

#include <algorithm>
#include <cctype>
#include <set>

#include "flowmotion/model/lexicon.hpp"

namespace flowmotion {
namespace {

struct Token {
  std::string text;   // as written
  std::string lower;  // lower case, for matching
  bool comma = false;
};

std::string lowered(std::string text) {
  for (char& c : text) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return text;
}

bool ends_with(const std::string& text, const std::string& end) {
  return text.size() >= end.size() && text.compare(text.size() - end.size(), end.size(), end) == 0;
}

// The word the lexicon reads a word outside the vocabulary as, where that is one word ("stooping" as
// "bending", "applauds" as "claps"), so that the joins below know it by its meaning; else the word.
std::string meaning(const std::string& word) {
  const Reading* reading = Lexicon::builtin().word(word);
  if (!reading || reading->alternatives.empty() || reading->alternatives.front().size() != 1) return word;
  return reading->alternatives.front().front();
}

// Words and commas; other punctuation stays on its word, and a final full stop goes.
std::vector<Token> tokenized(const std::string& prompt) {
  std::vector<Token> tokens;
  std::string word;
  const auto flush = [&] {
    if (!word.empty()) tokens.push_back({word, lowered(word)});
    word.clear();
  };
  for (char c : prompt) {
    if (std::isspace(static_cast<unsigned char>(c))) {
      flush();
    } else if (c == ',' || c == ';') {
      flush();
      tokens.push_back({",", ",", true});
    } else {
      word += c;
    }
  }
  flush();
  while (!tokens.empty() && !tokens.back().comma) {
    std::string& last = tokens.back().text;
    while (!last.empty() && (last.back() == '.' || last.back() == '!')) last.pop_back();
    if (!last.empty()) break;
    tokens.pop_back();
  }
  for (Token& t : tokens) t.lower = meaning(lowered(t.text));
  return tokens;
}

// Words ending in -s that are not verbs of the third person.
const std::set<std::string> kAdverbsInS = {"forwards", "backwards",  "sideways", "upwards",   "downwards",
                                           "towards",  "afterwards", "always",   "sometimes", "various"};

// A verb opening a new clause after "and": "waves", "picks", "is", "jumping".
bool verb_like(const Token& t) {
  if (t.comma) return false;
  const std::string& w = t.lower;
  if (w == "is") return true;
  if (w.size() > 4 && ends_with(w, "ing")) return true;
  return w.size() >= 4 && ends_with(w, "s") && !ends_with(w, "ss") && !kAdverbsInS.count(w);
}

const std::set<std::string> kDeterminers = {"a", "an", "the", "this", "that", "one"};
const std::set<std::string> kSubjects = {"someone", "somebody", "he", "she", "they", "person", "man", "woman", "figure", "human"};

bool one_of(const Token& t, const std::set<std::string>& words) { return !t.comma && words.count(t.lower); }

const std::set<std::string> kStand = {"stand", "stands", "standing"};
const std::set<std::string> kStanceEnds = {"foot", "leg"};
const std::set<std::string> kStoop = {"bend", "bends", "bending", "reach", "reaches", "reaching"};
const std::set<std::string> kTake = {"pick", "picks", "picking", "lift", "lifts", "lifting", "grab", "grabs", "grabbing"};
const std::set<std::string> kRaise = {"raise", "raises", "raising", "lift", "lifts", "lifting"};
const std::set<std::string> kRaisedUse = {"wave", "waves", "waving", "stretch", "stretches", "stretching"};
const std::set<std::string> kReturns = {"back", "again"};
const std::set<std::string> kStop = {"stop", "stops", "stopping"};
constexpr size_t kReturnReach = 4;  // words after the verb that may say "back" or "again"

// Whether "LEFT and RIGHT" describes one action rather than two in a row: RIGHT returns from or ends
// LEFT ("squats and stands back up", "raises both hands and lowers them again", "walks and stops"),
// LEFT is only the stance or reach RIGHT is done from ("stands on the left foot and hops", "stands and
// shifts the weight", "bends over and picks up a box", "raises one hand and waves"). left: [l0, l1)
// after the subject, right: the tokens from r0.
bool one_action(const std::vector<Token>& t, size_t l0, size_t l1, size_t r0) {
  if (l0 + 1 < l1 && one_of(t[l0], kDeterminers) && one_of(t[l0 + 1], kSubjects)) l0 += 2;  // its own subject
  else if (l0 < l1 && one_of(t[l0], kSubjects)) l0 += 1;
  if (l0 >= l1 || r0 >= t.size()) return false;
  size_t verb = l0;
  if (t[verb].lower == "is" && verb + 1 < l1) ++verb;  // "is standing"
  const Token& right = t[r0];
  for (size_t k = r0 + 1; k < t.size() && k <= r0 + kReturnReach && !t[k].comma; ++k)
    if (one_of(t[k], kReturns)) return true;
  if (one_of(right, kStop)) return true;
  if (right.lower.rfind("com", 0) == 0 && r0 + 3 < t.size() && t[r0 + 3].lower == "stop") return true;  // "comes to a stop"
  if (one_of(t[verb], kStand)) {
    // A bare stance ("stands", "stands idly", "stands on one foot"), not "stands still" (an action).
    if (l1 - verb == 1 || (l1 - verb == 2 && t[verb + 1].lower == "idly")) return true;
    if (t[verb + 1].lower == "on" && one_of(t[l1 - 1], kStanceEnds)) return true;
  }
  if (one_of(t[verb], kStoop) && one_of(right, kTake)) return true;
  if (one_of(t[verb], kRaise) && one_of(right, kRaisedUse)) return true;
  return false;
}

// Whether the words from k to the end of their clause say the actions happen together ("walks and
// waves at the same time", "... simultaneously"): one clause of two actions at once.
bool at_the_same_time(const std::vector<Token>& t, size_t k) {
  for (; k < t.size() && !t[k].comma && t[k].lower != "then"; ++k) {
    if (t[k].lower == "simultaneously") return true;
    if (t[k].lower == "same" && k + 1 < t.size() && t[k + 1].lower == "time") return true;
  }
  return false;
}

// The number of tokens from i that join two clauses (0: no join there); the clause before it began
// at token `start`.
size_t join_length(const std::vector<Token>& t, size_t i, size_t start) {
  const auto word = [&](size_t k, const char* w) { return k < t.size() && !t[k].comma && t[k].lower == w; };
  const auto verb_at = [&](size_t k) { return k < t.size() && verb_like(t[k]); };
  const auto gerund_at = [&](size_t k) { return k < t.size() && t[k].lower.size() > 4 && ends_with(t[k].lower, "ing"); };
  const size_t comma = t[i].comma ? 1 : 0;
  const size_t k = i + comma;
  if (word(k, "and") && word(k + 1, "then")) return comma + 2;
  if (word(k, "and") && word(k + 1, "finally")) return comma + 2;
  if (word(k, "after") && word(k + 1, "that")) return comma + 2;
  if (word(k, "then") || word(k, "afterwards") || word(k, "finally")) return comma + 1;
  if (word(k, "and") && verb_at(k + 1) && !one_action(t, start, i, k + 1) && !at_the_same_time(t, k + 1)) return comma + 1;
  if (word(k, "before") && gerund_at(k + 1)) return comma + 1;
  return 0;
}

std::string joined(const std::vector<Token>& tokens, size_t begin, size_t end) {
  std::string text;
  for (size_t i = begin; i < end; ++i) {
    if (!text.empty() && !tokens[i].comma) text += ' ';
    text += tokens[i].text;
  }
  return text;
}

// The sentence's subject ("a person", "the man", "someone"): tokens [opening, end), "first" and its
// comma skipped either side; body is where its predicate starts.
struct Subject {
  size_t opening = 0, end = 0, body = 0;
};

Subject subject_of(const std::vector<Token>& tokens) {
  // "First, the man ...", "the man first ...": "first" and its comma go.
  const auto skip_first = [&](size_t i) {
    if (i < tokens.size() && tokens[i].lower == "first") ++i;
    while (i < tokens.size() && tokens[i].comma) ++i;
    return i;
  };
  Subject out;
  out.opening = skip_first(0);
  const size_t opening = out.opening;
  out.end = opening;
  if (opening + 1 < tokens.size() && kDeterminers.count(tokens[opening].lower) && !tokens[opening + 1].comma)
    out.end = opening + 2;
  else if (opening < tokens.size() && kSubjects.count(tokens[opening].lower)) out.end = opening + 1;
  out.body = skip_first(out.end);
  return out;
}

// Actions of the upper body that a walk, a run or a turn can carry at the same time, and the body
// parts (body_parts.hpp) they are given then.
const std::set<std::string> kArmActions = {"wave",  "waves",   "waving",   "clap",    "claps",     "clapping",
                                           "punch", "punches", "punching", "throw",   "throws",    "throwing",
                                           "raise", "raises",  "raising",  "stretch", "stretches", "stretching"};
const std::set<std::string> kHeadActions = {"look", "looks", "looking", "glance", "glances", "glancing"};
// Verbs that are an arm action when the arms or an arm action follow: "lifts both arms up", "puts his
// hands up", "makes a throwing motion".
const std::set<std::string> kArmVerbs = {"lift", "lifts", "lifting", "put",    "puts",    "putting",
                                         "make", "makes", "making",  "hold",   "holds",   "holding",
                                         "move", "moves", "moving",  "extend", "extends", "extending"};
const std::set<std::string> kArmWords = {"arm", "arms", "hand", "hands", "fist", "fists"};
const std::set<std::string> kPronouns = {"he", "she", "they", "it"};

// The body parts of the action tokens [begin, end) name first (its first verb): {"arms"}, {"head"},
// or none for an action of the whole body.
std::vector<std::string> upper_body_parts(const std::vector<Token>& t, size_t begin, size_t end) {
  for (size_t k = begin; k < end; ++k) {
    if (one_of(t[k], kArmActions)) return {"arms"};
    if (one_of(t[k], kHeadActions)) return {"head"};
    if (one_of(t[k], kArmVerbs)) {
      for (size_t after = k + 1; after < end; ++after)
        if (one_of(t[after], kArmWords) || one_of(t[after], kArmActions)) return {"arms"};
      return {};
    }
    if (t[k].lower != "is" && verb_like(t[k])) return {};
  }
  return {};
}

}  // namespace

std::optional<SimultaneousActions> split_simultaneous(const std::string& clause) {
  const std::vector<Token> t = tokenized(clause);
  const Subject subject = subject_of(t);
  // The two actions' tokens: [left, left_end) and [right, right_end).
  const size_t left = subject.body;
  size_t left_end = 0, right = 0, right_end = t.size();
  for (size_t i = left + 1; i < t.size() && right == 0; ++i) {
    if (t[i].lower == "while") {
      left_end = i, right = i + 1;
    } else if (t[i].lower == "as" && i + 1 < t.size() && one_of(t[i + 1], kPronouns)) {
      left_end = i, right = i + 1;
    } else if (t[i].lower == "and" && at_the_same_time(t, i + 1)) {
      left_end = i, right = i + 1;
      for (size_t k = right; k < t.size(); ++k)
        if (t[k].lower == "simultaneously" || (t[k].lower == "same" && k >= 2 && t[k - 1].lower == "the")) {
          right_end = t[k].lower == "same" ? k - 2 : k;  // "at the same time" or "simultaneously" goes
          break;
        }
    }
  }
  if (right == 0) return std::nullopt;
  while (left_end > left && t[left_end - 1].comma) --left_end;
  if (right < right_end && one_of(t[right], kPronouns)) ++right;  // "while he waves", "as she claps"
  while (right_end > right && t[right_end - 1].comma) --right_end;
  if (left_end <= left || right_end <= right) return std::nullopt;
  const std::vector<std::string> left_parts = upper_body_parts(t, left, left_end);
  const std::vector<std::string> right_parts = upper_body_parts(t, right, right_end);
  // One action for the whole body and one of the upper body; two of either kind cannot share it.
  if (left_parts.empty() == right_parts.empty()) return std::nullopt;
  const bool left_whole = left_parts.empty();
  const std::string prefix = subject.end > subject.opening ? joined(t, subject.opening, subject.end) + " " : "";
  const auto text = [&](size_t begin, size_t end) { return prefix + joined(t, begin, end); };
  return SimultaneousActions{left_whole ? text(left, left_end) : text(right, right_end),
                             left_whole ? text(right, right_end) : text(left, left_end), left_whole ? right_parts : left_parts};
}

std::vector<std::string> split_into_clauses(const std::string& prompt) {
  const std::vector<Token> tokens = tokenized(prompt);
  const Subject sentence = subject_of(tokens);
  const size_t body = sentence.body;
  const std::string subject = joined(tokens, sentence.opening, sentence.end);

  // A clause that names its own subject ("..., then the man jumps") keeps it.
  const auto has_subject = [&](size_t i) {
    return kSubjects.count(tokens[i].lower) ||
           (kDeterminers.count(tokens[i].lower) && i + 1 < tokens.size() && kSubjects.count(tokens[i + 1].lower));
  };
  std::vector<std::string> clauses;
  size_t start = body;
  const auto close = [&](size_t end) {
    while (end > start && tokens[end - 1].comma) --end;
    if (end <= start) return;
    const std::string clause = joined(tokens, start, end);
    clauses.push_back(subject.empty() || has_subject(start) ? clause : subject + " " + clause);
  };
  for (size_t i = body; i < tokens.size();) {
    const size_t join = i > start ? join_length(tokens, i, start) : 0;
    if (join == 0) {
      ++i;
      continue;
    }
    close(i);
    i += join;
    while (i < tokens.size() && (tokens[i].lower == "then" || tokens[i].lower == "finally")) ++i;
    start = i;
  }
  close(tokens.size());
  if (clauses.size() <= 1) return {prompt};
  return clauses;
}

}  // namespace flowmotion
