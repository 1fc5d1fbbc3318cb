// The flows' training data: every clip's persons encoded by the frozen VAE into latents, once,
// before training (the VAE never runs inside a flow's training step).
//
// A clip of F feature rows gives windows of exactly `frames` rows (the VAE's training crop) at a
// stride of frames / 2; clips shorter than one window are left out (counted). Each window is
// encoded once per choice of leader: every person in the leader's frame at the window's first
// row (vae_train.h, window_frame), the leader first and the others in scene order after it. So a
// P-Flow sample is always a person at the origin facing +Z, as the sampler's first person is, and
// the persons after it are placed relative to it as in the data. Latents are the posterior means.
// Mirrored clips (with mirrored captions) are added when asked. Every window also carries S-Flow's
// spatial order of its persons (response_order.h), used where the flows' config asks for it.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "umf/generator/flow/flow_config.h"
#include "umf/generator/nn/rng.h"
#include "umf/generator/vae/vae_model.h"

namespace umf::flow {

struct LatentWindow {
  size_t clip = 0;       // index into LatentSet::captions
  int persons = 1;       // n: the leader, then n - 1 others
  std::vector<float> z;  // (n, P, R)
  // S-Flow's spatial order (response_order.h), from the persons' pelvis at the window's first row
  // in the leader's frame: whether this choice of leader is one, and the others in that order
  bool spatial_leader = true;
  std::vector<int> spatial_order;  // (n - 1) indices into the persons, 1..n-1
};

struct LatentSet {
  int P = 16, R = 32;
  int frames = 120;  // feature rows per window
  std::vector<std::vector<std::string>> captions;  // per clip (a mirrored clip is its own entry)
  std::vector<LatentWindow> windows;
  int64_t clips = 0;        // clips read
  int64_t short_clips = 0;  // clips shorter than one window, left out
  int64_t held_clips = 0;   // clips shorter than one window, held at their last frame to fill it
};

// Whether S-Flow trains on (and is evaluated on) window w under `order`: a window of two or more
// persons, and with the spatial order one of its leaders.
bool response_window(const LatentWindow& w, ResponseOrder order);
// The window's persons in the order S-Flow sees them, the leader first: spatial, the window's
// spatial_order; random, the others shuffled by rng, or in the window's order when rng is null.
std::vector<int> response_persons(const LatentWindow& w, ResponseOrder order, nn::Rng* rng);

// With hold_short, a clip shorter than one window but at least half of one is extended by
// repeating its last frame (every person standing as it ended: a bow, a wave, a jump that ends
// before the window does) and encoded as one window from its start.
// Throws umf::Error naming the folder when the split has no clip long enough for one window.
LatentSet encode_latent_set(const vae::VaeModel& vae, const std::filesystem::path& root,
                            const std::string& split, bool with_mirrored, bool hold_short = false);

}  // namespace umf::flow
