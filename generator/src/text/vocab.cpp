// The .vocab file (format in vocab.h): f16 conversion, writer, checking reader, the Vocab class
// and the extra word list. The wink JSON reader that builds one is in wink_json.cpp.
#include "umf/generator/text/vocab.h"

#include "umf/generator/nn/half.h"

#include <zlib.h>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <unordered_set>

#include "umf/generator/text/tokenizer.h"
#include "umf/motion/error.h"
#include "umf/motion/io.h"

namespace umf::text {
namespace {

constexpr char kMagic[8] = {'U', 'M', 'F', 'V', 'O', 'C', 'A', 'B'};
constexpr uint32_t kVersion = 1;
constexpr size_t kHeaderBytes = 24;  // magic, version, V, D, dtype
constexpr size_t kChecksumBytes = 4;

uint32_t float_bits(float f) {
  uint32_t u;
  std::memcpy(&u, &f, 4);
  return u;
}
float bits_float(uint32_t u) {
  float f;
  std::memcpy(&f, &u, 4);
  return f;
}

uint32_t crc32_of(std::span<const uint8_t> data) {
  uLong crc = crc32(0L, Z_NULL, 0);
  size_t done = 0;
  while (done < data.size()) {  // zlib takes uInt lengths
    const size_t n = std::min<size_t>(data.size() - done, 1u << 30);
    crc = crc32(crc, data.data() + done, static_cast<uInt>(n));
    done += n;
  }
  return static_cast<uint32_t>(crc);
}

// little-endian writers
void put_u16(std::vector<uint8_t>& out, uint16_t v) {
  out.push_back(static_cast<uint8_t>(v));
  out.push_back(static_cast<uint8_t>(v >> 8));
}
void put_u32(std::vector<uint8_t>& out, uint32_t v) {
  for (int shift = 0; shift < 32; shift += 8) out.push_back(static_cast<uint8_t>(v >> shift));
}
uint16_t get_u16(const uint8_t* p) { return static_cast<uint16_t>(p[0] | (p[1] << 8)); }
uint32_t get_u32(const uint8_t* p) {
  return static_cast<uint32_t>(p[0]) | (static_cast<uint32_t>(p[1]) << 8) |
         (static_cast<uint32_t>(p[2]) << 16) | (static_cast<uint32_t>(p[3]) << 24);
}

// 'word' for messages, with control bytes escaped.
std::string quote_word(std::string_view word) {
  std::string out = "'";
  for (char c : word) {
    const unsigned char u = static_cast<unsigned char>(c);
    if (u < 0x20 || u == 0x7F) {
      static const char* hex = "0123456789abcdef";
      out += "\\x";
      out += hex[u >> 4];
      out += hex[u & 15];
    } else {
      out += c;
    }
  }
  return out + "'";
}

// The checks a writer and from_data share with the file reader.
void check_data(const VocabData& data, VocabDType dtype, const std::string& where) {
  if (data.words.empty()) fail(where, "the vocabulary has no words (V = 0)");
  if (data.words.size() > std::numeric_limits<uint32_t>::max())
    fail(where, std::to_string(data.words.size()) + " words do not fit a uint32 count");
  if (data.dim <= 0) fail(where, "dimensions must be positive, got " + std::to_string(data.dim));
  const size_t dim = static_cast<size_t>(data.dim);
  if (data.unknown.size() != dim)
    fail(where, "unknown vector: expected " + std::to_string(dim) + " values, got " +
                    std::to_string(data.unknown.size()));
  if (data.vectors.size() != data.words.size() * dim)
    fail(where, "vectors: expected " + std::to_string(data.words.size()) + " x " +
                    std::to_string(dim) + " values, got " + std::to_string(data.vectors.size()));
  std::unordered_set<std::string_view> seen;
  for (size_t i = 0; i < data.words.size(); ++i) {
    const std::string& w = data.words[i];
    if (w.empty()) fail(where, "word " + std::to_string(i) + " is empty");
    if (w.size() > std::numeric_limits<uint16_t>::max())
      fail(where, "word " + std::to_string(i) + " is " + std::to_string(w.size()) +
                      " bytes long (at most 65535)");
    if (!seen.insert(w).second) fail(where, "duplicate word " + quote_word(w));
  }
  auto check_values = [&](const float* v, const std::string& row) {
    for (size_t j = 0; j < dim; ++j) {
      if (!std::isfinite(v[j]))
        fail(where, row + ": value " + std::to_string(j) + " is not finite");
      if (dtype == VocabDType::kF16 && std::isinf(nn::half_to_float(nn::float_to_half(v[j]))))
        fail(where, row + ": value " + std::to_string(j) + " (" + std::to_string(v[j]) +
                        ") overflows f16");
    }
  };
  check_values(data.unknown.data(), "unknown vector");
  for (size_t i = 0; i < data.words.size(); ++i)
    check_values(data.vectors.data() + i * dim, "word " + quote_word(data.words[i]));
}

void put_values(std::vector<uint8_t>& out, const float* v, size_t n, VocabDType dtype) {
  for (size_t i = 0; i < n; ++i) {
    if (dtype == VocabDType::kF32)
      put_u32(out, float_bits(v[i]));
    else
      put_u16(out, nn::float_to_half(v[i]));
  }
}

void get_values(const uint8_t* p, size_t n, VocabDType dtype, float* out) {
  for (size_t i = 0; i < n; ++i)
    out[i] = dtype == VocabDType::kF32 ? bits_float(get_u32(p + 4 * i))
                                       : nn::half_to_float(get_u16(p + 2 * i));
}

std::string_view trim(std::string_view s) {
  const auto is_blank = [](char c) { return c == ' ' || c == '\t' || c == '\r'; };
  while (!s.empty() && is_blank(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_blank(s.back())) s.remove_suffix(1);
  return s;
}

}  // namespace

const char* dtype_name(VocabDType dtype) { return dtype == VocabDType::kF16 ? "f16" : "f32"; }
int dtype_size(VocabDType dtype) { return dtype == VocabDType::kF16 ? 2 : 4; }

VocabDType dtype_from_name(std::string_view name, const std::string& where) {
  if (name == "f32") return VocabDType::kF32;
  if (name == "f16") return VocabDType::kF16;
  fail(where, "unknown dtype '" + std::string(name) + "' (expected f16 or f32)");
}

std::vector<uint8_t> vocab_serialize(const VocabData& data, VocabDType dtype) {
  check_data(data, dtype, "vocab");
  std::vector<uint8_t> out;
  size_t word_bytes = 0;
  for (const std::string& w : data.words) word_bytes += 2 + w.size();
  out.reserve(kHeaderBytes + word_bytes + (data.words.size() + 1) * data.dim * dtype_size(dtype) +
              kChecksumBytes);
  // header
  for (char c : kMagic) out.push_back(static_cast<uint8_t>(c));
  put_u32(out, kVersion);
  put_u32(out, static_cast<uint32_t>(data.words.size()));
  put_u32(out, static_cast<uint32_t>(data.dim));
  put_u32(out, static_cast<uint32_t>(dtype));
  // words
  for (const std::string& w : data.words) {
    put_u16(out, static_cast<uint16_t>(w.size()));
    out.insert(out.end(), w.begin(), w.end());
  }
  // unknown vector, then the word vectors
  put_values(out, data.unknown.data(), data.unknown.size(), dtype);
  put_values(out, data.vectors.data(), data.vectors.size(), dtype);
  put_u32(out, crc32_of(out));
  return out;
}

VocabData vocab_parse(std::span<const uint8_t> bytes, const std::string& source,
                      VocabDType* dtype_out) {
  const size_t n = bytes.size();
  const uint8_t* p = bytes.data();
  // header
  if (n < 8 || std::memcmp(p, kMagic, 8) != 0)
    fail(source, "not a vocabulary file (bad magic: expected \"UMFVOCAB\")");
  if (n < kHeaderBytes + kChecksumBytes)
    fail(source, "truncated: " + std::to_string(n) + " bytes, the header alone needs " +
                     std::to_string(kHeaderBytes + kChecksumBytes));
  const uint32_t version = get_u32(p + 8);
  if (version != kVersion)
    fail(source, "unsupported version " + std::to_string(version) + " (this build reads version " +
                     std::to_string(kVersion) + ")");
  const uint32_t count = get_u32(p + 12);
  const uint32_t dim = get_u32(p + 16);
  const uint32_t dtype_code = get_u32(p + 20);
  if (dtype_code > 1)
    fail(source,
         "unsupported dtype " + std::to_string(dtype_code) + " (expected 0 = f32 or 1 = f16)");
  const VocabDType dtype = static_cast<VocabDType>(dtype_code);
  if (count == 0) fail(source, "the vocabulary has no words (V = 0)");
  if (dim == 0) fail(source, "dimensions are 0 (D must be at least 1)");
  // each word takes at least 3 bytes: refuse a count the file cannot hold before allocating
  if (count > (n - kHeaderBytes) / 3)
    fail(source, "truncated: " + std::to_string(count) + " words cannot fit in " +
                     std::to_string(n) + " bytes");

  // words
  VocabData data;
  if (dim > static_cast<uint32_t>(std::numeric_limits<int>::max()))
    fail(source, "dimensions " + std::to_string(dim) + " too large");
  data.dim = static_cast<int>(dim);
  data.words.reserve(count);
  size_t pos = kHeaderBytes;
  std::unordered_map<std::string_view, uint32_t> first_row;
  for (uint32_t i = 0; i < count; ++i) {
    if (pos + 2 > n)
      fail(source, "truncated: word " + std::to_string(i) + " of " + std::to_string(count) +
                       " starts at byte " + std::to_string(pos) + ", the file has " +
                       std::to_string(n));
    const size_t len = get_u16(p + pos);
    pos += 2;
    if (len == 0) fail(source, "word " + std::to_string(i) + " is empty");
    if (pos + len > n)
      fail(source, "truncated: word " + std::to_string(i) + " needs " + std::to_string(len) +
                       " bytes at byte " + std::to_string(pos) + ", the file has " +
                       std::to_string(n));
    data.words.emplace_back(reinterpret_cast<const char*>(p + pos), len);
    pos += len;
  }
  for (uint32_t i = 0; i < count; ++i) {
    const auto [it, fresh] = first_row.emplace(data.words[i], i);
    if (!fresh)
      fail(source, "duplicate word " + quote_word(data.words[i]) + " (rows " +
                       std::to_string(it->second) + " and " + std::to_string(i) + ")");
  }

  // vectors and checksum: exactly (V + 1) x D values and 4 bytes must remain
  const uint64_t elem = static_cast<uint64_t>(dtype_size(dtype));
  const uint64_t rows = static_cast<uint64_t>(count) + 1;
  const uint64_t remaining = n - pos;
  const bool fits = dim <= (std::numeric_limits<uint64_t>::max() - kChecksumBytes) / elem / rows;
  const uint64_t expected = rows * dim * elem + kChecksumBytes;  // valid when `fits`
  if (!fits || remaining < expected)
    fail(source, "truncated: the vectors and checksum need " +
                     (fits ? std::to_string(expected) : std::string("more than 2^64")) +
                     " bytes after the words, the file has " + std::to_string(remaining));
  if (remaining > expected)
    fail(source, std::to_string(remaining - expected) + " unexpected bytes after the checksum");
  const uint32_t stored = get_u32(p + n - kChecksumBytes);
  const uint32_t computed = crc32_of(bytes.first(n - kChecksumBytes));
  if (stored != computed) {
    char msg[96];
    std::snprintf(msg, sizeof msg, "checksum mismatch: stored %08x, computed %08x (file corrupt)",
                  stored, computed);
    fail(source, msg);
  }

  data.unknown.resize(dim);
  get_values(p + pos, dim, dtype, data.unknown.data());
  pos += dim * elem;
  data.vectors.resize(static_cast<size_t>(count) * dim);
  get_values(p + pos, data.vectors.size(), dtype, data.vectors.data());
  auto check_finite = [&](const float* v, const std::string& row) {
    for (uint32_t j = 0; j < dim; ++j)
      if (!std::isfinite(v[j]))
        fail(source, row + ": value " + std::to_string(j) + " is not finite");
  };
  check_finite(data.unknown.data(), "unknown vector");
  for (uint32_t i = 0; i < count; ++i)
    check_finite(data.vectors.data() + static_cast<size_t>(i) * dim,
                 "word " + quote_word(data.words[i]));
  if (dtype_out) *dtype_out = dtype;
  return data;
}

VocabData vocab_read(const std::filesystem::path& path, VocabDType* dtype) {
  const std::vector<uint8_t> bytes = read_file_bytes(path);
  return vocab_parse(bytes, path.string(), dtype);
}

size_t vocab_write(const std::filesystem::path& path, const VocabData& data, VocabDType dtype) {
  std::vector<uint8_t> bytes;
  try {
    bytes = vocab_serialize(data, dtype);
  } catch (const Error& e) {
    throw Error(path.string() + ": " + e.what());
  }
  write_file_atomic(path, bytes);
  return bytes.size();
}

// ---- Vocab ----

Vocab Vocab::load(const std::filesystem::path& path) {
  VocabDType dtype = VocabDType::kF32;
  VocabData data = vocab_read(path, &dtype);
  return assemble(std::move(data), dtype);
}

Vocab Vocab::from_data(VocabData data, VocabDType dtype) {
  check_data(data, dtype, "vocab");
  return assemble(std::move(data), dtype);
}

Vocab Vocab::assemble(VocabData data, VocabDType dtype) {
  Vocab vocab;
  vocab.dim_ = data.dim;
  vocab.dtype_ = dtype;
  vocab.words_ = std::move(data.words);
  vocab.table_ = std::move(data.vectors);
  vocab.table_.insert(vocab.table_.end(), data.unknown.begin(), data.unknown.end());
  vocab.rows_.reserve(vocab.words_.size());
  for (size_t i = 0; i < vocab.words_.size(); ++i)
    vocab.rows_.emplace(vocab.words_[i], static_cast<int32_t>(i));
  return vocab;
}

const std::string& Vocab::word(int i) const {
  assert(i >= 0 && i < size());
  return words_[static_cast<size_t>(i)];
}

std::optional<int32_t> Vocab::index(std::string_view word) const {
  const auto it = rows_.find(word);
  if (it == rows_.end()) return std::nullopt;
  return it->second;
}

int32_t Vocab::lookup(std::string_view token) const {
  const auto it = rows_.find(token);
  return it == rows_.end() ? unknown_index() : it->second;
}

const float* Vocab::vector(int32_t i) const {
  assert(i >= 0 && i <= size());
  return table_.data() + static_cast<size_t>(i) * static_cast<size_t>(dim_);
}

TextEncoding Vocab::encode(std::string_view text) const {
  TextEncoding out;
  auto push = [&](std::string token) {
    const int32_t id = lookup(token);
    if (id == unknown_index() &&
        std::find(out.unknown.begin(), out.unknown.end(), token) == out.unknown.end())
      out.unknown.push_back(token);
    out.ids.push_back(id);
    out.tokens.push_back(std::move(token));
  };
  for (std::string& token : tokenize(text)) {
    // a hyphenated word the vocabulary lacks goes as its parts: "half-turn" -> half - turn
    const bool hyphenated = token.size() > 1 && token.find('-') != std::string::npos;
    if (!hyphenated || contains(token)) {
      push(std::move(token));
      continue;
    }
    size_t start = 0;
    while (true) {
      const size_t dash = token.find('-', start);
      push(token.substr(start, dash - start));
      if (dash == std::string::npos) break;
      push("-");
      start = dash + 1;
    }
  }
  return out;
}

// ---- word list ----

VocabWordList parse_word_list(std::string_view text, const std::string& source) {
  VocabWordList list;
  std::unordered_set<std::string> words;
  std::unordered_map<std::string, std::string> alias_source;
  auto check_word = [&](std::string_view w, int line) {
    const std::string where = source + ": line " + std::to_string(line);
    for (char c : w) {
      if (c == ' ' || c == '\t') fail(where, quote_word(w) + " has a space (one word a line)");
      if (c >= 'A' && c <= 'Z') fail(where, quote_word(w) + " is not lower case");
    }
  };
  int line_no = 0;
  size_t start = 0;
  while (start <= text.size()) {
    const size_t end = std::min(text.find('\n', start), text.size());
    const std::string_view line = trim(text.substr(start, end - start));
    start = end + 1;
    ++line_no;
    if (line.empty() || line.front() == '#') continue;
    const size_t eq = line.find('=');
    if (eq == std::string_view::npos) {
      check_word(line, line_no);
      if (alias_source.count(std::string(line)))
        fail(source + ": line " + std::to_string(line_no),
             quote_word(line) + " is both a word and an alias");
      if (words.insert(std::string(line)).second) list.words.emplace_back(line);
      continue;
    }
    const std::string_view word = trim(line.substr(0, eq));
    const std::string_view from = trim(line.substr(eq + 1));
    if (word.empty() || from.empty())
      fail(source + ": line " + std::to_string(line_no),
           "expected 'word = source', got " + quote_word(line));
    check_word(word, line_no);
    check_word(from, line_no);
    if (words.count(std::string(word)))
      fail(source + ": line " + std::to_string(line_no),
           quote_word(word) + " is both a word and an alias");
    const auto [it, fresh] = alias_source.emplace(word, from);
    if (fresh)
      list.aliases.emplace_back(word, from);
    else if (it->second != from)
      fail(source + ": line " + std::to_string(line_no),
           "alias " + quote_word(word) + " given twice, as " + quote_word(it->second) + " and " +
               quote_word(from));
  }
  return list;
}

}  // namespace umf::text
