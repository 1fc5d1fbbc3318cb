// Tests for captions.cpp: template expansion, subjects, sequences, vocabulary coverage.
#include "umf/generator/corpus/captions.h"

#include <gtest/gtest.h>

#include <set>

#include "test_paths.h"
#include "umf/generator/text/vocab.h"
#include "umf/motion/error.h"

namespace umf::corpus {
namespace {

TEST(CorpusCaptionsTest, ExpandsEveryAlternative) {
  const auto all = all_expansions("{walks|strolls} {forward|ahead}{ quickly|}");
  EXPECT_EQ(all.size(), 8u);
  EXPECT_NE(std::find(all.begin(), all.end(), "strolls ahead"), all.end());
  EXPECT_NE(std::find(all.begin(), all.end(), "walks forward quickly"), all.end());
  // nesting and empty alternatives leave no double spaces
  const auto nested = all_expansions("turns {{left|right} |}around .");
  EXPECT_EQ(nested, (std::vector<std::string>{"turns left around.", "turns right around.", "turns around."}));
}

TEST(CorpusCaptionsTest, RandomExpansionsAreSeededAndDistinct) {
  nn::Rng a(3), b(3);
  EXPECT_EQ(expand_template("{a|b|c|d} {e|f}", a), expand_template("{a|b|c|d} {e|f}", b));
  nn::Rng rng(4);
  const auto three = distinct_expansions("{walks|strolls|steps} {forward|ahead}", 3, rng);
  EXPECT_EQ(std::set<std::string>(three.begin(), three.end()).size(), 3u);
  const auto capped = distinct_expansions("{x|y}", 5, rng);
  EXPECT_EQ(capped.size(), 2u);  // only two exist
}

TEST(CorpusCaptionsTest, RejectsUnbalancedTemplates) {
  nn::Rng rng(1);
  EXPECT_THROW(expand_template("{a|b", rng), Error);
  EXPECT_THROW(expand_template("a}b", rng), Error);
  EXPECT_THROW(expand_template("a|b", rng), Error);
}

TEST(CorpusCaptionsTest, SequencesAndSentences) {
  nn::Rng rng(2);
  const std::string two = join_sequence({"walks forward", "waves"}, rng);
  EXPECT_NE(two.find("walks forward"), std::string::npos);
  EXPECT_NE(two.find("waves"), std::string::npos);
  EXPECT_NE(two.find("then"), std::string::npos);
  const std::string three = join_sequence({"squats", "jumps", "sits down"}, rng);
  EXPECT_EQ(three.rfind("sits down"), three.size() - 9);
  EXPECT_EQ(sentence("a person", "waves ,"), "a person waves,.");
  EXPECT_EQ(sentence("two friends", "hug"), "two friends hug.");
  EXPECT_EQ(count_word(5), "five");
  EXPECT_THROW(count_word(0), Error);
}

// Every word a subject or a sequence can produce is in the bundled vocabulary.
TEST(CorpusCaptionsTest, SubjectWordsAreInTheVocabulary) {
  const text::Vocab vocab =
      text::Vocab::load(test::bundled_vocab_path());
  std::vector<std::string> texts = all_expansions(singular_subject_template());
  for (int n = 2; n <= 16; ++n)
    for (const std::string& s : all_expansions(group_subject_template(n))) texts.push_back(s);
  nn::Rng rng(5);
  for (int i = 0; i < 20; ++i) texts.push_back(join_sequence({"walks", "waves", "sits"}, rng));
  for (const std::string& t : texts) EXPECT_TRUE(vocab.encode(t).unknown.empty()) << t;
}

}  // namespace
}  // namespace umf::corpus
