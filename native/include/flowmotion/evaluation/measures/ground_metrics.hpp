// Physical plausibility of joint motion against the floor: foot skating and floor penetration.
// Joints: [F, J, 3] in metres, Y up, floor at y = 0 (as the feature format's recovery puts it),
// J the skeleton's joint count (KIT-ML's millimetres must be divided by 1000 first).
#pragma once

#include "flowmotion/motion/array.hpp"
#include "flowmotion/motion/skeleton.hpp"

namespace flowmotion::metrics {

constexpr double kSkatingContactHeight = 0.05;  // metres: a foot joint this low touches the floor
// A foot joint in contact that moves faster than this slides: 2.5 cm per frame at 20 fps.
constexpr double kSkatingSpeed = 0.5;  // metres per second

// Foot skating ratio: the fraction of the F - 1 frame steps (f -> f + 1) in which at least one of
// the skeleton's four foot-contact joints (ankles and toes) is below kSkatingContactHeight in both
// frames and moves horizontally (the x-z displacement, height ignored) by more than
// kSkatingSpeed / fps, fps being the skeleton's frame rate. Throws std::invalid_argument on fewer
// than 2 frames or a shape that is not [F, J, 3].
double foot_skating_ratio(const FloatArray& joints, const Skeleton& skeleton);

// How far the body goes through the floor: per frame, the depth max(0, -min over joints of y).
struct FloorPenetration {
  double mean_depth = 0.0;  // metres, averaged over frames
  double max_depth = 0.0;   // metres, the deepest frame
};
FloorPenetration floor_penetration(const FloatArray& joints, const Skeleton& skeleton);

}  // namespace flowmotion::metrics
