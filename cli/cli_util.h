// Small helpers shared by the CLI commands.
#pragma once

#include <filesystem>
#include <string>

#include "umf/motion/motion.h"

namespace umf::cli {

// Creates the folder that will hold `path` (so `--out out/x.npz` works on a fresh checkout).
void make_parent_dirs(const std::filesystem::path& path);

// Writes a scene (atomically) after creating its folder, and says so on stdout.
void write_scene_and_report(const std::filesystem::path& path, const Scene& scene);

}  // namespace umf::cli
