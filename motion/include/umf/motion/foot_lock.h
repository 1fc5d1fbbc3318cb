// Foot locking: a generated foot that the model says is on the ground stays where it landed.
//
// A learned generator decodes feet that drift while planted (foot skating). Its features carry a
// contact channel per foot (features.h: 1 when the foot moves less than ~3 cm per frame within
// 5 cm of the ground). A frame is in contact when that label says so AND the decoded toe base
// itself is that low and that slow (a label on a foot that is high or sweeping fast is the
// model's mistake, and holding such a foot would drag the leg). Over every contact interval the
// foot (ankle and toe base, moved together) is held at one horizontal spot, and the knee is
// placed again by two-bone inverse kinematics so thigh and shin keep their lengths. Around each
// interval the correction fades in and out over `blend_frames` so the swing has no pop.
//
// Legend: T = frames, f = a foot (left: ankle 7, toe base 10, knee 4, hip 1; right: 8, 11, 5, 2),
// toe_xy[t] = the toe base's horizontal position (W's X, Y; metres), [a, b] = a contact
// interval (inclusive frames), target = mean over [a, b] of toe_xy,
//   d[t] = target - toe_xy[t]                     inside [a, b]
//   d[t] = w(t) (target - toe_xy[a or b])         within blend_frames outside, w a smoothstep
//                                                 falling from 1 at the interval to 0
//   ankle'[t] = ankle[t] + d[t], toe'[t] = toe[t] + d[t] (heights unchanged)
//   knee'[t]  = the point at |hip - knee| from the hip and |knee - ankle| from ankle'[t], in the
//               plane of hip, ankle' and the original knee (the leg bends the same way); when
//               ankle' would be out of the leg's reach only the part of d[t] that keeps it in
//               reach is applied (the foot keeps its height and slides by the remainder).
// Nothing else moves. Intervals shorter than min_frames are not locked (a flicker of the
// label), and gaps shorter than min_frames between two intervals are closed.
#pragma once

#include <array>
#include <vector>

#include "umf/motion/features.h"
#include "umf/motion/motion.h"

namespace umf {

struct FootLockOptions {
  int min_frames = 3;           // shortest contact interval that is locked, and shortest gap kept
  int blend_frames = 4;         // frames over which the correction fades in before and out after
  double max_height_m = 0.05;   // a contact frame's toe base is below this (features.h's 5 cm)
  double max_speed_mps = 0.95;  // and moves slower (features.h: 0.001 m^2 per frame at 30 fps)
};

// contact[foot][t] for the left (0) and right (1) foot, t = 0 .. T-1.
using FootContacts = std::array<std::vector<bool>, 2>;

// The decoded contact channels of the toe bases (features.h, columns 259 and 261) above 0.5,
// per frame of the motion the features describe (T = rows + 1; the last frame repeats the
// last row's label).
FootContacts contacts_from_features(const FeatureMatrix& features);

// Locks the feet of `motion` in place (see above); speeds at the motion's fps, frame t moving to
// t + 1 (the last frame: from t - 1). Throws Error when a contact vector's length is not the
// motion's frame count or the options are out of range (min_frames >= 1, blend_frames >= 0,
// limits > 0).
void lock_feet(Motion& motion, const FootContacts& contact, const FootLockOptions& options = {});

}  // namespace umf
