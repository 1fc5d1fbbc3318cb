// Procedural corpus clips: one generated clip = a scene, its captions and the actions (with
// parameters) that made it. Clip i of a corpus with seed S is generated from its own seed
// clip_seed(S, i), so a corpus is the same whatever the thread count or the order of work.
//
// Single-person locomotion clips (walk, jog, run straight or curved, backwards, sideways, turn in
// place, stand idle), action clips (actions.h, alone or in sequences of two or three) and mixed
// sequences of locomotion and actions, with captions from templates that follow the parameters
// (speed words, left/right and clockwise for turns, the side of sided actions, the order of
// actions). Two-person
// interactions are in interactions.h.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "umf/generator/corpus/actions.h"
#include "umf/generator/corpus/locomotion.h"
#include "umf/generator/nn/rng.h"
#include "umf/motion/motion.h"

namespace umf::corpus {

inline constexpr double kMinClipSeconds = 2.0;   // shortest corpus clip
inline constexpr double kMaxClipSeconds = 10.0;  // longest corpus clip

struct GeneratedClip {
  Scene scene;              // N persons in W; scene.texts = the captions (at least 3)
  nlohmann::json actions;   // per person: [{"name": ..., "params": {...}}, ...]
};

// The seed of clip `index` in a corpus built with `seed` (splitmix64 of the pair).
uint64_t clip_seed(uint64_t seed, int64_t index);

// The caption template (third-person verb phrases) that describes locomotion params.
std::string locomotion_caption_template(const LocomotionParams& params);

// The action name of locomotion params: "walk", "jog", "run", "walk_curved", "run_curved",
// "walk_backward", "walk_sideways", "turn_in_place", "stand_idle", ...
std::string locomotion_action_name(const LocomotionParams& params);

// The params as JSON (for meta.json's "actions").
nlohmann::json locomotion_params_json(const LocomotionParams& params);

// A single-person clip of one to three in-place actions one after the other (every action starts
// and ends in the standing pose at one placement, so they chain without seams), 2 to 10 s, with
// captions that name them in order ("squats, then jumps").
GeneratedClip generate_action_clip(nn::Rng& rng, int captions = 3);

// A single-person clip of two or three segments that mix locomotion and actions ("walks forward,
// then waves", "jogs in a circle, then jumps", "squats, then walks backwards"): at least one
// locomotion segment (walk, jog or run straight or curved, backwards, sideways, turn in place,
// with start_standing and end_standing so that every join is the standing pose), each segment
// starting at the previous one's end placement; 2 to 10 s; captions name the segments in order
// (join_sequence); actions lists every segment in order: {"name", "params"} (locomotion names and
// params as for locomotion clips, with "start_standing" / "end_standing").
GeneratedClip generate_sequence_clip(nn::Rng& rng, int captions = 3);

// A single-person locomotion clip of a random kind, gait and parameters, with `captions`
// distinct captions (fewer only if the templates cannot make that many).
GeneratedClip generate_locomotion_clip(nn::Rng& rng, int captions = 3);

}  // namespace umf::corpus
