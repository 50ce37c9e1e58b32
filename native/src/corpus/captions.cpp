#include "flowmotion/corpus/captions.hpp"

#include <algorithm>
#include <cctype>
#include <functional>
#include <map>
#include <set>
#include <stdexcept>

#include "flowmotion/common/number_words.hpp"

namespace flowmotion::corpus {

namespace {

constexpr int kFewestCaptions = 3;
constexpr int kMostCaptions = 5;
constexpr int kAttemptsPerCaption = 6;
const char* const kPossessive = "<poss>";  // replaced by his / her / their per subject

struct Word {
  std::string text, lemma, pos;
};
struct Verb {
  std::string lemma, third, gerund;
};
// A clause body: words and verbs; every verb takes the sentence's form, a negated one with its
// auxiliary ("does not move", "is not moving", "not moving").
struct Part {
  bool is_verb = false;
  Word word;
  Verb verb;
  bool negated = false;
};
using Phrase = std::vector<Part>;

enum class Form { kPresent, kProgressive, kGerund };

Word word(const std::string& text, const std::string& pos) { return {text, text, pos}; }
Word word(const std::string& text, const std::string& lemma, const std::string& pos) { return {text, lemma, pos}; }

Verb verb(const std::string& lemma) {
  static const std::map<std::string, std::pair<std::string, std::string>> irregular = {
      {"run", {"runs", "running"}},
      {"jog", {"jogs", "jogging"}},
      {"hop", {"hops", "hopping"}},
      {"stop", {"stops", "stopping"}},
      {"step", {"steps", "stepping"}},
      {"sit", {"sits", "sitting"}},
      {"get", {"gets", "getting"}},
      {"put", {"puts", "putting"}},
      {"do", {"does", "doing"}},
      {"go", {"goes", "going"}},
      {"lunge", {"lunges", "lunging"}},
      {"squat", {"squats", "squatting"}},
      {"take", {"takes", "taking"}},
      {"make", {"makes", "making"}},
      {"wave", {"waves", "waving"}},
      {"rise", {"rises", "rising"}},
      {"come", {"comes", "coming"}},
      {"perform", {"performs", "performing"}},
      {"stroll", {"strolls", "strolling"}},
      {"raise", {"raises", "raising"}},
      {"circle", {"circles", "circling"}},
      {"crouch", {"crouches", "crouching"}},
      {"stretch", {"stretches", "stretching"}},
      {"reach", {"reaches", "reaching"}},
      {"punch", {"punches", "punching"}},
      {"clap", {"claps", "clapping"}},
      {"shuffle", {"shuffles", "shuffling"}},
      {"zigzag", {"zigzags", "zigzagging"}},
      {"move", {"moves", "moving"}},
      {"glance", {"glances", "glancing"}},
      {"remain", {"remains", "remaining"}},
      {"shift", {"shifts", "shifting"}},
      {"sway", {"sways", "swaying"}},
      {"sidestep", {"sidesteps", "sidestepping"}},
      {"leap", {"leaps", "leaping"}},
      {"sprint", {"sprints", "sprinting"}},
      {"lift", {"lifts", "lifting"}},
      {"throw", {"throws", "throwing"}},
      {"bow", {"bows", "bowing"}},
      {"kneel", {"kneels", "kneeling"}},
      {"bend", {"bends", "bending"}},
      {"pick", {"picks", "picking"}},
      {"lower", {"lowers", "lowering"}},
      {"stay", {"stays", "staying"}},
      {"stand", {"stands", "standing"}},
      {"walk", {"walks", "walking"}},
      {"turn", {"turns", "turning"}},
      {"jump", {"jumps", "jumping"}},
      {"kick", {"kicks", "kicking"}},
      {"look", {"looks", "looking"}},
      {"spin", {"spins", "spinning"}},
      {"rotate", {"rotates", "rotating"}},
      {"pivot", {"pivots", "pivoting"}},
      {"march", {"marches", "marching"}},
      {"back", {"backs", "backing"}},
      {"keep", {"keeps", "keeping"}},
      {"salute", {"salutes", "saluting"}},
      {"give", {"gives", "giving"}},
      {"point", {"points", "pointing"}},
      {"extend", {"extends", "extending"}},
      {"drink", {"drinks", "drinking"}},
      {"bring", {"brings", "bringing"}},
      {"talk", {"talks", "talking"}},
      {"hold", {"holds", "holding"}},
      {"answer", {"answers", "answering"}},
      {"nod", {"nods", "nodding"}},
      {"box", {"boxes", "boxing"}},
      {"shadowbox", {"shadowboxes", "shadowboxing"}},
      {"tiptoe", {"tiptoes", "tiptoeing"}},
      {"sneak", {"sneaks", "sneaking"}},
      {"drop", {"drops", "dropping"}},
      {"balance", {"balances", "balancing"}},
      {"twirl", {"twirls", "twirling"}},
      {"dance", {"dances", "dancing"}},
      {"skip", {"skips", "skipping"}},
      {"swing", {"swings", "swinging"}},
      {"play", {"plays", "playing"}},
      {"hit", {"hits", "hitting"}},
      {"climb", {"climbs", "climbing"}},
      {"lie", {"lies", "lying"}},
      {"fall", {"falls", "falling"}},
      {"trip", {"trips", "tripping"}},
      {"collapse", {"collapses", "collapsing"}},
      {"carry", {"carries", "carrying"}},
      {"push", {"pushes", "pushing"}},
      {"pull", {"pulls", "pulling"}},
      {"drag", {"drags", "dragging"}},
      {"lean", {"leans", "leaning"}},
      {"limp", {"limps", "limping"}},
      {"favour", {"favours", "favouring"}},
      {"hobble", {"hobbles", "hobbling"}}};
  const auto it = irregular.find(lemma);
  if (it == irregular.end()) throw std::logic_error("caption grammar: no forms for verb " + lemma);
  return {lemma, it->second.first, it->second.second};
}

struct Builder {
  Phrase phrase;
  Builder& v(const std::string& lemma) {
    phrase.push_back({true, {}, verb(lemma)});
    return *this;
  }
  Builder& not_v(const std::string& lemma) {
    phrase.push_back({true, {}, verb(lemma), true});
    return *this;
  }
  Builder& w(const std::string& text, const std::string& pos) {
    phrase.push_back({false, word(text, pos), {}});
    return *this;
  }
  Builder& w(const std::string& text, const std::string& lemma, const std::string& pos) {
    phrase.push_back({false, word(text, lemma, pos), {}});
    return *this;
  }
  Builder& poss() { return w(kPossessive, "DET"); }
  // A verb after "to": always the base form, whatever the sentence's tense.
  Builder& infinitive(const std::string& lemma) { return w(lemma, "VERB"); }
  Builder& add(const Phrase& more) {
    phrase.insert(phrase.end(), more.begin(), more.end());
    return *this;
  }
};

using Rng = std::mt19937_64;

int roll(Rng& rng, int n) { return std::uniform_int_distribution<int>(0, n - 1)(rng); }
bool chance(Rng& rng, double p) { return std::bernoulli_distribution(p)(rng); }

const char* number_word(int n) {
  if (n < 0 || static_cast<size_t>(n) >= kNumberWords.size()) throw std::logic_error("caption grammar: count out of range");
  return kNumberWords[static_cast<size_t>(n)];
}

// "twice", "three times", "once"; empty for count 0.
Phrase times(int count, Rng& rng) {
  Builder b;
  if (count == 1) {
    if (chance(rng, 0.5)) b.w("once", "ADV");
  } else if (count == 2 && chance(rng, 0.6)) {
    b.w("twice", "ADV");
  } else if (count >= 2) {
    b.w(number_word(count), "NUM").w("times", "time", "NOUN");
  }
  return b.phrase;
}

Phrase speed_words(const std::string& speed, Rng& rng) {
  Builder b;
  if (speed == "slow") {
    switch (roll(rng, 4)) {
      case 0:
        b.w("slowly", "ADV");
        break;
      case 1:
        b.w("at", "ADP").w("a", "DET").w("slow", "ADJ").w("pace", "NOUN");
        break;
      case 2:
        b.w("leisurely", "ADV");
        break;
      default:
        b.w("very", "ADV").w("slowly", "ADV");
        break;
    }
  } else if (speed == "fast") {
    switch (roll(rng, 4)) {
      case 0:
        b.w("quickly", "ADV");
        break;
      case 1:
        b.w("fast", "ADV");
        break;
      case 2:
        b.w("briskly", "ADV");
        break;
      default:
        b.w("at", "ADP").w("a", "DET").w("fast", "ADJ").w("pace", "NOUN");
        break;
    }
  } else if (speed == "normal" && chance(rng, 0.25)) {
    if (chance(rng, 0.5)) b.w("at", "ADP").w("a", "DET").w("normal", "ADJ").w("pace", "NOUN");
    else b.w("steadily", "ADV");
  }
  return b.phrase;
}

// "to the left", "left", "to <poss> left"
Phrase towards(const std::string& side, Rng& rng) {
  Builder b;
  switch (roll(rng, 3)) {
    case 0:
      b.w("to", "ADP").w("the", "DET").w(side, "NOUN");
      break;
    case 1:
      b.w(side, "ADV");
      break;
    default:
      b.w("to", "ADP").poss().w(side, "NOUN");
      break;
  }
  return b.phrase;
}

// "with <poss> left hand", "using the right leg"
Phrase with_limb(const std::string& side, const std::string& limb, const std::string& limbs, Rng& rng) {
  Builder b;
  if (chance(rng, 0.25)) b.w("using", "use", "VERB");
  else b.w("with", "ADP");
  if (side == "both") b.w("both", "DET").w(limbs, limb, "NOUN");
  else (chance(rng, 0.6) ? b.poss() : b.w("the", "DET")).w(side, "ADJ").w(limb, "NOUN");
  return b.phrase;
}

Phrase forward_words(Rng& rng) {
  Builder b;
  switch (roll(rng, 5)) {
    case 0:
      b.w("forward", "ADV");
      break;
    case 1:
      b.w("forwards", "forward", "ADV");
      break;
    case 2:
      b.w("ahead", "ADV");
      break;
    case 3:
      b.w("straight", "ADV").w("ahead", "ADV");
      break;
    default:
      b.w("forward", "ADV").w("in", "ADP").w("a", "DET").w("straight", "ADJ").w("line", "NOUN");
      break;
  }
  return b.phrase;
}

Phrase circle_direction(const ActionLabel& a, Rng& rng) {
  Builder b;
  if (a.direction == "clockwise") {
    b.w("clockwise", "ADV");
  } else {
    switch (roll(rng, 3)) {
      case 0:
        b.w("counterclockwise", "ADV");
        break;
      case 1:
        b.w("counter-clockwise", "counterclockwise", "ADV");
        break;
      default:
        b.w("anticlockwise", "ADV");
        break;
    }
  }
  return b.phrase;
}

using PhraseMaker = std::function<Phrase(const ActionLabel&, Rng&)>;

using Phrasebook = std::map<std::string, std::vector<PhraseMaker>>;

// Alternative phrasings per family of the first repertoire; one is drawn for each caption.
const Phrasebook& first_phrasebook() {
  static const std::map<std::string, std::vector<PhraseMaker>> book = {
      {"walk_forward",
       {[](const ActionLabel& a, Rng& r) { return Builder().v("walk").add(forward_words(r)).add(speed_words(a.speed, r)).phrase; },
        [](const ActionLabel& a, Rng& r) {
          return Builder()
              .add(a.speed == "slow" ? Builder().v("stroll").phrase : Builder().v("walk").phrase)
              .add(speed_words(a.speed, r))
              .add(forward_words(r))
              .phrase;
        },
        [](const ActionLabel& a, Rng& r) {
          return Builder()
              .v("take")
              .w("a", "DET")
              .w("few", "ADJ")
              .w("steps", "step", "NOUN")
              .add(forward_words(r))
              .add(speed_words(a.speed, r))
              .phrase;
        },
        [](const ActionLabel& a, Rng& r) {
          return Builder().v(a.speed == "fast" ? "march" : "walk").add(forward_words(r)).add(speed_words(a.speed, r)).phrase;
        }}},
      {"walk_backward",
       {[](const ActionLabel& a, Rng& r) {
          return Builder()
              .v("walk")
              .w(chance(r, 0.5) ? "backward" : "backwards", "backward", "ADV")
              .add(speed_words(a.speed, r))
              .phrase;
        },
        [](const ActionLabel& a, Rng& r) { return Builder().v("step").w("backward", "ADV").add(speed_words(a.speed, r)).phrase; },
        [](const ActionLabel& a, Rng& r) {
          return Builder().v("move").w("backwards", "backward", "ADV").add(speed_words(a.speed, r)).phrase;
        },
        [](const ActionLabel& a, Rng& r) { return Builder().v("back").w("up", "ADP").add(speed_words(a.speed, r)).phrase; }}},
      {"walk_sideways",
       {[](const ActionLabel& a, Rng& r) {
          return Builder().v("walk").w("sideways", "ADV").add(towards(a.direction, r)).add(speed_words(a.speed, r)).phrase;
        },
        [](const ActionLabel& a, Rng& r) {
          return Builder().v("sidestep").add(towards(a.direction, r)).add(speed_words(a.speed, r)).phrase;
        },
        [](const ActionLabel& a, Rng& r) {
          return Builder().v("shuffle").w("sideways", "ADV").add(towards(a.direction, r)).phrase;
        },
        [](const ActionLabel& a, Rng& r) {
          return Builder().v("step").w("sideways", "ADV").add(towards(a.direction, r)).add(speed_words(a.speed, r)).phrase;
        }}},
      {"jog",
       {[](const ActionLabel&, Rng& r) { return Builder().v("jog").add(forward_words(r)).phrase; },
        [](const ActionLabel&, Rng&) { return Builder().v("jog").phrase; },
        [](const ActionLabel&, Rng&) { return Builder().v("go").w("for", "ADP").w("a", "DET").w("jog", "NOUN").phrase; },
        [](const ActionLabel&, Rng& r) { return Builder().v("run").w("lightly", "ADV").add(forward_words(r)).phrase; }}},
      {"run",
       {[](const ActionLabel&, Rng& r) { return Builder().v("run").add(forward_words(r)).phrase; },
        [](const ActionLabel&, Rng& r) { return Builder().v("run").w("fast", "ADV").add(forward_words(r)).phrase; },
        [](const ActionLabel&, Rng& r) { return Builder().v("sprint").add(forward_words(r)).phrase; },
        [](const ActionLabel&, Rng&) { return Builder().v("run").w("quickly", "ADV").phrase; }}},
      {"walk_circle",
       {[](const ActionLabel& a, Rng& r) {
          return Builder().v("walk").w("in", "ADP").w("a", "DET").w("circle", "NOUN").add(circle_direction(a, r)).phrase;
        },
        [](const ActionLabel& a, Rng& r) {
          return Builder()
              .v("walk")
              .w("around", "ADV")
              .w("in", "ADP")
              .w("a", "DET")
              .w("circle", "NOUN")
              .add(circle_direction(a, r))
              .phrase;
        },
        [](const ActionLabel& a, Rng& r) {
          return Builder().v("walk").w("a", "DET").w("full", "ADJ").w("circle", "NOUN").add(circle_direction(a, r)).phrase;
        },
        [](const ActionLabel& a, Rng& r) { return Builder().v("circle").w("around", "ADV").add(circle_direction(a, r)).phrase; }}},
      {"turn_in_place",
       {[](const ActionLabel& a, Rng& r) {
          return a.direction == "around" ? Builder().v("turn").w("around", "ADV").phrase
                                         : Builder().v("turn").add(towards(a.direction, r)).phrase;
        },
        [](const ActionLabel& a, Rng& r) {
          return Builder()
              .v(a.direction == "around" ? "spin" : "rotate")
              .add(a.direction == "around" ? Builder().w("around", "ADV").phrase : towards(a.direction, r))
              .w("in", "ADP")
              .w("place", "NOUN")
              .phrase;
        },
        [](const ActionLabel& a, Rng& r) {
          return a.direction == "around"
                     ? Builder()
                           .v("turn")
                           .w("to", "PART")
                           .infinitive("face")
                           .w("the", "DET")
                           .w("opposite", "ADJ")
                           .w("direction", "NOUN")
                           .phrase
                     : Builder().v("turn").w("ninety", "NUM").w("degrees", "degree", "NOUN").add(towards(a.direction, r)).phrase;
        },
        [](const ActionLabel& a, Rng& r) {
          return a.direction == "around" ? Builder().v("make").w("a", "DET").w("half", "ADJ").w("turn", "NOUN").phrase
                                         : Builder().v("pivot").add(towards(a.direction, r)).phrase;
        }}},
      {"walk_and_turn",
       {[](const ActionLabel& a, Rng& r) {
          return Builder().v("walk").add(forward_words(r)).w("and", "CCONJ").v("turn").add(towards(a.direction, r)).phrase;
        },
        [](const ActionLabel& a, Rng& r) {
          return Builder().v("walk").w("and", "CCONJ").w("then", "ADV").v("turn").add(towards(a.direction, r)).phrase;
        },
        [](const ActionLabel& a, Rng&) {
          return Builder()
              .v("walk")
              .w("forward", "ADV")
              .w("and", "CCONJ")
              .v("make")
              .w("a", "DET")
              .w(a.direction, "ADJ")
              .w("turn", "NOUN")
              .phrase;
        },
        [](const ActionLabel& a, Rng& r) {
          return Builder()
              .v("walk")
              .w("ahead", "ADV")
              .w("before", "ADP")
              .w("turning", "turn", "VERB")
              .add(towards(a.direction, r))
              .phrase;
        }}},
      {"walk_and_stop",
       {[](const ActionLabel& a, Rng& r) {
          return Builder().v("walk").add(forward_words(r)).add(speed_words(a.speed, r)).w("and", "CCONJ").v("stop").phrase;
        },
        [](const ActionLabel& a, Rng& r) {
          return Builder()
              .v("walk")
              .w("a", "DET")
              .w("few", "ADJ")
              .w("steps", "step", "NOUN")
              .add(speed_words(a.speed, r))
              .w("and", "CCONJ")
              .w("then", "ADV")
              .v("stop")
              .phrase;
        },
        [](const ActionLabel& a, Rng& r) {
          return Builder()
              .v("walk")
              .add(speed_words(a.speed, r))
              .w("and", "CCONJ")
              .v("come")
              .w("to", "ADP")
              .w("a", "DET")
              .w("stop", "NOUN")
              .phrase;
        },
        [](const ActionLabel& a, Rng& r) {
          return Builder()
              .v("walk")
              .add(forward_words(r))
              .add(speed_words(a.speed, r))
              .w("and", "CCONJ")
              .w("then", "ADV")
              .v("stand")
              .w("still", "ADV")
              .phrase;
        }}},
      {"zigzag",
       {[](const ActionLabel&, Rng&) { return Builder().v("walk").w("in", "ADP").w("a", "DET").w("zigzag", "NOUN").phrase; },
        [](const ActionLabel&, Rng&) { return Builder().v("zigzag").w("forward", "ADV").phrase; },
        [](const ActionLabel&, Rng&) {
          return Builder().v("walk").w("forward", "ADV").w("in", "ADP").w("a", "DET").w("zigzag", "ADJ").w("pattern", "NOUN").phrase;
        },
        [](const ActionLabel&, Rng&) {
          return Builder()
              .v("walk")
              .w("diagonally", "ADV")
              .w("from", "ADP")
              .w("side", "NOUN")
              .w("to", "ADP")
              .w("side", "NOUN")
              .phrase;
        }}},
      {"jump_in_place",
       {[](const ActionLabel& a, Rng& r) { return Builder().v("jump").add(times(a.count, r)).phrase; },
        [](const ActionLabel& a, Rng& r) {
          return Builder().v("jump").w("in", "ADP").w("place", "NOUN").add(times(a.count, r)).phrase;
        },
        [](const ActionLabel& a, Rng& r) {
          return Builder().v("jump").w("up", "ADV").w("and", "CCONJ").w("down", "ADV").add(times(a.count, r)).phrase;
        },
        [](const ActionLabel& a, Rng&) {
          return a.count == 1 ? Builder().v("do").w("a", "DET").w("jump", "NOUN").phrase
                              : Builder().v("do").w(number_word(a.count), "NUM").w("jumps", "jump", "NOUN").phrase;
        }}},
      {"jump_forward",
       {[](const ActionLabel& a, Rng& r) { return Builder().v("jump").w("forward", "ADV").add(times(a.count, r)).phrase; },
        [](const ActionLabel& a, Rng& r) { return Builder().v("leap").add(forward_words(r)).add(times(a.count, r)).phrase; },
        [](const ActionLabel& a, Rng&) {
          return a.count == 1
                     ? Builder().v("make").w("a", "DET").w("jump", "NOUN").w("forward", "ADV").phrase
                     : Builder().v("make").w(number_word(a.count), "NUM").w("jumps", "jump", "NOUN").w("forward", "ADV").phrase;
        },
        [](const ActionLabel& a, Rng& r) { return Builder().v("jump").w("ahead", "ADV").add(times(a.count, r)).phrase; }}},
      {"hop",
       {[](const ActionLabel& a, Rng& r) {
          return Builder().v("hop").w("on", "ADP").poss().w(a.side, "ADJ").w("foot", "NOUN").add(times(a.count, r)).phrase;
        },
        [](const ActionLabel& a, Rng& r) {
          return Builder().v("hop").add(times(a.count, r)).w("on", "ADP").w("the", "DET").w(a.side, "ADJ").w("leg", "NOUN").phrase;
        },
        [](const ActionLabel& a, Rng& r) {
          return Builder()
              .v("jump")
              .w("on", "ADP")
              .w("one", "NUM")
              .w("leg", "NOUN")
              .add(times(a.count, r))
              .w(",", "PUNCT")
              .w("the", "DET")
              .w(a.side, "ADJ")
              .w("one", "NOUN")
              .phrase;
        },
        [](const ActionLabel& a, Rng& r) {
          return Builder()
              .v("stand")
              .w("on", "ADP")
              .poss()
              .w(a.side, "ADJ")
              .w("foot", "NOUN")
              .w("and", "CCONJ")
              .v("hop")
              .add(times(a.count, r))
              .phrase;
        }}},
      {"jumping_jacks",
       {[](const ActionLabel& a, Rng&) {
          return Builder().v("do").w(number_word(a.count), "NUM").w("jumping", "jumping", "VERB").w("jacks", "jack", "NOUN").phrase;
        },
        [](const ActionLabel& a, Rng&) {
          return Builder()
              .v("perform")
              .w(number_word(a.count), "NUM")
              .w("jumping", "jumping", "VERB")
              .w("jacks", "jack", "NOUN")
              .phrase;
        },
        [](const ActionLabel& a, Rng& r) {
          return Builder().v("do").w("jumping", "jumping", "VERB").w("jacks", "jack", "NOUN").add(times(a.count, r)).phrase;
        },
        [](const ActionLabel&, Rng&) {
          return Builder().v("do").w("jumping", "jumping", "VERB").w("jacks", "jack", "NOUN").phrase;
        }}},
      {"squat",
       {[](const ActionLabel& a, Rng& r) { return Builder().v("squat").w("down", "ADV").add(times(a.count, r)).phrase; },
        [](const ActionLabel& a, Rng&) {
          return a.count == 1 ? Builder().v("do").w("a", "DET").w("squat", "NOUN").phrase
                              : Builder().v("do").w(number_word(a.count), "NUM").w("squats", "squat", "NOUN").phrase;
        },
        [](const ActionLabel& a, Rng& r) {
          return Builder().v("crouch").w("down", "ADV").w("and", "CCONJ").v("rise").w("again", "ADV").add(times(a.count, r)).phrase;
        },
        [](const ActionLabel& a, Rng& r) {
          return Builder().v("squat").w("and", "CCONJ").v("stand").w("back", "ADV").w("up", "ADP").add(times(a.count, r)).phrase;
        }}},
      {"lunge",
       {[](const ActionLabel& a, Rng& r) {
          return Builder().v("lunge").w("forward", "ADV").add(with_limb(a.side, "leg", "legs", r)).add(times(a.count, r)).phrase;
        },
        [](const ActionLabel& a, Rng& r) {
          return Builder()
              .v("step")
              .w("forward", "ADV")
              .w("into", "ADP")
              .w("a", "DET")
              .w("lunge", "NOUN")
              .add(with_limb(a.side, "leg", "legs", r))
              .phrase;
        },
        [](const ActionLabel& a, Rng& r) {
          return Builder()
              .v("do")
              .w("a", "DET")
              .w("lunge", "NOUN")
              .add(with_limb(a.side, "foot", "feet", r))
              .w("in", "ADP")
              .w("front", "NOUN")
              .add(times(a.count, r))
              .phrase;
        }}},
      {"kick",
       {[](const ActionLabel& a, Rng& r) {
          return Builder().v("kick").add(with_limb(a.side, "leg", "legs", r)).add(times(a.count, r)).phrase;
        },
        [](const ActionLabel& a, Rng& r) {
          return Builder().v("kick").w("forward", "ADV").add(with_limb(a.side, "foot", "feet", r)).add(times(a.count, r)).phrase;
        },
        [](const ActionLabel& a, Rng&) {
          return Builder()
              .v("do")
              .w(a.count == 1 ? "a" : number_word(a.count), a.count == 1 ? "DET" : "NUM")
              .w(a.side, "ADJ")
              .w(a.count == 1 ? "kick" : "kicks", "kick", "NOUN")
              .phrase;
        },
        [](const ActionLabel& a, Rng& r) {
          return Builder()
              .v("kick")
              .poss()
              .w(a.side, "ADJ")
              .w("leg", "NOUN")
              .w("out", "ADV")
              .w("in", "ADP")
              .w("front", "NOUN")
              .add(times(a.count, r))
              .phrase;
        }}},
      {"sit_down",
       {[](const ActionLabel&, Rng&) {
          return Builder()
              .v("sit")
              .w("down", "ADV")
              .w("on", "ADP")
              .w("the", "DET")
              .w("floor", "NOUN")
              .w("and", "CCONJ")
              .v("stand")
              .w("back", "ADV")
              .w("up", "ADP")
              .phrase;
        },
        [](const ActionLabel&, Rng&) {
          return Builder()
              .v("sit")
              .w("on", "ADP")
              .w("the", "DET")
              .w("ground", "NOUN")
              .w("and", "CCONJ")
              .w("then", "ADV")
              .v("get")
              .w("up", "ADP")
              .phrase;
        },
        [](const ActionLabel&, Rng&) {
          return Builder()
              .v("lower")
              .w("down", "ADV")
              .w("to", "PART")
              .infinitive("sit")
              .w("on", "ADP")
              .w("the", "DET")
              .w("floor", "NOUN")
              .w("and", "CCONJ")
              .v("rise")
              .w("again", "ADV")
              .phrase;
        },
        [](const ActionLabel&, Rng&) {
          return Builder()
              .v("sit")
              .w("down", "ADV")
              .w("on", "ADP")
              .w("the", "DET")
              .w("ground", "NOUN")
              .w("before", "ADP")
              .w("standing", "stand", "VERB")
              .w("up", "ADP")
              .phrase;
        }}},
      {"kneel",
       {[](const ActionLabel& a, Rng&) {
          return Builder()
              .v("kneel")
              .w("down", "ADV")
              .w("on", "ADP")
              .poss()
              .w(a.side, "ADJ")
              .w("knee", "NOUN")
              .w("and", "CCONJ")
              .v("get")
              .w("back", "ADV")
              .w("up", "ADP")
              .phrase;
        },
        [](const ActionLabel& a, Rng&) {
          return Builder().v("kneel").w("on", "ADP").w("the", "DET").w(a.side, "ADJ").w("knee", "NOUN").phrase;
        },
        [](const ActionLabel&, Rng&) {
          return Builder()
              .v("go")
              .w("down", "ADV")
              .w("on", "ADP")
              .w("one", "NUM")
              .w("knee", "NOUN")
              .w("and", "CCONJ")
              .v("stand")
              .w("up", "ADP")
              .w("again", "ADV")
              .phrase;
        },
        [](const ActionLabel&, Rng&) { return Builder().v("kneel").w("down", "ADV").w("briefly", "ADV").phrase; }}},
      {"pick_up",
       {[](const ActionLabel& a, Rng& r) {
          return Builder()
              .v("bend")
              .w("down", "ADV")
              .w("to", "PART")
              .infinitive("pick")
              .w("something", "PRON")
              .w("up", "ADP")
              .add(with_limb(a.side, "hand", "hands", r))
              .phrase;
        },
        [](const ActionLabel& a, Rng& r) {
          return Builder()
              .v("pick")
              .w("something", "PRON")
              .w("up", "ADP")
              .w("from", "ADP")
              .w("the", "DET")
              .w("floor", "NOUN")
              .add(with_limb(a.side, "hand", "hands", r))
              .phrase;
        },
        [](const ActionLabel&, Rng&) {
          return Builder()
              .v("reach")
              .w("down", "ADV")
              .w("and", "CCONJ")
              .v("pick")
              .w("up", "ADP")
              .w("an", "a", "DET")
              .w("object", "NOUN")
              .phrase;
        },
        [](const ActionLabel& a, Rng& r) {
          return Builder()
              .v("bend")
              .w("over", "ADP")
              .w("and", "CCONJ")
              .v("lift")
              .w("something", "PRON")
              .w("off", "ADP")
              .w("the", "DET")
              .w("ground", "NOUN")
              .add(with_limb(a.side, "hand", "hands", r))
              .phrase;
        }}},
      {"wave",
       {[](const ActionLabel& a, Rng& r) { return Builder().v("wave").add(with_limb(a.side, "hand", "hands", r)).phrase; },
        [](const ActionLabel& a, Rng&) {
          return (a.side == "both" ? Builder().v("wave").w("both", "DET").w("hands", "hand", "NOUN")
                                   : Builder().v("wave").poss().w(a.side, "ADJ").w("hand", "NOUN"))
              .phrase;
        },
        [](const ActionLabel& a, Rng& r) {
          return Builder().v("wave").w("hello", "INTJ").add(with_limb(a.side, "hand", "hands", r)).phrase;
        },
        [](const ActionLabel& a, Rng& r) {
          return Builder()
              .v("raise")
              .w(a.side == "both" ? "both" : "one", a.side == "both" ? "DET" : "NUM")
              .w(a.side == "both" ? "hands" : "hand", "hand", "NOUN")
              .w("and", "CCONJ")
              .v("wave")
              .add(a.side == "both" ? Phrase{} : with_limb(a.side, "hand", "hands", r))
              .phrase;
        }}},
      {"raise_arms",
       {[](const ActionLabel& a, Rng&) {
          return (a.side == "both" ? Builder().v("raise").w("both", "DET").w("arms", "arm", "NOUN")
                                   : Builder().v("raise").poss().w(a.side, "ADJ").w("arm", "NOUN"))
              .w("above", "ADP")
              .poss()
              .w("head", "NOUN")
              .phrase;
        },
        [](const ActionLabel& a, Rng&) {
          return (a.side == "both" ? Builder().v("lift").w("both", "DET").w("arms", "arm", "NOUN")
                                   : Builder().v("lift").w("the", "DET").w(a.side, "ADJ").w("arm", "NOUN"))
              .w("up", "ADP")
              .phrase;
        },
        [](const ActionLabel& a, Rng&) {
          return (a.side == "both" ? Builder().v("put").poss().w("hands", "hand", "NOUN")
                                   : Builder().v("put").poss().w(a.side, "ADJ").w("hand", "NOUN"))
              .w("up", "ADP")
              .w("in", "ADP")
              .w("the", "DET")
              .w("air", "NOUN")
              .phrase;
        },
        [](const ActionLabel& a, Rng&) {
          return (a.side == "both" ? Builder().v("raise").w("both", "DET").w("hands", "hand", "NOUN")
                                   : Builder().v("raise").poss().w(a.side, "ADJ").w("hand", "NOUN"))
              .w("over", "ADP")
              .poss()
              .w("head", "NOUN")
              .w("and", "CCONJ")
              .v("lower")
              .w(a.side == "both" ? "them" : "it", a.side == "both" ? "they" : "it", "PRON")
              .w("again", "ADV")
              .phrase;
        }}},
      {"clap",
       {[](const ActionLabel& a, Rng& r) {
          return Builder().v("clap").poss().w("hands", "hand", "NOUN").add(times(a.count, r)).phrase;
        },
        [](const ActionLabel& a, Rng& r) { return Builder().v("clap").add(times(a.count, r)).phrase; },
        [](const ActionLabel& a, Rng& r) {
          return Builder().v("clap").poss().w("hands", "hand", "NOUN").w("together", "ADV").add(times(a.count, r)).phrase;
        }}},
      {"punch",
       {[](const ActionLabel& a, Rng& r) {
          return Builder().v("punch").add(with_limb(a.side, "hand", "hands", r)).add(times(a.count, r)).phrase;
        },
        [](const ActionLabel& a, Rng& r) {
          return Builder().v("punch").w("forward", "ADV").add(with_limb(a.side, "fist", "fists", r)).add(times(a.count, r)).phrase;
        },
        [](const ActionLabel& a, Rng& r) {
          return Builder()
              .v("throw")
              .w(a.count == 1 ? "a" : number_word(a.count), a.count == 1 ? "DET" : "NUM")
              .w(a.count == 1 ? "punch" : "punches", "punch", "NOUN")
              .add(with_limb(a.side, "arm", "arms", r))
              .phrase;
        },
        [](const ActionLabel& a, Rng& r) {
          return Builder()
              .v("punch")
              .w("straight", "ADV")
              .w("ahead", "ADV")
              .add(with_limb(a.side, "arm", "arms", r))
              .add(times(a.count, r))
              .phrase;
        }}},
      {"throw",
       {[](const ActionLabel& a, Rng& r) {
          return Builder().v("throw").w("something", "PRON").add(with_limb(a.side, "hand", "hands", r)).phrase;
        },
        [](const ActionLabel& a, Rng& r) {
          return Builder().v("throw").w("a", "DET").w("ball", "NOUN").add(with_limb(a.side, "hand", "hands", r)).phrase;
        },
        [](const ActionLabel& a, Rng& r) {
          return Builder()
              .v("make")
              .w("a", "DET")
              .w("throwing", "throwing", "NOUN")
              .w("motion", "NOUN")
              .add(with_limb(a.side, "arm", "arms", r))
              .phrase;
        },
        [](const ActionLabel& a, Rng&) {
          return Builder()
              .v("throw")
              .w("an", "a", "DET")
              .w("object", "NOUN")
              .w("overhand", "ADV")
              .w("with", "ADP")
              .poss()
              .w(a.side, "ADJ")
              .w("arm", "NOUN")
              .phrase;
        }}},
      {"stretch",
       {[](const ActionLabel&, Rng&) { return Builder().v("stretch").poss().w("arms", "arm", "NOUN").phrase; },
        [](const ActionLabel&, Rng&) {
          return Builder()
              .v("stretch")
              .poss()
              .w("arms", "arm", "NOUN")
              .w("above", "ADP")
              .poss()
              .w("head", "NOUN")
              .w("and", "CCONJ")
              .w("out", "ADV")
              .w("to", "ADP")
              .w("the", "DET")
              .w("sides", "side", "NOUN")
              .phrase;
        },
        [](const ActionLabel&, Rng&) {
          return Builder().v("raise").poss().w("arms", "arm", "NOUN").w("and", "CCONJ").v("stretch").phrase;
        },
        [](const ActionLabel&, Rng&) {
          return Builder()
              .v("reach")
              .w("up", "ADV")
              .w("high", "ADV")
              .w("and", "CCONJ")
              .w("then", "ADV")
              .v("stretch")
              .poss()
              .w("arms", "arm", "NOUN")
              .w("out", "ADV")
              .phrase;
        }}},
      {"bow",
       {[](const ActionLabel& a, Rng& r) { return Builder().v("bow").add(times(a.count, r)).phrase; },
        [](const ActionLabel& a, Rng& r) { return Builder().v("bow").w("down", "ADV").add(times(a.count, r)).phrase; },
        [](const ActionLabel& a, Rng& r) {
          return Builder().v("bend").w("forward", "ADV").w("in", "ADP").w("a", "DET").w("bow", "NOUN").add(times(a.count, r)).phrase;
        },
        [](const ActionLabel& a, Rng&) {
          return a.count == 1 ? Builder().v("take").w("a", "DET").w("bow", "NOUN").phrase
                              : Builder().v("bow").w(number_word(a.count), "NUM").w("times", "time", "NOUN").phrase;
        }}},
      {"look_around",
       {[](const ActionLabel&, Rng&) { return Builder().v("look").w("around", "ADV").phrase; },
        [](const ActionLabel&, Rng&) {
          return Builder().v("turn").poss().w("head", "NOUN").w("to", "PART").infinitive("look").w("around", "ADV").phrase;
        },
        [](const ActionLabel&, Rng&) { return Builder().v("glance").w("around", "ADV").phrase; },
        [](const ActionLabel&, Rng&) {
          return Builder()
              .v("stand")
              .w("and", "CCONJ")
              .v("look")
              .w("from", "ADP")
              .w("side", "NOUN")
              .w("to", "ADP")
              .w("side", "NOUN")
              .phrase;
        }}},
      {"stand_still",
       {[](const ActionLabel&, Rng&) { return Builder().v("stand").w("still", "ADV").phrase; },
        [](const ActionLabel&, Rng&) { return Builder().v("stand").w("in", "ADP").w("place", "NOUN").phrase; },
        [](const ActionLabel&, Rng&) { return Builder().v("remain").w("standing", "stand", "VERB").phrase; },
        [](const ActionLabel&, Rng&) { return Builder().v("stay").w("still", "ADV").phrase; }}},
      {"idle_shift",
       {[](const ActionLabel&, Rng&) {
          return Builder()
              .v("shift")
              .poss()
              .w("weight", "NOUN")
              .w("from", "ADP")
              .w("one", "NUM")
              .w("foot", "NOUN")
              .w("to", "ADP")
              .w("the", "DET")
              .w("other", "ADJ")
              .phrase;
        },
        [](const ActionLabel&, Rng&) {
          return Builder().v("stand").w("and", "CCONJ").v("shift").poss().w("weight", "NOUN").phrase;
        },
        [](const ActionLabel&, Rng&) {
          return Builder().v("sway").w("slightly", "ADV").w("while", "SCONJ").w("standing", "stand", "VERB").phrase;
        },
        [](const ActionLabel&, Rng&) {
          return Builder()
              .v("stand")
              .w("idly", "ADV")
              .w("and", "CCONJ")
              .v("shift")
              .w("from", "ADP")
              .w("foot", "NOUN")
              .w("to", "ADP")
              .w("foot", "NOUN")
              .phrase;
        }}},
  };
  return book;
}

Phrase in_place(Rng& rng) {
  return chance(rng, 0.65) ? Builder().w("in", "ADP").w("place", "NOUN").phrase
                           : Builder().w("on", "ADP").w("the", "DET").w("spot", "NOUN").phrase;
}

// "and gets back up"
Phrase and_gets_back_up() { return Builder().w("and", "CCONJ").v("get").w("back", "ADV").w("up", "ADP").phrase; }

// "on the floor"
Phrase on_the(const std::string& noun) { return Builder().w("on", "ADP").w("the", "DET").w(noun, "NOUN").phrase; }

// "with both hands", "in both hands"
Phrase with_both_hands(const std::string& preposition) {
  return Builder().w(preposition, "ADP").w("both", "DET").w("hands", "hand", "NOUN").phrase;
}

// "to the ground"
Phrase to_the(const std::string& noun) { return Builder().w("to", "ADP").w("the", "DET").w(noun, "NOUN").phrase; }

Phrase without(const std::string& gerund, const std::string& lemma) {
  return Builder().w("without", "ADP").w(gerund, lemma, "VERB").phrase;
}

// "forward", "to the left": where a point is aimed.
Phrase pointing_words(const ActionLabel& a, Rng& rng) {
  if (a.direction != "forward") return towards(a.direction, rng);
  return chance(rng, 0.5) ? forward_words(rng) : Builder().w("in", "ADP").w("front", "NOUN").phrase;
}

// "a sip", "two sips"
Phrase counted(int count, const std::string& one, const std::string& many) {
  return count == 1 ? Builder().w("a", "DET").w(one, "NOUN").phrase
                    : Builder().w(number_word(count), "NUM").w(many, one, "NOUN").phrase;
}

// Stepping in place: "<verb> in place", "<verb> on the spot", and one family's own phrasings.
std::vector<PhraseMaker> in_place_phrases(const std::string& lemma, std::vector<PhraseMaker> own) {
  own.push_back([lemma](const ActionLabel&, Rng& r) { return Builder().v(lemma).add(in_place(r)).phrase; });
  own.push_back([lemma](const ActionLabel&, Rng&) { return Builder().v(lemma).w("in", "ADP").w("place", "NOUN").phrase; });
  own.push_back(
      [lemma](const ActionLabel&, Rng&) { return Builder().v(lemma).w("on", "ADP").w("the", "DET").w("spot", "NOUN").phrase; });
  return own;
}

// The phrasings repertoire `repertoire` adds to the one before it: its new families', and
// stillness said with negation.
const Phrasebook& added_phrases(int repertoire) {
  static const Phrasebook none;
  static const Phrasebook second = {
      {"stand_still",
       {[](const ActionLabel&, Rng&) { return Builder().not_v("move").phrase; },
        [](const ActionLabel&, Rng&) { return Builder().not_v("move").w("at", "ADP").w("all", "DET").phrase; },
        [](const ActionLabel&, Rng&) { return Builder().v("stay").w("still", "ADV").add(without("moving", "move")).phrase; },
        [](const ActionLabel&, Rng&) { return Builder().v("stand").w("motionless", "ADJ").phrase; },
        [](const ActionLabel&, Rng& r) { return Builder().v("stand").add(in_place(r)).add(without("moving", "move")).phrase; },
        [](const ActionLabel&, Rng&) { return Builder().v("keep").w("still", "ADJ").phrase; }}},
      {"walk_in_place",
       in_place_phrases("walk",
                        {[](const ActionLabel&, Rng& r) { return Builder().v("step").add(in_place(r)).phrase; },
                         [](const ActionLabel&, Rng& r) {
                           return Builder().v("walk").add(in_place(r)).add(without("moving", "move")).w("forward", "ADV").phrase;
                         }})},
      {"march_in_place",
       in_place_phrases("march", {[](const ActionLabel&, Rng& r) {
                                    return Builder()
                                        .v("march")
                                        .add(in_place(r))
                                        .w("lifting", "lift", "VERB")
                                        .poss()
                                        .w("knees", "knee", "NOUN")
                                        .w("high", "ADV")
                                        .phrase;
                                  },
                                  [](const ActionLabel&, Rng&) {
                                    return Builder().v("march").add(without("going", "go")).w("anywhere", "ADV").phrase;
                                  }})},
      {"jog_in_place",
       in_place_phrases(
           "jog", {[](const ActionLabel&, Rng& r) {
                     return Builder().v("jog").add(in_place(r)).add(without("moving", "move")).w("forward", "ADV").phrase;
                   },
                   [](const ActionLabel&, Rng& r) { return Builder().v("run").w("lightly", "ADV").add(in_place(r)).phrase; }})},
      {"run_in_place",
       in_place_phrases("run",
                        {[](const ActionLabel&, Rng& r) { return Builder().v("run").w("fast", "ADV").add(in_place(r)).phrase; },
                         [](const ActionLabel&, Rng& r) {
                           return Builder().v("sprint").add(in_place(r)).add(without("going", "go")).w("anywhere", "ADV").phrase;
                         }})},
      {"march_forward",
       {[](const ActionLabel&, Rng& r) { return Builder().v("march").add(forward_words(r)).phrase; },
        [](const ActionLabel&, Rng& r) {
          return Builder()
              .v("march")
              .add(forward_words(r))
              .w("lifting", "lift", "VERB")
              .poss()
              .w("knees", "knee", "NOUN")
              .w("high", "ADV")
              .phrase;
        },
        [](const ActionLabel&, Rng& r) {
          return Builder().v("walk").add(forward_words(r)).w("with", "ADP").w("high", "ADJ").w("knees", "knee", "NOUN").phrase;
        },
        [](const ActionLabel&, Rng&) {
          return Builder().v("march").w("ahead", "ADV").w("like", "ADP").w("a", "DET").w("soldier", "NOUN").phrase;
        }}},
      {"tiptoe",
       {[](const ActionLabel&, Rng& r) { return Builder().v("tiptoe").add(forward_words(r)).phrase; },
        [](const ActionLabel&, Rng& r) {
          return Builder().v("walk").add(forward_words(r)).w("on", "ADP").w("tiptoe", "NOUN").phrase;
        },
        [](const ActionLabel&, Rng& r) {
          return Builder().v("walk").add(forward_words(r)).w("on", "ADP").poss().w("toes", "toe", "NOUN").phrase;
        },
        [](const ActionLabel&, Rng& r) {
          return Builder().v("sneak").add(forward_words(r)).w("on", "ADP").w("tiptoes", "tiptoe", "NOUN").phrase;
        }}},
      {"salute",
       {[](const ActionLabel& a, Rng& r) { return Builder().v("salute").add(with_limb(a.side, "hand", "hands", r)).phrase; },
        [](const ActionLabel&, Rng&) { return Builder().v("salute").phrase; },
        [](const ActionLabel& a, Rng& r) {
          return Builder().v("give").w("a", "DET").w("salute", "NOUN").add(with_limb(a.side, "hand", "hands", r)).phrase;
        },
        [](const ActionLabel& a, Rng&) {
          return Builder()
              .v("raise")
              .poss()
              .w(a.side, "ADJ")
              .w("hand", "NOUN")
              .w("to", "ADP")
              .poss()
              .w("forehead", "NOUN")
              .w("in", "ADP")
              .w("a", "DET")
              .w("salute", "NOUN")
              .phrase;
        }}},
      {"point",
       {[](const ActionLabel& a, Rng& r) {
          return Builder().v("point").add(pointing_words(a, r)).add(with_limb(a.side, "hand", "hands", r)).phrase;
        },
        [](const ActionLabel& a, Rng& r) {
          return Builder().v("point").w("at", "ADP").w("something", "PRON").add(pointing_words(a, r)).phrase;
        },
        [](const ActionLabel& a, Rng& r) {
          return Builder()
              .v("extend")
              .poss()
              .w(a.side, "ADJ")
              .w("arm", "NOUN")
              .w("and", "CCONJ")
              .v("point")
              .add(pointing_words(a, r))
              .phrase;
        },
        [](const ActionLabel& a, Rng& r) {
          return Builder().v("point").add(with_limb(a.side, "arm", "arms", r)).add(pointing_words(a, r)).phrase;
        }}},
      {"drink",
       {[](const ActionLabel& a, Rng& r) {
          return Builder()
              .v("drink")
              .w("from", "ADP")
              .w("a", "DET")
              .w("cup", "NOUN")
              .add(with_limb(a.side, "hand", "hands", r))
              .phrase;
        },
        [](const ActionLabel& a, Rng&) {
          return Builder().v("take").add(counted(a.count, "sip", "sips")).w("from", "ADP").w("a", "DET").w("glass", "NOUN").phrase;
        },
        [](const ActionLabel&, Rng&) {
          return Builder()
              .v("bring")
              .w("a", "DET")
              .w("glass", "NOUN")
              .w("to", "ADP")
              .poss()
              .w("mouth", "NOUN")
              .w("and", "CCONJ")
              .v("drink")
              .phrase;
        },
        [](const ActionLabel& a, Rng& r) {
          return Builder().v("drink").w("something", "PRON").add(with_limb(a.side, "hand", "hands", r)).phrase;
        }}},
      {"talk_on_phone",
       {[](const ActionLabel&, Rng&) { return Builder().v("talk").w("on", "ADP").w("the", "DET").w("phone", "NOUN").phrase; },
        [](const ActionLabel& a, Rng&) {
          return Builder().v("hold").w("a", "DET").w("phone", "NOUN").w("to", "ADP").poss().w(a.side, "ADJ").w("ear", "NOUN").phrase;
        },
        [](const ActionLabel&, Rng&) { return Builder().v("make").w("a", "DET").w("phone", "NOUN").w("call", "NOUN").phrase; },
        [](const ActionLabel& a, Rng& r) {
          return Builder().v("answer").w("the", "DET").w("phone", "NOUN").add(with_limb(a.side, "hand", "hands", r)).phrase;
        }}},
      {"clap_overhead",
       {[](const ActionLabel& a, Rng& r) {
          return Builder()
              .v("clap")
              .poss()
              .w("hands", "hand", "NOUN")
              .w("above", "ADP")
              .poss()
              .w("head", "NOUN")
              .add(times(a.count, r))
              .phrase;
        },
        [](const ActionLabel& a, Rng& r) {
          return Builder().v("clap").w("over", "ADP").poss().w("head", "NOUN").add(times(a.count, r)).phrase;
        },
        [](const ActionLabel& a, Rng& r) {
          return Builder().v("clap").w("high", "ADV").w("above", "ADP").poss().w("head", "NOUN").add(times(a.count, r)).phrase;
        }}},
      {"nod",
       {[](const ActionLabel& a, Rng& r) { return Builder().v("nod").add(times(a.count, r)).phrase; },
        [](const ActionLabel& a, Rng& r) { return Builder().v("nod").poss().w("head", "NOUN").add(times(a.count, r)).phrase; },
        [](const ActionLabel& a, Rng& r) { return Builder().v("nod").w("yes", "INTJ").add(times(a.count, r)).phrase; },
        [](const ActionLabel& a, Rng& r) {
          return Builder().v("nod").w("in", "ADP").w("agreement", "NOUN").add(times(a.count, r)).phrase;
        }}},
      {"box",
       {[](const ActionLabel&, Rng&) {
          return Builder()
              .v("box")
              .w("with", "ADP")
              .w("jabs", "jab", "NOUN")
              .w("and", "CCONJ")
              .w("crosses", "cross", "NOUN")
              .phrase;
        },
        [](const ActionLabel& a, Rng&) {
          return Builder()
              .v("throw")
              .w(number_word(a.count), "NUM")
              .w("punches", "punch", "NOUN")
              .w("from", "ADP")
              .w("a", "DET")
              .w("boxing", "boxing", "NOUN")
              .w("guard", "NOUN")
              .phrase;
        },
        [](const ActionLabel&, Rng&) { return Builder().v("shadowbox").phrase; },
        [](const ActionLabel& a, Rng& r) {
          return Builder().v("punch").w("with", "ADP").w("both", "DET").w("fists", "fist", "NOUN").add(times(a.count, r)).phrase;
        }}},
      {"kneel_both",
       {[](const ActionLabel&, Rng&) {
          return Builder().v("kneel").w("on", "ADP").w("both", "DET").w("knees", "knee", "NOUN").phrase;
        },
        [](const ActionLabel&, Rng&) {
          return Builder()
              .v("kneel")
              .w("down", "ADV")
              .w("on", "ADP")
              .w("both", "DET")
              .w("knees", "knee", "NOUN")
              .add(and_gets_back_up())
              .phrase;
        },
        [](const ActionLabel&, Rng&) {
          return Builder().v("go").w("down", "ADV").w("on", "ADP").poss().w("knees", "knee", "NOUN").phrase;
        },
        [](const ActionLabel&, Rng&) { return Builder().v("drop").w("to", "ADP").poss().w("knees", "knee", "NOUN").phrase; }}},
      {"tree_pose",
       {[](const ActionLabel& a, Rng&) {
          return Builder()
              .v("do")
              .w("a", "DET")
              .w("tree", "NOUN")
              .w("pose", "NOUN")
              .w("on", "ADP")
              .poss()
              .w(a.side, "ADJ")
              .w("leg", "NOUN")
              .phrase;
        },
        [](const ActionLabel& a, Rng&) {
          return Builder()
              .v("stand")
              .w("on", "ADP")
              .poss()
              .w(a.side, "ADJ")
              .w("leg", "NOUN")
              .w("in", "ADP")
              .w("a", "DET")
              .w("yoga", "NOUN")
              .w("tree", "NOUN")
              .w("pose", "NOUN")
              .phrase;
        },
        [](const ActionLabel& a, Rng&) {
          return Builder()
              .v("balance")
              .w("on", "ADP")
              .poss()
              .w(a.side, "ADJ")
              .w("foot", "NOUN")
              .w("with", "ADP")
              .poss()
              .w("hands", "hand", "NOUN")
              .w("above", "ADP")
              .poss()
              .w("head", "NOUN")
              .phrase;
        },
        [](const ActionLabel& a, Rng&) {
          return Builder()
              .v("do")
              .w("a", "DET")
              .w("yoga", "NOUN")
              .w("pose", "NOUN")
              .w("standing", "stand", "VERB")
              .w("on", "ADP")
              .w("the", "DET")
              .w(a.side, "ADJ")
              .w("leg", "NOUN")
              .phrase;
        }}},
      {"spin",
       {[](const ActionLabel&, Rng&) { return Builder().v("spin").w("around", "ADV").phrase; },
        [](const ActionLabel& a, Rng& r) { return Builder().v("spin").w("around", "ADV").add(circle_direction(a, r)).phrase; },
        [](const ActionLabel& a, Rng& r) {
          return Builder().v("do").w("a", "DET").w("full", "ADJ").w("turn", "NOUN").add(circle_direction(a, r)).phrase;
        },
        [](const ActionLabel&, Rng&) {
          return Builder().v("turn").w("all", "ADV").w("the", "DET").w("way", "NOUN").w("around", "ADV").phrase;
        },
        [](const ActionLabel&, Rng&) { return Builder().v("twirl").w("around", "ADV").w("once", "ADV").phrase; }}},
      {"dance",
       {[](const ActionLabel&, Rng&) { return Builder().v("dance").phrase; },
        [](const ActionLabel&, Rng&) {
          return Builder()
              .v("dance")
              .w("swaying", "sway", "VERB")
              .poss()
              .w("hips", "hip", "NOUN")
              .w("from", "ADP")
              .w("side", "NOUN")
              .w("to", "ADP")
              .w("side", "NOUN")
              .phrase;
        },
        [](const ActionLabel& a, Rng& r) {
          return Builder()
              .v("sway")
              .w("from", "ADP")
              .w("side", "NOUN")
              .w("to", "ADP")
              .w("side", "NOUN")
              .w("with", "ADP")
              .poss()
              .w("arms", "arm", "NOUN")
              .w("in", "ADP")
              .w("the", "DET")
              .w("air", "NOUN")
              .add(times(a.count, r))
              .phrase;
        },
        [](const ActionLabel&, Rng&) {
          return Builder().v("dance").w("with", "ADP").poss().w("hands", "hand", "NOUN").w("up", "ADV").phrase;
        }}},
      {"jump_rope",
       {[](const ActionLabel&, Rng&) { return Builder().v("jump").w("rope", "NOUN").phrase; },
        [](const ActionLabel&, Rng&) { return Builder().v("skip").w("rope", "NOUN").phrase; },
        [](const ActionLabel& a, Rng& r) { return Builder().v("jump").w("rope", "NOUN").add(times(a.count, r)).phrase; },
        [](const ActionLabel& a, Rng&) {
          return Builder()
              .v("do")
              .w(number_word(a.count), "NUM")
              .w("jumps", "jump", "NOUN")
              .w("with", "ADP")
              .w("a", "DET")
              .w("jump", "NOUN")
              .w("rope", "NOUN")
              .phrase;
        }}},
      {"golf_swing",
       {[](const ActionLabel&, Rng&) { return Builder().v("swing").w("a", "DET").w("golf", "NOUN").w("club", "NOUN").phrase; },
        [](const ActionLabel&, Rng&) { return Builder().v("take").w("a", "DET").w("golf", "NOUN").w("swing", "NOUN").phrase; },
        [](const ActionLabel&, Rng&) { return Builder().v("hit").w("a", "DET").w("golf", "NOUN").w("ball", "NOUN").phrase; },
        [](const ActionLabel& a, Rng&) {
          return Builder().v("swing").w("a", "DET").w("golf", "NOUN").w("club", "NOUN").w(a.side, "ADJ").w("handed", "ADJ").phrase;
        }}},
      {"tennis_swing",
       {[](const ActionLabel& a, Rng& r) {
          return Builder()
              .v("swing")
              .w("a", "DET")
              .w("tennis", "NOUN")
              .w("racket", "NOUN")
              .add(with_limb(a.side, "hand", "hands", r))
              .add(times(a.count, r))
              .phrase;
        },
        [](const ActionLabel& a, Rng& r) {
          return Builder()
              .v("hit")
              .w("a", "DET")
              .w("forehand", "NOUN")
              .add(with_limb(a.side, "hand", "hands", r))
              .add(times(a.count, r))
              .phrase;
        },
        [](const ActionLabel& a, Rng&) {
          return Builder()
              .v("play")
              .w("tennis", "NOUN")
              .w(",", "PUNCT")
              .w("hitting", "hit", "VERB")
              .add(counted(a.count, "forehand", "forehands"))
              .phrase;
        },
        [](const ActionLabel& a, Rng& r) {
          return Builder()
              .v("swing")
              .poss()
              .w(a.side, "ADJ")
              .w("arm", "NOUN")
              .w("like", "ADP")
              .w("a", "DET")
              .w("tennis", "NOUN")
              .w("player", "NOUN")
              .add(times(a.count, r))
              .phrase;
        }}},
      {"step_up",
       {[](const ActionLabel&, Rng&) {
          return Builder()
              .v("step")
              .w("up", "ADP")
              .w("onto", "ADP")
              .w("a", "DET")
              .w("box", "NOUN")
              .w("and", "CCONJ")
              .v("step")
              .w("back", "ADV")
              .w("down", "ADV")
              .phrase;
        },
        [](const ActionLabel& a, Rng& r) {
          return Builder()
              .v("step")
              .w("up", "ADP")
              .w("onto", "ADP")
              .w("a", "DET")
              .w("platform", "NOUN")
              .add(with_limb(a.side, "foot", "feet", r))
              .w("and", "CCONJ")
              .v("come")
              .w("back", "ADV")
              .w("down", "ADV")
              .phrase;
        },
        [](const ActionLabel&, Rng&) {
          return Builder()
              .v("climb")
              .w("onto", "ADP")
              .w("a", "DET")
              .w("step", "NOUN")
              .w("and", "CCONJ")
              .v("get")
              .w("down", "ADV")
              .w("again", "ADV")
              .phrase;
        },
        [](const ActionLabel& a, Rng&) {
          return Builder()
              .v("step")
              .w("up", "ADV")
              .w("with", "ADP")
              .poss()
              .w(a.side, "ADJ")
              .w("foot", "NOUN")
              .w("first", "ADV")
              .w("and", "CCONJ")
              .w("then", "ADV")
              .v("step")
              .w("down", "ADV")
              .phrase;
        }}},
      {"carry",
       {[](const ActionLabel&, Rng&) { return Builder().v("carry").w("a", "DET").w("box", "NOUN").w("forward", "ADV").phrase; },
        [](const ActionLabel&, Rng&) {
          return Builder().v("walk").w("forward", "ADV").w("carrying", "carry", "VERB").w("something", "PRON").phrase;
        },
        [](const ActionLabel&, Rng&) {
          return Builder()
              .v("walk")
              .w("ahead", "ADV")
              .w("holding", "hold", "VERB")
              .w("a", "DET")
              .w("box", "NOUN")
              .add(with_both_hands("in"))
              .phrase;
        },
        [](const ActionLabel&, Rng&) {
          return Builder().v("carry").w("something", "PRON").w("in", "ADP").poss().w("arms", "arm", "NOUN").phrase;
        },
        [](const ActionLabel&, Rng&) {
          return Builder().v("walk").w("slowly", "ADV").w("carrying", "carry", "VERB").w("a", "DET").w("package", "NOUN").phrase;
        }}},
      {"push_pull",
       {[](const ActionLabel& a, Rng&) {
          const bool push = a.direction == "forward";
          return Builder()
              .v(push ? "push" : "pull")
              .w("something", "PRON")
              .w("heavy", "ADJ")
              .w(push ? "forward" : "backward", "ADV")
              .phrase;
        },
        [](const ActionLabel& a, Rng&) {
          return a.direction == "forward"
                     ? Builder().v("push").w("a", "DET").w("cart", "NOUN").w("ahead", "ADV").phrase
                     : Builder().v("pull").w("a", "DET").w("rope", "NOUN").w("stepping", "step", "VERB").w("back", "ADV").phrase;
        },
        [](const ActionLabel& a, Rng&) {
          return a.direction == "forward"
                     ? Builder()
                           .v("lean")
                           .w("into", "ADP")
                           .w("a", "DET")
                           .w("heavy", "ADJ")
                           .w("box", "NOUN")
                           .w("and", "CCONJ")
                           .v("push")
                           .w("it", "PRON")
                           .w("forward", "ADV")
                           .phrase
                     : Builder().v("drag").w("a", "DET").w("heavy", "ADJ").w("box", "NOUN").w("backward", "ADV").phrase;
        },
        [](const ActionLabel& a, Rng&) {
          return a.direction == "forward"
                     ? Builder().v("walk").w("forward", "ADV").w("pushing", "push", "VERB").w("something", "PRON").phrase
                     : Builder().v("walk").w("backward", "ADV").w("pulling", "pull", "VERB").w("something", "PRON").phrase;
        },
        [](const ActionLabel& a, Rng&) {
          return Builder()
              .v(a.direction == "forward" ? "push" : "pull")
              .w("a", "DET")
              .w("door", "NOUN")
              .add(with_both_hands("with"))
              .phrase;
        }}},
      {"limp",
       {[](const ActionLabel&, Rng&) { return Builder().v("limp").w("forward", "ADV").phrase; },
        [](const ActionLabel& a, Rng&) {
          return Builder()
              .v("walk")
              .w("forward", "ADV")
              .w("favouring", "favour", "VERB")
              .poss()
              .w(a.side, "ADJ")
              .w("leg", "NOUN")
              .phrase;
        },
        [](const ActionLabel& a, Rng&) {
          return Builder().v("limp").w("on", "ADP").poss().w("hurt", "ADJ").w(a.side, "ADJ").w("leg", "NOUN").phrase;
        },
        [](const ActionLabel&, Rng&) { return Builder().v("hobble").w("ahead", "ADV").w("slowly", "ADV").phrase; },
        [](const ActionLabel& a, Rng&) {
          return Builder()
              .v("walk")
              .w("with", "ADP")
              .w("a", "DET")
              .w("limp", "NOUN")
              .w("on", "ADP")
              .poss()
              .w(a.side, "ADJ")
              .w("side", "NOUN")
              .phrase;
        }}},
      {"fall_down",
       {[](const ActionLabel&, Rng&) { return Builder().v("fall").w("down", "ADV").add(and_gets_back_up()).phrase; },
        [](const ActionLabel&, Rng&) {
          return Builder().v("fall").add(to_the("ground")).w("and", "CCONJ").v("stand").w("up", "ADP").w("again", "ADV").phrase;
        },
        [](const ActionLabel&, Rng&) {
          return Builder().v("trip").w("and", "CCONJ").v("fall").add(on_the("floor")).add(and_gets_back_up()).phrase;
        },
        [](const ActionLabel&, Rng&) { return Builder().v("collapse").add(to_the("floor")).add(and_gets_back_up()).phrase; },
        [](const ActionLabel&, Rng&) {
          return Builder()
              .v("fall")
              .w("over", "ADV")
              .w("and", "CCONJ")
              .v("get")
              .w("back", "ADV")
              .w("on", "ADP")
              .poss()
              .w("feet", "foot", "NOUN")
              .phrase;
        }}},
      {"lie_down",
       {[](const ActionLabel&, Rng&) {
          return Builder().v("lie").w("down", "ADV").w("on", "ADP").poss().w("back", "NOUN").add(and_gets_back_up()).phrase;
        },
        [](const ActionLabel&, Rng&) {
          return Builder()
              .v("lie")
              .w("down", "ADV")
              .add(on_the("floor"))
              .w("and", "CCONJ")
              .v("stand")
              .w("up", "ADP")
              .w("again", "ADV")
              .phrase;
        },
        [](const ActionLabel&, Rng&) {
          return Builder()
              .v("lie")
              .add(on_the("ground"))
              .w("for", "ADP")
              .w("a", "DET")
              .w("moment", "NOUN")
              .w("and", "CCONJ")
              .v("rise")
              .w("again", "ADV")
              .phrase;
        },
        [](const ActionLabel&, Rng&) {
          return Builder().v("lie").w("flat", "ADV").add(on_the("floor")).w("briefly", "ADV").phrase;
        }}},
      {"climb_stairs",
       {[](const ActionLabel& a, Rng&) {
          return Builder().v("climb").w("up", "ADP").w(number_word(a.count), "NUM").w("stairs", "stair", "NOUN").phrase;
        },
        [](const ActionLabel&, Rng&) {
          return Builder().v("walk").w("up", "ADP").w("the", "DET").w("stairs", "stair", "NOUN").phrase;
        },
        [](const ActionLabel&, Rng&) {
          return Builder()
              .v("go")
              .w("up", "ADP")
              .w("a", "DET")
              .w("flight", "NOUN")
              .w("of", "ADP")
              .w("stairs", "stair", "NOUN")
              .phrase;
        },
        [](const ActionLabel& a, Rng&) {
          return Builder()
              .v("climb")
              .w("the", "DET")
              .w("stairs", "stair", "NOUN")
              .w("starting", "start", "VERB")
              .w("with", "ADP")
              .poss()
              .w(a.side, "ADJ")
              .w("foot", "NOUN")
              .phrase;
        }}},
  };
  return repertoire == 2 ? second : none;
}

struct Subject {
  std::vector<Word> words;
  std::string possessive;
};

Subject pick_subject(Rng& rng) {
  const int which = roll(rng, 10);
  const char* det = chance(rng, 0.6) ? "a" : "the";
  const char* neutral_possessive = chance(rng, 0.5) ? "his" : "their";
  switch (which) {
    case 0:
    case 1:
    case 2:
      return {{word(det, "DET"), word("person", "NOUN")}, neutral_possessive};
    case 3:
    case 4:
      return {{word(det, "DET"), word("man", "NOUN")}, "his"};
    case 5:
      return {{word(det, "DET"), word("woman", "NOUN")}, "her"};
    case 6:
      return {{word("someone", "PRON")}, neutral_possessive};
    case 7:
      return {{word(det, "DET"), word("figure", "NOUN")}, neutral_possessive};
    case 8:
      return {{word("this", "DET"), word("person", "NOUN")}, neutral_possessive};
    default:
      return {{word(det, "DET"), word("human", "NOUN")}, neutral_possessive};
  }
}

void append_clause(const Phrase& phrase, Form form, std::vector<Word>& out) {
  bool first_verb = true;
  for (const Part& part : phrase) {
    if (!part.is_verb) {
      out.push_back(part.word);
      continue;
    }
    if (form == Form::kProgressive && first_verb) out.push_back(word("is", "be", "AUX"));
    const Verb& v = part.verb;
    if (part.negated) {
      if (form == Form::kPresent) out.push_back(word("does", "do", "AUX"));
      out.push_back(word("not", "PART"));
      out.push_back(word(form == Form::kPresent ? v.lemma : v.gerund, v.lemma, "VERB"));
    } else {
      out.push_back(word(form == Form::kPresent ? v.third : v.gerund, v.lemma, "VERB"));
    }
    first_verb = false;
  }
}

// Words joining clause i to the one before it.
std::vector<Word> joiner(Rng& rng, bool last, Form form, Form* next_form) {
  *next_form = form;
  switch (roll(rng, last ? 6 : 3)) {
    case 0:
      return {word(",", "PUNCT"), word("then", "ADV")};
    case 1:
      return {word("and", "CCONJ"), word("then", "ADV")};
    case 2:
      return {word(",", "PUNCT"), word("after", "ADP"), word("that", "PRON")};
    case 3:
      return {word("and", "CCONJ")};
    case 4:
      if (form == Form::kPresent) {
        *next_form = Form::kGerund;
        return {word("before", "ADP")};
      }
      return {word(",", "PUNCT"), word("and", "CCONJ"), word("then", "ADV")};
    default:
      return {word(",", "PUNCT"), word("and", "CCONJ"), word("then", "ADV")};
  }
}

// A clause done at the same time as the one before, said the ways the sampler reads as at once:
// "while waving", "as he waves" (he or she only: "as they wave" would need the plural verb), or
// "and waves at the same time".
void append_at_once(const Phrase& phrase, Form form, const Subject& subject, Rng& rng, std::vector<Word>& words) {
  const bool pronoun = subject.possessive == "his" || subject.possessive == "her";
  switch (roll(rng, pronoun ? 3 : 2)) {
    case 0:
      words.push_back(word("while", "SCONJ"));
      append_clause(phrase, Form::kGerund, words);
      break;
    case 1:
      words.push_back(word("and", "CCONJ"));
      append_clause(phrase, form, words);
      words.insert(words.end(), {word("at", "ADP"), word("the", "DET"), word("same", "ADJ"), word("time", "NOUN")});
      break;
    default:
      words.push_back(word("as", "SCONJ"));
      words.push_back(subject.possessive == "his" ? word("he", "PRON") : word("she", "PRON"));
      append_clause(phrase, Form::kPresent, words);
      break;
  }
}

Caption render(const std::vector<Word>& words, bool capitalise, bool full_stop) {
  Caption caption;
  for (const Word& w : words) {
    if (w.pos == "PUNCT") {
      caption.text += w.text;
      continue;
    }
    if (!caption.text.empty()) caption.text += ' ';
    caption.text += w.text;
    caption.tokens.push_back({w.lemma, w.pos});
  }
  if (capitalise && !caption.text.empty())
    caption.text[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(caption.text[0])));
  if (full_stop) caption.text += '.';
  return caption;
}

// The phrasings of a repertoire: the first one's, with those each later one adds after them.
const Phrasebook& phrasebook(int repertoire) {
  static const std::vector<Phrasebook> books = [] {
    std::vector<Phrasebook> out(kLatestRepertoire + 1);
    out[1] = first_phrasebook();
    for (int r = 2; r <= kLatestRepertoire; ++r) {
      out[static_cast<size_t>(r)] = out[static_cast<size_t>(r - 1)];
      for (const auto& [family, makers] : added_phrases(r)) {
        auto& all = out[static_cast<size_t>(r)][family];
        all.insert(all.end(), makers.begin(), makers.end());
      }
    }
    return out;
  }();
  require_repertoire(repertoire);
  return books[static_cast<size_t>(repertoire)];
}

Caption write_one(const Phrasebook& book, const std::vector<ActionLabel>& actions, Rng& rng) {
  const Subject subject = pick_subject(rng);
  const int form_roll = roll(rng, 20);
  Form form = form_roll < 12 ? Form::kPresent : form_roll < 17 ? Form::kProgressive : Form::kGerund;
  std::vector<Word> words = subject.words;
  const bool at_once = std::any_of(actions.begin(), actions.end(), [](const ActionLabel& a) { return a.at_once; });
  const bool first_then = actions.size() > 1 && form == Form::kPresent && chance(rng, 0.15) && !at_once;
  if (first_then) words.push_back(word("first", "ADV"));
  for (size_t i = 0; i < actions.size(); ++i) {
    const auto& makers = book.at(actions[i].family);
    const Phrase phrase = makers[static_cast<size_t>(roll(rng, static_cast<int>(makers.size())))](actions[i], rng);
    Form clause_form = form;
    if (i > 0 && actions[i].at_once) {
      append_at_once(phrase, form, subject, rng, words);
      continue;
    }
    if (i > 0) {
      const auto join = joiner(rng, i + 1 == actions.size(), form, &clause_form);
      words.insert(words.end(), join.begin(), join.end());
    }
    append_clause(phrase, clause_form, words);
  }
  for (Word& w : words)
    if (w.text == kPossessive) w = {subject.possessive, subject.possessive, "DET"};
  return render(words, chance(rng, 0.3), chance(rng, 0.5));
}

}  // namespace

