// Whole-file reads and atomic writes.
//
// An atomic write never leaves a half-written target: the bytes go to a temporary file in the
// target's own folder (rename is only atomic within one file system), named
// ".<name>.tmp.<pid>.<counter>" so that concurrent writers never share one, are flushed to disk
// with fsync, and the temporary is then renamed over the target. On any failure the temporary
// is removed and the target is left as it was.
#include "umf/motion/io.h"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <system_error>

#include "umf/motion/error.h"

namespace umf {
namespace fs = std::filesystem;

namespace {

std::string errno_text(int err) { return std::strerror(err); }

// Opens `path` for reading, with the reason in the error when it cannot.
std::ifstream open_for_reading(const fs::path& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) fail(path.string(), "cannot open: is a directory");
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path.string(), "cannot open for reading: " + errno_text(errno));
  return in;
}

template <typename Buffer>
Buffer read_whole(const fs::path& path) {
  std::ifstream in = open_for_reading(path);
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  if (size < 0) fail(path.string(), "cannot determine the file size");
  in.seekg(0, std::ios::beg);
  Buffer buffer(static_cast<size_t>(size), 0);
  in.read(reinterpret_cast<char*>(buffer.data()), size);
  if (in.gcount() != size)
    fail(path.string(),
         "read " + std::to_string(in.gcount()) + " of " + std::to_string(size) + " bytes");
  return buffer;
}

// A name no other writer (thread or process) uses at the same time.
fs::path temp_path_for(const fs::path& path) {
  static std::atomic<uint64_t> counter{0};
  // appended piece by piece: "." + std::string trips a false -Wrestrict in GCC 12 (bug 105329)
  std::string name = ".";
  name += path.filename().string();
  name += ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter++);
  return path.parent_path() / name;
}

// Writes all bytes to a new file and fsyncs it; returns an error text, empty on success. A file
// it created is removed again on failure (one it could not create is not ours to remove).
std::string write_and_sync(const fs::path& temp, std::span<const uint8_t> bytes, unsigned mode) {
  // O_EXCL: never write through a file (or link) that someone else created under this name.
  const int fd = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, mode);
  if (fd < 0) return "cannot create temporary file: " + errno_text(errno);
  std::string problem;
  size_t done = 0;
  while (done < bytes.size() && problem.empty()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0)
      problem = "write failed: " + errno_text(errno);
    else
      done += static_cast<size_t>(n);
  }
  if (problem.empty() && ::fsync(fd) != 0) problem = "fsync failed: " + errno_text(errno);
  if (::close(fd) != 0 && problem.empty()) problem = "close failed: " + errno_text(errno);
  if (!problem.empty()) {
    std::error_code ec;
    fs::remove(temp, ec);  // best effort; the write error is the one to report
  }
  return problem;
}

}  // namespace

std::vector<uint8_t> read_file_bytes(const fs::path& path) {
  return read_whole<std::vector<uint8_t>>(path);
}

std::string read_file_text(const fs::path& path) { return read_whole<std::string>(path); }

void write_file_atomic(const fs::path& path, std::span<const uint8_t> bytes, unsigned mode) {
  const std::string where = path.string();
  if (path.filename().empty()) fail(where, "cannot write: not a file name");
  const fs::path folder = path.parent_path().empty() ? fs::path(".") : path.parent_path();
  std::error_code ec;
  if (!fs::is_directory(folder, ec))
    fail(where, "cannot write: folder '" + folder.string() + "' does not exist");
  if (fs::is_directory(path, ec)) fail(where, "cannot write: is a directory");

  const fs::path temp = temp_path_for(path);
  const std::string problem = write_and_sync(temp, bytes, mode);
  if (!problem.empty()) fail(where, problem);
  fs::rename(temp, path, ec);
  if (ec) {
    const std::string reason = ec.message();
    fs::remove(temp, ec);  // best effort; the rename error is the one to report
    fail(where, "cannot rename temporary file into place: " + reason);
  }
}

void write_file_atomic(const fs::path& path, const std::string& text, unsigned mode) {
  write_file_atomic(
      path, std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(text.data()), text.size()),
      mode);
}

}  // namespace umf
