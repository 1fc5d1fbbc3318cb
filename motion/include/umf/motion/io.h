// Whole-file reads and atomic writes.
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

namespace umf {

// Reads a whole file; throws Error("<path>: cannot open ...") when it cannot.
std::vector<uint8_t> read_file_bytes(const std::filesystem::path& path);
std::string read_file_text(const std::filesystem::path& path);

// Writes a file atomically: the bytes go to a temporary file in the same folder, which is then
// renamed over `path`. On any failure the temporary is removed and `path` is left untouched.
// `mode` is the new file's permission bits before the umask (0600 for secrets: the file is never
// readable by others, not even for a moment).
void write_file_atomic(const std::filesystem::path& path, std::span<const uint8_t> bytes,
                       unsigned mode = 0666);
void write_file_atomic(const std::filesystem::path& path, const std::string& text,
                       unsigned mode = 0666);

}  // namespace umf
