// Caption tokenizer (rules in tokenizer.h): normalise the bytes, then one left-to-right scan that
// cuts words, numbers, clitics and punctuation.
#include "umf/generator/text/tokenizer.h"

#include <array>
#include <cassert>

namespace umf::text {
namespace {

constexpr std::array<const char*, 20> kOnes = {
    "zero",     "one",     "two",     "three",     "four",     "five",    "six",
    "seven",    "eight",   "nine",    "ten",       "eleven",   "twelve",  "thirteen",
    "fourteen", "fifteen", "sixteen", "seventeen", "eighteen", "nineteen"};
constexpr std::array<const char*, 10> kTens = {"",      "",      "twenty",  "thirty", "forty",
                                               "fifty", "sixty", "seventy", "eighty", "ninety"};

// The clitics split off after an apostrophe ("'s", "'re", ...), without the apostrophe; "n't"
// is handled apart because it takes the word's last letter.
constexpr std::array<std::string_view, 6> kClitics = {"s", "re", "ll", "ve", "m", "d"};

bool is_space(unsigned char c) {
  return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f';
}
bool is_digit(unsigned char c) { return c >= '0' && c <= '9'; }
// after lower-casing: ASCII letters and every non-ASCII (UTF-8) byte
bool is_letter(unsigned char c) { return (c >= 'a' && c <= 'z') || c >= 0x80; }
bool is_word_char(unsigned char c) { return is_letter(c) || is_digit(c); }
bool is_ascii_letter(unsigned char c) { return c >= 'a' && c <= 'z'; }

// ASCII lower case; typographic quotes and dashes to their ASCII forms.
std::string normalise(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (size_t i = 0; i < text.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    // U+2013 U+2014 (dashes), U+2018 U+2019 (single quotes), U+201C U+201D (double quotes)
    if (c == 0xE2 && i + 2 < text.size() && static_cast<unsigned char>(text[i + 1]) == 0x80) {
      const unsigned char last = static_cast<unsigned char>(text[i + 2]);
      const char ascii = (last == 0x93 || last == 0x94)   ? '-'
                         : (last == 0x98 || last == 0x99) ? '\''
                         : (last == 0x9C || last == 0x9D) ? '"'
                                                          : '\0';
      if (ascii != '\0') {
        out += ascii;
        i += 2;
        continue;
      }
    }
    out += (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : static_cast<char>(c);
  }
  return out;
}

bool is_spelled_integer(const std::string& token) {
  if (token.empty() || token.size() > 3) return false;  // kMaxSpelledNumber = 999
  for (char c : token)
    if (!is_digit(static_cast<unsigned char>(c))) return false;
  return token.size() == 1 || token[0] != '0';
}

// Emits a finished word: integers become words, everything else goes as it is.
void emit_word(std::vector<std::string>& tokens, std::string word) {
  if (word.empty()) return;
  if (is_spelled_integer(word)) {
    for (std::string& w : number_words(std::stoi(word))) tokens.push_back(std::move(w));
    return;
  }
  tokens.push_back(std::move(word));
}

// The ASCII letters starting at s[i] (a clitic candidate) when a non-word byte or the end follows.
std::string_view letters_to_word_end(const std::string& s, size_t i) {
  size_t end = i;
  while (end < s.size() && is_ascii_letter(static_cast<unsigned char>(s[end]))) ++end;
  if (end < s.size() && is_word_char(static_cast<unsigned char>(s[end]))) return {};
  return std::string_view(s).substr(i, end - i);
}

}  // namespace

std::vector<std::string> number_words(int n) {
  assert(n >= 0 && n <= kMaxSpelledNumber);
  std::vector<std::string> words;
  if (n >= 100) {
    words.emplace_back(kOnes[n / 100]);
    words.emplace_back("hundred");
    n %= 100;
    if (n == 0) return words;
  }
  if (n < 20) {
    words.emplace_back(kOnes[n]);
  } else {
    std::string w = kTens[n / 10];
    if (n % 10 != 0) w += std::string("-") + kOnes[n % 10];
    words.push_back(std::move(w));
  }
  return words;
}

std::vector<std::string> tokenize(std::string_view text) {
  const std::string s = normalise(text);
  std::vector<std::string> tokens;
  size_t i = 0;
  while (i < s.size()) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    // whitespace and control bytes separate tokens
    if (is_space(c) || c < 0x20 || c == 0x7F) {
      ++i;
      continue;
    }
    // punctuation: one token per character
    if (!is_word_char(c)) {
      tokens.emplace_back(1, static_cast<char>(c));
      ++i;
      continue;
    }
    // a word: letters and digits, joined by in-word hyphens and in-number '.' ','
    std::string word;
    while (i < s.size()) {
      const unsigned char here = static_cast<unsigned char>(s[i]);
      if (is_word_char(here)) {
        word += static_cast<char>(here);
        ++i;
        continue;
      }
      const unsigned char prev = static_cast<unsigned char>(word.back());
      const unsigned char next = i + 1 < s.size() ? static_cast<unsigned char>(s[i + 1]) : 0;
      const bool joins = (here == '-' && is_letter(prev) && is_letter(next)) ||
                         ((here == '.' || here == ',') && is_digit(prev) && is_digit(next));
      if (!joins) break;
      word += static_cast<char>(here);
      ++i;
    }
    // a clitic after the word: "'s" "'re" "'ll" "'ve" "'m" "'d", or "n't" taking the last n
    if (i < s.size() && s[i] == '\'' && is_letter(static_cast<unsigned char>(word.back()))) {
      const std::string_view after = letters_to_word_end(s, i + 1);
      if (after == "t" && word.back() == 'n') {
        word.pop_back();
        emit_word(tokens, std::move(word));
        tokens.emplace_back("n't");
        i += 2;
        continue;
      }
      for (std::string_view clitic : kClitics) {
        if (after != clitic) continue;
        emit_word(tokens, std::move(word));
        std::string token(1, '\'');
        token.append(clitic);
        tokens.push_back(std::move(token));
        word.clear();
        i += 1 + clitic.size();
        break;
      }
    }
    emit_word(tokens, std::move(word));
  }
  return tokens;
}

}  // namespace umf::text
