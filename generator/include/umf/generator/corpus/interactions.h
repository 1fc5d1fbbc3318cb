// Two-person interactions of the procedural corpus, with both roles.
//
// Composed from locomotion (locomotion.h) and in-place actions (actions.h) placed relative to
// each other, so that the persons never pass through each other (their body capsules stay apart,
// metrics.h scene_separation) except at the intended contact points.
//
// Frames: W = Z-up world, metres, ground at z = 0; 30 fps; 2 to 10 s per clip.
#pragma once

#include <string>
#include <vector>

#include "umf/generator/corpus/clips.h"
#include "umf/generator/nn/rng.h"

namespace umf::corpus {

// The two-person interactions: "walk_side_by_side", "follow", "wave_at_each_other",
// "bow_to_each_other", "dance_facing".
const std::vector<std::string>& composed_interactions();

// A two-person clip of one of composed_interactions() (`name` empty: a random one). Throws Error
// on an unknown name. clip.actions lists both persons with their "role".
GeneratedClip generate_interaction_clip(nn::Rng& rng, const std::string& name = "",
                                        int captions = 3);

}  // namespace umf::corpus
