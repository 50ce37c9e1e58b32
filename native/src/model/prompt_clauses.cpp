#include "flowmotion/model/prompt_clauses.hpp"

#include <algorithm>
#include <cctype>
#include <set>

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
  for (Token& t : tokens) t.lower = lowered(t.text);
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
  if (word(k, "and") && verb_at(k + 1) && !one_action(t, start, i, k + 1)) return comma + 1;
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

}  // namespace

std::vector<std::string> split_into_clauses(const std::string& prompt) {
  const std::vector<Token> tokens = tokenized(prompt);
  // "First, the man ...", "the man first ...": "first" and its comma go.
  const auto skip_first = [&](size_t i) {
    if (i < tokens.size() && tokens[i].lower == "first") ++i;
    while (i < tokens.size() && tokens[i].comma) ++i;
    return i;
  };
  const size_t opening = skip_first(0);
  size_t body = opening;
  if (opening + 1 < tokens.size() && kDeterminers.count(tokens[opening].lower) && !tokens[opening + 1].comma) body = opening + 2;
  else if (opening < tokens.size() && kSubjects.count(tokens[opening].lower)) body = opening + 1;
  const std::string subject = joined(tokens, opening, body);
  body = skip_first(body);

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
