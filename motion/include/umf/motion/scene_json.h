// A scene as one JSON document, for tools that cannot read .npz (web viewers, game engines).
//
// {
//   "format": "umf.scene.json", "version": 1,
//   "fps": 30.0, "num_people": N, "num_frames": T,
//   "frame": "world: Z-up, X forward, Y left, metres, ground z = 0",
//   "joint_names": [22 names], "parents": [22 ints],
//   "texts": [...], "seed": int | null, "model": str | null, "source": {...},
//   "people": [ { "joints": [ [ [x, y, z] x 22 ] x T ] } x N ]
// }
// Positions are written with 6 decimals (micrometres).
#pragma once

#include <string>

#include "umf/motion/motion.h"

namespace umf {

std::string scene_to_json(const Scene& scene);

}  // namespace umf
