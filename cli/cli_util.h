// Small helpers shared by the CLI commands.
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <string>

#include "umf/motion/motion.h"

namespace umf::cli {

// Creates the folder that will hold `path` (so `--out out/x.npz` works on a fresh checkout).
void make_parent_dirs(const std::filesystem::path& path);

// Writes a scene (atomically) after creating its folder, and says so on stdout.
void write_scene_and_report(const std::filesystem::path& path, const Scene& scene);

// A file bundled under models/ (e.g. "vocab/wink-sg100d-30k.vocab"), looked for in this order:
//   1. $UMF_MODELS_DIR/<relative> when the variable is set (and only there);
//   2. <folder of the umf binary>/../models/<relative> (a build folder at the checkout's root);
//   3. <source checkout this binary was compiled from>/models/<relative>.
// Throws Error naming the places tried when it is in none of them.
std::filesystem::path bundled_model_path(const std::string& relative);

// A scene file bundled under scenes/ (e.g. "flat.xml"), looked for like bundled_model_path:
// $UMF_SCENES_DIR/<name> when set (and only there), <umf binary's folder>/../scenes/<name>,
// then <source checkout>/scenes/<name>.
std::filesystem::path bundled_scene_path(const std::string& name);

// The word vectors `option` names, or the bundled ones (models/vocab/wink-sg100d-30k.vocab) when
// it is empty.
std::filesystem::path vocab_path(const std::string& option);

// A config file (a path, or a name ending in .json), or the name of a bundled one:
// models/configs/<folder><name>.json (folder "" for the VAE's, "flows/" for the flows').
std::filesystem::path config_path(const std::string& config, const std::string& folder = "");

// The folder of the humanoid templates (models/humanoid).
std::filesystem::path humanoid_templates();

// A progress bar on stderr: redrawn in place on a terminal ("[####      ]  40% 200/500 clips,
// 3 s, 4 s left"), else a line per `lines` steps (e.g. 10: every 10 %). Quiet: nothing.
class ProgressBar {
 public:
  ProgressBar(const char* unit, int lines, bool quiet);
  ~ProgressBar();  // ends a bar left open (an error message then starts on its own line)
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;
  void update(int64_t done, int64_t total);

 private:
  const char* unit_;
  int lines_;
  bool quiet_, tty_;
  bool open_line_ = false;
  int last_line_ = 0;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now(), last_{};
};

}  // namespace umf::cli
