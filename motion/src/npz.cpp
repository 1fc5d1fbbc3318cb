// Zip archives and NumPy .npz files (overview in umf/motion/npz.h).
//
// Zip layout (PKWARE APPNOTE 6.3), all integers little-endian:
//   [local header + data] per member, then the central directory (one header per member),
//   then [ZIP64 end record, ZIP64 locator] (only when a count/size/offset overflows), then the
//   end-of-central-directory record (EOCD) and an optional comment of up to 65535 bytes.
// Local header (30 bytes + name + extra):
//   0 sig 0x04034b50 | 4 version needed | 6 flags | 8 method | 10 time | 12 date | 14 crc32 |
//   18 compressed size | 22 uncompressed size | 26 name length | 28 extra length
// Central directory header (46 bytes + name + extra + comment):
//   0 sig 0x02014b50 | 4 made by | 6 needed | 8 flags | 10 method | 12 time | 14 date | 16 crc32 |
//   20 compressed size | 24 uncompressed size | 28 name len | 30 extra len | 32 comment len |
//   34 disk start | 36 internal attr | 38 external attr | 42 local header offset
// EOCD (22 bytes + comment):
//   0 sig 0x06054b50 | 4 this disk | 6 disk of CD | 8 entries on disk | 10 entries |
//   12 CD size | 16 CD offset | 20 comment length
// ZIP64 locator (20 bytes, right before the EOCD):
//   0 sig 0x07064b50 | 4 disk of ZIP64 end | 8 offset of ZIP64 end | 16 total disks
// ZIP64 end record (56 bytes + extensible data):
//   0 sig 0x06064b50 | 4 record size - 12 | 12 made by | 14 needed | 16 this disk | 20 disk of CD |
//   24 entries on disk | 32 entries | 40 CD size | 48 CD offset
// ZIP64 extra field (id 0x0001): the 64-bit values of the fields that are 0xFFFFFFFF (0xFFFF for
// the disk), in the order uncompressed size, compressed size, local offset, disk start.
// The central directory is authoritative: local headers may hold placeholders (data descriptor,
// flag bit 3) and are only used to find where the data starts.
#include "umf/motion/npz.h"

#include <zlib.h>

#include <algorithm>
#include <set>
#include <sstream>

#include "umf/motion/error.h"
#include "umf/motion/io.h"

namespace umf {
namespace {

constexpr uint32_t kLocalSig = 0x04034b50;
constexpr uint32_t kCentralSig = 0x02014b50;
constexpr uint32_t kEndSig = 0x06054b50;
constexpr uint32_t kZip64EndSig = 0x06064b50;
constexpr uint32_t kZip64LocatorSig = 0x07064b50;
constexpr size_t kLocalSize = 30, kCentralSize = 46, kEndSize = 22, kLocatorSize = 20;
constexpr size_t kZip64EndSize = 56;
constexpr size_t kMaxComment = 65535;
constexpr uint16_t kZip64ExtraId = 0x0001;
constexpr uint32_t kSat32 = 0xFFFFFFFF;  // "see the ZIP64 record"
constexpr uint16_t kSat16 = 0xFFFF;
constexpr uint64_t kMaxMemberSize = uint64_t{1} << 32;  // 4 GiB uncompressed
// Deflate cannot compress better than about 1032:1; a member claiming more is corrupt, and
// refusing it avoids allocating a huge buffer on the word of a forged header.
constexpr uint64_t kMaxDeflateRatio = 1032;
constexpr uint16_t kMethodStored = 0, kMethodDeflate = 8;
constexpr uint16_t kFlagEncrypted = 1 << 0, kFlagStrongEncryption = 1 << 6, kFlagUtf8 = 1 << 11;
constexpr uint16_t kVersion = 20;                   // 2.0: what stored members with folders need
constexpr uint16_t kMadeByUnix = 3 << 8;            // so unzip applies the permissions below
constexpr uint32_t kExternalAttr = 0100644u << 16;  // regular file, rw-r--r--
constexpr uint16_t kDosDate1980 = (0 << 9) | (1 << 5) | 1;  // 1980-01-01; time 00:00:00 is 0
constexpr size_t kChunk = size_t{1} << 30;                  // zlib counts in 32-bit uInt

std::string hex32(uint32_t v) {
  std::ostringstream s;
  s << "0x" << std::hex << v;
  return s.str();
}

std::string method_text(uint16_t method) {
  switch (method) {
    case 12:
      return "12 (bzip2)";
    case 14:
      return "14 (lzma)";
    case 93:
      return "93 (zstd)";
    case 95:
      return "95 (xz)";
    default:
      return std::to_string(method);
  }
}

uint32_t crc32_of(std::span<const uint8_t> data) {
  uLong crc = crc32(0L, Z_NULL, 0);
  for (size_t done = 0; done < data.size(); done += kChunk) {
    const size_t n = std::min(kChunk, data.size() - done);
    crc = crc32(crc, data.data() + done, static_cast<uInt>(n));
  }
  return static_cast<uint32_t>(crc);
}

// ---- reading ----

// Bounds-checked little-endian reads from the archive bytes.
class ByteReader {
 public:
  ByteReader(std::span<const uint8_t> bytes, const std::string& name) : b_(bytes), name_(name) {}

