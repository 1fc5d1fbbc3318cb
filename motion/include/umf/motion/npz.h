// Zip archives and NumPy .npz files (a zip of .npy members, as np.savez writes).
//
// Reader: finds the end-of-central-directory record from the end of the file (so a zip comment
// is fine), follows ZIP64 records and extra fields (np.savez writes every member with
// force_zip64: its local headers carry a ZIP64 extra field and, with some Python versions,
// 0xFFFFFFFF sizes; sizes are taken from the central directory), reads members that are stored
// (method 0, np.savez) or deflated (method 8, np.savez_compressed) and checks each one's CRC-32.
// Not a zip, truncation, bad CRC, other compression methods, encryption, duplicate member names,
// multi-disk archives and members over 4 GiB uncompressed are errors "<file>: <problem>".
//
// Writer: stored members sorted by name, fixed DOS timestamp 1980-01-01 00:00 (the same members
// always give the same bytes), no ZIP64 (a member or archive of 4 GiB or more is an error),
// written atomically. numpy.load and unzip read it.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <span>
#include <string>
#include <vector>

#include "umf/motion/npy.h"

namespace umf {

// The members of a zip archive: member name -> uncompressed bytes, sorted by name.
using ZipMembers = std::map<std::string, std::vector<uint8_t>>;

// Parses zip bytes; `name` labels errors ("scene.npz: bad CRC-32 for member 'joints.npy' ...").
ZipMembers zip_parse_members(std::span<const uint8_t> bytes, const std::string& name);
ZipMembers zip_read_members(const std::filesystem::path& path);

// Serialises members as a stored (uncompressed) zip; `name` labels errors.
std::vector<uint8_t> zip_serialize_members(const ZipMembers& members, const std::string& name);
void zip_write_members(const std::filesystem::path& path, const ZipMembers& members);

// A .npz file: its .npy members parsed, every other member kept as raw bytes.
struct NpzFile {
  std::map<std::string, NpyArray> arrays;     // member "x.npy" under key "x" (np.load's key)
  std::map<std::string, std::string> others;  // other members under their full name
                                              // ("meta.json"); raw bytes, usually text
};

// Reads a .npz; errors in a member name it as "<path>:<member>" ("scene.npz:joints.npy: ...").
// NaN and Inf in arrays are errors unless allow_non_finite.
NpzFile npz_read(const std::filesystem::path& path, bool allow_non_finite = false);

// Writes arrays as "<key>.npy" members plus the other members, atomically. An other member whose
// name ends in ".npy" is an error (it would read back as an array).
void npz_write(const std::filesystem::path& path, const NpzFile& npz);

}  // namespace umf
