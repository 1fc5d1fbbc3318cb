// The JSON-lines log of a training run (one object per finished epoch, with an "epoch" member),
// shared by the VAE's and the flows' trainers.
#pragma once

#include <filesystem>

#include <nlohmann/json.hpp>

namespace umf {

// Appends one line; throws umf::Error naming the file when it cannot be written.
void append_log_line(const std::filesystem::path& path, const nlohmann::json& line);

// Keeps the lines of epochs <= `epochs` (a resumed run rewrites what came after); written
// atomically. A missing file is left missing.
void trim_log(const std::filesystem::path& path, int epochs);

}  // namespace umf