  size_t size() const { return b_.size(); }
  std::span<const uint8_t> bytes() const { return b_; }

  void need(uint64_t offset, uint64_t n, const std::string& what) const {
    if (offset > b_.size() || n > b_.size() - offset)
      fail(name_, "truncated: " + what + " needs " + std::to_string(n) + " bytes at offset " +
                      std::to_string(offset) + ", the file has " + std::to_string(b_.size()));
  }
  uint64_t le(uint64_t offset, int n) const {
    uint64_t v = 0;
    for (int i = n - 1; i >= 0; --i) v = (v << 8) | b_[offset + i];
    return v;
  }
  uint16_t u16(uint64_t offset) const { return static_cast<uint16_t>(le(offset, 2)); }
  uint32_t u32(uint64_t offset) const { return static_cast<uint32_t>(le(offset, 4)); }
  uint64_t u64(uint64_t offset) const { return le(offset, 8); }
  std::string text(uint64_t offset, size_t n) const {
    return std::string(reinterpret_cast<const char*>(b_.data() + offset), n);
  }

 private:
  std::span<const uint8_t> b_;
  const std::string& name_;
};

struct CentralDirectory {
  uint64_t entries = 0;
  uint64_t size = 0;
  uint64_t offset = 0;
};

struct Entry {
  std::string name;
  uint16_t flags = 0;
  uint16_t method = 0;
  uint32_t crc = 0;
  uint64_t compressed_size = 0;
  uint64_t size = 0;  // uncompressed
  uint64_t local_offset = 0;
};

// The EOCD is the last signature whose comment length reaches exactly to the end of the file.
size_t find_end_record(const ByteReader& r, const std::string& name) {
  if (r.size() < kEndSize)
    fail(name, "not a zip file (" + std::to_string(r.size()) + " bytes, too short)");
  const size_t last = r.size() - kEndSize;
  const size_t first = last > kMaxComment ? last - kMaxComment : 0;
  for (size_t pos = last + 1; pos-- > first;) {
    if (r.u32(pos) == kEndSig && pos + kEndSize + r.u16(pos + 20) == r.size()) return pos;
  }
  fail(name, "not a zip file or truncated (no end-of-central-directory record)");
}

// Replaces the EOCD's values with the ZIP64 end record's when a ZIP64 locator precedes it.
void read_zip64_end(const ByteReader& r, size_t eocd, const std::string& name,
                    CentralDirectory& cd) {
  const size_t locator = eocd - kLocatorSize;
  if (r.u32(locator + 4) != 0 || r.u32(locator + 16) > 1)
    fail(name, "multi-disk zip archives are not supported");
  const uint64_t end = r.u64(locator + 8);
  r.need(end, kZip64EndSize, "ZIP64 end-of-central-directory record");
  if (r.u32(end) != kZip64EndSig) fail(name, "bad ZIP64 end-of-central-directory signature");
  if (r.u32(end + 16) != 0 || r.u32(end + 20) != 0 || r.u64(end + 24) != r.u64(end + 32))
    fail(name, "multi-disk zip archives are not supported");
  cd.entries = r.u64(end + 32);
  cd.size = r.u64(end + 40);
  cd.offset = r.u64(end + 48);
}

CentralDirectory read_end_records(const ByteReader& r, const std::string& name) {
  const size_t eocd = find_end_record(r, name);
  CentralDirectory cd{r.u16(eocd + 10), r.u32(eocd + 12), r.u32(eocd + 16)};
  const bool has_locator = eocd >= kLocatorSize && r.u32(eocd - kLocatorSize) == kZip64LocatorSig;
  if (has_locator) {
    read_zip64_end(r, eocd, name, cd);
  } else {
    if (cd.entries == kSat16 || cd.size == kSat32 || cd.offset == kSat32)
      fail(name, "ZIP64 values announced but no ZIP64 end-of-central-directory locator");
    if (r.u16(eocd + 4) != 0 || r.u16(eocd + 6) != 0 || r.u16(eocd + 8) != r.u16(eocd + 10))
      fail(name, "multi-disk zip archives are not supported");
  }
  r.need(cd.offset, cd.size, "central directory");
  // Each central header takes at least 46 bytes: a larger count is a forged header.
  if (cd.entries > cd.size / kCentralSize)
    fail(name, "central directory of " + std::to_string(cd.size) + " bytes cannot hold " +
                   std::to_string(cd.entries) + " entries");
  return cd;
}

// Fills the entry's saturated fields from a ZIP64 extra field.
void apply_zip64_extra(const ByteReader& r, uint64_t extra, uint64_t extra_len, bool disk_saturated,
                       Entry& e, const std::string& name) {
  const bool need[3] = {e.size == kSat32, e.compressed_size == kSat32, e.local_offset == kSat32};
  if (!need[0] && !need[1] && !need[2] && !disk_saturated) return;
  uint64_t* fields[3] = {&e.size, &e.compressed_size, &e.local_offset};
  for (uint64_t p = extra; p + 4 <= extra + extra_len;) {
    const uint16_t id = r.u16(p), len = r.u16(p + 2);
    if (p + 4 + len > extra + extra_len) break;
    if (id == kZip64ExtraId) {
      uint64_t q = p + 4;
      for (int i = 0; i < 3; ++i) {
        if (!need[i]) continue;
        if (q + 8 > p + 4 + len) fail(name, "member '" + e.name + "': ZIP64 extra field too short");
        *fields[i] = r.u64(q);
        q += 8;
      }
      if (disk_saturated && (q + 4 > p + 4 + len || r.u32(q) != 0))
        fail(name, "multi-disk zip archives are not supported");
      return;
    }
    p += 4 + len;
  }
  fail(name, "member '" + e.name + "': sizes are 0xFFFFFFFF but there is no ZIP64 extra field");
}

// Parses the central header at `p`; returns the offset of the next one.
uint64_t read_central_entry(const ByteReader& r, uint64_t p, uint64_t end, Entry& e,
                            const std::string& name) {
  if (p + kCentralSize > end) fail(name, "truncated central directory");
  if (r.u32(p) != kCentralSig)
    fail(name, "bad central directory signature at offset " + std::to_string(p));
  e.flags = r.u16(p + 8);
  e.method = r.u16(p + 10);
  e.crc = r.u32(p + 16);
  e.compressed_size = r.u32(p + 20);
  e.size = r.u32(p + 24);
  const uint16_t name_len = r.u16(p + 28), extra_len = r.u16(p + 30), comment_len = r.u16(p + 32);
  const uint16_t disk = r.u16(p + 34);
  e.local_offset = r.u32(p + 42);
  const uint64_t next = p + kCentralSize + name_len + extra_len + comment_len;
  if (next > end) fail(name, "truncated central directory");
  e.name = r.text(p + kCentralSize, name_len);
  if (disk != 0 && disk != kSat16) fail(name, "multi-disk zip archives are not supported");
  apply_zip64_extra(r, p + kCentralSize + name_len, extra_len, disk == kSat16, e, name);
  return next;
}

std::vector<Entry> read_central_directory(const ByteReader& r, const CentralDirectory& cd,
                                          const std::string& name) {
  std::vector<Entry> entries(cd.entries);
  std::set<std::string> names;
  uint64_t p = cd.offset;
  for (Entry& e : entries) {
    p = read_central_entry(r, p, cd.offset + cd.size, e, name);
    if (!names.insert(e.name).second) fail(name, "duplicate member name '" + e.name + "'");
  }
  return entries;
}

void check_entry(const Entry& e, const std::string& name) {
  const std::string member = "member '" + e.name + "'";
  if ((e.flags & (kFlagEncrypted | kFlagStrongEncryption)) || e.method == 99)
    fail(name, member + " is encrypted; encrypted archives are not supported");
  if (e.method != kMethodStored && e.method != kMethodDeflate)
    fail(name, member + " uses unsupported compression method " + method_text(e.method) +
                   " (supported: 0 stored, 8 deflate)");
  if (e.size > kMaxMemberSize)
    fail(name, member + " is " + std::to_string(e.size) +
                   " bytes uncompressed, more than the 4 GiB limit");
  if (e.method == kMethodStored && e.size != e.compressed_size)
    fail(name, member + " is stored but its sizes differ (" + std::to_string(e.compressed_size) +
                   " vs " + std::to_string(e.size) + ")");
  if (e.method == kMethodDeflate && e.size / kMaxDeflateRatio > e.compressed_size)
    fail(name, member + " claims " + std::to_string(e.size) + " bytes from " +
                   std::to_string(e.compressed_size) + " compressed bytes, impossible for deflate");
}

// Where the member's data starts, from its local header.
uint64_t data_offset(const ByteReader& r, const Entry& e, const std::string& name) {
  const std::string member = "member '" + e.name + "'";
  r.need(e.local_offset, kLocalSize, member + " local header");
  if (r.u32(e.local_offset) != kLocalSig) fail(name, member + ": bad local header signature");
  const uint16_t name_len = r.u16(e.local_offset + 26), extra_len = r.u16(e.local_offset + 28);
  r.need(e.local_offset + kLocalSize, name_len, member + " local header");
  if (r.text(e.local_offset + kLocalSize, name_len) != e.name)
    fail(name, member + ": local header names a different member");
  return e.local_offset + kLocalSize + name_len + extra_len;
}

// Frees the zlib stream on every path out of inflate_raw.
struct InflateStream {
  z_stream zs{};
  bool live = false;
  ~InflateStream() {
    if (live) inflateEnd(&zs);
  }
};

// Inflates a raw deflate stream (no zlib header: windowBits -15) of known output size.
std::vector<uint8_t> inflate_raw(std::span<const uint8_t> in, uint64_t size,
                                 const std::string& where) {
  std::vector<uint8_t> out(static_cast<size_t>(size));
  uint8_t no_output = 0;  // zlib rejects a null output pointer, even with room for 0 bytes
  InflateStream s;
  if (inflateInit2(&s.zs, -15) != Z_OK) fail(where, "cannot initialise zlib");
  s.live = true;
  for (;;) {
    if (s.zs.avail_in == 0) {
      s.zs.next_in = const_cast<Bytef*>(in.data() + s.zs.total_in);
      s.zs.avail_in = static_cast<uInt>(std::min<uint64_t>(kChunk, in.size() - s.zs.total_in));
    }
    if (s.zs.avail_out == 0) {
      s.zs.next_out = out.empty() ? &no_output : out.data() + s.zs.total_out;
      s.zs.avail_out = static_cast<uInt>(std::min<uint64_t>(kChunk, size - s.zs.total_out));
    }
    const int ret = inflate(&s.zs, Z_NO_FLUSH);
    if (ret == Z_STREAM_END) break;
    if (ret == Z_OK) continue;
    if (ret == Z_BUF_ERROR && s.zs.total_out == size)
      fail(where, "decompresses to more than the " + std::to_string(size) + " bytes declared");
    if (ret == Z_BUF_ERROR) fail(where, "compressed data ends early (truncated deflate stream)");
    fail(where, std::string("corrupt deflate data: ") + (s.zs.msg ? s.zs.msg : "zlib error"));
  }
  if (s.zs.total_out != size)
    fail(where, "decompresses to " + std::to_string(s.zs.total_out) + " bytes, " +
                    std::to_string(size) + " declared");
  return out;
}

std::vector<uint8_t> read_member(const ByteReader& r, const Entry& e, const std::string& name) {
  check_entry(e, name);
  const uint64_t start = data_offset(r, e, name);
  r.need(start, e.compressed_size, "member '" + e.name + "' data");
  const std::span<const uint8_t> raw = r.bytes().subspan(start, e.compressed_size);
  std::vector<uint8_t> data = e.method == kMethodStored
                                  ? std::vector<uint8_t>(raw.begin(), raw.end())
                                  : inflate_raw(raw, e.size, name + ": member '" + e.name + "'");
  const uint32_t crc = crc32_of(data);
  if (crc != e.crc)
    fail(name, "bad CRC-32 for member '" + e.name + "' (expected " + hex32(e.crc) + ", got " +
                   hex32(crc) + "); the file is corrupt");
  return data;
}

// ---- writing ----

void put(std::vector<uint8_t>& out, uint64_t v, int n) {
  for (int i = 0; i < n; ++i) out.push_back(static_cast<uint8_t>(v >> (8 * i)));
}

struct WrittenEntry {
  const std::string* name;
  uint16_t flags;
  uint32_t crc;
  uint32_t size;
  uint32_t local_offset;
};

uint16_t name_flags(const std::string& member) {
  const bool ascii = std::all_of(member.begin(), member.end(),
                                 [](char c) { return static_cast<unsigned char>(c) < 0x80; });
  return ascii ? 0 : kFlagUtf8;  // tells readers the name is UTF-8, not code page 437
}

// The fields local and central headers share, from "version needed" to the name length.
void put_common(std::vector<uint8_t>& out, const WrittenEntry& e) {
  put(out, kVersion, 2);
  put(out, e.flags, 2);
  put(out, kMethodStored, 2);
  put(out, 0, 2);  // time 00:00:00
  put(out, kDosDate1980, 2);
  put(out, e.crc, 4);
  put(out, e.size, 4);  // compressed = uncompressed: stored
  put(out, e.size, 4);
  put(out, e.name->size(), 2);
}

void put_central_header(std::vector<uint8_t>& out, const WrittenEntry& e) {
  put(out, kCentralSig, 4);
  put(out, kMadeByUnix | kVersion, 2);
  put_common(out, e);
  put(out, 0, 2);  // extra length
  put(out, 0, 2);  // comment length
  put(out, 0, 2);  // disk start
  put(out, 0, 2);  // internal attributes
  put(out, kExternalAttr, 4);
  put(out, e.local_offset, 4);
  out.insert(out.end(), e.name->begin(), e.name->end());
}

void check_writable(const std::string& member, const std::vector<uint8_t>& data, size_t offset,
                    const std::string& where) {
  if (member.empty()) fail(where, "empty member name");
  if (member.size() > kSat16) fail(where, "member name longer than 65535 bytes");
  if (data.size() >= kSat32 || offset >= kSat32)
    fail(where, "member '" + member + "' would pass 4 GiB; the writer does not write ZIP64");
}

}  // namespace

ZipMembers zip_parse_members(std::span<const uint8_t> bytes, const std::string& name) {
  const ByteReader r(bytes, name);
  const CentralDirectory cd = read_end_records(r, name);
  ZipMembers members;
  for (const Entry& e : read_central_directory(r, cd, name))
    members[e.name] = read_member(r, e, name);
  return members;
}

ZipMembers zip_read_members(const std::filesystem::path& path) {
  return zip_parse_members(read_file_bytes(path), path.string());
}

std::vector<uint8_t> zip_serialize_members(const ZipMembers& members, const std::string& name) {
  if (members.size() >= kSat16)
    fail(name, "more than 65534 members; the writer does not write ZIP64");
  std::vector<uint8_t> out;
  std::vector<WrittenEntry> written;
  for (const auto& [member, data] : members) {
    check_writable(member, data, out.size(), name);
    const WrittenEntry e{&member, name_flags(member), crc32_of(data),
                         static_cast<uint32_t>(data.size()), static_cast<uint32_t>(out.size())};
    put(out, kLocalSig, 4);
    put_common(out, e);
    put(out, 0, 2);  // extra length
    out.insert(out.end(), member.begin(), member.end());
    out.insert(out.end(), data.begin(), data.end());
    written.push_back(e);
  }
  const size_t cd_offset = out.size();
  for (const WrittenEntry& e : written) put_central_header(out, e);
  const size_t cd_size = out.size() - cd_offset;
  if (out.size() >= kSat32) fail(name, "archive would pass 4 GiB; the writer does not write ZIP64");
  put(out, kEndSig, 4);
  put(out, 0, 2);  // this disk
  put(out, 0, 2);  // disk of the central directory
  put(out, written.size(), 2);
  put(out, written.size(), 2);
  put(out, cd_size, 4);
  put(out, cd_offset, 4);
  put(out, 0, 2);  // comment length
  return out;
}

void zip_write_members(const std::filesystem::path& path, const ZipMembers& members) {
  write_file_atomic(path, zip_serialize_members(members, path.string()));
}

NpzFile npz_read(const std::filesystem::path& path, bool allow_non_finite) {
  const std::string where = path.string();
  NpzFile npz;
  for (auto& [member, bytes] : zip_read_members(path)) {
    constexpr std::string_view kSuffix = ".npy";
    if (member.size() > kSuffix.size() && member.ends_with(kSuffix)) {
      const std::string key = member.substr(0, member.size() - kSuffix.size());
      npz.arrays[key] = npy_parse(bytes, where + ":" + member, allow_non_finite);
    } else {
      npz.others[member] = std::string(bytes.begin(), bytes.end());
    }
  }
  return npz;
}

void npz_write(const std::filesystem::path& path, const NpzFile& npz) {
  const std::string where = path.string();
  ZipMembers members;
  for (const auto& [key, array] : npz.arrays) {
    if (key.empty()) fail(where, "empty array name");
    try {
      members[key + ".npy"] = npy_serialize(array);
    } catch (const Error& e) {
      fail(where + ":" + key + ".npy", e.what());  // say which array was not writable
    }
  }
  for (const auto& [member, bytes] : npz.others) {
    if (member.ends_with(".npy"))
      fail(where, "member '" + member + "' ends in .npy but is not an array");
    members[member] = std::vector<uint8_t>(bytes.begin(), bytes.end());
  }
  zip_write_members(path, members);
}

}  // namespace umf
