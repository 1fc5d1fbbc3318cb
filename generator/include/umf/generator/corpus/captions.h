// Caption templates for the procedural corpus.
//
// A template is text with alternatives in braces, nested as needed: "{walks|strolls} {forward|
// ahead}{ quickly|}" expands to one of 2 x 2 x 2 sentences; an empty alternative makes a part
// optional. Actions describe themselves with templates of third-person verb phrases; subjects
// ("a person", "someone", "two friends", "a group of five") and sequences ("A, then B") are
// composed here, so every caption of the corpus comes from a finite, checkable set of words.
#pragma once

#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "umf/generator/nn/rng.h"

namespace umf::corpus {

// One expansion of a template, choosing every alternative uniformly with rng. Throws Error on
// unbalanced braces. Runs of spaces left by empty alternatives are collapsed.
std::string expand_template(std::string_view pattern, nn::Rng& rng);

// Every expansion of a template (for vocabulary checks), or the first `limit` of them.
std::vector<std::string> all_expansions(std::string_view pattern, size_t limit = 100000);

// Up to `count` distinct expansions (fewer when the template has fewer), in draw order.
std::vector<std::string> distinct_expansions(std::string_view pattern, size_t count,
                                             nn::Rng& rng);

// Up to `count` distinct captions drawn from make_caption (4 * count draws at most: a template
// with few expansions gives fewer).
std::vector<std::string> distinct_captions(int count,
                                           const std::function<std::string()>& make_caption);

// A singular subject: "a person", "someone", "a man", ...
std::string singular_subject(nn::Rng& rng);
// A template of the singular subjects (for vocabulary checks).
std::string_view singular_subject_template();

// A subject for n people (n >= 2): "two people", "a pair of friends", "a group of five", ...
std::string group_subject(int n, nn::Rng& rng);
std::string group_subject_template(int n);

// The English word of 1..20 ("one" ... "twenty").
std::string_view count_word(int n);

// Verb phrases one after the other: "walks forward, then waves", "first squats and then
// jumps", "walks forward, turns around, and then sits down".
std::string join_sequence(const std::vector<std::string>& verb_phrases, nn::Rng& rng);

// "subject verb_phrase." with the first letter as is (HumanML3D captions are mostly lower case).
std::string sentence(const std::string& subject, const std::string& verb_phrase);

}  // namespace umf::corpus