std::vector<Caption> write_captions(const std::vector<ActionLabel>& actions, std::mt19937_64& rng, int repertoire) {
  if (actions.empty()) throw std::invalid_argument("write_captions: a clip needs at least one action");
  const Phrasebook& book = phrasebook(repertoire);
  for (const ActionLabel& a : actions)
    if (!book.count(a.family)) throw std::invalid_argument("write_captions: no phrases for family '" + a.family + "'");
  const int wanted = std::uniform_int_distribution<int>(kFewestCaptions, kMostCaptions)(rng);
  std::vector<Caption> captions;
  std::set<std::string> seen;
  for (int attempt = 0; attempt < wanted * kAttemptsPerCaption && static_cast<int>(captions.size()) < wanted; ++attempt) {
    Caption caption = write_one(book, actions, rng);
    // Captions differing only in capitals or the full stop count as one.
    std::string key;
    for (char ch : caption.text) key += static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
    if (!key.empty() && key.back() == '.') key.pop_back();
    if (seen.insert(key).second) captions.push_back(std::move(caption));
  }
  return captions;
}

std::string caption_line(const Caption& caption) {
  std::string line = caption.text + "#";
  for (size_t i = 0; i < caption.tokens.size(); ++i)
    line += (i ? " " : "") + caption.tokens[i].lemma + "/" + caption.tokens[i].pos;
  return line + "#0.0#0.0";
}

}  // namespace flowmotion::corpus
