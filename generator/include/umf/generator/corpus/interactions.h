// Two-person interactions of the procedural corpus, with both roles.
//
// Composed from locomotion (locomotion.h) and from standing controls on the pose-control rig
// (the same frame builder as the in-place actions of actions.h), placed relative to each other,
// so that the persons never pass through each other (their body capsules stay apart, metrics.h
// scene_separation) except at the intended contact points, which scene.source["contact_parts"]
// names ("forearm", "upper_arm": the capsule kinds allowed to touch the partner).
//
// Interactions (roles of person 0 / person 1):
//   walk_side_by_side  right of pair / left of pair: walking or jogging the same straight path
//   follow             leader / follower: the same path, one behind the other
//   wave_at_each_other, bow_to_each_other, dance_facing   facing partner / facing partner
//   handshake          initiator / responder: both right (or left) hands meet on the centre
//                      line at waist height, pump 2-4 times and let go (contact: forearm)
//   hug                initiator / partner: both step in, arms around the partner's back (one
//                      over the shoulder, one under the arm), a gentle sway, let go and step
//                      back; torsos and heads close but apart (contact: forearm, upper_arm)
//   high_five          initiator / partner: raised hands (left, right or both, mirrored) meet
//                      at about head height (contact: forearm)
//   push               pusher / pushed: the pusher steps in and shoves the chest with one or
//                      both hands; the pushed torso recoils and stumbles back two or three foot
//                      moves, then recovers at a new spot (contact: forearm)
//   punch_dodge        attacker / defender: one or two jabs at the head; the defender leans
//                      back, ducks, slips aside (no contact) or blocks with the forearms
//                      (contact: forearm)
//   hand_over          giver / receiver: the giver reaches out, both hands meet, the giver
//                      withdraws and the receiver draws the object in (contact: forearm)
//   circle_each_other  circler / opposite circler: walking one circle around a shared centre on
//                      opposite sides, looking along the path or at each other
//   chase              runner / chaser: the same straight or curved path, the chaser behind and
//                      faster, closing in but never closer than about 1.2 m
// Parameters (distance, tempo, hands, amplitude, durations) are drawn from the Rng and recorded
// in clip.actions: per person [{"name", "role", "params"}].
//
// Frames: W = Z-up world, metres, ground at z = 0; 30 fps; 2 to 10 s per clip; height factors
// kMinHeightFactor..kMaxHeightFactor.
#pragma once

#include <string>
#include <vector>

#include "umf/generator/corpus/clips.h"
#include "umf/generator/corpus/rig.h"
#include "umf/generator/nn/rng.h"
#include "umf/motion/kinematics.h"

namespace umf::corpus {

// The two-person interactions: "walk_side_by_side", "follow", "wave_at_each_other",
// "bow_to_each_other", "dance_facing", "handshake", "hug", "high_five", "push", "punch_dodge",
// "hand_over", "circle_each_other", "chase".
const std::vector<std::string>& composed_interactions();

// A generated interaction with what made it: the characters and every pose (for joint-range
// checks).
struct InteractionResult {
  GeneratedClip clip;                      // scene (2 persons), captions, actions with roles
  std::vector<Character> characters;       // (2) the persons' rigs
  std::vector<std::vector<Pose>> poses;    // (2, T) the pose of every frame
};

// An interaction of composed_interactions() (`name` empty: a random one). Throws Error on an
// unknown name.
InteractionResult generate_interaction(nn::Rng& rng, const std::string& name = "",
                                       int captions = 3);

// The clip of generate_interaction. clip.actions lists both persons with their "role".
GeneratedClip generate_interaction_clip(nn::Rng& rng, const std::string& name = "",
                                        int captions = 3);

// The caption templates an interaction can use (every expansion is a possible caption; for
// vocabulary checks). Throws Error on an unknown name.
std::vector<std::string> interaction_caption_templates(const std::string& name);

}  // namespace umf::corpus
