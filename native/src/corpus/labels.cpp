#include "flowmotion/corpus/labels.hpp"

#include <cstdio>
#include <sstream>

namespace flowmotion::corpus {

namespace {

// Label values are generator vocabulary (lower-case words and underscores), never user text, so
// they need no JSON escaping beyond the quotes.
std::string quoted(const std::string& s) { return "\"" + s + "\""; }

std::string number(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.3f", value);
  return buffer;
}

}  // namespace

std::string labels_to_json(const ClipLabels& labels) {
  std::ostringstream out;
  out << "{\n  \"id\": " << quoted(labels.id) << ",\n  \"split\": " << quoted(labels.split)
      << ",\n  \"frames\": " << labels.frames << ",\n  \"fps\": " << number(labels.fps) << ",\n  \"actions\": [";
  for (size_t i = 0; i < labels.actions.size(); ++i) {
    const ActionLabel& a = labels.actions[i];
    out << (i ? "," : "") << "\n    {\"order\": " << i << ", \"family\": " << quoted(a.family) << ", \"side\": " << quoted(a.side)
        << ", \"direction\": " << quoted(a.direction) << ", \"speed\": " << quoted(a.speed) << ", \"count\": " << a.count
        << ", \"turn_degrees\": " << number(a.turn_degrees) << ", \"start_seconds\": " << number(a.start_seconds)
        << ", \"end_seconds\": " << number(a.end_seconds) << (a.at_once ? ", \"at_once\": true" : "") << "}";
  }
  out << "\n  ]\n}\n";
  return out.str();
}

}  // namespace flowmotion::corpus
