// Caption templates (see captions.h).
#include "umf/generator/corpus/captions.h"

#include <algorithm>
#include <array>
#include <set>

#include "umf/motion/error.h"

namespace umf::corpus {
namespace {

// A parsed template: a sequence of parts, each a literal or a choice between templates.
struct Node {
  std::string literal;                 // when alternatives is empty
  std::vector<std::vector<Node>> alternatives;
};

std::vector<Node> parse(std::string_view s, size_t& i, bool nested, std::string_view whole) {
  std::vector<Node> seq;
  std::string literal;
  auto flush = [&] {
    if (!literal.empty()) seq.push_back(Node{literal, {}});
    literal.clear();
  };
  while (i < s.size()) {
    const char c = s[i];
    if (c == '{') {
      flush();
      ++i;
      Node choice;
      while (true) {
        choice.alternatives.push_back(parse(s, i, true, whole));
        if (i >= s.size()) throw Error("caption template '" + std::string(whole) + "': unclosed '{'");
        if (s[i++] == '}') break;  // else '|': next alternative
      }
      seq.push_back(std::move(choice));
    } else if (nested && (c == '|' || c == '}')) {
      break;
    } else if (c == '}' || c == '|') {
      throw Error("caption template '" + std::string(whole) + "': '" + std::string(1, c) +
                  "' outside braces");
    } else {
      literal += c;
      ++i;
    }
  }
  flush();
  return seq;
}

std::vector<Node> parse_template(std::string_view pattern) {
  size_t i = 0;
  return parse(pattern, i, false, pattern);
}

void expand_random(const std::vector<Node>& seq, nn::Rng& rng, std::string& out) {
  for (const Node& node : seq) {
    if (node.alternatives.empty()) {
      out += node.literal;
    } else {
      expand_random(node.alternatives[rng.below(node.alternatives.size())], rng, out);
    }
  }
}

// Every expansion of seq[k..] appended to prefix.
void expand_all(const std::vector<Node>& seq, size_t k, const std::string& prefix,
                std::vector<std::string>& out, size_t limit) {
  if (out.size() >= limit) return;
  if (k == seq.size()) {
    out.push_back(prefix);
    return;
  }
  const Node& node = seq[k];
  if (node.alternatives.empty()) {
    expand_all(seq, k + 1, prefix + node.literal, out, limit);
    return;
  }
  for (const auto& alternative : node.alternatives) {
    std::vector<std::string> heads;
    expand_all(alternative, 0, prefix, heads, limit);
    for (const std::string& head : heads) expand_all(seq, k + 1, head, out, limit);
  }
}

// Collapses runs of spaces, drops spaces before punctuation and at the ends.
std::string tidy(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == ' ' && (out.empty() || out.back() == ' ')) continue;
    if ((c == ',' || c == '.' || c == ';') && !out.empty() && out.back() == ' ') out.pop_back();
    out += c;
  }
  while (!out.empty() && out.back() == ' ') out.pop_back();
  return out;
}

constexpr std::array<std::string_view, 20> kCountWords = {
    "one",     "two",     "three",     "four",     "five",    "six",      "seven",
    "eight",   "nine",    "ten",       "eleven",   "twelve",  "thirteen", "fourteen",
    "fifteen", "sixteen", "seventeen", "eighteen", "nineteen", "twenty"};

}  // namespace

std::string expand_template(std::string_view pattern, nn::Rng& rng) {
  std::string out;
  expand_random(parse_template(pattern), rng, out);
  return tidy(out);
}

std::vector<std::string> all_expansions(std::string_view pattern, size_t limit) {
  std::vector<std::string> raw;
  expand_all(parse_template(pattern), 0, "", raw, limit);
  std::vector<std::string> out;
  std::set<std::string> seen;
  for (const std::string& s : raw)
    if (seen.insert(tidy(s)).second) out.push_back(tidy(s));
  return out;
}

std::vector<std::string> distinct_expansions(std::string_view pattern, size_t count,
                                             nn::Rng& rng) {
  const std::vector<Node> tree = parse_template(pattern);
  std::vector<std::string> out;
  std::set<std::string> seen;
  // a template with fewer expansions than `count` runs out of new ones: stop after many misses
  for (size_t tries = 0; out.size() < count && tries < 50 * count; ++tries) {
    std::string s;
    expand_random(tree, rng, s);
    s = tidy(s);
    if (seen.insert(s).second) out.push_back(s);
  }
  return out;
}

std::vector<std::string> distinct_captions(int count,
                                           const std::function<std::string()>& make_caption) {
  std::vector<std::string> out;
  for (int i = 0; i < count * 4 && static_cast<int>(out.size()) < count; ++i) {
    std::string caption = make_caption();
    if (std::find(out.begin(), out.end(), caption) == out.end()) out.push_back(std::move(caption));
  }
  return out;
}

std::string_view singular_subject_template() {
  return "{a person|someone|a man|a woman|the person|a human|an individual|a figure}";
}

std::string singular_subject(nn::Rng& rng) { return expand_template(singular_subject_template(), rng); }

std::string_view count_word(int n) {
  if (n < 1 || n > static_cast<int>(kCountWords.size())) throw Error("count_word: n out of range");
  return kCountWords[n - 1];
}

std::string group_subject_template(int n) {
  if (n < 2) throw Error("group_subject: needs at least two people");
  const std::string count(count_word(n));
  if (n == 2)
    return "{two people|two persons|a pair of people|two friends|both people|two men|two women|"
           "a man and a woman|the pair|the two}";
  return "{" + count + " people|" + count + " persons|a group of " + count + "|" + count +
         " friends|a group of " + count + " people|the " + count + " of them}";
}

std::string group_subject(int n, nn::Rng& rng) { return expand_template(group_subject_template(n), rng); }

std::string join_sequence(const std::vector<std::string>& verb_phrases, nn::Rng& rng) {
  if (verb_phrases.empty()) throw Error("join_sequence: no verb phrases");
  if (verb_phrases.size() == 1) return verb_phrases[0];
  if (verb_phrases.size() == 2) {
    const std::string& a = verb_phrases[0];
    const std::string& b = verb_phrases[1];
    switch (rng.below(4)) {
      case 0: return a + ", then " + b;
      case 1: return a + " and then " + b;
      case 2: return "first " + a + ", then " + b;
      default: return a + ", and after that " + b;
    }
  }
  std::string out;
  for (size_t i = 0; i + 1 < verb_phrases.size(); ++i) out += verb_phrases[i] + ", ";
  return out + (rng.below(2) ? "and then " : "then ") + verb_phrases.back();
}

std::string sentence(const std::string& subject, const std::string& verb_phrase) {
  return tidy(subject + " " + verb_phrase + ".");
}

}  // namespace umf::corpus
