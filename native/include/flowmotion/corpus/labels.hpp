// Ground-truth labels of a corpus clip, written as labels/ID.json next to the motion, so that an
// evaluation can check whether a motion does what its caption says.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace flowmotion::corpus {

// One action of a clip, in the order it happens.
struct ActionLabel {
  std::string family;              // one of family_names()
  std::string side = "none";       // limb used: left, right, both, none
  std::string direction = "none";  // forward, backward, left, right, clockwise,
                                   // counterclockwise, around, none
  std::string speed = "none";      // slow, normal, fast, none
  int count = 0;                   // repetitions; 0 when the action is not counted
  double turn_degrees = 0.0;       // heading change, > 0 to the left
  double start_seconds = 0.0, end_seconds = 0.0;
  // Done at the same time as the action before it (an arm or head action layered on a gait),
  // within that action's time; written to labels/ID.json only when true.
  bool at_once = false;
};

struct ClipLabels {
  std::string id;
  std::string split;  // train, val, test
  int frames = 0;
  double fps = 20.0;
  std::vector<ActionLabel> actions;
};

std::string labels_to_json(const ClipLabels& labels);

}  // namespace flowmotion::corpus
