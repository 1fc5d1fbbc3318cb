// Foot locking: a generated foot that is planted stays where it landed, and one that moves
// clears the floor.
//
// A learned generator decodes feet that drift while planted (foot skating). Its features carry a
// contact channel per foot (features.h: 1 when the foot moves less than ~3 cm per frame within
// 5 cm of the ground). A frame is in contact when that label says so AND the decoded toe base
// itself is that low and that slow (a label on a foot that is high or sweeping fast is the
// model's mistake, and holding such a foot would drag the leg); with use_labels off, low and
// slow alone decide. Over every contact interval the foot (ankle and toe base, moved together)
// is held at one horizontal spot, and the knee is placed again by two-bone inverse kinematics
// so thigh and shin keep their lengths. Around each interval the correction fades in and out
// over `blend_frames` so the swing has no pop.
//
// Legend: T = frames, f = a foot (left: ankle 7, toe base 10, knee 4, hip 1; right: 8, 11, 5, 2),
// toe_xy[t] = the toe base's horizontal position (W's X, Y; metres), [a, b] = a contact
// interval (inclusive frames), target = mean over [a, b] of toe_xy,
//   d[t] = target - toe_xy[t]                     inside [a, b]
//   d[t] = w(t) (target - toe_xy[a or b])         within blend_frames outside, w a smoothstep
//                                                 falling from 1 at the interval to 0
//   ankle'[t] = ankle[t] + d[t], toe'[t] = toe[t] + d[t] (heights unchanged)
//   knee'[t]  = the point at |hip - knee| from the hip and |knee - ankle| from ankle'[t],
//               bending the way the original knee bent off the original hip-ankle line (off
//               the moved line a knee the ankle moved past would fold backwards); when
//               ankle' would be out of the leg's reach only the part of d[t] that keeps it in
//               reach is applied, the horizontal part first (the foot slides, or hovers, by the
//               remainder).
// Nothing else moves. Intervals shorter than min_frames are not locked (a flicker of the
// label), and gaps shorter than min_frames between two intervals are closed.
//
// Further corrections, off by default, make the contacts clean (umf generate turns them on):
// - hold_height: in contact the toe base is also at rest_toe_height_m (the height of a flat
//   foot's toe base above its sole), so a planted foot neither floats nor sinks; the vertical
//   part of d fades like the horizontal one. An interval whose spot the leg cannot reach in
//   every frame (at 99 % of thigh + shin, or as straight as it was decoded) is cut into
//   stretches it can reach, 3 frames apart: a foot that slid further than a leg stretches
//   takes steps instead.
// - swing_clearance_m > 0: a foot between two contacts [.., b] and [a', ..] (n = a' - b - 1
//   frames) lifts, travels and is set down. With L = 2 frames to lift (1 when n < 5) and
//   u = (t - b) / (a' - b), the toe's decoded path, corrected by (1 - u) d[b] + u d[a'] so it
//   runs from one spot to the next, is re-timed: frame t takes the path's point at
//     tau(t) = b + (a' - b) smoothstep((t - b - L) / (n + 1 - 2 L))   (clamped to [0, 1])
//   so the L frames after lift-off keep the first spot and the L before landing the next one;
//   the toe's height is at least rest + (swing_clearance_m - rest) min(1, k / L) with k the
//   frames since lift-off (or to landing). A swing frame whose spot the straightened leg
//   cannot reach yet (a runner's last frame before touch-down, the body still behind) stays at
//   swing_clearance_m: the foot is still in the air. Before the first contact and after the last,
//   where no swing reaches, a toe base that moves low and faster than 1 cm per frame (0.3 m/s)
//   lifts off the same way (the first frame on the spot) up to the last such frame: a decoded foot
//   the leg could not hold to the clip's end steps off instead of sliding. Outside the
//   contacts, a toe base moving faster than max_speed_mps is at least swing_clearance_m high. A
//   foot that moves along the floor would scrape it: the toe base clears it whenever the foot
//   moves, as the training corpus has it (generator/src/corpus/locomotion.cpp lifts the toe before
//   it moves forward).
// - anchor_double_support: while both feet are in contact (after the landing below, before the
//   holds) the body cannot travel: where the pelvis and both toe bases step the same way and
//   neither toe moves faster than 1 cm per frame (a swing), every joint of that frame and all
//   later ones moves back by the step the three share (per axis, the smallest of the three).
//   A decoded person drifting on gliding feet stays where it stands; a walk (a foot swings), a
//   pelvis over still feet, or feet sliding one way under a pelvis going the other are left to
//   the holds.
// - max_flight_s > 0: first, a person none of whose joints comes down to rest_toe_height_m
//   within max_flight_s is brought down: drop[t] = the lowest joint's height above the rest
//   height, lowest over the frames within max_flight_s / 2 of t, averaged over the same
//   frames and never more than frame t's own lowest joint allows; every joint of frame t is
//   lowered by drop[t]. Then every spell off the floor (the lowest joint more than 1 cm above
//   the rest height) that lasts longer than a fall from the pelvis' rise h over it allows,
//   2 sqrt(2 h / g) + 2 frames, is a hover, not a flight: its frames come down until their
//   lowest joint is at the rest height (the drop spread over 2 frames each side, never below
//   the floor). A real flight (a run's, a jump's) keeps its height. A jump the decoder slowed
//   down (a spell in which the pelvis rose 10 cm or more, over the spell or from its lowest in
//   the spell to the apex, and whose highest clearance c above the rest height is 8 cm or more:
//   too long for either rule) keeps the flight a throw to that apex makes: for |dt| < sqrt(2 c / g)
//   about the apex frame, both landings leave the lowest joint at least c - g dt^2 / 2 above the
//   rest height; the rest of the spell comes down.
#pragma once

#include <array>
#include <vector>

#include "umf/motion/features.h"
#include "umf/motion/motion.h"

namespace umf {

struct FootLockOptions {
  int min_frames = 3;           // shortest contact interval that is locked, and shortest gap kept
  int blend_frames = 4;         // frames over which the correction fades in before and out after
  double max_height_m = 0.05;   // a contact frame's toe base is at most this above the rest
                                // height (features.h's 5 cm)
  double max_speed_mps = 0.95;  // and moves slower (features.h: 0.001 m^2 per frame at 30 fps)
  double pelvis_speed_fraction = 0.0;  // or slower than this fraction of the pelvis' horizontal
                                       // speed, when that is more (a running foot lands faster)
  double rest_toe_height_m = 0.0;      // a flat foot's toe base above the floor (z = 0), metres
  bool hold_height = false;            // in contact the toe base is at rest_toe_height_m
  double swing_clearance_m = 0.0;      // > 0: a moving foot's toe base is at least this high
  double max_flight_s = 0.0;           // > 0: longer spells with no joint near the floor are landed
  bool use_labels = true;              // false: the toe's height and speed alone find the contacts
  bool anchor_double_support = false;  // a body gliding on both planted feet is held back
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
// limits > 0, pelvis_speed_fraction and max_flight_s >= 0, rest_toe_height_m >= 0,
// swing_clearance_m 0 or above rest_toe_height_m).
void lock_feet(Motion& motion, const FootContacts& contact, const FootLockOptions& options = {});

}  // namespace umf
