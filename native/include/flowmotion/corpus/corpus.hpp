// The procedural corpus, written in HumanML3D's directory layout:
//   new_joints/ID.npy (F, 22, 3)   joint positions of the body model, metres, Y up, floor at 0
//   new_joint_vecs/ID.npy (F-1, 263) the motion core's feature extraction of those joints
//   texts/ID.txt                   3-5 lines `caption#lemma/POS ...#0.0#0.0`
//   labels/ID.json                 ground truth per action (family, side, direction, ...)
//   train.txt, val.txt, test.txt   IDs, one a line (about 80/5/15, drawn per clip from the seed)
//   Mean.npy, Std.npy              (263,) statistics over every clip, Std grouped as the spec says
// Clip i depends only on (seed, i), so a corpus is reproducible whatever the thread count.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "flowmotion/corpus/actions.hpp"
#include "flowmotion/corpus/captions.hpp"
#include "flowmotion/corpus/labels.hpp"
#include "flowmotion/motion/array.hpp"

namespace flowmotion::corpus {

struct SynthesizedClip {
  ClipLabels labels;
  FloatArray joints;    // [F, 22, 3]
  FloatArray features;  // [F-1, 263]
  std::vector<Caption> captions;
};

// Clip `index` of the corpus drawn from `seed` with the families and phrasings of `repertoire`
// (actions.hpp); throws std::invalid_argument for an unknown repertoire.
SynthesizedClip synthesize_clip(uint64_t seed, int index, int repertoire = kDefaultRepertoire);

struct CorpusOptions {
  std::string out_dir;
  int clips = 0;
  uint64_t seed = 0;
  int threads = 2;
  int repertoire = kDefaultRepertoire;
};

struct CorpusSummary {
  int clips = 0;
  int64_t frames = 0;
  int train = 0, val = 0, test = 0;
  double seconds = 0.0;                          // wall-clock time of the generation
  std::map<std::string, int> actions_by_family;  // how many actions of each family the clips hold
};

// Writes the corpus; throws std::invalid_argument for clips < 1, threads < 1 or an unknown
// repertoire, and IoError when the directory or a file cannot be written.
CorpusSummary synthesize_corpus(const CorpusOptions& options);

// "000042"
std::string clip_id(int index);

}  // namespace flowmotion::corpus
