// Group activities of three to six people for the procedural motion corpus, with roles.
//
// Composed from locomotion (locomotion.h), in-place actions (actions.h) and the shared pose
// controls, placed relative to each other so that nobody passes through anybody else (body
// capsules apart, metrics.h scene_separation) except where hands are held on purpose (the ring
// dance lists "contact_parts": ["forearm"] in its source).
//
// Activities (group_activities(), in this order):
//   walk_in_line       walk together in a column (one behind another) or a row (side by side)
//   ring_dance         a ring facing the centre, hands held with both neighbours (wrists meet by
//                      arm IK), swaying and bobbing together, or side-stepping around the ring
//   group_wave         a loose group standing and facing one way; everyone waves, each with their
//                      own hand and timing
//   gather             spread out on a wide circle, everyone starts from standing (a little apart
//                      in time), walks towards the common centre and stops on a small circle
//                      facing the middle
//   scatter            standing close together, everyone sets off outward, each in their own
//                      direction; walking on to the end, or stopping farther apart
//   follow_the_leader  a column walking on one circle (same centre, radius and speed), each
//                      started further behind on the arc
//   line_up            from staggered distances behind a line, everyone walks from standing into
//                      their slot and stops: a line side by side, everyone facing the same way
//   group_clap         a loose group standing and facing one way, everyone claps
//
// Frames: W = Z-up world, metres, ground at z = 0; 30 fps; 2 to 10 s per clip; every person has
// the same frame count.
#pragma once

#include <string>
#include <vector>

#include "umf/generator/corpus/clips.h"
#include "umf/generator/nn/rng.h"

namespace umf::corpus {

inline constexpr int kMinGroupPeople = 3;
inline constexpr int kMaxGroupPeople = 6;

// Group activities for 3..6 people, in a fixed order.
const std::vector<std::string>& group_activities();

// A clip of `people` (3..6) persons doing activity `name` (empty: a random one), with `captions`
// distinct captions that name how many they are. clip.actions holds one array per person of
// {"name", "role", "params"}; clip.scene.source = {"kind": "umf-corpus", "generator": "group",
// "activity": name} (plus "contact_parts" where hands touch on purpose). Throws umf::Error on an
// unknown name or people outside 3..6.
GeneratedClip generate_group_clip(nn::Rng& rng, int people, const std::string& name = "",
                                  int captions = 3);

// The caption templates of an activity for n people (every expansion is a caption it may give;
// for vocabulary checks). Throws umf::Error like generate_group_clip.
std::vector<std::string> group_caption_templates(const std::string& name, int people);

}  // namespace umf::corpus
