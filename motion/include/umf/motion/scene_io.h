// Scene files: one Scene as a .npz (numpy.load opens it).
//
// Members (N = people, T = frames):
//   joints.npy  float32 (N, T, 22, 3)  joint positions in the world frame W, metres
//   fps.npy     float32 ()             frames per second (a 1-element array is read too)
//   meta.json   UTF-8 JSON object:
//     "format": "umf.scene", "version": 1,
//     "texts": [string, ...], "seed": integer >= 0 or null, "model": string or null,
//     "joint_names": kJointNames, "parents": kParents, "source": object,
//     "frame": kSceneFrame,
//     any further key: Scene::extra_meta
//   <name>.npy  any further array: Scene::extra_arrays["<name>"], dtype kept (f4 or f8)
//
// Reading requires joints.npy, fps.npy and meta.json with "format" and "version"; "texts",
// "seed", "model" and "source" default to empty when absent; "joint_names", "parents" and
// "frame", when present, must be this library's. Joints may also be float64. Any other member is
// an error (a scene has nowhere to keep it, and dropping it silently would lose data). The
// scene is then checked with scene_validate. Errors name the file and, where it applies, the
// member: "walk.npz:joints.npy: shape (2, 5, 21, 3), expected (N, T, 22, 3)".
//
// Writing checks the scene first (scene_validate, finite extra arrays, no extra key or array that
// shadows one of the above) and writes atomically: on failure the target is left untouched.
// fps is stored as float32, so an fps that float32 cannot represent (29.97) reads back rounded.
// A Scene::model of "" is written as null, and a null model reads back as "".
#pragma once

#include <filesystem>
#include <string_view>

#include "umf/motion/motion.h"

namespace umf {

inline constexpr std::string_view kSceneFormat = "umf.scene";
inline constexpr int kSceneVersion = 1;
inline constexpr std::string_view kSceneFrame =
    "world: Z-up, X forward, Y left, metres, ground z = 0";

Scene scene_read(const std::filesystem::path& path);
void scene_write(const std::filesystem::path& path, const Scene& scene);

}  // namespace umf
